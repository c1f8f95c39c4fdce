// setup_triangles.cpp: launches kernels/setup_triangles.cl: project_vertices, one work-item per
// transformed vertex, then setup_triangles, one per triangle.
#include "pipeline.h"

namespace clr {

std::vector<cl::Event> enqueue_setup_triangles(Pipeline& p) {
    cl::Kernel& project = p.project_vertices;
    project.setArg(0, p.clip_pos);
    project.setArg(1, p.frame);
    project.setArg(2, p.window_pos);
    std::vector<cl::Event> events{launch_1d(p, project, p.params.vertex_count, false)};
    cl::Kernel& k = p.setup_triangles;
    k.setArg(0, p.indices);
    k.setArg(1, p.draws);
    k.setArg(2, p.materials);
    k.setArg(3, p.clip_pos);
    k.setArg(4, p.window_pos);
    k.setArg(5, p.frame);
    k.setArg(6, p.tri_setup);
    k.setArg(7, p.tri_bounds);
    events.push_back(launch_1d(p, k, p.params.triangle_count, false));
    return events;
}

}  // namespace clr
