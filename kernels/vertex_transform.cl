/* vertex_transform.cl: stage 1. One work-item per transformed vertex: morph targets, then the
 * skin or the node's matrix (object -> world), world -> clip, the world-space normal, the
 * world-space tangent where the scene has normal maps (morphed and skinned like the normal), and, for flat
 * and Gouraud shading, the vertex's lighting for its front and back face.
 *
 * Build options (vertex_program_options, host/pipeline/specialization.cpp): CLR_MORPHING and
 * CLR_SKINNING compile in the morph and skin paths, also in the general build; a scene without
 * them runs the plain affine transform only. Every float operation below is in a stated order
 * without contraction; host/scene/posed_geometry.cpp (which the oracle uses) performs the same
 * sequence, so the results match bit for bit. */
#ifdef CLR_GENERAL
#define NORMAL_MAPS_ON(frame) ((frame)->normal_maps != 0)
#elif defined(CLR_NORMAL_MAPS)
#define NORMAL_MAPS_ON(frame) 1
#else
#define NORMAL_MAPS_ON(frame) 0
#endif

/* A tangent follows the surface like a position difference: mat3(world) * t, summed left to
 * right as the oracle does. A mirroring transform (det < 0) flips the frame's handedness, so the
 * bitangent cross(n, t) * w still follows the mirrored surface. */
float4 transform_tangent(__global const DrawRecord* draw, float4 t) {
    __global const float* m = draw->world;
    return (float4)(m[0] * t.x + m[4] * t.y + m[8] * t.z, m[1] * t.x + m[5] * t.y + m[9] * t.z,
                    m[2] * t.x + m[6] * t.y + m[10] * t.z, (draw->flags & CLR_DRAW_MIRRORED) ? -t.w : t.w);
}

/* m * (p, 1) for a column-major 4x4 matrix m (any address space), summed left to right; the
 * oracle does the same. */
#define TRANSFORM_POINT(m, p)                                              \
    ((float4)((m)[0] * (p).x + (m)[4] * (p).y + (m)[8] * (p).z + (m)[12],  \
              (m)[1] * (p).x + (m)[5] * (p).y + (m)[9] * (p).z + (m)[13],  \
              (m)[2] * (p).x + (m)[6] * (p).y + (m)[10] * (p).z + (m)[14], \
              (m)[3] * (p).x + (m)[7] * (p).y + (m)[11] * (p).z + (m)[15]))

#ifdef CLR_SKINNING
#define VERTEX_SKINNING 1
#endif
#ifdef CLR_MORPHING
#define VERTEX_MORPHING 1
#endif

/* The vertex streams and pose buffers the stage reads. */
typedef struct {
    __global const float* positions;
    __global const float* normals;
    __global const uint* skin_joints;
    __global const float* skin_weights;
    __global const float* morph_deltas;
    __global const float* joint_matrices;
    __global const float* morph_weights;
    __global const float* tangents;
} VertexInputs;

/* a x b, component by component as written (no builtin: its order is not specified). */
float3 cross_ordered(float3 a, float3 b) {
    return (float3)(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}

#ifdef VERTEX_MORPHING
/* Base attributes plus each target's displacement times its weight, targets in order; weights of
 * exactly 0 are skipped (they add nothing, and most targets of a frame are usually off). A draw
 * with CLR_DRAW_MORPH_TANGENTS has 9 floats per target and vertex, the TANGENT displacement
 * moving the tangent's xyz (glTF keeps its w); `tangent` is null when the tangent is not wanted. */
void morph_vertex(const VertexInputs* in, __global const DrawRecord* draw, uint i, float3* p, float3* n,
                  float4* tangent) {
    uint stride = (draw->flags & CLR_DRAW_MORPH_TANGENTS) ? 9u : 6u;
    for (uint t = 0; t < draw->morph_targets; ++t) {
        float w = in->morph_weights[draw->morph_weight_offset + t];
        if (w == 0.0f) continue;
        __global const float* d =
            in->morph_deltas + draw->morph_offset + stride * ((size_t)t * draw->vertex_count + i);
        *p = (float3)((*p).x + w * d[0], (*p).y + w * d[1], (*p).z + w * d[2]);
        *n = (float3)((*n).x + w * d[3], (*n).y + w * d[4], (*n).z + w * d[5]);
        if (tangent && stride == 9u)
            *tangent = (float4)((*tangent).x + w * d[6], (*tangent).y + w * d[7], (*tangent).z + w * d[8],
                                (*tangent).w);
    }
}
#endif

#ifdef VERTEX_SKINNING
/* The skin matrix of vertex i: sum of weight x joint matrix over its influences, in order, the
 * 12 affine entries (3 rows of 4 columns, column-major like the joints); zero weights skipped. */
void blend_joints(const VertexInputs* in, __global const DrawRecord* draw, uint i, float m[12]) {
    for (int e = 0; e < 12; ++e) m[e] = 0.0f;
    uint first = draw->skin_offset + i * draw->skin_influences;
    for (uint k = 0; k < draw->skin_influences; ++k) {
        float w = in->skin_weights[first + k];
        if (w == 0.0f) continue;
        __global const float* j =
            in->joint_matrices + 16 * ((size_t)draw->joint_offset + in->skin_joints[first + k]);
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 3; ++r) m[3 * c + r] = m[3 * c + r] + w * j[4 * c + r];
    }
}

float3 skin_point(const float m[12], float3 p) {
    return (float3)(m[0] * p.x + m[3] * p.y + m[6] * p.z + m[9], m[1] * p.x + m[4] * p.y + m[7] * p.z + m[10],
                    m[2] * p.x + m[5] * p.y + m[8] * p.z + m[11]);
}

/* The normal by the cofactor matrix of the skin's linear part, signed by its determinant: the
 * inverse-transpose times |det|, the same direction once normalised, without a division, and
 * still defined for the singular matrices animations use (a joint scaled to 0). Columns
 * c0, c1, c2: cof = [c1 x c2, c2 x c0, c0 x c1]. */
float3 skin_normal(const float m[12], float3 n) {
    float3 c0 = (float3)(m[0], m[1], m[2]), c1 = (float3)(m[3], m[4], m[5]), c2 = (float3)(m[6], m[7], m[8]);
    float3 a = cross_ordered(c1, c2), b = cross_ordered(c2, c0), c = cross_ordered(c0, c1);
    float det = c0.x * a.x + c0.y * a.y + c0.z * a.z;
    float3 wn = (float3)(a.x * n.x + b.x * n.y + c.x * n.z, a.y * n.x + b.y * n.y + c.y * n.z,
                         a.z * n.x + b.z * n.y + c.z * n.z);
    return det < 0.0f ? -wn : wn;
}

/* The tangent, a direction in the surface, by the skin's linear part itself (not its cofactor),
 * its handedness flipped where the skin mirrors (the determinant as skin_normal computes it). */
float4 skin_tangent(const float m[12], float4 t) {
    float3 c0 = (float3)(m[0], m[1], m[2]), c1 = (float3)(m[3], m[4], m[5]), c2 = (float3)(m[6], m[7], m[8]);
    float3 a = cross_ordered(c1, c2);
    float det = c0.x * a.x + c0.y * a.y + c0.z * a.z;
    return (float4)(m[0] * t.x + m[3] * t.y + m[6] * t.z, m[1] * t.x + m[4] * t.y + m[7] * t.z,
                    m[2] * t.x + m[5] * t.y + m[8] * t.z, det < 0.0f ? -t.w : t.w);
}
#endif

/* Vertex i of the draw in world space, with its world normal when `nrm` is not null and its world
 * tangent when `tangent` is not null. */
float3 posed_vertex(const VertexInputs* in, __global const DrawRecord* draw, uint i, float3* nrm,
                    float4* tangent) {
    uint src = draw->src_vertex_offset + i;
    float3 p = vload3(src, in->positions);
    float3 n = nrm ? vload3(src, in->normals) : (float3)(0.0f);
    float4 t = tangent ? vload4(src, in->tangents) : (float4)(0.0f);
#ifdef VERTEX_MORPHING
    if (draw->morph_targets > 0) morph_vertex(in, draw, i, &p, &n, tangent ? &t : 0);
#endif
#ifdef VERTEX_SKINNING
    if (draw->skin_influences > 0) {
        float m[12];
        blend_joints(in, draw, i, m);
        if (nrm) *nrm = skin_normal(m, n);
        if (tangent) *tangent = skin_tangent(m, t);
        return skin_point(m, p);
    }
#endif
    if (nrm) {
        __global const float* nm = draw->normal_matrix;
        *nrm = (float3)(nm[0] * n.x + nm[4] * n.y + nm[8] * n.z, nm[1] * n.x + nm[5] * n.y + nm[9] * n.z,
                        nm[2] * n.x + nm[6] * n.y + nm[10] * n.z);
    }
    if (tangent) *tangent = transform_tangent(draw, t);
    return TRANSFORM_POINT(draw->world, p).xyz; /* glTF node matrices are affine */
}

/* The stage's buffers, as vertex_transform and vertex_transform_groups take them. */
#define VERTEX_TRANSFORM_PARAMS                                                                       \
    __global const float *positions, __global const float *normals, __global const uint *skin_joints, \
        __global const float *skin_weights, __global const float *morph_deltas,                       \
        __global const float *joint_matrices, __global const float *morph_weights,                    \
        __global const DrawRecord *draws, __global const MaterialRecord *materials,                   \
        __global const LightRecord *lights, __constant FrameParams *frame, __global float *clip_pos,  \
        __global float *world_pos, __global float *world_nrm, __global float *vtx_light,              \
        __global const float *tangents, __global float *world_tan
#define VERTEX_TRANSFORM_ARGS                                                                          \
    positions, normals, skin_joints, skin_weights, morph_deltas, joint_matrices, morph_weights, draws, \
        materials, lights, frame, clip_pos, world_pos, world_nrm, vtx_light, tangents, world_tan

/* Transformed vertex v: its world position, clip position, world normal and tangent, and the
 * per-vertex lighting of flat and Gouraud shading. */
void transform_vertex(uint v, VERTEX_TRANSFORM_PARAMS) {
    uint d = find_draw_by_vertex(draws, frame->draw_count, v);
    __global const DrawRecord* draw = &draws[d];
    uint i = v - draw->dst_vertex_offset;
    VertexInputs in = {positions,    normals,        skin_joints,   skin_weights,
                       morph_deltas, joint_matrices, morph_weights, tangents};

    float3 wn;
    float4 wt;
    bool want_tangent = NORMAL_MAPS_ON(frame);
    float3 world = posed_vertex(&in, draw, i, &wn, want_tangent ? &wt : 0);
    uint first = i - i % 3;
    if ((draw->flags & CLR_DRAW_FLAT_NORMALS) && (draw->skin_influences > 0 || draw->morph_targets > 0) &&
        first + 2 < draw->vertex_count) {
        /* The face normal of the posed triangle, as a mesh without normals posed and then flat
         * shaded has; every corner computes the same one. */
        float3 p0 = first == i ? world : posed_vertex(&in, draw, first, 0, 0);
        float3 p1 = first + 1 == i ? world : posed_vertex(&in, draw, first + 1, 0, 0);
        float3 p2 = first + 2 == i ? world : posed_vertex(&in, draw, first + 2, 0, 0);
        wn = cross_ordered(p1 - p0, p2 - p0);
    }
    vstore3(world, v, world_pos);
    vstore4(TRANSFORM_POINT(frame->view_proj, world), v, clip_pos);
    vstore3(wn, v, world_nrm);
    if (want_tangent) vstore4(wt, v, world_tan);

    if (SHADING_MODE(frame) != CLR_SHADING_PHONG) {
        float nl = length(wn);
        float3 n = nl > 0.0f && isfinite(nl) ? wn / nl : (float3)(0.0f);
        float3 view = view_direction(frame, world, n);
        float shininess = materials[draw->material].shininess;
        float3 diffuse, specular;
        accumulate_lights(lights, frame, n, world, view, shininess, &diffuse, &specular);
        vstore3(diffuse + frame->ambient, 0, vtx_light + 12 * v);
        vstore3(specular, 0, vtx_light + 12 * v + 3);
        accumulate_lights(lights, frame, -n, world, view, shininess, &diffuse, &specular);
        vstore3(diffuse + frame->ambient, 0, vtx_light + 12 * v + 6);
        vstore3(specular, 0, vtx_light + 12 * v + 9);
    }
}

__kernel void vertex_transform(VERTEX_TRANSFORM_PARAMS) {
    uint v = get_global_id(0);
    if (v < frame->vertex_count) transform_vertex(v, VERTEX_TRANSFORM_ARGS);
}

/* ---- The transform at SIMD width (CPU devices): CLR_SETUP_LANES consecutive vertices of one
 * draw per work-item in explicit vector types, a lane each (as project_vertex_groups; PoCL runs
 * the kernel above one vertex at a time in scalar code). Each lane performs transform_vertex's
 * float operations in its order, so every output is bit-identical. The affine path only: groups
 * that span two draws, the last partial group, skinned or morphed draws, and flat and Gouraud
 * shading (per-vertex lighting) take transform_vertex lane by lane. */
#ifndef CLR_SETUP_LANES
#define CLR_SETUP_LANES 8
#endif

/* Eight packed float3 (24 floats from `p`) as x, y, z vectors, and back. */
void load_float3_octet(__global const float* p, float8* x, float8* y, float8* z) {
    float8 a = vload8(0, p), b = vload8(1, p), c = vload8(2, p);
    *x = (float8)(a.s036, b.s147, c.s25);
    *y = (float8)(a.s147, b.s25, c.s036);
    *z = (float8)(a.s25, b.s036, c.s147);
}
void store_float3_octet(float8 x, float8 y, float8 z, __global float* p) {
    vstore8((float8)(x.s0, y.s0, z.s0, x.s1, y.s1, z.s1, x.s2, y.s2), 0, p);
    vstore8((float8)(z.s2, x.s3, y.s3, z.s3, x.s4, y.s4, z.s4, x.s5), 1, p);
    vstore8((float8)(y.s5, z.s5, x.s6, y.s6, z.s6, x.s7, y.s7, z.s7), 2, p);
}
/* Eight packed float4 (32 floats from `p`) as x, y, z, w vectors, and back. */
void load_float4_octet(__global const float* p, float8* x, float8* y, float8* z, float8* w) {
    float16 a = vload16(0, p), b = vload16(1, p);
    *x = (float8)(a.s048c, b.s048c);
    *y = (float8)(a.s159d, b.s159d);
    *z = (float8)(a.s26ae, b.s26ae);
    *w = (float8)(a.s37bf, b.s37bf);
}
void store_float4_octet(float8 x, float8 y, float8 z, float8 w, __global float* p) {
    float8 xy_lo = (float8)(x.s0, y.s0, x.s1, y.s1, x.s2, y.s2, x.s3, y.s3);
    float8 zw_lo = (float8)(z.s0, w.s0, z.s1, w.s1, z.s2, w.s2, z.s3, w.s3);
    float8 xy_hi = (float8)(x.s4, y.s4, x.s5, y.s5, x.s6, y.s6, x.s7, y.s7);
    float8 zw_hi = (float8)(z.s4, w.s4, z.s5, w.s5, z.s6, w.s6, z.s7, w.s7);
    vstore16(
        (float16)(xy_lo.s01, zw_lo.s01, xy_lo.s23, zw_lo.s23, xy_lo.s45, zw_lo.s45, xy_lo.s67, zw_lo.s67), 0,
        p);
    vstore16(
        (float16)(xy_hi.s01, zw_hi.s01, xy_hi.s23, zw_hi.s23, xy_hi.s45, zw_hi.s45, xy_hi.s67, zw_hi.s67), 1,
        p);
}

/* The affine transform of eight vertices of `draw` from source vertex `src` to transformed
 * vertex `v`: transform_vertex's operations for a draw without skin or morph targets, with
 * Phong shading (nothing lit per vertex). */
void transform_vertex_octet(uint v, uint src, __global const DrawRecord* draw, bool want_tangent,
                            VERTEX_TRANSFORM_PARAMS) {
    __global const float* m = draw->world;
    __global const float* nm = draw->normal_matrix;
    __constant const float* vp = frame->view_proj;
    float8 px, py, pz, nx, ny, nz;
    load_float3_octet(positions + 3 * (size_t)src, &px, &py, &pz);
    load_float3_octet(normals + 3 * (size_t)src, &nx, &ny, &nz);
    /* TRANSFORM_POINT(draw->world, p).xyz, then TRANSFORM_POINT(frame->view_proj, world). */
    float8 wx = m[0] * px + m[4] * py + m[8] * pz + m[12];
    float8 wy = m[1] * px + m[5] * py + m[9] * pz + m[13];
    float8 wz = m[2] * px + m[6] * py + m[10] * pz + m[14];
    store_float3_octet(wx, wy, wz, world_pos + 3 * (size_t)v);
    store_float4_octet(vp[0] * wx + vp[4] * wy + vp[8] * wz + vp[12],
                       vp[1] * wx + vp[5] * wy + vp[9] * wz + vp[13],
                       vp[2] * wx + vp[6] * wy + vp[10] * wz + vp[14],
                       vp[3] * wx + vp[7] * wy + vp[11] * wz + vp[15], clip_pos + 4 * (size_t)v);
    store_float3_octet(nm[0] * nx + nm[4] * ny + nm[8] * nz, nm[1] * nx + nm[5] * ny + nm[9] * nz,
                       nm[2] * nx + nm[6] * ny + nm[10] * nz, world_nrm + 3 * (size_t)v);
    if (want_tangent) {
        float8 tx, ty, tz, tw;
        load_float4_octet(tangents + 4 * (size_t)src, &tx, &ty, &tz, &tw);
        store_float4_octet(m[0] * tx + m[4] * ty + m[8] * tz, m[1] * tx + m[5] * ty + m[9] * tz,
                           m[2] * tx + m[6] * ty + m[10] * tz, (draw->flags & CLR_DRAW_MIRRORED) ? -tw : tw,
                           world_tan + 4 * (size_t)v);
    }
}

/* transform_vertex for CLR_SETUP_LANES (8 or 16: two octets) vertices per work-item. */
__kernel void vertex_transform_groups(VERTEX_TRANSFORM_PARAMS) {
    uint first = get_global_id(0) * CLR_SETUP_LANES, count = frame->vertex_count;
    if (first >= count) return;
    __global const DrawRecord* draw = &draws[find_draw_by_vertex(draws, frame->draw_count, first)];
    uint i = first - draw->dst_vertex_offset;
    bool affine = SHADING_MODE(frame) == CLR_SHADING_PHONG;
#ifdef VERTEX_MORPHING
    affine &= draw->morph_targets == 0;
#endif
#ifdef VERTEX_SKINNING
    affine &= draw->skin_influences == 0;
#endif
    if (!affine || count - first < CLR_SETUP_LANES || i + CLR_SETUP_LANES > draw->vertex_count) {
        for (uint v = first; v < min(first + CLR_SETUP_LANES, count); ++v)
            transform_vertex(v, VERTEX_TRANSFORM_ARGS);
        return;
    }
    bool want_tangent = NORMAL_MAPS_ON(frame);
    uint src = draw->src_vertex_offset + i;
    for (uint o = 0; o < CLR_SETUP_LANES; o += 8)
        transform_vertex_octet(first + o, src + o, draw, want_tangent, VERTEX_TRANSFORM_ARGS);
}
