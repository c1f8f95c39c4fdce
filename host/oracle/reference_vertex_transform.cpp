// reference_vertex_transform.cpp: the oracle's vertex transform (see reference_vertex_transform.h).
#include "oracle/reference_vertex_transform.h"

namespace clr {

ReferenceVertices reference_vertex_transform(const std::vector<float>& positions,
                                             const std::vector<float>& normals,
                                             const std::vector<DrawRecord>& draws,
                                             const float view_proj[16]) {
    size_t total = 0;
    for (const DrawRecord& d : draws)
        total = std::max<size_t>(total, size_t(d.dst_vertex_offset) + d.vertex_count);
    ReferenceVertices out;
    out.clip.assign(4 * total, 0.0f);
    out.world.assign(3 * total, 0.0f);
    out.normal.assign(3 * total, 0.0f);
    const float* vp = view_proj;
    for (const DrawRecord& d : draws) {
        const float* m = d.world;
        const float* nm = d.normal_matrix;
        for (uint32_t i = 0; i < d.vertex_count; ++i) {
            const size_t src = size_t(d.src_vertex_offset) + i, dst = size_t(d.dst_vertex_offset) + i;
            const float px = positions[3 * src], py = positions[3 * src + 1], pz = positions[3 * src + 2];
            // Column-major m * (p, 1), each row summed left to right: the order the stage defines.
            float wx = m[0] * px + m[4] * py + m[8] * pz + m[12];
            float wy = m[1] * px + m[5] * py + m[9] * pz + m[13];
            float wz = m[2] * px + m[6] * py + m[10] * pz + m[14];
            out.world[3 * dst] = wx;
            out.world[3 * dst + 1] = wy;
            out.world[3 * dst + 2] = wz;
            for (int r = 0; r < 4; ++r)
                out.clip[4 * dst + r] = vp[r] * wx + vp[4 + r] * wy + vp[8 + r] * wz + vp[12 + r];
            const float nx = normals[3 * src], ny = normals[3 * src + 1], nz = normals[3 * src + 2];
            for (int r = 0; r < 3; ++r)
                out.normal[3 * dst + r] = nm[r] * nx + nm[4 + r] * ny + nm[8 + r] * nz;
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
