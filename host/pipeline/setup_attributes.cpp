// setup_attributes.cpp: launches kernels/setup_attributes.cl, one work-item per triangle, after
// triangle setup: the barycentric planes that shading and blending evaluate per pixel. After
// setup_triangle_groups (setup lanes > 1), which writes them itself, the renderer launches nothing.
#include "pipeline/pipeline.h"

namespace clr {

std::vector<cl::Event> enqueue_setup_attributes(Pipeline& p) {
    cl::Kernel& k = p.setup_attributes;
    set_args(k, 0, p.tri_setup, p.clip_pos, p.frame, p.tri_attrib);
    return {launch_1d(p, k, p.params.triangle_count, false)};
}

}  // namespace clr
