/* texture_sampling.cl: texture filtering, shared by shading and by the alpha test in coverage.
 * Nearest, bilinear and mipmapped filtering as glTF's samplers name them, with repeat,
 * clamp-to-edge and mirrored-repeat wrapping per axis. The level of detail comes from analytic
 * UV derivatives (the visibility buffer has no 2x2 quads to difference).
 *
 * Texels are stored per texture in its TextureRecord.format (host/scene/textures.h): sRGB colour
 * as 16-bit linear RGBA (decoded at upload), linear data as 8-bit UNORM with only the channels
 * materials read, so filtering converts and blends integers with no table lookup per texel.
 * Filters blend the raw stored values (0..65535 or 0..255) of the stored channels and scale once
 * per level (texel_scale), then place the channels where the record says; shade_spans.cl's vector
 * filters do the same operations in the same order. */

/* What a stored value is multiplied by: 1 / (2^bits - 1). */
float texel_scale(__global const TextureRecord* tex) {
    return tex->format == CLR_TEXELS_RGBA16 ? 1.0f / 65535.0f : 1.0f / 255.0f;
}

/* The channels a format stores: 4, or 2 (RG8) or 1 (R8) from first_channel on. */
uint stored_channels(__global const TextureRecord* tex) {
    return tex->format == CLR_TEXELS_R8 ? 1u : tex->format == CLR_TEXELS_RG8 ? 2u : 4u;
}

/* Stored channels (x the first) to RGBA: the channels the format does not store read 0. */
float4 place_channels(float4 stored, __global const TextureRecord* tex) {
    uint count = stored_channels(tex), first = tex->first_channel;
    if (count == 4) return stored;
    if (first == 0) return (float4)(stored.x, count == 2 ? stored.y : 0.0f, 0.0f, 0.0f);
    if (first == 1) return (float4)(0.0f, stored.x, count == 2 ? stored.y : 0.0f, 0.0f);
    if (first == 2) return (float4)(0.0f, 0.0f, stored.x, count == 2 ? stored.y : 0.0f);
    return (float4)(0.0f, 0.0f, 0.0f, stored.x);
}

int wrap_texel(int i, int n, uint mode) {
    if (mode == CLR_WRAP_CLAMP) return clamp(i, 0, n - 1);
    if (mode == CLR_WRAP_REPEAT) {
        int r = i % n;
        return r < 0 ? r + n : r;
    }
    int period = 2 * n, r = i % period;
    if (r < 0) r += period;
    return r < n ? r : period - 1 - r;
}

/* A coordinate reduced to one period of its wrap mode, so scaled texel indices stay small and
 * exact however far outside [0, 1] it lies. Clamped coordinates beyond [-1, 2] clamp the same. */
float reduce_coordinate(float u, uint mode) {
    /* u - floor(u) rounds to exactly 1 for u just below 0: keep it below 1. */
    if (mode == CLR_WRAP_REPEAT) return fmin(u - floor(u), 0x1.fffffep-1f);
    if (mode == CLR_WRAP_MIRROR) return u - 2.0f * floor(0.5f * u);
    return clamp(u, -1.0f, 2.0f);
}

/* A texel's raw stored values, x the first stored channel, those not stored 0. */
float4 fetch_texel(__global const uchar* texels, __global const TextureRecord* tex, uint level, int x, int y,
                   int level_width) {
    uint i = tex->level_offset[level] + (uint)(y * level_width + x);
    if (tex->format == CLR_TEXELS_RGBA16) return convert_float4(((__global const ushort4*)texels)[i]);
    if (tex->format == CLR_TEXELS_RGBA8) return convert_float4(((__global const uchar4*)texels)[i]);
    if (tex->format == CLR_TEXELS_RG8)
        return (float4)(convert_float2(((__global const uchar2*)texels)[i]), 0.0f, 0.0f);
    return (float4)((float)texels[i], 0.0f, 0.0f, 0.0f);
}

/* One mip level, nearest or bilinear; (u, v) already reduced by reduce_coordinate. */
float4 sample_level(__global const uchar* texels, __global const TextureRecord* tex, uint level, float u,
                    float v, bool bilinear) {
    int w = max(tex->width >> level, 1), h = max(tex->height >> level, 1);
    if (!bilinear) {
        int x = wrap_texel((int)floor(u * (float)w), w, tex->wrap_s);
        int y = wrap_texel((int)floor(v * (float)h), h, tex->wrap_t);
        return place_channels(fetch_texel(texels, tex, level, x, y, w) * texel_scale(tex), tex);
    }
    float x = u * (float)w - 0.5f, y = v * (float)h - 0.5f;
    float x0f = floor(x), y0f = floor(y);
    float fx = x - x0f, fy = y - y0f;
    int x0 = wrap_texel((int)x0f, w, tex->wrap_s), x1 = wrap_texel((int)x0f + 1, w, tex->wrap_s);
    int y0 = wrap_texel((int)y0f, h, tex->wrap_t), y1 = wrap_texel((int)y0f + 1, h, tex->wrap_t);
    float4 t00 = fetch_texel(texels, tex, level, x0, y0, w);
    float4 t10 = fetch_texel(texels, tex, level, x1, y0, w);
    float4 t01 = fetch_texel(texels, tex, level, x0, y1, w);
    float4 t11 = fetch_texel(texels, tex, level, x1, y1, w);
    return place_channels(
        ((t00 * (1.0f - fx) + t10 * fx) * (1.0f - fy) + (t01 * (1.0f - fx) + t11 * fx) * fy) *
            texel_scale(tex),
        tex);
}

/* The level of detail for UV derivatives per pixel: log2 of the longer screen-axis footprint in
 * texels (the GL formula, without its per-quad approximation), as half the log2 of its square:
 * no square root, and the vector filters compute the same float. */
float texture_lod(__global const TextureRecord* tex, float2 duv_dx, float2 duv_dy) {
    float2 size = (float2)((float)tex->width, (float)tex->height);
    float2 a = duv_dx * size, b = duv_dy * size;
    float rho2 = fmax(a.x * a.x + a.y * a.y, b.x * b.x + b.y * b.y);
    return 0.5f * log2(rho2); /* -inf for a zero footprint: magnification */
}

/* The filters a texture is sampled with, (minification, magnification): its sampler's, or the
 * --filter override (a build option, or FrameParams in the general program). */
uint2 texture_filters(__global const TextureRecord* tex, __constant FrameParams* frame) {
#ifdef CLR_FILTER_MIN
    return (uint2)(CLR_FILTER_MIN, CLR_FILTER_MAG);
#else
    if (frame->filter_min == CLR_FILTER_FROM_SAMPLER) return (uint2)(tex->min_filter, tex->mag_filter);
    return (uint2)(frame->filter_min, frame->filter_mag);
#endif
}

/* Samples texture `tex` at (u, v) with the given LOD, filtered as its sampler says or as the
 * --filter override (a build option, or FrameParams in the general program) says. */
float4 sample_texture_lod(__global const uchar* texels, __global const TextureRecord* tex, float u, float v,
                          float lod, __constant FrameParams* frame) {
    uint2 filters = texture_filters(tex, frame);
    uint min_filter = filters.x, mag_filter = filters.y;
    float ur = reduce_coordinate(u, tex->wrap_s), vr = reduce_coordinate(v, tex->wrap_t);
    if (!(lod > 0.0f)) /* magnification (also NaN: degenerate derivatives) */
        return sample_level(texels, tex, 0, ur, vr, mag_filter == CLR_FILTER_LINEAR);
    if (min_filter == CLR_FILTER_NEAREST || min_filter == CLR_FILTER_LINEAR)
        return sample_level(texels, tex, 0, ur, vr, min_filter == CLR_FILTER_LINEAR);
    float max_level = (float)(tex->levels - 1);
    lod = fmin(lod, max_level);
    bool bilinear =
        min_filter == CLR_FILTER_LINEAR_MIPMAP_NEAREST || min_filter == CLR_FILTER_LINEAR_MIPMAP_LINEAR;
    if (min_filter == CLR_FILTER_NEAREST_MIPMAP_NEAREST || min_filter == CLR_FILTER_LINEAR_MIPMAP_NEAREST)
        /* The nearest level as GL 4.6 8.14.3 rounds it: halves go down. */
        return sample_level(texels, tex, lod <= 0.5f ? 0u : (uint)ceil(lod + 0.5f) - 1u, ur, vr, bilinear);
    uint level0 = (uint)floor(lod);
    uint level1 = min(level0 + 1, tex->levels - 1);
    float f = lod - (float)level0;
    float4 a = sample_level(texels, tex, level0, ur, vr, bilinear);
    if (level1 == level0 || f == 0.0f) return a;
    return a * (1.0f - f) + sample_level(texels, tex, level1, ur, vr, bilinear) * f;
}

/* Samples `count` (u, v, lod) points of one texture: the kernel the texture tests run alone. */
__kernel void sample_texture_points(__global const uchar* texels, __global const TextureRecord* textures,
                                    uint texture, __global const float* uv_lod, uint count,
                                    __constant FrameParams* frame, __global float4* out) {
    uint i = get_global_id(0);
    if (i >= count) return;
    out[i] = sample_texture_lod(texels, &textures[texture], uv_lod[3 * i], uv_lod[3 * i + 1],
                                uv_lod[3 * i + 2], frame);
}
