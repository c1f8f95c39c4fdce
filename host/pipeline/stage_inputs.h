// stage_inputs.h: what running one stage on its own needs, shared by the library's StageRunner
// (host/api/stages_api.cpp) and the kernel-level tests: caller data as device buffers, buffers
// read back, and the frame parameters every stage reads.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

#include "pipeline/pipeline.h"

namespace clr {

// A read-only buffer holding `data` (padded: OpenCL buffers are at least 16 bytes).
template <typename T>
cl::Buffer stage_input(Pipeline& p, const std::vector<T>& data, const char* what) {
    std::vector<uint8_t> bytes(std::max<size_t>(16, data.size() * sizeof(T)), 0);
    if (!data.empty()) std::memcpy(bytes.data(), data.data(), data.size() * sizeof(T));
    return make_buffer(p, CL_MEM_READ_ONLY, bytes.size(), what, bytes.data());
}

// The first `count` elements of `buffer`, read when the queue reaches them.
template <typename T>
std::vector<T> read_stage_output(Pipeline& p, const cl::Buffer& buffer, size_t count) {
    std::vector<T> out(count);
    if (count) p.queue.enqueueReadBuffer(buffer, CL_TRUE, 0, count * sizeof(T), out.data());
    return out;
}

// Frame parameters for a width x height viewport: Phong, specular on, ambient 0.1, the samplers'
// filters, scene lighting, `lights` lights.
inline FrameParams stage_frame_params(int width, int height, uint32_t vertices, uint32_t triangles,
                                      uint32_t draws, uint32_t lights = 1) {
    FrameParams f{};
    f.width = width;
    f.height = height;
    f.vertex_count = vertices;
    f.triangle_count = triangles;
    f.draw_count = draws;
    f.light_count = lights;
    f.shading_mode = CLR_SHADING_PHONG;
    f.specular = 1;
    f.ambient = 0.1f;
    f.filter_min = f.filter_mag = CLR_FILTER_FROM_SAMPLER;
    f.scene_lighting = 1;
    return f;
}

}  // namespace clr
