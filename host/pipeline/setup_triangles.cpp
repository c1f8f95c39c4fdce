// setup_triangles.cpp: launches kernels/setup_triangles.cl: project_vertices, one work-item per
// transformed vertex, then setup_triangles, one per triangle; or, with setup lanes 8 or 16 (CPU
// devices), project_vertex_groups and setup_triangle_groups, that many per work-item.
#include "pipeline/pipeline.h"

namespace clr {

std::vector<cl::Event> enqueue_setup_triangles(Pipeline& p) {
    const bool groups = p.setup_lanes > 1;
    const size_t lanes = size_t(groups ? p.setup_lanes : 1);
    // A group is a work-item's worth of 8 or 16 items: small work-groups of them, so that a
    // small scene's few groups still spread over the compute units.
    cl::Kernel& project = groups ? p.project_vertex_groups : p.project_vertices;
    set_args(project, 0, p.clip_pos, p.frame, p.window_pos);
    std::vector<cl::Event> events{launch_1d(p, project, (p.params.vertex_count + lanes - 1) / lanes, groups)};
    cl::Kernel& k = groups ? p.setup_triangle_groups : p.setup_triangles;
    set_args(k, 0, p.indices, p.draws, p.materials, p.clip_pos, p.window_pos, p.frame, p.tri_setup,
             p.tri_bounds);
    events.push_back(launch_1d(p, k, (p.params.triangle_count + lanes - 1) / lanes, groups));
    return events;
}

}  // namespace clr
