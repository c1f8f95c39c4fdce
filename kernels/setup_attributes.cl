/* setup_attributes.cl: stage 2, with triangle setup: once per drawn triangle, its
 * perspective-correct barycentrics as three planes in pixel coordinates (TriAttributes in
 * clraster_types.h), so a shaded pixel costs three plane evaluations and one division instead of
 * three cross products in homogeneous coordinates (Olano & Greer 1997) per pixel.
 *
 * The weight of vertex i at NDC point p is f_i = (p_x, p_y, 1) . (r_j x r_k) with r = (x, y, w) in
 * clip space (valid for any w, so clipped triangles need nothing more); with p_x = (px + 0.5) sx - 1
 * it is linear in the pixel coordinates, and its step per pixel is k_i.x sx, k_i.y sy.
 *
 * store_triangle_attributes is the one definition: setup_triangle_groups calls it for each drawn
 * triangle while it still holds the vertex indices and the box (no second pass over TriSetup);
 * the setup_attributes kernel runs it after setup_triangles, one work-item per triangle. */

/* Writes the barycentric planes of the triangle with transformed vertices v0, v1, v2 and first
 * pixel (ox, oy). */
void store_triangle_attributes(uint t, uint v0, uint v1, uint v2, int ox, int oy,
                               __global const float* clip_pos, __constant FrameParams* frame,
                               __global TriAttributes* tri_attrib) {
    float4 c0 = vload4(v0, clip_pos), c1 = vload4(v1, clip_pos), c2 = vload4(v2, clip_pos);
    float3 r0 = (float3)(c0.x, c0.y, c0.w), r1 = (float3)(c1.x, c1.y, c1.w), r2 = (float3)(c2.x, c2.y, c2.w);
    float3 k0 = cross(r1, r2), k1 = cross(r2, r0), k2 = cross(r0, r1);
    float sx = 2.0f / (float)frame->width, sy = 2.0f / (float)frame->height;
    float3 p = (float3)(((float)ox + 0.5f) * sx - 1.0f, ((float)oy + 0.5f) * sy - 1.0f, 1.0f);
    float3 dx = (float3)(k0.x, k1.x, k2.x) * sx, dy = (float3)(k0.y, k1.y, k2.y) * sy;
    /* The record in three 16-byte stores and one 8-byte store (its padding is never read). */
    __global float* a = (__global float*)(tri_attrib + t);
    vstore4((float4)(dx, (dx.x + dx.y) + dx.z), 0, a);
    vstore4((float4)(dy, (dy.x + dy.y) + dy.z), 1, a);
    vstore4((float4)(dot(p, k0), dot(p, k1), dot(p, k2), 0.0f), 2, a);
    vstore2(as_float2((int2)(ox, oy)), 6, a);
}

__kernel void setup_attributes(__global const TriSetup* tri_setup, __global const float* clip_pos,
                               __constant FrameParams* frame, __global TriAttributes* tri_attrib) {
    uint t = get_global_id(0);
    if (t >= frame->triangle_count) return;
    __global const TriSetup* s = &tri_setup[t];
    if (s->flags & CLR_TRI_CULLED) return; /* never shaded nor alpha tested */
    store_triangle_attributes(t, s->vertex[0], s->vertex[1], s->vertex[2], s->min_x, s->min_y, clip_pos,
                              frame, tri_attrib);
}
