/* frame_buffer.cl: frame-buffer conversions after shading. */

/* Linear colour -> 8-bit sRGB (exact curve, round to nearest), alpha 255. Rows are written top
 * row first (image row 0 = window row height - 1), the order image files use. */
__kernel void encode_srgb8(__global const float4* color, __constant FrameParams* frame,
                           __constant const float* srgb8_thresholds, __constant const uchar* srgb8_first_code,
                           __global uchar4* rgba8) {
    int px = get_global_id(0), py = get_global_id(1), width = frame->width, height = frame->height;
    if (px >= width || py >= height) return;
    rgba8[(size_t)(height - 1 - py) * width + px] =
        rgba8_from_linear(color[(size_t)py * width + px].xyz, srgb8_thresholds, srgb8_first_code);
}
