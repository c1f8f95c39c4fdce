// rasterize_atomic.cpp: launches kernels/rasterize_atomic.cl: clears the visibility buffer and
// resolves coverage and depth into it, with 64-bit atomics or the two-pass 32-bit fallback.
#include "pipeline/pipeline.h"

namespace clr {

std::vector<cl::Event> enqueue_coverage(Pipeline& p) {
    if (p.coverage_path == CoveragePath::Binned) return enqueue_binned_coverage(p);
    p.keys_outside_grid_empty = false;  // keys anywhere: a later binned frame clears around its grid
    std::vector<cl::Event> events(1);
    const size_t pixels = p.pixel_count();
    const uint32_t triangles = p.params.triangle_count;
    if (p.coverage_path == CoveragePath::Atomic64) {
        p.queue.enqueueFillBuffer(p.visibility, cl_ulong(CLR_EMPTY_KEY), 0, pixels * 8, nullptr, &events[0]);
        cl::Kernel& k = p.rasterize_atomic;
        set_args(k, set_surface_args(p, k), p.tri_bounds, p.visibility);
        events.push_back(launch_1d(p, k, triangles, true));
        return events;
    }
    if (!p.depth32()) {
        p.depth32 = make_buffer(p, CL_MEM_READ_WRITE, pixels * 4, "depth buffer");
        p.ids32 = make_buffer(p, CL_MEM_READ_WRITE, pixels * 4, "triangle id buffer");
    }
    events.resize(2);
    p.queue.enqueueFillBuffer(p.depth32, cl_uint(CLR_EMPTY_KEY >> 32), 0, pixels * 4, nullptr, &events[0]);
    p.queue.enqueueFillBuffer(p.ids32, cl_uint(CLR_NO_TRIANGLE), 0, pixels * 4, nullptr, &events[1]);
    cl::Kernel& depth = p.rasterize_depth32;
    set_args(depth, set_surface_args(p, depth), p.tri_bounds, p.depth32);
    events.push_back(launch_1d(p, depth, triangles, true));
    cl::Kernel& ids = p.rasterize_id32;
    set_args(ids, set_surface_args(p, ids), p.tri_bounds, p.depth32, p.ids32);
    events.push_back(launch_1d(p, ids, triangles, true));
    cl::Kernel& pack = p.pack_visibility;
    set_args(pack, 0, p.depth32, p.ids32, p.frame, p.visibility);
    events.push_back(launch_1d(p, pack, pixels, false));
    return events;
}

std::vector<cl::Event> enqueue_coverage_count(Pipeline& p) {
    const size_t pixels = p.pixel_count();
    if (!p.coverage()) p.coverage = make_buffer(p, CL_MEM_READ_WRITE, pixels * 4, "coverage count buffer");
    std::vector<cl::Event> events = enqueue_culled_record_completion(p);
    events.emplace_back();
    p.queue.enqueueFillBuffer(p.coverage, cl_uint(0), 0, pixels * 4, nullptr, &events.back());
    cl::Kernel& k = p.count_coverage;
    set_args(k, 0, p.tri_setup, p.frame, p.coverage);
    events.push_back(launch_1d(p, k, p.params.triangle_count, true));
    return events;
}

}  // namespace clr
