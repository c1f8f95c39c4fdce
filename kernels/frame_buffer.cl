/* frame_buffer.cl: frame-buffer conversions after shading: the 8-bit encode and the supersampling
 * resolve. */

/* Linear colour -> 8-bit sRGB (exact curve, round to nearest), alpha 255. Rows are written top
 * row first (image row 0 = window row height - 1), the order image files use. */
__kernel void encode_srgb8(__global const float4* color, __constant FrameParams* frame,
                           __constant const uint* srgb8_codes, __global uchar4* rgba8) {
    int px = get_global_id(0), py = get_global_id(1), width = frame->width, height = frame->height;
    if (px >= width || py >= height) return;
    rgba8[(size_t)(height - 1 - py) * width + px] =
        rgba8_from_linear(color[(size_t)py * width + px].xyz, srgb8_codes);
}

/* The background's code where a frame shaded only the window pixels `shaded` (x0, y0, x1, y1,
 * inclusive) that its geometry can reach (every other pixel's key is empty): shade_*_srgb8 would
 * encode frame->background there, so the same encode, once per work-item. A 2D launch: x = run of
 * CLR_FILL_RUN columns, y = window row; runs wholly inside the rectangle return at once. */
__kernel void fill_background_srgb8(__constant FrameParams* frame, int4 shaded,
                                    __constant const uint* srgb8_codes, __global uchar4* rgba8) {
    int x0 = get_global_id(0) * CLR_FILL_RUN, py = get_global_id(1), width = frame->width,
        height = frame->height;
    if (x0 >= width || py >= height) return;
    bool row_shaded = py >= shaded.y && py <= shaded.w;
    if (row_shaded && x0 >= shaded.x && x0 + CLR_FILL_RUN - 1 <= shaded.z) return;
    uchar4 background = rgba8_from_linear(vload3(0, frame->background), srgb8_codes);
    __global uchar4* row = rgba8 + (size_t)(height - 1 - py) * width;
    for (int x = x0, end = min(x0 + CLR_FILL_RUN, width); x < end; ++x)
        if (!row_shaded || x < shaded.x || x > shaded.z) row[x] = background;
}

/* Supersampling resolve: output pixel (px, py) (window rows) is the box filter of the k x k
 * samples (k px + i, k py + j) of the sample-resolution linear colour, in linear light. Each
 * sample is scaled by 1 / k^2 (a power of two: exact, and the sum of samples clamped to 3e38 cannot
 * overflow) and the scaled samples are added in a fixed order (sample rows j = 0..k-1, each left
 * to right, one float add at a time), so the result is bit-reproducible and equals the same sum
 * done on the host. `frame` holds the sample grid's size (k x the output size). */
float3 resolved_color(__global const float4* samples, int sample_width, int k, int px, int py) {
    const float scale = 1.0f / (float)(k * k);
    float3 sum = (float3)(0.0f);
    for (int j = 0; j < k; ++j) {
        __global const float4* row = samples + (size_t)(k * py + j) * sample_width + (size_t)(k * px);
        for (int i = 0; i < k; ++i) sum += row[i].xyz * scale;
    }
    return sum;
}

/* The resolved linear colour at output size, window rows (for a float readback). */
__kernel void resolve_samples(__global const float4* samples, __constant FrameParams* frame, int k,
                              __global float4* color_out) {
    int px = get_global_id(0), py = get_global_id(1), width = frame->width / k, height = frame->height / k;
    if (px >= width || py >= height) return;
    color_out[(size_t)py * width + px] = (float4)(resolved_color(samples, frame->width, k, px, py), 1.0f);
}

/* resolve_samples and encode_srgb8 fused: 8-bit sRGB at output size, image rows (top first). */
__kernel void resolve_samples_srgb8(__global const float4* samples, __constant FrameParams* frame, int k,
                                    __constant const uint* srgb8_codes, __global uchar4* rgba8) {
    int px = get_global_id(0), py = get_global_id(1), width = frame->width / k, height = frame->height / k;
    if (px >= width || py >= height) return;
    rgba8[(size_t)(height - 1 - py) * width + px] =
        rgba8_from_linear(resolved_color(samples, frame->width, k, px, py), srgb8_codes);
}
