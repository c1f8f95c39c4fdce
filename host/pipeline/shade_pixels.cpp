// shade_pixels.cpp: launches kernels/shade_pixels.cl: shading, one work-item per pixel, then
// blending of the alpha-BLEND triangles when there are any; or shading fused with the 8-bit
// encode when there are none.
#include "pipeline/pipeline.h"

namespace clr {

std::vector<cl::Event> enqueue_shade_pixels(Pipeline& p) {
    ensure_color_buffer(p);
    cl::Kernel& k = p.shade_pixels;
    set_args(k, set_surface_args(p, k), p.visibility, p.color);
    std::vector<cl::Event> events{launch_pixels(p, k)};
    if (p.params.blend_count > 0) {
        cl::Kernel& b = p.blend_pixels;
        set_args(b, set_surface_args(p, b), p.visibility, p.blend_list, p.color);
        events.push_back(launch_1d(p, b, p.pixel_count(), false));
    }
    return events;
}

std::vector<cl::Event> enqueue_shade_pixels_srgb8(Pipeline& p) {
    cl::Kernel& k = p.shade_pixels_srgb8;
    set_args(k, set_surface_args(p, k), p.visibility, p.srgb8_thresholds, p.srgb8_first_code, p.rgba8);
    return {launch_pixels(p, k)};
}

}  // namespace clr
