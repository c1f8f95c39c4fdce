// shade_pixels.cpp: launches kernels/shade_pixels.cl: shading, one work-item per pixel, then
// blending of the alpha-BLEND triangles when there are any; or shading fused with the 8-bit
// encode when there are none.
#include "pipeline.h"

namespace clr {

std::vector<cl::Event> enqueue_shade_pixels(Pipeline& p) {
    ensure_color_buffer(p);
    cl::Kernel& k = p.shade_pixels;
    cl_uint next = set_surface_args(p, k);
    k.setArg(next, p.visibility);
    k.setArg(next + 1, p.color);
    std::vector<cl::Event> events{launch_pixels(p, k)};
    if (p.params.blend_count > 0) {
        cl::Kernel& b = p.blend_pixels;
        next = set_surface_args(p, b);
        b.setArg(next, p.visibility);
        b.setArg(next + 1, p.blend_list);
        b.setArg(next + 2, p.color);
        events.push_back(launch_1d(p, b, p.pixel_count(), false));
    }
    return events;
}

std::vector<cl::Event> enqueue_shade_pixels_srgb8(Pipeline& p) {
    cl::Kernel& k = p.shade_pixels_srgb8;
    cl_uint next = set_surface_args(p, k);
    k.setArg(next, p.visibility);
    k.setArg(next + 1, p.srgb8_thresholds);
    k.setArg(next + 2, p.srgb8_first_code);
    k.setArg(next + 3, p.rgba8);
    return {launch_pixels(p, k)};
}

}  // namespace clr
