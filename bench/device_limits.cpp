// device_limits.cpp: clraster-device-limits, what scripts/bench --limits measures the stages
// against: the device's achievable memory bandwidth (stream copy and triad over buffers far larger
// than any cache) and its vector arithmetic rate (independent FMA chains at the preferred float
// vector width), with the kernels of bench/device_limits.cl. Prints one JSON object.
//   clraster-device-limits [--device D] [--mib N] [--repeats R]
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "common/error.h"
#include "device_limits_source.h"
#include "pipeline/opencl_device.h"

namespace {

double event_seconds(const cl::Event& e) {
    e.wait();
    return double(e.getProfilingInfo<CL_PROFILING_COMMAND_END>() -
                  e.getProfilingInfo<CL_PROFILING_COMMAND_START>()) *
           1e-9;
}

// The best and the median of `repeats` runs of `launch` (seconds each).
template <typename Launch>
std::pair<double, double> best_and_median(int repeats, Launch&& launch) {
    std::vector<double> times;
    launch();  // warm-up: first touch of the buffers, kernel compilation for this size
    for (int r = 0; r < repeats; ++r) times.push_back(launch());
    std::sort(times.begin(), times.end());
    return {times.front(), times[times.size() / 2]};
}

}  // namespace

int main(int argc, char** argv) {
    std::string device_choice;
    size_t mib = 256;
    int repeats = 7;
    for (int i = 1; i < argc; ++i) {
        std::string arg = argv[i];
        auto value = [&]() -> std::string {
            if (i + 1 >= argc) {
                std::cerr << "clraster-device-limits: " << arg << " needs a value\n";
                std::exit(1);
            }
            return argv[++i];
        };
        if (arg == "--device")
            device_choice = value();
        else if (arg == "--mib")
            mib = size_t(std::max(1L, std::stol(value())));
        else if (arg == "--repeats")
            repeats = std::max(1, std::stoi(value()));
        else {
            std::cerr << "usage: clraster-device-limits [--device D] [--mib N] [--repeats R]\n";
            return arg == "-h" || arg == "--help" ? 0 : 1;
        }
    }
    try {
        const clr::DeviceInfo device = clr::select_device(device_choice);
        cl::Context context(device.device);
        cl::CommandQueue queue(context, device.device, CL_QUEUE_PROFILING_ENABLE);
        const cl_uint lanes = device.device.getInfo<CL_DEVICE_PREFERRED_VECTOR_WIDTH_FLOAT>();
        const cl_uint fma_lanes = lanes >= 16 ? 16 : lanes >= 8 ? 8 : lanes >= 4 ? 4 : 1;
        cl::Program program(context, kDeviceLimitsSource);
        const std::string options = "-cl-std=CL1.2 -DLIMITS_LANES=" + std::to_string(fma_lanes);
        try {
            program.build({device.device}, options.c_str());
        } catch (const cl::Error&) {
            throw clr::Error("device_limits.cl: build failed: " +
                             program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(device.device));
        }
        // Buffers of `mib` MiB each, within the device's allocation limit.
        size_t bytes = std::min<uint64_t>(uint64_t(mib) << 20, device.max_alloc_bytes) / 64 * 64;
        const size_t items = bytes / 64;
        cl::Buffer a(context, CL_MEM_READ_WRITE, bytes), b(context, CL_MEM_READ_WRITE, bytes),
            c(context, CL_MEM_READ_WRITE, bytes);
        for (cl::Buffer* buffer : {&a, &b, &c}) queue.enqueueFillBuffer(*buffer, 1.0f, 0, bytes);
        queue.finish();

        cl::Kernel copy(program, "stream_copy"), triad(program, "stream_triad"), fma(program, "fma_chains");
        copy.setArg(0, a);
        copy.setArg(1, b);
        triad.setArg(0, a);
        triad.setArg(1, b);
        triad.setArg(2, c);
        triad.setArg(3, 0.5f);
        auto run = [&](cl::Kernel& k, size_t global) {
            cl::Event e;
            queue.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(global), cl::NullRange, nullptr, &e);
            return event_seconds(e);
        };
        auto [copy_best, copy_median] = best_and_median(repeats, [&] { return run(copy, items); });
        auto [triad_best, triad_median] = best_and_median(repeats, [&] { return run(triad, items); });

        // Enough work-items to fill every compute unit many times over; enough iterations that
        // the loop, not the launch, dominates.
        const size_t fma_items = size_t(std::max<cl_uint>(device.compute_units, 1)) * 4096;
        const int iterations = 4096;
        cl::Buffer out(context, CL_MEM_WRITE_ONLY, fma_items * sizeof(float));
        fma.setArg(0, out);
        fma.setArg(1, iterations);
        fma.setArg(2, 0.999999f);
        fma.setArg(3, 1e-7f);
        auto [fma_best, fma_median] = best_and_median(repeats, [&] { return run(fma, fma_items); });
        const double flops = double(fma_items) * iterations * 8.0 * fma_lanes * 2.0;

        std::printf(
            "{\"device\": \"%s\", \"compute_units\": %u, \"preferred_float_vector_width\": %u, "
            "\"fma_lanes\": %u, \"buffer_bytes\": %zu, "
            "\"copy_bytes_per_s\": %.6g, \"copy_bytes_per_s_median\": %.6g, "
            "\"triad_bytes_per_s\": %.6g, \"triad_bytes_per_s_median\": %.6g, "
            "\"fma_flops_per_s\": %.6g, \"fma_flops_per_s_median\": %.6g}\n",
            device.device_name.c_str(), device.compute_units, lanes, fma_lanes, bytes,
            2.0 * bytes / copy_best, 2.0 * bytes / copy_median, 3.0 * bytes / triad_best,
            3.0 * bytes / triad_median, flops / fma_best, flops / fma_median);
    } catch (const clr::Error& e) {
        std::cerr << "clraster-device-limits: " << e.what() << "\n";
        return 1;
    } catch (const cl::Error& e) {
        std::cerr << "clraster-device-limits: " << e.what() << ": " << clr::cl_error_name(e.err()) << "\n";
        return 1;
    }
    return 0;
}
