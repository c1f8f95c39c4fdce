// opencl_device.h: finding OpenCL devices and naming their errors.
#pragma once

#define CL_HPP_TARGET_OPENCL_VERSION 120
#define CL_HPP_MINIMUM_OPENCL_VERSION 120
#define CL_HPP_ENABLE_EXCEPTIONS
#include <CL/opencl.hpp>
#include <cstdint>
#include <string>
#include <vector>

namespace clr {

struct DeviceInfo {
    int index = 0;  // position in list_devices()
    cl::Platform platform;
    cl::Device device;
    std::string platform_name, device_name, device_version, driver_version;
    cl_device_type type = 0;
    bool int64_atomics = false;
    bool correctly_rounded_divide_sqrt = false;
    uint64_t max_alloc_bytes = 0, global_mem_bytes = 0, local_mem_bytes = 0;
    uint32_t compute_units = 0;
    size_t max_work_group_size = 0;
    size_t max_work_item_size = 0;  // CL_DEVICE_MAX_WORK_ITEM_SIZES[0]
    std::string label() const;      // "pthread-skylake... (Portable Computing Language)"
};

// Every device of every platform, in platform order. Empty when no OpenCL platform is installed.
std::vector<DeviceInfo> list_devices();

// By index ("1") or by a case-insensitive substring of "platform device" ("basic", "oclgrind");
// empty selects the first device. Throws clr::Error naming the choice when nothing matches.
DeviceInfo select_device(const std::string& choice);

// "CL_OUT_OF_RESOURCES" for -5, and so on.
std::string cl_error_name(cl_int code);

// A one-line message for a failed OpenCL call: "clEnqueueNDRangeKernel on <device>: CL_...".
std::string describe_cl_error(const cl::Error& error, const DeviceInfo& device);

}  // namespace clr
