// opencl_device.cpp: device discovery, error names, and the program cache.
#include "pipeline/opencl_device.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "clraster_types.h"
#include "pipeline/embedded_kernels.h"
#include "common/atomic_file.h"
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

// FNV-1a, 64 bits: a cache key, not a security boundary.
static uint64_t fnv1a(const std::string& text, uint64_t hash = 1469598103934665603ull) {
    for (unsigned char c : text) hash = (hash ^ c) * 1099511628211ull;
    return hash;
}

static std::filesystem::path cache_directory() {
    if (const char* dir = std::getenv("CLRASTER_CACHE_DIR")) return dir;
    if (const char* xdg = std::getenv("XDG_CACHE_HOME")) return std::filesystem::path(xdg) / "clraster";
    if (const char* home = std::getenv("HOME")) return std::filesystem::path(home) / ".cache" / "clraster";
    return {};
}

static std::string program_source() {
    std::string source;
    for (const EmbeddedKernel& k : embedded_kernel_sources())
        source += std::string("/* ---- ") + k.name + " ---- */\n" + k.text + "\n";
    return source;
}

static BuiltProgram build_program_unchecked(const cl::Context& context, const DeviceInfo& device,
                                            const std::string& options);

BuiltProgram build_program(const cl::Context& context, const DeviceInfo& device, const std::string& options) {
    // Every OpenCL failure while building becomes one line naming the call and the device.
    try {
        return build_program_unchecked(context, device, options);
    } catch (const cl::Error& e) {
        throw Error("kernel build: " + describe_cl_error(e, device));
    }
}

static BuiltProgram build_program_unchecked(const cl::Context& context, const DeviceInfo& device,
                                            const std::string& options) {
    auto start = std::chrono::steady_clock::now();
    const std::string source = program_source();
    std::string full_options = options + " -cl-std=CL1.2";
    if (device.correctly_rounded_divide_sqrt) full_options += " -cl-fp32-correctly-rounded-divide-sqrt";
    if (device.int64_atomics) full_options += " -DCLR_HAVE_INT64_ATOMICS";

    std::string key_text = source + '\n' + full_options + '\n' + device.platform_name + '\n' +
                           device.device_name + '\n' + device.device_version + '\n' + device.driver_version;
    char key[17];
    std::snprintf(key, sizeof key, "%016llx", static_cast<unsigned long long>(fnv1a(key_text)));
    std::filesystem::path dir = cache_directory();
    std::filesystem::path cached = dir.empty() ? std::filesystem::path() : dir / (std::string(key) + ".bin");

    BuiltProgram built;
    std::vector<cl::Device> devices{device.device};
    std::error_code ec;
    if (!cached.empty() && std::filesystem::exists(cached, ec)) {
        std::ifstream in(cached, std::ios::binary);
        std::vector<unsigned char> binary((std::istreambuf_iterator<char>(in)),
                                          std::istreambuf_iterator<char>());
        try {
            cl::Program::Binaries binaries{binary};
            cl::Program program(context, devices, binaries);
            program.build(devices, full_options.c_str());
            built.program = program;
            built.from_cache = true;
        } catch (const cl::Error&) {
            std::filesystem::remove(cached, ec);  // stale or foreign: rebuild from source below
        }
    }
    if (!built.from_cache) {
        cl::Program program(context, source);
        try {
            program.build(devices, full_options.c_str());
        } catch (const cl::Error& e) {
            std::string log;
            try {
                log = program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(device.device);
            } catch (const cl::Error&) {
                log = "(the build log could not be read)";
            }
            throw Error("kernel build on " + device.device_name + " failed (" + cl_error_name(e.err()) +
                        "):\n" + log);
        }
        built.program = program;
        if (!cached.empty()) {
            std::vector<std::vector<unsigned char>> binaries = program.getInfo<CL_PROGRAM_BINARIES>();
            std::filesystem::create_directories(dir, ec);
            if (!binaries.empty() && !binaries[0].empty() && !ec) {
                // Atomic, so a concurrent run never reads half a binary; a cache that cannot be
                // written only costs the next run a compile.
                try {
                    write_text_atomically(cached, std::string(binaries[0].begin(), binaries[0].end()));
                } catch (const Error&) {
                }
            }
        }
    }
    built.build_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return built;
}

}  // namespace clr
