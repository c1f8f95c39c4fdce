// frame_times.h: what one frame's stages took, as the renderer measures them; apart from
// renderer.h so the batch job description reaches no OpenCL header.
#pragma once

#include <string>
#include <vector>

namespace clr {

// One kernel's part of a stage: its launches in the frame (or the clears and transfers the stage
// enqueues, named by command type), from OpenCL profiling events.
struct KernelTime {
    std::string kernel;
    double ms = 0.0;
};

struct StageTime {
    std::string stage;
    double ms = 0.0;                  // the sum of `kernels`
    std::vector<KernelTime> kernels;  // in enqueue order, each name once (repeated launches summed)
};

struct FrameTimes {
    double frame_ms = 0.0;          // wall clock, first enqueue to finished colour buffer
    std::vector<StageTime> stages;  // from OpenCL profiling events
    double kernels_ms = 0.0;        // the sum of the stages' commands
    // frame_ms - kernels_ms: what the host adds between and around the commands (enqueueing,
    // launch latency, the wait for the last command), so --stats shows launch overhead.
    double host_gap_ms = 0.0;
};

}  // namespace clr
