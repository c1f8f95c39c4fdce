/* shade_pixels.cl: stage 4. One work-item per pixel reads the visibility buffer, refetches the
 * winning triangle and shades it (surface.cl): hidden fragments are never shaded. blend_pixels
 * then composites alpha-BLEND triangles over the opaque result, back to front; without them,
 * shade_pixels_srgb8 shades and encodes in one pass. */

/* The linear colour of pixel (px, py): the background, or the visible triangle shaded. */
float3 pixel_color(const SurfaceInputs* in, __global const ulong* visibility, int px, int py) {
    uint t = (uint)visibility[(size_t)py * in->frame->width + px];
    if (t >= in->frame->triangle_count) return vload3(0, in->frame->background); /* CLR_NO_TRIANGLE */
    Fragment f = fragment_at(in, t, px, py);
    return shade_fragment(in, &f, base_color_at(in, &f));
}

/* Linear colour into `color_out`, for blending, resolving samples, or a float readback. A 2D
 * launch: x = column, y = window row. */
__kernel void shade_pixels(SURFACE_PARAMS, __global const ulong* visibility, __global float4* color_out) {
    int px = get_global_id(0), py = get_global_id(1);
    if (px >= frame->width || py >= frame->height) return;
    SurfaceInputs in = SURFACE_INPUTS;
    color_out[(size_t)py * frame->width + px] = (float4)(pixel_color(&in, visibility, px, py), 1.0f);
}

/* Shading and encode_srgb8 fused, for frames whose colour goes straight to 8 bits: the 16-byte
 * linear colour per pixel is never written nor read back. Same codes as encode_srgb8 of
 * shade_pixels' output (the same functions on the same floats). */
__kernel void shade_pixels_srgb8(SURFACE_PARAMS, __global const ulong* visibility,
                                 __constant const uint* srgb8_codes, __global uchar4* rgba8) {
    int px = get_global_id(0), py = get_global_id(1);
    if (px >= frame->width || py >= frame->height) return;
    __global uchar4* out = rgba8 + (size_t)(frame->height - 1 - py) * frame->width + px;
    uint t = (uint)visibility[(size_t)py * frame->width + px];
    float3 c = vload3(0, frame->background);
    /* The surface inputs only for covered pixels: PoCL keeps a copy of the struct per work-item. */
    if (t < frame->triangle_count) {
        SurfaceInputs in = SURFACE_INPUTS;
        Fragment f = fragment_at(&in, t, px, py);
        c = shade_fragment(&in, &f, base_color_at(&in, &f));
    }
    *out = rgba8_from_linear(c, srgb8_codes);
}

/* Alpha BLEND: every triangle of blend_list (sorted back to front by the host: draws by distance
 * of their bounds' centre from the eye, triangles in index order within a draw) that covers the
 * pixel in front of the opaque surface is shaded and composited with "over", in list order. Each
 * pixel walks the whole list: cost grows with pixels x blend triangles. */
__kernel void blend_pixels(SURFACE_PARAMS, __global const ulong* visibility, __global const uint* blend_list,
                           __global float4* color) {
    size_t p = get_global_id(0);
    int width = frame->width;
    if (p >= (size_t)width * frame->height) return;
    int px = (int)(p % width), py = (int)(p / width);
    uint opaque_bits = (uint)(visibility[p] >> 32);
    float4 dst = color[p];
    SurfaceInputs in = SURFACE_INPUTS;
    for (uint i = 0; i < frame->blend_count; ++i) {
        uint t = blend_list[i];
        __global const TriSetup* g = &tri_setup[t];
        if (px < g->min_x || px > g->max_x || py < g->min_y || py > g->max_y || (g->flags & CLR_TRI_CULLED))
            continue;
        TriSetup s = *g;
        bool inside = true;
        for (int e = 0; e < 4; ++e) inside &= EDGE_FUNCTION(s, e, px, py) >= 0;
        float z = depth_at(&s, px, py);
        if (!inside || !(z < 1.0f) || as_uint(z) >= opaque_bits) continue;
        Fragment f = fragment_at(&in, t, px, py);
        float4 base = base_color_at(&in, &f);
        float a = clamp(base.w, 0.0f, 1.0f);
        dst.xyz = shade_fragment(&in, &f, base) * a + dst.xyz * (1.0f - a);
    }
    color[p] = dst;
}
