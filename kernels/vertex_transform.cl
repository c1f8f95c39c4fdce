/* vertex_transform.cl: stage 1. One work-item per transformed vertex: morph targets, then the
 * skin or the node's matrix (object -> world), world -> clip, the world-space normal, the
 * world-space tangent where the scene has normal maps, and, for flat and Gouraud shading, the
 * vertex's lighting for its front and back face.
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
void transform_tangent(__global const DrawRecord* draw, __global const float* tangents, uint src, uint v,
                       __global float* world_tan) {
    float4 t = vload4(src, tangents);
    __global const float* m = draw->world;
    float4 wt = (float4)(m[0] * t.x + m[4] * t.y + m[8] * t.z, m[1] * t.x + m[5] * t.y + m[9] * t.z,
                         m[2] * t.x + m[6] * t.y + m[10] * t.z, (draw->flags & CLR_DRAW_MIRRORED) ? -t.w : t.w);
    vstore4(wt, v, world_tan);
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
} VertexInputs;

/* a x b, component by component as written (no builtin: its order is not specified). */
float3 cross_ordered(float3 a, float3 b) {
    return (float3)(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}

#ifdef VERTEX_MORPHING
/* Base attributes plus each target's displacement times its weight, targets in order; weights of
 * exactly 0 are skipped (they add nothing, and most targets of a frame are usually off). */
void morph_vertex(const VertexInputs* in, __global const DrawRecord* draw, uint i, float3* p, float3* n) {
    for (uint t = 0; t < draw->morph_targets; ++t) {
        float w = in->morph_weights[draw->morph_weight_offset + t];
        if (w == 0.0f) continue;
        __global const float* d =
            in->morph_deltas + 6 * ((size_t)draw->morph_offset + (size_t)t * draw->vertex_count + i);
        *p = (float3)((*p).x + w * d[0], (*p).y + w * d[1], (*p).z + w * d[2]);
        *n = (float3)((*n).x + w * d[3], (*n).y + w * d[4], (*n).z + w * d[5]);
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
#endif

/* Vertex i of the draw in world space, with its world normal when `nrm` is not null. */
float3 posed_vertex(const VertexInputs* in, __global const DrawRecord* draw, uint i, float3* nrm) {
    uint src = draw->src_vertex_offset + i;
    float3 p = vload3(src, in->positions);
    float3 n = nrm ? vload3(src, in->normals) : (float3)(0.0f);
#ifdef VERTEX_MORPHING
    if (draw->morph_targets > 0) morph_vertex(in, draw, i, &p, &n);
#endif
#ifdef VERTEX_SKINNING
    if (draw->skin_influences > 0) {
        float m[12];
        blend_joints(in, draw, i, m);
        if (nrm) *nrm = skin_normal(m, n);
        return skin_point(m, p);
    }
#endif
    if (nrm) {
        __global const float* nm = draw->normal_matrix;
        *nrm = (float3)(nm[0] * n.x + nm[4] * n.y + nm[8] * n.z, nm[1] * n.x + nm[5] * n.y + nm[9] * n.z,
                        nm[2] * n.x + nm[6] * n.y + nm[10] * n.z);
    }
    return TRANSFORM_POINT(draw->world, p).xyz; /* glTF node matrices are affine */
}

__kernel void vertex_transform(__global const float* positions, __global const float* normals,
                               __global const uint* skin_joints, __global const float* skin_weights,
                               __global const float* morph_deltas, __global const float* joint_matrices,
                               __global const float* morph_weights, __global const DrawRecord* draws,
                               __global const MaterialRecord* materials, __global const LightRecord* lights,
                               __constant FrameParams* frame, __global float* clip_pos,
                               __global float* world_pos, __global float* world_nrm,
                               __global float* vtx_light, __global const float* tangents,
                               __global float* world_tan) {
    uint v = get_global_id(0);
    if (v >= frame->vertex_count) return;
    uint d = find_draw_by_vertex(draws, frame->draw_count, v);
    __global const DrawRecord* draw = &draws[d];
    uint i = v - draw->dst_vertex_offset;
    VertexInputs in = {positions,    normals,        skin_joints,  skin_weights,
                       morph_deltas, joint_matrices, morph_weights};

    float3 wn;
    float3 world = posed_vertex(&in, draw, i, &wn);
    uint first = i - i % 3;
    if ((draw->flags & CLR_DRAW_FLAT_NORMALS) && (draw->skin_influences > 0 || draw->morph_targets > 0) &&
        first + 2 < draw->vertex_count) {
        /* The face normal of the posed triangle, as a mesh without normals posed and then flat
         * shaded has; every corner computes the same one. */
        float3 p0 = first == i ? world : posed_vertex(&in, draw, first, 0);
        float3 p1 = first + 1 == i ? world : posed_vertex(&in, draw, first + 1, 0);
        float3 p2 = first + 2 == i ? world : posed_vertex(&in, draw, first + 2, 0);
        wn = cross_ordered(p1 - p0, p2 - p0);
    }
    vstore3(world, v, world_pos);
    vstore4(TRANSFORM_POINT(frame->view_proj, world), v, clip_pos);
    vstore3(wn, v, world_nrm);
    if (NORMAL_MAPS_ON(frame)) transform_tangent(draw, tangents, draw->src_vertex_offset + i, v, world_tan);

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
