// reference_vertex_transform.cpp: the oracle's vertex transform (see reference_vertex_transform.h).
// The float sequences are posed_geometry's, which are the kernel's.
#include "oracle/reference_vertex_transform.h"

#include <algorithm>

#include "scene/posed_geometry.h"

namespace clr {

namespace {

struct VertexSource {
    const std::vector<float>& positions;
    const std::vector<float>& normals;
    const ReferenceDeformation& deformation;
};

glm::vec3 load3(const std::vector<float>& a, size_t i) {
    return glm::vec3(a[3 * i], a[3 * i + 1], a[3 * i + 2]);
}

// Vertex i of draw d in world space, and its world normal when `normal` is given.
glm::vec3 posed_vertex(const VertexSource& in, const DrawRecord& d, uint32_t i, glm::vec3* normal) {
    const size_t src = size_t(d.src_vertex_offset) + i;
    glm::vec3 p = load3(in.positions, src);
    glm::vec3 n = normal ? load3(in.normals, src) : glm::vec3(0.0f);
    const ReferenceDeformation& def = in.deformation;
    for (uint32_t t = 0; t < d.morph_targets; ++t) {
        const float w = def.morph_weights[d.morph_weight_offset + t];
        if (w == 0.0f) continue;
        const size_t delta = 2 * (size_t(d.morph_offset) + size_t(t) * d.vertex_count + i);
        p = morph_add(p, w, load3(def.morph_deltas, delta));
        n = morph_add(n, w, load3(def.morph_deltas, delta + 1));
    }
    if (d.skin_influences > 0) {
        const size_t first = size_t(d.skin_offset) + size_t(i) * d.skin_influences;
        const SkinMatrix m =
            blend_joint_matrices(&def.skin_joints[first], &def.skin_weights[first], d.skin_influences,
                                 &def.joint_matrices[16 * size_t(d.joint_offset)]);
        if (normal) *normal = skin_normal(m, n);
        return skin_point(m, p);
    }
    if (normal) *normal = transform_normal(d.normal_matrix, n);
    return transform_affine(d.world, p);
}

}  // namespace

ReferenceVertices reference_vertex_transform(const std::vector<float>& positions,
                                             const std::vector<float>& normals,
                                             const std::vector<DrawRecord>& draws, const float view_proj[16],
                                             const ReferenceDeformation& deformation) {
    size_t total = 0;
    for (const DrawRecord& d : draws)
        total = std::max<size_t>(total, size_t(d.dst_vertex_offset) + d.vertex_count);
    ReferenceVertices out;
    out.clip.assign(4 * total, 0.0f);
    out.world.assign(3 * total, 0.0f);
    out.normal.assign(3 * total, 0.0f);
    const float* vp = view_proj;
    const VertexSource in{positions, normals, deformation};
    for (const DrawRecord& d : draws) {
        const bool posed = d.skin_influences > 0 || d.morph_targets > 0;
        for (uint32_t i = 0; i < d.vertex_count; ++i) {
            const size_t dst = size_t(d.dst_vertex_offset) + i;
            glm::vec3 normal;
            const glm::vec3 world = posed_vertex(in, d, i, &normal);
            const uint32_t first = i - i % 3;
            if ((d.flags & CLR_DRAW_FLAT_NORMALS) && posed && first + 2 < d.vertex_count) {
                // The posed triangle's face normal, the same for its three corners.
                const glm::vec3 p0 = first == i ? world : posed_vertex(in, d, first, nullptr);
                const glm::vec3 p1 = first + 1 == i ? world : posed_vertex(in, d, first + 1, nullptr);
                const glm::vec3 p2 = first + 2 == i ? world : posed_vertex(in, d, first + 2, nullptr);
                normal = cross_ordered(p1 - p0, p2 - p0);
            }
            for (int r = 0; r < 3; ++r) {
                out.world[3 * dst + r] = world[r];
                out.normal[3 * dst + r] = normal[r];
            }
            // Column-major view_proj * (world, 1), each row summed left to right.
            for (int r = 0; r < 4; ++r)
                out.clip[4 * dst + r] =
                    vp[r] * world.x + vp[4 + r] * world.y + vp[8 + r] * world.z + vp[12 + r];
        }
    }
    return out;
}

std::vector<float> reference_transform_tangents(const std::vector<float>& tangents,
                                                const std::vector<DrawRecord>& draws) {
    size_t total = 0;
    for (const DrawRecord& d : draws)
        total = std::max<size_t>(total, size_t(d.dst_vertex_offset) + d.vertex_count);
    std::vector<float> out(4 * total, 0.0f);
    for (const DrawRecord& d : draws) {
        const float* m = d.world;
        const bool mirrored = (d.flags & CLR_DRAW_MIRRORED) != 0;
        for (uint32_t i = 0; i < d.vertex_count; ++i) {
            const size_t src = size_t(d.src_vertex_offset) + i, dst = size_t(d.dst_vertex_offset) + i;
            const float tx = tangents[4 * src], ty = tangents[4 * src + 1], tz = tangents[4 * src + 2];
            for (int r = 0; r < 3; ++r) out[4 * dst + r] = m[r] * tx + m[4 + r] * ty + m[8 + r] * tz;
            out[4 * dst + 3] = mirrored ? -tangents[4 * src + 3] : tangents[4 * src + 3];
        }
    }
    return out;
}

}  // namespace clr
