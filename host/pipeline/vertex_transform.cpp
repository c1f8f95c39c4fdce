// vertex_transform.cpp: launches kernels/vertex_transform.cl, one work-item per transformed vertex.
#include "pipeline/pipeline.h"

namespace clr {

std::vector<cl::Event> enqueue_vertex_transform(Pipeline& p) {
    cl::Kernel& k = p.vertex_transform;
    set_args(k, 0, p.positions, p.normals, p.skin_joints, p.skin_weights, p.morph_deltas, p.joint_matrices,
             p.morph_weights, p.draws, p.materials, p.lights, p.frame, p.clip_pos, p.world_pos, p.world_nrm,
             p.vtx_light, p.tangents, p.world_tan);
    return {launch_1d(p, k, p.params.vertex_count, false)};
}

}  // namespace clr
