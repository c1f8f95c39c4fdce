// vertex_transform.cpp: launches kernels/vertex_transform.cl, one work-item per transformed vertex,
// or at a setup width of 8 or 16 (CPU devices) vertex_transform_groups, that many per work-item.
#include "pipeline/pipeline.h"

namespace clr {

std::vector<cl::Event> enqueue_vertex_transform(Pipeline& p) {
    const bool groups = p.setup_lanes > 1;
    cl::Kernel& k = groups ? p.vertex_transform_groups : p.vertex_transform;
    set_args(k, 0, p.positions, p.normals, p.skin_joints, p.skin_weights, p.morph_deltas, p.joint_matrices,
             p.morph_weights, p.draws, p.materials, p.lights, p.frame, p.clip_pos, p.world_pos, p.world_nrm,
             p.vtx_light, p.tangents, p.world_tan);
    const size_t lanes = size_t(groups ? p.setup_lanes : 1);
    return {launch_1d(p, k, (p.params.vertex_count + lanes - 1) / lanes, groups)};
}

}  // namespace clr
