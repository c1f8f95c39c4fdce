// setup_triangles.cpp: launches kernels/setup_triangles.cl: project_vertices, one work-item per
// transformed vertex, then setup_triangles, one per triangle.
#include "pipeline/pipeline.h"

namespace clr {

std::vector<cl::Event> enqueue_setup_triangles(Pipeline& p) {
    cl::Kernel& project = p.project_vertices;
    set_args(project, 0, p.clip_pos, p.frame, p.window_pos);
    std::vector<cl::Event> events{launch_1d(p, project, p.params.vertex_count, false)};
    cl::Kernel& k = p.setup_triangles;
    set_args(k, 0, p.indices, p.draws, p.materials, p.clip_pos, p.window_pos, p.frame, p.tri_setup,
             p.tri_bounds);
    events.push_back(launch_1d(p, k, p.params.triangle_count, false));
    return events;
}

}  // namespace clr
