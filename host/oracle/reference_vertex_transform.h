// reference_vertex_transform.h: the oracle's stage 1, kernels/vertex_transform.cl's rules
// (float32 by definition; bit-exact), morph targets and skins included.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "clraster_types.h"

namespace clr {

struct ReferenceVertices {
    std::vector<float> clip;    // 4 per transformed vertex
    std::vector<float> world;   // 3 per transformed vertex
    std::vector<float> normal;  // 3 per transformed vertex (not normalised)
};

// The skin and morph streams and the pose, laid out as the device buffers of the same names
// (clraster_types.h); empty for scenes without skins or morph targets.
struct ReferenceDeformation {
    std::vector<uint32_t> skin_joints;
    std::vector<float> skin_weights, morph_deltas, joint_matrices, morph_weights;
};

// positions, normals: 3 floats per source vertex; draws as uploaded; view_proj column-major.
ReferenceVertices reference_vertex_transform(const std::vector<float>& positions,
                                             const std::vector<float>& normals,
                                             const std::vector<DrawRecord>& draws, const float view_proj[16],
                                             const ReferenceDeformation& deformation = {});

// World-space tangents (4 per transformed vertex) from tangents (4 floats per source vertex):
// mat3(world) * xyz in the stage's float order, w negated for mirroring draws.
std::vector<float> reference_transform_tangents(const std::vector<float>& tangents,
                                                const std::vector<DrawRecord>& draws);

}  // namespace clr
