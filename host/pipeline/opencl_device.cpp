// opencl_device.cpp: device discovery and error names.
#include "pipeline/opencl_device.h"

#include <algorithm>
#include <cstdlib>
#include <sstream>

#include "common/error.h"

namespace clr {

std::string DeviceInfo::label() const {
    return device_name + " (" + platform_name + ")";
}

static std::string trimmed(std::string s) {
    while (!s.empty() && (s.back() == '\0' || s.back() == ' ')) s.pop_back();
    return s;
}

std::vector<DeviceInfo> list_devices() {
    std::vector<DeviceInfo> out;
    std::vector<cl::Platform> platforms;
    try {
        cl::Platform::get(&platforms);
    } catch (const cl::Error&) {
        return out;  // CL_PLATFORM_NOT_FOUND_KHR: no ICD installed
    }
    for (const cl::Platform& platform : platforms) {
        std::vector<cl::Device> devices;
        try {
            platform.getDevices(CL_DEVICE_TYPE_ALL, &devices);
        } catch (const cl::Error&) {
            continue;  // a platform without devices
        }
        for (const cl::Device& device : devices) {
            try {
                DeviceInfo info;
                info.index = static_cast<int>(out.size());
                info.platform = platform;
                info.device = device;
                info.platform_name = trimmed(platform.getInfo<CL_PLATFORM_NAME>());
                info.device_name = trimmed(device.getInfo<CL_DEVICE_NAME>());
                info.device_version = trimmed(device.getInfo<CL_DEVICE_VERSION>());
                info.driver_version = trimmed(device.getInfo<CL_DRIVER_VERSION>());
                info.type = device.getInfo<CL_DEVICE_TYPE>();
                std::string ext = device.getInfo<CL_DEVICE_EXTENSIONS>();
                info.int64_atomics = ext.find("cl_khr_int64_extended_atomics") != std::string::npos &&
                                     ext.find("cl_khr_int64_base_atomics") != std::string::npos;
                info.correctly_rounded_divide_sqrt =
                    (device.getInfo<CL_DEVICE_SINGLE_FP_CONFIG>() & CL_FP_CORRECTLY_ROUNDED_DIVIDE_SQRT) != 0;
                info.max_alloc_bytes = device.getInfo<CL_DEVICE_MAX_MEM_ALLOC_SIZE>();
                info.global_mem_bytes = device.getInfo<CL_DEVICE_GLOBAL_MEM_SIZE>();
                info.local_mem_bytes = device.getInfo<CL_DEVICE_LOCAL_MEM_SIZE>();
                info.compute_units = device.getInfo<CL_DEVICE_MAX_COMPUTE_UNITS>();
                info.max_work_group_size = device.getInfo<CL_DEVICE_MAX_WORK_GROUP_SIZE>();
                info.max_work_item_size = device.getInfo<CL_DEVICE_MAX_WORK_ITEM_SIZES>().at(0);
                out.push_back(info);
            } catch (const cl::Error& e) {
                // A device that cannot answer the queries the pipeline needs is left out, and said so.
                std::fprintf(stderr, "warning: OpenCL device skipped: %s: %s\n", e.what(),
                             cl_error_name(e.err()).c_str());
            }
        }
    }
    return out;
}

static std::string lowered(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
    return s;
}

DeviceInfo select_device(const std::string& choice) {
    std::vector<DeviceInfo> devices = list_devices();
    if (devices.empty()) throw Error("OpenCL: no platform or device found (is pocl-opencl-icd installed?)");
    if (choice.empty()) return devices.front();
    bool numeric = std::all_of(choice.begin(), choice.end(), [](unsigned char c) { return std::isdigit(c); });
    if (numeric) {
        size_t index = std::stoul(choice);
        if (index >= devices.size())
            throw Error("device " + choice + ": there are " + std::to_string(devices.size()) +
                        " OpenCL devices");
        return devices[index];
    }
    for (const DeviceInfo& d : devices)
        if (lowered(d.platform_name + " " + d.device_name).find(lowered(choice)) != std::string::npos)
            return d;
    throw Error("device '" + choice + "': no OpenCL device name matches (see 'clraster devices')");
}

std::string cl_error_name(cl_int code) {
    switch (code) {
#define CLR_ERROR_CASE(name) \
    case name:               \
        return #name;
        CLR_ERROR_CASE(CL_SUCCESS)
        CLR_ERROR_CASE(CL_DEVICE_NOT_FOUND)
        CLR_ERROR_CASE(CL_DEVICE_NOT_AVAILABLE)
        CLR_ERROR_CASE(CL_COMPILER_NOT_AVAILABLE)
        CLR_ERROR_CASE(CL_MEM_OBJECT_ALLOCATION_FAILURE)
        CLR_ERROR_CASE(CL_OUT_OF_RESOURCES)
        CLR_ERROR_CASE(CL_OUT_OF_HOST_MEMORY)
        CLR_ERROR_CASE(CL_PROFILING_INFO_NOT_AVAILABLE)
        CLR_ERROR_CASE(CL_MEM_COPY_OVERLAP)
        CLR_ERROR_CASE(CL_IMAGE_FORMAT_MISMATCH)
        CLR_ERROR_CASE(CL_IMAGE_FORMAT_NOT_SUPPORTED)
        CLR_ERROR_CASE(CL_BUILD_PROGRAM_FAILURE)
        CLR_ERROR_CASE(CL_MAP_FAILURE)
        CLR_ERROR_CASE(CL_MISALIGNED_SUB_BUFFER_OFFSET)
        CLR_ERROR_CASE(CL_EXEC_STATUS_ERROR_FOR_EVENTS_IN_WAIT_LIST)
        CLR_ERROR_CASE(CL_COMPILE_PROGRAM_FAILURE)
        CLR_ERROR_CASE(CL_LINKER_NOT_AVAILABLE)
        CLR_ERROR_CASE(CL_LINK_PROGRAM_FAILURE)
        CLR_ERROR_CASE(CL_DEVICE_PARTITION_FAILED)
        CLR_ERROR_CASE(CL_KERNEL_ARG_INFO_NOT_AVAILABLE)
        CLR_ERROR_CASE(CL_INVALID_VALUE)
        CLR_ERROR_CASE(CL_INVALID_DEVICE_TYPE)
        CLR_ERROR_CASE(CL_INVALID_PLATFORM)
        CLR_ERROR_CASE(CL_INVALID_DEVICE)
        CLR_ERROR_CASE(CL_INVALID_CONTEXT)
        CLR_ERROR_CASE(CL_INVALID_QUEUE_PROPERTIES)
        CLR_ERROR_CASE(CL_INVALID_COMMAND_QUEUE)
        CLR_ERROR_CASE(CL_INVALID_HOST_PTR)
        CLR_ERROR_CASE(CL_INVALID_MEM_OBJECT)
        CLR_ERROR_CASE(CL_INVALID_IMAGE_FORMAT_DESCRIPTOR)
        CLR_ERROR_CASE(CL_INVALID_IMAGE_SIZE)
        CLR_ERROR_CASE(CL_INVALID_SAMPLER)
        CLR_ERROR_CASE(CL_INVALID_BINARY)
        CLR_ERROR_CASE(CL_INVALID_BUILD_OPTIONS)
        CLR_ERROR_CASE(CL_INVALID_PROGRAM)
        CLR_ERROR_CASE(CL_INVALID_PROGRAM_EXECUTABLE)
        CLR_ERROR_CASE(CL_INVALID_KERNEL_NAME)
        CLR_ERROR_CASE(CL_INVALID_KERNEL_DEFINITION)
        CLR_ERROR_CASE(CL_INVALID_KERNEL)
        CLR_ERROR_CASE(CL_INVALID_ARG_INDEX)
        CLR_ERROR_CASE(CL_INVALID_ARG_VALUE)
        CLR_ERROR_CASE(CL_INVALID_ARG_SIZE)
        CLR_ERROR_CASE(CL_INVALID_KERNEL_ARGS)
        CLR_ERROR_CASE(CL_INVALID_WORK_DIMENSION)
        CLR_ERROR_CASE(CL_INVALID_WORK_GROUP_SIZE)
        CLR_ERROR_CASE(CL_INVALID_WORK_ITEM_SIZE)
        CLR_ERROR_CASE(CL_INVALID_GLOBAL_OFFSET)
        CLR_ERROR_CASE(CL_INVALID_EVENT_WAIT_LIST)
        CLR_ERROR_CASE(CL_INVALID_EVENT)
        CLR_ERROR_CASE(CL_INVALID_OPERATION)
        CLR_ERROR_CASE(CL_INVALID_GL_OBJECT)
        CLR_ERROR_CASE(CL_INVALID_BUFFER_SIZE)
        CLR_ERROR_CASE(CL_INVALID_MIP_LEVEL)
        CLR_ERROR_CASE(CL_INVALID_GLOBAL_WORK_SIZE)
        CLR_ERROR_CASE(CL_INVALID_PROPERTY)
        CLR_ERROR_CASE(CL_INVALID_IMAGE_DESCRIPTOR)
        CLR_ERROR_CASE(CL_INVALID_COMPILER_OPTIONS)
        CLR_ERROR_CASE(CL_INVALID_LINKER_OPTIONS)
        CLR_ERROR_CASE(CL_INVALID_DEVICE_PARTITION_COUNT)
#undef CLR_ERROR_CASE
        case -1001:
            return "CL_PLATFORM_NOT_FOUND_KHR";
        default:
            return "OpenCL error " + std::to_string(code);
    }
}

std::string describe_cl_error(const cl::Error& error, const DeviceInfo& device) {
    return std::string(error.what()) + " on " + device.device_name + ": " + cl_error_name(error.err());
}

}  // namespace clr
