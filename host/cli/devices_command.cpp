// devices_command.cpp: clraster devices.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_common.h"
#include "common/error.h"
#include "output/image_output.h"
#include "pipeline/opencl_device.h"
#include "pipeline/renderer.h"
#include "scene/camera.h"

namespace cli {

using clr::Error;

namespace {

int run_devices() {
    std::vector<clr::DeviceInfo> devices = clr::list_devices();
    if (devices.empty()) throw Error("OpenCL: no platform or device found (is pocl-opencl-icd installed?)");
    for (const clr::DeviceInfo& d : devices) {
        const char* type = (d.type & CL_DEVICE_TYPE_GPU)   ? "GPU"
                           : (d.type & CL_DEVICE_TYPE_CPU) ? "CPU"
                                                           : "other";
        std::printf("%d: %s\n", d.index, d.device_name.c_str());
        std::printf("   platform        %s\n", d.platform_name.c_str());
        std::printf("   type            %s, %s, driver %s\n", type, d.device_version.c_str(),
                    d.driver_version.c_str());
        std::printf("   64-bit atomics  %s\n",
                    d.int64_atomics ? "yes (atomic-min visibility)" : "no (two-pass 32-bit fallback)");
        std::printf("   compute units   %u\n", d.compute_units);
        std::printf("   max allocation  %llu MiB of %llu MiB global memory\n",
                    static_cast<unsigned long long>(d.max_alloc_bytes >> 20),
                    static_cast<unsigned long long>(d.global_mem_bytes >> 20));
        std::printf("   local memory    %llu KiB\n",
                    static_cast<unsigned long long>(d.local_mem_bytes >> 10));
        std::printf("   work-group max  %zu\n", d.max_work_group_size);
    }
    return 0;
}

}  // namespace

CommandRun define_devices(CLI::App& command) {
    command.description(
        "lists every OpenCL platform and device: 64-bit atomics, max allocation, local memory, compute "
        "units");
    return [] { return run_devices(); };
}

}  // namespace cli
