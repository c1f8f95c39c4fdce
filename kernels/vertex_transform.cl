/* vertex_transform.cl: stage 1. One work-item per transformed vertex: object -> world -> clip,
 * the world-space normal (inverse-transpose of the model matrix), the world-space tangent where
 * the scene has normal maps, and, for flat and Gouraud shading, the vertex's lighting for its
 * front and back face. */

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
#define TRANSFORM_POINT(m, p)                                          \
    ((float4)((m)[0] * (p).x + (m)[4] * (p).y + (m)[8] * (p).z + (m)[12], \
              (m)[1] * (p).x + (m)[5] * (p).y + (m)[9] * (p).z + (m)[13], \
              (m)[2] * (p).x + (m)[6] * (p).y + (m)[10] * (p).z + (m)[14], \
              (m)[3] * (p).x + (m)[7] * (p).y + (m)[11] * (p).z + (m)[15]))

__kernel void vertex_transform(__global const float* positions, __global const float* normals,
                               __global const DrawRecord* draws, __global const MaterialRecord* materials,
                               __global const LightRecord* lights, __constant FrameParams* frame,
                               __global float* clip_pos, __global float* world_pos, __global float* world_nrm,
                               __global float* vtx_light, __global const float* tangents,
                               __global float* world_tan) {
    uint v = get_global_id(0);
    if (v >= frame->vertex_count) return;
    uint d = find_draw_by_vertex(draws, frame->draw_count, v);
    __global const DrawRecord* draw = &draws[d];
    uint src = draw->src_vertex_offset + (v - draw->dst_vertex_offset);

    float3 p = vload3(src, positions);
    float3 world = TRANSFORM_POINT(draw->world, p).xyz; /* glTF node matrices are affine */
    vstore3(world, v, world_pos);
    vstore4(TRANSFORM_POINT(frame->view_proj, world), v, clip_pos);

    float3 n = vload3(src, normals);
    __global const float* nm = draw->normal_matrix;
    float3 wn = (float3)(nm[0] * n.x + nm[4] * n.y + nm[8] * n.z,
                         nm[1] * n.x + nm[5] * n.y + nm[9] * n.z,
                         nm[2] * n.x + nm[6] * n.y + nm[10] * n.z);
    vstore3(wn, v, world_nrm);
    if (NORMAL_MAPS_ON(frame)) transform_tangent(draw, tangents, src, v, world_tan);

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
