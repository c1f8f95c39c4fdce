// frame_times.h: what one frame's stages took, as the renderer measures them; apart from
// renderer.h so the batch job description reaches no OpenCL header.
#pragma once

#include <string>
#include <vector>

namespace clr {

struct StageTime {
    std::string stage;
    double ms = 0.0;
};

struct FrameTimes {
    double frame_ms = 0.0;          // wall clock, first enqueue to finished colour buffer
    std::vector<StageTime> stages;  // from OpenCL profiling events
};

}  // namespace clr
