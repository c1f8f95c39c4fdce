// shade_pixels.cpp: launches the shading kernels: one work-item per pixel (kernels/shade_pixels.cl)
// or, with p.shading_lanes 8 or 16, one per run of that many pixels of a row in vectors
// (kernels/shade_spans.cl); then blending of the alpha-BLEND triangles, one pixel per work-item,
// when there are any; or shading fused with the 8-bit encode when there are none.
#include <algorithm>

#include "pipeline/pipeline.h"

namespace clr {

// The shading kernel's launch: pixels, or runs of p.shading_lanes pixels along x.
static cl::Event launch_shading(Pipeline& p, cl::Kernel& k) {
    if (p.shading_lanes <= 1) return launch_pixels(p, k);
    const size_t lanes = size_t(p.shading_lanes);
    return launch_pixels(p, k, (size_t(p.params.width) + lanes - 1) / lanes, size_t(p.params.height));
}

std::vector<cl::Event> enqueue_shade_pixels(Pipeline& p) {
    ensure_color_buffer(p);
    cl::Kernel& k = p.shading_lanes > 1 ? p.shade_spans : p.shade_pixels;
    set_args(k, set_surface_args(p, k), p.visibility, p.color);
    std::vector<cl::Event> events{launch_shading(p, k)};
    if (p.params.blend_count > 0) {
        cl::Kernel& b = p.blend_pixels;
        set_args(b, set_surface_args(p, b), p.visibility, p.blend_list, p.color);
        events.push_back(launch_1d(p, b, p.pixel_count(), false));
    }
    return events;
}

// Runs of p.shading_lanes pixels aligned as in a whole-frame launch, so every pixel is shaded by
// the same lanes either way (the same floats).
std::vector<cl::Event> enqueue_shade_pixels_shaded_rect(Pipeline& p) {
    ensure_color_buffer(p);
    cl::Kernel& k = p.shading_lanes > 1 ? p.shade_spans : p.shade_pixels;
    set_args(k, set_surface_args(p, k), p.visibility, p.color);
    const Pipeline::PixelRect& r = p.shaded;
    if (r.x1 < r.x0 || r.y1 < r.y0) return {};
    const size_t lanes = size_t(std::max(p.shading_lanes, 1)), first_run = size_t(r.x0) / lanes;
    const size_t runs = size_t(r.x1) / lanes + 1 - first_run;
    return {launch_pixels(p, k, runs, size_t(r.y1 - r.y0 + 1), first_run, size_t(r.y0))};
}

std::vector<cl::Event> enqueue_shade_pixels_srgb8(Pipeline& p) {
    cl::Kernel& k = p.shading_lanes > 1 ? p.shade_spans_srgb8 : p.shade_pixels_srgb8;
    set_args(k, set_surface_args(p, k), p.visibility, p.srgb8_codes, p.rgba8);
    if (p.shade_whole_frame) return {launch_shading(p, k)};
    // Only the pixels the geometry can reach; the background elsewhere, stored without shading.
    std::vector<cl::Event> events = enqueue_fill_background_srgb8(p);
    const Pipeline::PixelRect& r = p.shaded;
    if (r.x1 < r.x0 || r.y1 < r.y0) return events;
    const size_t lanes = size_t(std::max(p.shading_lanes, 1)), first_run = size_t(r.x0) / lanes;
    const size_t runs = size_t(r.x1) / lanes + 1 - first_run;
    events.push_back(launch_pixels(p, k, runs, size_t(r.y1 - r.y0 + 1), first_run, size_t(r.y0)));
    return events;
}

}  // namespace clr
