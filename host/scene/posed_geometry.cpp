// posed_geometry.cpp: the vertex stage's morph and skin on the CPU (see posed_geometry.h). Keep
// each expression in kernels/vertex_transform.cl's order: the build has -ffp-contract=off.
#include "scene/posed_geometry.h"

#include <cmath>
#include <cstring>

namespace clr {

glm::vec3 morph_add(glm::vec3 p, float w, glm::vec3 delta) {
    return glm::vec3(p.x + w * delta.x, p.y + w * delta.y, p.z + w * delta.z);
}

SkinMatrix blend_joint_matrices(const uint32_t* joints, const float* weights, uint32_t influences,
                                const float* joint_matrices) {
    SkinMatrix s;
    for (float& e : s.m) e = 0.0f;
    for (uint32_t k = 0; k < influences; ++k) {
        const float w = weights[k];
        if (w == 0.0f) continue;
        const float* j = joint_matrices + 16 * size_t(joints[k]);
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 3; ++r) s.m[3 * c + r] = s.m[3 * c + r] + w * j[4 * c + r];
    }
    return s;
}

glm::vec3 skin_point(const SkinMatrix& s, glm::vec3 p) {
    const float* m = s.m;
    return glm::vec3(m[0] * p.x + m[3] * p.y + m[6] * p.z + m[9],
                     m[1] * p.x + m[4] * p.y + m[7] * p.z + m[10],
                     m[2] * p.x + m[5] * p.y + m[8] * p.z + m[11]);
}

glm::vec3 cross_ordered(glm::vec3 a, glm::vec3 b) {
    return glm::vec3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}

glm::vec3 skin_normal(const SkinMatrix& s, glm::vec3 n) {
    const float* m = s.m;
    const glm::vec3 c0(m[0], m[1], m[2]), c1(m[3], m[4], m[5]), c2(m[6], m[7], m[8]);
    const glm::vec3 a = cross_ordered(c1, c2), b = cross_ordered(c2, c0), c = cross_ordered(c0, c1);
    const float det = c0.x * a.x + c0.y * a.y + c0.z * a.z;
    const glm::vec3 wn(a.x * n.x + b.x * n.y + c.x * n.z, a.y * n.x + b.y * n.y + c.y * n.z,
                       a.z * n.x + b.z * n.y + c.z * n.z);
    return det < 0.0f ? -wn : wn;
}

glm::vec3 transform_affine(const float m[16], glm::vec3 p) {
    return glm::vec3(m[0] * p.x + m[4] * p.y + m[8] * p.z + m[12],
                     m[1] * p.x + m[5] * p.y + m[9] * p.z + m[13],
                     m[2] * p.x + m[6] * p.y + m[10] * p.z + m[14]);
}

glm::vec3 transform_normal(const float nm[12], glm::vec3 n) {
    return glm::vec3(nm[0] * n.x + nm[4] * n.y + nm[8] * n.z, nm[1] * n.x + nm[5] * n.y + nm[9] * n.z,
                     nm[2] * n.x + nm[6] * n.y + nm[10] * n.z);
}

uint32_t skin_influences(const Mesh& mesh) {
    if (mesh.joints[0].empty()) return 0;
    return mesh.joints[1].empty() ? 4u : 8u;
}

bool draw_is_skinned(const Mesh& mesh, const Draw& draw) {
    return !draw.joint_matrices.empty() && skin_influences(mesh) > 0;
}

float morph_weight(const Mesh& mesh, const Draw& draw, size_t target) {
    const size_t targets = mesh.morph_targets.size();
    if (draw.morph_weights.size() == targets) return draw.morph_weights[target];
    if (mesh.default_weights.size() == targets) return mesh.default_weights[target];
    return 0.0f;
}

namespace {

// Morphed position and normal of vertex v, and its skin matrix when skinned (false: a weighted
// joint beyond the draw's skin).
bool morph_and_skin(const Mesh& mesh, const Draw& draw, uint32_t v, glm::vec3& p, glm::vec3& n,
                    SkinMatrix* skin) {
    p = mesh.positions[v];
    n = mesh.normals.size() > v ? mesh.normals[v] : glm::vec3(0.0f);
    for (size_t t = 0; t < mesh.morph_targets.size(); ++t) {
        const float w = morph_weight(mesh, draw, t);
        if (w == 0.0f) continue;
        const MorphTarget& target = mesh.morph_targets[t];
        p = morph_add(p, w, target.positions.empty() ? glm::vec3(0.0f) : target.positions[v]);
        n = morph_add(n, w, target.normals.empty() ? glm::vec3(0.0f) : target.normals[v]);
    }
    if (!draw_is_skinned(mesh, draw)) return true;
    uint32_t joints[8];
    float weights[8];
    const uint32_t influences = skin_influences(mesh);
    for (uint32_t k = 0; k < influences; ++k) {
        joints[k] = mesh.joints[k / 4][v][int(k % 4)];
        weights[k] = mesh.weights[k / 4][v][int(k % 4)];
        if (weights[k] != 0.0f && joints[k] >= draw.joint_matrices.size()) return false;
    }
    *skin = blend_joint_matrices(joints, weights, influences, &draw.joint_matrices[0][0][0]);
    return true;
}

}  // namespace

glm::vec3 posed_position(const Mesh& mesh, const Draw& draw, uint32_t v) {
    glm::vec3 p, n;
    SkinMatrix skin;
    if (!morph_and_skin(mesh, draw, v, p, n, &skin)) return glm::vec3(NAN);
    if (draw_is_skinned(mesh, draw)) return skin_point(skin, p);
    float world[16];
    std::memcpy(world, &draw.world[0][0], sizeof world);
    return transform_affine(world, p);
}

glm::vec3 posed_normal(const Mesh& mesh, const Draw& draw, uint32_t v) {
    const bool skinned = draw_is_skinned(mesh, draw);
    const uint32_t first = v - v % 3;
    if (mesh.flat_normals && (skinned || !mesh.morph_targets.empty()) && first + 2 < mesh.positions.size()) {
        const glm::vec3 p0 = posed_position(mesh, draw, first), p1 = posed_position(mesh, draw, first + 1),
                        p2 = posed_position(mesh, draw, first + 2);
        return cross_ordered(p1 - p0, p2 - p0);
    }
    glm::vec3 p, n;
    SkinMatrix skin;
    if (!morph_and_skin(mesh, draw, v, p, n, &skin)) return glm::vec3(NAN);
    if (skinned) return skin_normal(skin, n);
    const glm::mat3 normal_matrix = glm::transpose(glm::inverse(glm::mat3(draw.world)));
    float nm[12] = {};
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) nm[4 * c + r] = normal_matrix[c][r];
    return transform_normal(nm, n);
}

}  // namespace clr
