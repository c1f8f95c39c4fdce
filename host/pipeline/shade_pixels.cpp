// shade_pixels.cpp: launches the shading kernels: one work-item per pixel (kernels/shade_pixels.cl)
// or, with p.shading_lanes 8 or 16, one per run of that many pixels of a row in vectors
// (kernels/shade_spans.cl); then blending of the alpha-BLEND triangles, one pixel per work-item,
// when there are any; or shading fused with the 8-bit encode when there are none.
#include <algorithm>

#include "pipeline/pipeline.h"

namespace clr {

// Runs of the SIMD shading kernels, `runs` x `rows` from (first_run, first_row), in work-groups of
// 8 runs by 16 rows: a CPU thread shades one work-group at a time, row after row, so the texels and
// vertices one row of the block reads are still in its cache for the next (whole rows as
// work-groups read each texel row again only a frame row later). Items beyond the launch's
// rectangle shade pixels outside it, whose keys are empty; items beyond the frame return at once.
static cl::Event launch_runs(Pipeline& p, cl::Kernel& k, size_t runs, size_t rows, size_t first_run = 0,
                             size_t first_row = 0) {
    const size_t limit = p.kernel_group_limit(k);
    // One block shape for every launch, however small the rectangle: PoCL compiles a kernel once
    // more for each work-group size it meets.
    size_t block_runs = 8, block_rows = 16;
    while (block_runs * block_rows > limit && block_rows > 1) block_rows /= 2;
    while (block_runs * block_rows > limit && block_runs > 1) block_runs /= 2;
    cl::Event event;
    p.queue.enqueueNDRangeKernel(k,
                                 first_run || first_row ? cl::NDRange(first_run, first_row) : cl::NullRange,
                                 cl::NDRange((runs + block_runs - 1) / block_runs * block_runs,
                                             (rows + block_rows - 1) / block_rows * block_rows),
                                 cl::NDRange(block_runs, block_rows), nullptr, &event);
    note_launch(p, k, event);
    return event;
}

// The shading kernel's launch: pixels, or runs of p.shading_lanes pixels along x.
static cl::Event launch_shading(Pipeline& p, cl::Kernel& k) {
    if (p.shading_lanes <= 1) return launch_pixels(p, k);
    const size_t lanes = size_t(p.shading_lanes);
    return launch_runs(p, k, (size_t(p.params.width) + lanes - 1) / lanes, size_t(p.params.height));
}

// The shading kernel over p.shaded (not empty): runs of p.shading_lanes pixels aligned as in a
// whole-frame launch, so every pixel is shaded by the same lanes either way (the same floats).
static cl::Event launch_shading_rect(Pipeline& p, cl::Kernel& k) {
    const Pipeline::PixelRect& r = p.shaded;
    const size_t lanes = size_t(std::max(p.shading_lanes, 1)), first_run = size_t(r.x0) / lanes;
    const size_t runs = size_t(r.x1) / lanes + 1 - first_run, rows = size_t(r.y1 - r.y0 + 1);
    if (p.shading_lanes <= 1) return launch_pixels(p, k, runs, rows, first_run, size_t(r.y0));
    return launch_runs(p, k, runs, rows, first_run, size_t(r.y0));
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

std::vector<cl::Event> enqueue_shade_pixels_shaded_rect(Pipeline& p) {
    ensure_color_buffer(p);
    cl::Kernel& k = p.shading_lanes > 1 ? p.shade_spans : p.shade_pixels;
    set_args(k, set_surface_args(p, k), p.visibility, p.color);
    const Pipeline::PixelRect& r = p.shaded;
    if (r.x1 < r.x0 || r.y1 < r.y0) return {};
    return {launch_shading_rect(p, k)};
}

std::vector<cl::Event> enqueue_shade_pixels_srgb8(Pipeline& p) {
    cl::Kernel& k = p.shading_lanes > 1 ? p.shade_spans_srgb8 : p.shade_pixels_srgb8;
    set_args(k, set_surface_args(p, k), p.visibility, p.srgb8_codes, p.rgba8);
    if (p.shade_whole_frame) return {launch_shading(p, k)};
    // Only the pixels the geometry can reach; the background elsewhere, stored without shading.
    std::vector<cl::Event> events = enqueue_fill_background_srgb8(p);
    const Pipeline::PixelRect& r = p.shaded;
    if (r.x1 < r.x0 || r.y1 < r.y0) return events;
    events.push_back(launch_shading_rect(p, k));
    return events;
}

}  // namespace clr
