// rasterize_lines.cpp: launches kernels/rasterize_lines.cl: the setup of the scene's segments and
// points, then their fragments into the visibility buffer the triangles' coverage left.
#include "pipeline/pipeline.h"

namespace clr {

std::vector<cl::Event> enqueue_setup_lines(Pipeline& p) {
    if (p.line_count == 0) return {};
    cl::Kernel& k = p.setup_lines;
    set_args(k, 0, p.indices, p.draws, p.materials, p.clip_pos, p.window_pos, p.frame, p.line_draws,
             cl_uint(p.line_draw_count), cl_uint(p.line_count), p.line_setup, p.tri_setup, p.tri_attrib);
    return {launch_1d(p, k, p.line_count, false)};
}

std::vector<cl::Event> enqueue_line_coverage(Pipeline& p) {
    if (p.line_count == 0) return {};
    // Atomic mins commute, so adding these fragments after the triangles' gives the keys one pass
    // over every primitive would: the nearest, ties to the lower primitive id.
    if (p.device.int64_atomics && p.coverage_path != CoveragePath::Atomic32) {
        cl::Kernel& k = p.rasterize_lines;
        set_args(k, 0, p.line_setup, cl_uint(p.line_count), p.frame, p.visibility);
        return {launch_1d(p, k, p.line_count, true)};
    }
    const size_t pixels = p.pixel_count();
    if (!p.depth32()) {
        p.depth32 = make_buffer(p, CL_MEM_READ_WRITE, pixels * 4, "depth buffer");
        p.ids32 = make_buffer(p, CL_MEM_READ_WRITE, pixels * 4, "triangle id buffer");
    }
    std::vector<cl::Event> events;
    cl::Kernel& split = p.split_visibility;
    set_args(split, 0, p.visibility, p.frame, p.depth32, p.ids32);
    events.push_back(launch_1d(p, split, pixels, false));
    cl::Kernel& depth = p.rasterize_lines_depth32;
    set_args(depth, 0, p.line_setup, cl_uint(p.line_count), p.frame, p.depth32);
    events.push_back(launch_1d(p, depth, p.line_count, true));
    cl::Kernel& drop = p.drop_superseded_ids;
    set_args(drop, 0, p.visibility, p.frame, p.depth32, p.ids32);
    events.push_back(launch_1d(p, drop, pixels, false));
    cl::Kernel& ids = p.rasterize_lines_id32;
    set_args(ids, 0, p.line_setup, cl_uint(p.line_count), p.frame, p.depth32, p.ids32);
    events.push_back(launch_1d(p, ids, p.line_count, true));
    cl::Kernel& pack = p.pack_visibility;
    set_args(pack, 0, p.depth32, p.ids32, p.frame, p.visibility);
    events.push_back(launch_1d(p, pack, pixels, false));
    return events;
}

}  // namespace clr
