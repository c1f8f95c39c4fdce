// posed_geometry.h: one vertex as the vertex stage poses it, on the CPU: morph targets, then the
// skin (or the node's matrix). The float operations and their order are those of
// kernels/vertex_transform.cl, so the oracle, Scene::bounds and the kernels agree bit for bit.
#pragma once

#include <cstdint>
#include <glm/glm.hpp>

#include "scene/scene.h"

namespace clr {

// ---- the stage's float sequences -------------------------------------------------------------

// p + w * delta, per component.
glm::vec3 morph_add(glm::vec3 p, float w, glm::vec3 delta);

// A skin matrix: the 12 affine entries of sum(weight x joint matrix), 3 rows of 4 columns,
// column-major like glm (entry 3 c + r is row r of column c).
struct SkinMatrix {
    float m[12];
};

// Influences in order, weights of exactly 0 skipped; joint_matrices holds 16 floats per joint
// (column-major), joints index it.
SkinMatrix blend_joint_matrices(const uint32_t* joints, const float* weights, uint32_t influences,
                                const float* joint_matrices);
glm::vec3 skin_point(const SkinMatrix& s, glm::vec3 p);
// The normal by the cofactor matrix of the linear part, negated where its determinant is negative
// (the inverse-transpose's direction, defined for singular matrices too).
glm::vec3 skin_normal(const SkinMatrix& s, glm::vec3 n);
// m * (p, 1) for a column-major 4x4, rows summed left to right, xyz.
glm::vec3 transform_affine(const float m[16], glm::vec3 p);
// The normal matrix (3 columns of 4 floats, DrawRecord::normal_matrix) applied to n.
glm::vec3 transform_normal(const float nm[12], glm::vec3 n);
// a x b, component by component as written.
glm::vec3 cross_ordered(glm::vec3 a, glm::vec3 b);

// ---- the scene's own vertices ----------------------------------------------------------------

// Joints per vertex of a skinned mesh: 8 with JOINTS_1, 4 with JOINTS_0 only, 0 without.
uint32_t skin_influences(const Mesh& mesh);
// True when `draw` skins `mesh` (joint matrices given and the mesh has JOINTS_0).
bool draw_is_skinned(const Mesh& mesh, const Draw& draw);
// The morph weights `draw` applies: its own, else the mesh's defaults, else 0 (one per target).
float morph_weight(const Mesh& mesh, const Draw& draw, size_t target);

// Vertex v of `mesh` as `draw` poses it, in world space: morph targets weighted as morph_weight
// says, then the skin (the draw's world ignored) or the draw's world matrix.
glm::vec3 posed_position(const Mesh& mesh, const Draw& draw, uint32_t v);
// Its world normal, not normalised: morphed, then by the skin's cofactor matrix or the draw's
// normal matrix (transpose(inverse(mat3(world)))); for a posed mesh with flat normals the face
// normal of its posed triangle.
glm::vec3 posed_normal(const Mesh& mesh, const Draw& draw, uint32_t v);

}  // namespace clr
