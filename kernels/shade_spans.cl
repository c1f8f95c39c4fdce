/* shade_spans.cl: stage 4 at SIMD width, for CPU devices. One work-item shades a run of
 * CLR_SHADE_LANES pixels of one row with explicit vector types, a lane per pixel: PoCL's
 * work-item loop vectoriser gives up on the per-pixel kernels of shade_pixels.cl and runs them
 * scalar, while explicit vectors reach LLVM as vectors (as in rasterize_tiles).
 *
 * A run usually shows a few small triangles of one material. Each triangle interpolates what
 * shading reads (barycentrics, UVs and their screen derivatives, normal, position, tangent,
 * vertex colour) into the lanes that show it, with selects; texturing and lighting then run once
 * over all lanes of that material (gather_surface_lanes, shade_surface_lanes). Every lane
 * evaluates the same operations as surface.cl does for one pixel, so lanes agree with the
 * per-pixel kernels to a few roundings (length and sqrt may round differently). Lanes showing the
 * background or beyond the row keep the background.
 * Texture filtering runs in vectors too: LOD, wraps, addresses, weights and blends lane-wise; the
 * texel places and weights (sample_texels_lanes) are found once for the maps of a material that
 * share them (a sample group: the same UVs, size, levels, wraps and filters, as glTF models'
 * maps usually are), and each map's texels are then read there (sample_at_texels_lanes). The
 * texel loads and the 8-bit encode's table reads are one per lane, each put straight into a
 * vector lane (PER_LANE), never through a private array. */

#ifndef CLR_SHADE_LANES
#define CLR_SHADE_LANES 8
#endif
#if CLR_SHADE_LANES == 16
typedef float16 floatL;
typedef int16 intL;
typedef uint16 uintL;
typedef ushort16 ushortL;
typedef ulong16 ulongL;
#define LANE_INDEX ((intL)(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15))
#define convert_floatL convert_float16
#define convert_intL convert_int16
#define convert_uintL convert_uint16
#define as_floatL as_float16
#define as_uintL as_uint16
#define vloadL vload16
#define vstoreL vstore16
#define convert_ulongL convert_ulong16
/* A vector of one expression per lane, lane i written with LANE_EXPR(i). */
#define PER_LANE(E) \
    (E(0), E(1), E(2), E(3), E(4), E(5), E(6), E(7), E(8), E(9), E(10), E(11), E(12), E(13), E(14), E(15))
#elif CLR_SHADE_LANES == 8
typedef float8 floatL;
typedef int8 intL;
typedef uint8 uintL;
typedef ushort8 ushortL;
typedef ulong8 ulongL;
#define LANE_INDEX ((intL)(0, 1, 2, 3, 4, 5, 6, 7))
#define convert_floatL convert_float8
#define convert_intL convert_int8
#define convert_uintL convert_uint8
#define as_floatL as_float8
#define as_uintL as_uint8
#define vloadL vload8
#define vstoreL vstore8
#define convert_ulongL convert_ulong8
#define PER_LANE(E) (E(0), E(1), E(2), E(3), E(4), E(5), E(6), E(7))
#else
#error "CLR_SHADE_LANES must be 8 or 16"
#endif
#define LANES CLR_SHADE_LANES
/* Lane i of a vector: .s0 ... .sf. */
#define LANE_0 s0
#define LANE_1 s1
#define LANE_2 s2
#define LANE_3 s3
#define LANE_4 s4
#define LANE_5 s5
#define LANE_6 s6
#define LANE_7 s7
#define LANE_8 s8
#define LANE_9 s9
#define LANE_10 sa
#define LANE_11 sb
#define LANE_12 sc
#define LANE_13 sd
#define LANE_14 se
#define LANE_15 sf
#define LANE_OF(v, i) ((v).LANE_##i)

/* Three or four values per lane, component-wise (structure of arrays). */
typedef struct {
    floatL x, y, z;
} float3L;
typedef struct {
    floatL x, y, z, w;
} float4L;

float3L splat3(float3 v) {
    float3L r = {(floatL)(v.x), (floatL)(v.y), (floatL)(v.z)};
    return r;
}
float3L add3(float3L a, float3L b) {
    float3L r = {a.x + b.x, a.y + b.y, a.z + b.z};
    return r;
}
float3L sub3(float3L a, float3L b) {
    float3L r = {a.x - b.x, a.y - b.y, a.z - b.z};
    return r;
}
float3L scale3(float3L a, floatL s) {
    float3L r = {a.x * s, a.y * s, a.z * s};
    return r;
}
floatL dot3(float3L a, float3L b) {
    return (a.x * b.x + a.y * b.y) + a.z * b.z;
}
float3L select3(float3L a, float3L b, intL take_b) {
    float3L r = {select(a.x, b.x, take_b), select(a.y, b.y, take_b), select(a.z, b.z, take_b)};
    return r;
}
float3L min3(float3L a, float hi) {
    float3L r = {fmin(a.x, hi), fmin(a.y, hi), fmin(a.z, hi)};
    return r;
}
float3L min_max3(float3L a, float lo, float hi) {
    float3L r = {fmin(fmax(a.x, lo), hi), fmin(fmax(a.y, lo), hi), fmin(fmax(a.z, lo), hi)};
    return r;
}

/* The barycentrics of the run's lanes for one triangle and their change per pixel, from its
 * planes (the operations of fragment_at, lane-wise). */
typedef struct {
    floatL b0, b1, b2;
#ifdef CLR_TEXTURES
    floatL dx0, dx1, dx2, dy0, dy1, dy2;
#endif
} Barycentrics;

Barycentrics barycentrics_at(const TriAttributes* a, intL px, int py) {
    float4 ox = vload4(0, a->bary_dx), oy = vload4(0, a->bary_dy), o = vload4(0, a->bary_origin);
    floatL dx = convert_floatL(px - a->origin_x);
    float dy = (float)(py - a->origin_y);
    floatL w0 = ((floatL)(o.x) + ox.x * dx) + oy.x * dy;
    floatL w1 = ((floatL)(o.y) + ox.y * dx) + oy.y * dy;
    floatL w2 = ((floatL)(o.z) + ox.z * dx) + oy.z * dy;
    floatL inv_sum = 1.0f / ((w0 + w1) + w2);
    Barycentrics b;
    b.b0 = w0 * inv_sum;
    b.b1 = w1 * inv_sum;
    b.b2 = w2 * inv_sum;
#ifdef CLR_TEXTURES
    b.dx0 = (ox.x - b.b0 * ox.w) * inv_sum;
    b.dx1 = (ox.y - b.b1 * ox.w) * inv_sum;
    b.dx2 = (ox.z - b.b2 * ox.w) * inv_sum;
    b.dy0 = (oy.x - b.b0 * oy.w) * inv_sum;
    b.dy1 = (oy.y - b.b1 * oy.w) * inv_sum;
    b.dy2 = (oy.z - b.b2 * oy.w) * inv_sum;
#endif
    return b;
}

/* A per-vertex float3 attribute interpolated in every lane. */
float3L interpolate3_lanes(__global const float* a, uint3 v, const Barycentrics* b) {
    float3 a0 = vload3(v.x, a), a1 = vload3(v.y, a), a2 = vload3(v.z, a);
    float3L r = {(a0.x * b->b0 + a1.x * b->b1) + a2.x * b->b2, (a0.y * b->b0 + a1.y * b->b1) + a2.y * b->b2,
                 (a0.z * b->b0 + a1.z * b->b1) + a2.z * b->b2};
    return r;
}
/* A per-vertex float4 attribute interpolated in every lane. */
float4L interpolate4_lanes(__global const float* a, uint3 v, const Barycentrics* b) {
    float4 a0 = vload4(v.x, a), a1 = vload4(v.y, a), a2 = vload4(v.z, a);
    float4L r = {(a0.x * b->b0 + a1.x * b->b1) + a2.x * b->b2, (a0.y * b->b0 + a1.y * b->b1) + a2.y * b->b2,
                 (a0.z * b->b0 + a1.z * b->b1) + a2.z * b->b2, (a0.w * b->b0 + a1.w * b->b1) + a2.w * b->b2};
    return r;
}
float3L interpolate3_strided(__global const float* a, uint3 v, uint stride, const Barycentrics* b) {
    float3 a0 = vload3(0, a + stride * v.x), a1 = vload3(0, a + stride * v.y),
           a2 = vload3(0, a + stride * v.z);
    float3L r = {(a0.x * b->b0 + a1.x * b->b1) + a2.x * b->b2, (a0.y * b->b0 + a1.y * b->b1) + a2.y * b->b2,
                 (a0.z * b->b0 + a1.z * b->b1) + a2.z * b->b2};
    return r;
}

/* ---- Texture filtering in vectors: texture_sampling.cl's filters, lane by lane the same floats.
 * The texture and its filters are the same in every lane (one slot of one triangle); LOD, and so
 * level, filter (magnified or minified) and texel addresses, differ per lane. */

float4L select4(float4L a, float4L b, intL take_b) {
    float4L r = {select(a.x, b.x, take_b), select(a.y, b.y, take_b), select(a.z, b.z, take_b),
                 select(a.w, b.w, take_b)};
    return r;
}
float4L lerp4(float4L a, float4L b, floatL t) {
    float4L r = {a.x * (1.0f - t) + b.x * t, a.y * (1.0f - t) + b.y * t, a.z * (1.0f - t) + b.z * t,
                 a.w * (1.0f - t) + b.w * t};
    return r;
}

/* reduce_coordinate in every lane. */
floatL reduce_coordinate_lanes(floatL u, uint mode) {
    if (mode == CLR_WRAP_REPEAT) return fmin(u - floor(u), 0x1.fffffep-1f);
    if (mode == CLR_WRAP_MIRROR) return u - 2.0f * floor(0.5f * u);
    return clamp(u, -1.0f, 2.0f);
}

/* Integer min, max and clamp of a vector take their bounds as vectors here: Oclgrind 21.10's
 * forms with a scalar bound read lanes past the first from beyond the scalar, which gave texel
 * indices out of the buffer under its checks (PoCL's are right). */

/* wrap_texel for the indices a reduced coordinate yields: repeat's lie in [-1, n], mirrored
 * repeat's in [-1, 2n], so a period added or taken off once replaces the division. The final
 * clamp is clamp-to-edge itself, and keeps lanes with non-finite coordinates inside the level. */
intL wrap_texel_lanes(intL i, intL n, uint mode) {
    if (mode == CLR_WRAP_REPEAT) {
        i = select(i, i + n, i < 0);
        i = select(i, i - n, i >= n);
    } else if (mode == CLR_WRAP_MIRROR) {
        intL period = n + n;
        i = select(i, i + period, i < 0);
        i = select(i, i - period, i >= period);
        i = select(i, period - 1 - i, i >= n);
    }
    return max(min(i, n - 1), (intL)(0));
}

/* The channels of 16-bit RGBA texels (one 8-byte word a lane, x in the low 16 bits), as floats. */
float4L rgba16_channels_lanes(ulongL t) {
    uintL lo = convert_uintL(t), hi = convert_uintL(t >> 32);
    float4L c = {convert_floatL(lo & 0xFFFFu), convert_floatL(lo >> 16), convert_floatL(hi & 0xFFFFu),
                 convert_floatL(hi >> 16)};
    return c;
}

/* The channels an 8-bit format stores, from the low bits of `t` (x in the lowest byte); the
 * others 0. */
float4L texel8_channels_lanes(uintL t, uint format) {
    floatL zero = (floatL)(0.0f);
    float4L c = {convert_floatL(t & 0xFFu), zero, zero, zero};
    if (format == CLR_TEXELS_R8) return c;
    c.y = convert_floatL((t >> 8) & 0xFFu);
    if (format == CLR_TEXELS_RG8) return c;
    c.z = convert_floatL((t >> 16) & 0xFFu);
    c.w = convert_floatL(t >> 24);
    return c;
}

/* log2 of the texels a 32-bit word holds: RGBA8 1, RG8 2, R8 4. */
uint texels_per_word_log2(uint format) {
    return format == CLR_TEXELS_R8 ? 2u : format == CLR_TEXELS_RG8 ? 1u : 0u;
}

/* The raw stored values at `index`, counted in texels of `format` (inactive lanes load texel 0),
 * x the first stored channel, channels not stored 0: place_channels_lanes puts them in place.
 * One aligned load per lane put straight into a vector (no private arrays: their narrow stores
 * then a wide load stall the store buffer), the channels split and converted vector-wide: 16-bit
 * RGBA an 8-byte word per texel; the 8-bit formats the 32-bit word holding the texel (RG8 two
 * texels a word, R8 four), shifted down to it. */
float4L fetch_texels_lanes(__global const uchar* texels, uint format, uintL index) {
    if (format == CLR_TEXELS_RGBA16) {
#ifdef __ENDIAN_LITTLE__
        __global const ulong* words = (__global const ulong*)texels; /* x in the low 16 bits */
#define TEXEL_WORD(i) words[LANE_OF(index, i)]
        ulongL t = (ulongL)PER_LANE(TEXEL_WORD);
#undef TEXEL_WORD
#else
        __global const ushort4* rgba = (__global const ushort4*)texels;
#define TEXEL_WORD(i) as_ulong(rgba[LANE_OF(index, i)].wzyx)
        ulongL t = (ulongL)PER_LANE(TEXEL_WORD);
#undef TEXEL_WORD
#endif
        return rgba16_channels_lanes(t);
    }
    uint per_word_log2 = texels_per_word_log2(format);
    uintL word_index = index >> per_word_log2;
#ifdef __ENDIAN_LITTLE__
    __global const uint* words = (__global const uint*)texels; /* byte k in bits 8k .. 8k + 7 */
#define TEXEL_WORD(i) words[LANE_OF(word_index, i)]
    uintL t = (uintL)PER_LANE(TEXEL_WORD);
#undef TEXEL_WORD
#else
    __global const uchar4* bytes = (__global const uchar4*)texels;
#define TEXEL_WORD(i) as_uint(bytes[LANE_OF(word_index, i)].wzyx)
    uintL t = (uintL)PER_LANE(TEXEL_WORD);
#undef TEXEL_WORD
#endif
    return texel8_channels_lanes(t >> ((index & ((1u << per_word_log2) - 1u)) * (32u >> per_word_log2)),
                                 format);
}

/* fetch_texels_lanes of 16-bit RGBA at `index` and at index + 1 (the texel to its right, where
 * it lies in the same row) from one 16-byte load a lane. The load reaches 8 bytes past the last
 * texel: the upload pads the texels by 8 bytes. (Pairs of 8-bit texels, one 8-byte load a lane,
 * measured slower than two loads.) */
void fetch_rgba16_pairs_lanes(__global const uchar* texels, uintL index, float4L* at, float4L* right) {
#ifdef __ENDIAN_LITTLE__
    __global const ulong* words = (__global const ulong*)texels;
#define PAIR_FIRST(i) vload2(0, words + LANE_OF(index, i)).x
#define PAIR_SECOND(i) vload2(0, words + LANE_OF(index, i)).y
#else
    __global const ushort4* rgba = (__global const ushort4*)texels;
#define PAIR_FIRST(i) as_ulong(rgba[LANE_OF(index, i)].wzyx)
#define PAIR_SECOND(i) as_ulong(rgba[LANE_OF(index, i) + 1].wzyx)
#endif
    *at = rgba16_channels_lanes((ulongL)PER_LANE(PAIR_FIRST));
    *right = rgba16_channels_lanes((ulongL)PER_LANE(PAIR_SECOND));
#undef PAIR_FIRST
#undef PAIR_SECOND
}

/* lerp4 and a scale of the channels a format stores: the others stay 0 and cost nothing. */
float4L lerp_stored_lanes(float4L a, float4L b, floatL t, uint channels) {
    float4L r = a;
    r.x = a.x * (1.0f - t) + b.x * t;
    if (channels > 1) r.y = a.y * (1.0f - t) + b.y * t;
    if (channels > 2) {
        r.z = a.z * (1.0f - t) + b.z * t;
        r.w = a.w * (1.0f - t) + b.w * t;
    }
    return r;
}
float4L scale_stored_lanes(float4L a, float s, uint channels) {
    float4L r = a;
    r.x = a.x * s;
    if (channels > 1) r.y = a.y * s;
    if (channels > 2) {
        r.z = a.z * s;
        r.w = a.w * s;
    }
    return r;
}

/* place_channels in every lane. */
float4L place_channels_lanes(float4L stored, __global const TextureRecord* tex) {
    uint channels = stored_channels(tex), first = tex->first_channel;
    if (channels == 4 || first == 0) return stored; /* R8 and RG8 from R: already in place */
    floatL zero = (floatL)(0.0f);
    float4L c = {zero, zero, zero, zero};
    if (first == 1) {
        c.y = stored.x;
        if (channels == 2) c.z = stored.y;
    } else if (first == 2) {
        c.z = stored.x;
        if (channels == 2) c.w = stored.y;
    } else {
        c.w = stored.x;
    }
    return c;
}

/* Where sample_level reads one mip level in every lane, each lane at its own level, and how it
 * weighs what it reads: the same for every texture of the same size, levels, wrap modes and
 * filters sampled at the same coordinates, so textures sharing those share one (a material's maps
 * usually do). Texel numbers are counted from the level's first texel; lanes in `off` read the
 * buffer's texel 0 and are discarded. */
typedef struct {
    intL level, off;
    bool nearest, bilinear; /* some active lane takes the nearest texel, some lane the 2x2 */
    intL take_bilinear;     /* per lane (magnified and minified lanes may filter differently) */
    intL nearest_texel, t00, t10, t01, t11;
    floatL fx, fy;
} LevelTexels;

/* Texels and weights of sample_texture_lod in every lane: one level, or two blended with weight f. */
typedef struct {
    LevelTexels level[2];
    floatL f;
    bool two_levels;
} SampleTexels;

void level_texels_lanes(__global const TextureRecord* tex, intL level, floatL u, floatL v, intL bilinear,
                        intL active, LevelTexels* t) {
    intL w = max((intL)(tex->width) >> level, (intL)(1)), h = max((intL)(tex->height) >> level, (intL)(1));
    floatL wf = convert_floatL(w), hf = convert_floatL(h);
    t->level = level;
    t->off = !active;
    t->take_bilinear = bilinear;
    t->nearest = any(active & ~bilinear);
    t->bilinear = any(active & bilinear);
    /* Reduced coordinates give u w in [-w, 2w]: the float clamp changes none of them, but keeps a
     * NaN or infinite lane's conversion to int defined (fmax drops NaN). */
    floatL lo_x = -wf - 1.0f, hi_x = 2.0f * wf + 1.0f, lo_y = -hf - 1.0f, hi_y = 2.0f * hf + 1.0f;
    if (t->nearest) {
        intL x = wrap_texel_lanes(convert_intL(floor(fmin(fmax(u * wf, lo_x), hi_x))), w, tex->wrap_s);
        intL y = wrap_texel_lanes(convert_intL(floor(fmin(fmax(v * hf, lo_y), hi_y))), h, tex->wrap_t);
        t->nearest_texel = y * w + x;
    }
    if (t->bilinear) {
        floatL x = fmin(fmax(u * wf - 0.5f, lo_x), hi_x), y = fmin(fmax(v * hf - 0.5f, lo_y), hi_y);
        floatL x0f = floor(x), y0f = floor(y);
        t->fx = x - x0f;
        t->fy = y - y0f;
        intL xi = convert_intL(x0f), yi = convert_intL(y0f);
        intL x0 = wrap_texel_lanes(xi, w, tex->wrap_s), x1 = wrap_texel_lanes(xi + 1, w, tex->wrap_s);
        intL y0 = wrap_texel_lanes(yi, h, tex->wrap_t), y1 = wrap_texel_lanes(yi + 1, h, tex->wrap_t);
        intL row0 = y0 * w, row1 = y1 * w;
        t->t00 = row0 + x0;
        t->t10 = row0 + x1;
        t->t01 = row1 + x0;
        t->t11 = row1 + x1;
    }
}

/* sample_level in every lane: texture tex's texels at the places t names, filtered. */
float4L sample_level_lanes(__global const uchar* texels, __global const TextureRecord* tex,
                           const LevelTexels* t) {
    int last = (int)tex->levels - 1;
#define LEVEL_OFFSET(i) tex->level_offset[clamp(LANE_OF(t->level, i), 0, last)]
    uintL base = (uintL)PER_LANE(LEVEL_OFFSET);
#undef LEVEL_OFFSET
    uint format = tex->format, channels = stored_channels(tex);
    float scale = texel_scale(tex);
    float4L c = {(floatL)(0.0f), (floatL)(0.0f), (floatL)(0.0f), (floatL)(0.0f)};
    if (t->nearest) {
        uintL index = select(base + as_uintL(t->nearest_texel), (uintL)(0u), t->off);
        c = scale_stored_lanes(fetch_texels_lanes(texels, format, index), scale, channels);
    }
    if (t->bilinear) {
        /* 16-bit RGBA: each row's two texels from one 16-byte load a lane where the right one is
         * the next texel (every lane but those on a wrap or clamp at the level's right edge,
         * fetched again alone). */
        float4L t00, t10, t01, t11;
        uintL i00 = select(base + as_uintL(t->t00), (uintL)(0u), t->off),
              i10 = select(base + as_uintL(t->t10), (uintL)(0u), t->off),
              i01 = select(base + as_uintL(t->t01), (uintL)(0u), t->off),
              i11 = select(base + as_uintL(t->t11), (uintL)(0u), t->off);
        if (format == CLR_TEXELS_RGBA16) {
            fetch_rgba16_pairs_lanes(texels, i00, &t00, &t10);
            fetch_rgba16_pairs_lanes(texels, i01, &t01, &t11);
            intL apart = ~t->off & (t->t10 != t->t00 + 1);
            if (any(apart)) {
                t10 = select4(t10, fetch_texels_lanes(texels, format, i10), apart);
                t11 = select4(t11, fetch_texels_lanes(texels, format, i11), apart);
            }
        } else {
            t00 = fetch_texels_lanes(texels, format, i00);
            t10 = fetch_texels_lanes(texels, format, i10);
            t01 = fetch_texels_lanes(texels, format, i01);
            t11 = fetch_texels_lanes(texels, format, i11);
        }
        float4L f = scale_stored_lanes(
            lerp_stored_lanes(lerp_stored_lanes(t00, t10, t->fx, channels),
                              lerp_stored_lanes(t01, t11, t->fx, channels), t->fy, channels),
            scale, channels);
        c = t->nearest ? select4(c, f, t->take_bilinear) : f;
    }
    return place_channels_lanes(c, tex);
}

/* sample_texture_lod's level choice and weights in every lane, for texture tex at (u, v). */
void sample_texels_lanes(__global const TextureRecord* tex, floatL u, floatL v, floatL lod, intL active,
                         __constant FrameParams* frame, SampleTexels* s) {
    uint2 filters = texture_filters(tex, frame);
    uint min_filter = filters.x, mag_filter = filters.y;
    s->two_levels = false;
    /* Inactive lanes hold anything: they sample (0, 0) at LOD 0 and are discarded by the caller. */
    intL off = !active;
    u = select(u, (floatL)(0.0f), off);
    v = select(v, (floatL)(0.0f), off);
    lod = select(lod, (floatL)(0.0f), off);
    floatL ur = reduce_coordinate_lanes(u, tex->wrap_s), vr = reduce_coordinate_lanes(v, tex->wrap_t);
    intL magnified = !(lod > 0.0f); /* also NaN: degenerate derivatives */
    bool min_bilinear = min_filter == CLR_FILTER_LINEAR || min_filter == CLR_FILTER_LINEAR_MIPMAP_NEAREST ||
                        min_filter == CLR_FILTER_LINEAR_MIPMAP_LINEAR;
    intL bilinear =
        select((intL)(min_bilinear ? -1 : 0), (intL)(mag_filter == CLR_FILTER_LINEAR ? -1 : 0), magnified);
    if (min_filter == CLR_FILTER_NEAREST || min_filter == CLR_FILTER_LINEAR) {
        level_texels_lanes(tex, (intL)(0), ur, vr, bilinear, active, &s->level[0]);
        return;
    }
    /* Mipmapped: magnified lanes take level 0 at LOD 0 (which selects level 0 with weight 0). */
    int last = (int)tex->levels - 1;
    floatL l = fmin(select(lod, (floatL)(0.0f), magnified), (float)last);
    if (min_filter == CLR_FILTER_NEAREST_MIPMAP_NEAREST || min_filter == CLR_FILTER_LINEAR_MIPMAP_NEAREST) {
        /* The nearest level as GL 4.6 8.14.3 rounds it: halves go down. */
        intL level = select(convert_intL(ceil(l + 0.5f)) - 1, (intL)(0), l <= 0.5f);
        level_texels_lanes(tex, level, ur, vr, bilinear, active, &s->level[0]);
        return;
    }
    intL level0 = convert_intL(floor(l));
    intL level1 = min(level0 + 1, (intL)(last));
    s->f = select(l - convert_floatL(level0), (floatL)(0.0f), level1 == level0);
    level_texels_lanes(tex, level0, ur, vr, bilinear, active, &s->level[0]);
    intL blended = active & (s->f != 0.0f);
    if (!any(blended)) return;
    s->two_levels = true;
    level_texels_lanes(tex, level1, ur, vr, bilinear, blended, &s->level[1]);
}

/* Texture tex filtered at the texels and weights s names (sample_texels_lanes). */
float4L sample_at_texels_lanes(__global const uchar* texels, __global const TextureRecord* tex,
                               const SampleTexels* s) {
    float4L a = sample_level_lanes(texels, tex, &s->level[0]);
    if (!s->two_levels) return a;
    /* Lanes with weight 0 keep a exactly: a * 1 + b * 0 with b finite. */
    return lerp4(a, sample_level_lanes(texels, tex, &s->level[1]), s->f);
}

/* Samples `count` (u, v, lod) points of texture `texture`, LANES per work-item through the vector
 * filters, at the texel places of record `places` (the texture itself, or one of a sample group:
 * the same size, levels, wraps and filters): the kernel the texture tests run beside
 * sample_texture_points. */
__kernel void sample_texture_points_lanes(__global const uchar* texels,
                                          __global const TextureRecord* textures, uint texture, uint places,
                                          __global const float* uv_lod, uint count,
                                          __constant FrameParams* frame, __global float4* out) {
    uint first = get_global_id(0) * LANES;
    if (first >= count) return;
    float u[LANES], v[LANES], lod[LANES];
    int on[LANES];
    for (int l = 0; l < LANES; ++l) {
        uint i = min(first + l, count - 1);
        on[l] = first + l < count ? -1 : 0;
        u[l] = uv_lod[3 * i];
        v[l] = uv_lod[3 * i + 1];
        lod[l] = uv_lod[3 * i + 2];
    }
    SampleTexels at;
    sample_texels_lanes(&textures[places], vloadL(0, u), vloadL(0, v), vloadL(0, lod), vloadL(0, on), frame,
                        &at);
    float4L c = sample_at_texels_lanes(texels, &textures[texture], &at);
    float r[LANES], g[LANES], b[LANES], a[LANES];
    vstoreL(c.x, 0, r);
    vstoreL(c.y, 0, g);
    vstoreL(c.z, 0, b);
    vstoreL(c.w, 0, a);
    for (int l = 0; l < LANES && first + l < count; ++l) out[first + l] = (float4)(r[l], g[l], b[l], a[l]);
}

/* pow_unit (lighting.cl) in every lane, with selects for its early returns. */
floatL pow_unit_lanes(floatL x, floatL y) {
    uintL bits = as_uintL(x);
    intL e = convert_intL(bits >> 23) - 127;
    floatL m = as_floatL((bits & 0x007FFFFFu) | 0x3F800000u);
    intL big = m > 1.41421356f;
    m = select(m, m * 0.5f, big);
    e -= big; /* true is -1 */
    floatL s = (m - 1.0f) / (m + 1.0f), s2 = s * s, s4 = s2 * s2;
    floatL series = (0.333333333f + s2 * 0.2f) + s4 * (0.142857143f + s2 * 0.111111111f);
    floatL v = y * (convert_floatL(e) + (s + s * s2 * series) * 2.88539008f);
    /* Lanes with v <= -126 return 0 below; the clamp keeps their conversion in range. */
    intL k = convert_intL(fmax(v, -127.0f) - 0.5f);
    floatL g = (v - convert_floatL(k)) * 0.693147181f, g2 = g * g, g4 = g2 * g2;
    floatL p = ((1.0f + g) + g2 * (0.5f + g * 0.166666667f)) +
               g4 * ((0.0416666667f + g * 0.00833333333f) + g2 * (0.00138888889f + g * 0.000198412698f));
    floatL r = p * as_floatL(as_uintL(k + 127) << 23);
    r = select(r, (floatL)(0.0f), !(v > -126.0f));
    r = select(r, (floatL)(0.0f), !(x >= 0x1p-126f));
    return select(r, (floatL)(1.0f), !(x < 1.0f));
}

floatL length3(float3L a) {
    return sqrt(dot3(a, a));
}

/* light_direction in every lane: the attenuation, and the direction towards the light in *l. */
floatL light_direction_lanes(__global const LightRecord* light, float3L p, float3L n, float3L* l) {
#ifndef CLR_DIRECTIONAL_LIGHTS_ONLY
    if (light->type != CLR_LIGHT_DIRECTIONAL) {
        float3L to_light = sub3(splat3(vload3(0, light->position)), p);
        floatL c = length3(to_light);
        *l = select3(n, scale3(to_light, 1.0f / c), c > 0.0f);
        float kc = light->attenuation[0], kl = light->attenuation[1], kq = light->attenuation[2];
        floatL attenuation = 1.0f / fmax(kc + kl * c + kq * c * c, 1e-6f);
        if (light->range > 0.0f) {
            floatL r = c / light->range;
            attenuation *= clamp(1.0f - r * r * r * r, 0.0f, 1.0f);
        }
        if (light->type == CLR_LIGHT_SPOT) {
            float3 axis = vload3(0, light->direction);
            floatL cd = (axis.x * -l->x + axis.y * -l->y) + axis.z * -l->z;
            floatL cone =
                clamp((cd - light->cos_outer) / fmax(light->cos_inner - light->cos_outer, 1e-4f), 0.0f, 1.0f);
            attenuation *= cone * cone;
        }
        return attenuation;
    }
#endif
    *l = splat3(vload3(0, light->direction));
    return (floatL)(1.0f);
}

/* accumulate_lights in every lane. */
void accumulate_lights_lanes(__global const LightRecord* lights, __constant FrameParams* frame, float3L n,
                             float3L p, float3L view, floatL shininess, float3L* diffuse, float3L* specular) {
    float3L d = splat3((float3)(0.0f)), s = d;
    for (uint i = 0; i < LIGHT_COUNT(frame); ++i) {
        __global const LightRecord* light = &lights[i];
        float3L l;
        floatL attenuation = light_direction_lanes(light, p, n, &l);
        float3 rad = vload3(0, light->radiance);
        float3L radiance = {fmin(rad.x * attenuation, 3.0e38f), fmin(rad.y * attenuation, 3.0e38f),
                            fmin(rad.z * attenuation, 3.0e38f)};
        floatL ndl = dot3(n, l);
        d = add3(d, scale3(radiance, fmax(ndl, 0.0f)));
        intL lit = ndl > 0.0f;
        if (SPECULAR_ON(frame) && any(lit)) {
            float3L h = add3(l, view);
            floatL hl = length3(h);
            h = select3(n, scale3(h, 1.0f / hl), hl > 0.0f);
            floatL lobe = select((floatL)(0.0f), pow_unit_lanes(fmax(dot3(n, h), 0.0f), shininess), lit);
            s = add3(s, scale3(radiance, lobe));
        }
    }
    *diffuse = min3(d, 3.0e38f);
    *specular = min3(s, 3.0e38f);
}

/* view_direction in every lane. */
float3L view_direction_lanes(__constant FrameParams* frame, float3L p, float3L n) {
    if (frame->orthographic) return splat3(vload3(0, frame->view_dir));
    float3L v = sub3(splat3(vload3(0, frame->eye)), p);
    floatL vl = length3(v);
    return select3(n, scale3(v, 1.0f / vl), vl > 0.0f);
}

/* ---- What a material's shading reads, lane by lane. A run usually shows a few small triangles of
 * one material: each triangle interpolates only its inputs into the lanes showing it (a few
 * multiply-adds and selects), and texturing and lighting, the costly part, then run once for all
 * of those lanes. Every lane's values are the same floats as surface.cl's for its pixel. */

#define SLOT_BASE_COLOR 0
#define SLOT_EMISSIVE 1
#define SLOT_METALLIC_ROUGHNESS 2
#define SLOT_NORMAL 3
#define SLOT_OCCLUSION 4

#ifdef CLR_TEXTURES
/* One texture slot in every lane: its coordinates (clamp's shift added back, as sample_slot) and
 * the larger squared screen derivative in texels, whose log is the LOD (texture_lod). */
typedef struct {
    floatL u, v, footprint;
} SlotLanes;
#endif

typedef struct {
    intL back;                     /* lanes showing a back face of a double-sided material */
    float4L vertex_color;          /* COLOR_0 */
    float3L position, normal;      /* Phong: world position and normal, not yet normalised */
    floatL normal_length;          /* |normal|: the front face's geometric one where it is broken */
    float4L tangent;               /* normal maps: tangent and handedness, interpolated */
    float3L lit_diffuse, lit_spec; /* Gouraud and flat: the lit side's per-vertex lighting */
#ifdef CLR_TEXTURES
    SlotLanes slot[5]; /* SLOT_* */
#endif
} SurfaceLanes;

/* Whether the material's surface is lit (shade_fragment's early returns): lines, points and
 * unlit materials show their base colour. */
bool surface_is_lit(__constant FrameParams* frame, __global const MaterialRecord* material, uint tri_flags) {
    if (tri_flags & CLR_TRI_LINE) return false;
#ifdef CLR_GENERAL
    if (SCENE_LIGHTING(frame) && (material->flags & CLR_MATERIAL_UNLIT)) return false;
#elif defined(CLR_UNLIT)
    if (material->flags & CLR_MATERIAL_UNLIT) return false;
#endif
    return true;
}

#ifdef CLR_TEXTURES
/* Which slots shading samples: the base colour always, the rest only when the surface is lit, and
 * occlusion, metallic-roughness and emissive only with the scene's lighting. */
bool slot_sampled(__constant FrameParams* frame, __global const MaterialRecord* material, bool lit,
                  int slot) {
    switch (slot) {
        case SLOT_BASE_COLOR:
            return material->base_color_texture.texture >= 0;
        case SLOT_EMISSIVE:
#ifdef CLR_USE_EMISSIVE
            return lit && SCENE_LIGHTING(frame) && material->emissive_texture.texture >= 0;
#else
            return false;
#endif
        case SLOT_METALLIC_ROUGHNESS:
            return lit && SHADING_MODE(frame) == CLR_SHADING_PHONG && SCENE_LIGHTING(frame) &&
                   material->metallic_roughness_texture.texture >= 0;
        case SLOT_NORMAL:
#ifdef CLR_NORMAL_MAPS
            return lit && SHADING_MODE(frame) == CLR_SHADING_PHONG && material->normal_texture.texture >= 0;
#else
            return false;
#endif
        default:
            return lit && SCENE_LIGHTING(frame) && material->occlusion_texture.texture >= 0;
    }
}

__global const TextureSlot* material_slot(__global const MaterialRecord* material, int slot) {
    switch (slot) {
        case SLOT_BASE_COLOR:
            return &material->base_color_texture;
        case SLOT_EMISSIVE:
            return &material->emissive_texture;
        case SLOT_METALLIC_ROUGHNESS:
            return &material->metallic_roughness_texture;
        case SLOT_NORMAL:
            return &material->normal_texture;
        default:
            return &material->occlusion_texture;
    }
}

/* The slot whose coordinates and texel places serve slot k: the lowest slot sampled here of k's
 * sample group (slots reading the same UV channel of textures of the same size, levels, wraps and
 * filters: assign_sample_groups on the host), or k itself. */
int sample_source(__constant FrameParams* frame, __global const MaterialRecord* material, bool lit, int k) {
    uint group = material_slot(material, k)->sample_group;
    if (group == 0) return k;
    for (int j = 0; j < k; ++j)
        if (material_slot(material, j)->sample_group == group && slot_sampled(frame, material, lit, j))
            return j;
    return k;
}

/* sample_slot's coordinates and derivatives for the lanes `take` of one triangle. */
void gather_slot_lanes(const SurfaceInputs* in, const Fragment* f, const Barycentrics* b,
                       __global const TextureSlot* slot, intL take, SlotLanes* s) {
    uint channel = slot->channel * 2, stride = 2 * CLR_UV_SLOTS;
    float2 uv0 = vload2(0, in->texcoords + stride * f->src.x + channel),
           uv1 = vload2(0, in->texcoords + stride * f->src.y + channel),
           uv2 = vload2(0, in->texcoords + stride * f->src.z + channel);
    float2 shift = 2.0f * floor(0.5f * uv0);
    uv0 -= shift;
    uv1 -= shift;
    uv2 -= shift;
    floatL u = (uv0.x * b->b0 + uv1.x * b->b1) + uv2.x * b->b2,
           v = (uv0.y * b->b0 + uv1.y * b->b1) + uv2.y * b->b2;
    __global const TextureRecord* tex = &in->textures[slot->texture];
    float sw = (float)tex->width, sh = (float)tex->height;
    floatL ax = ((uv0.x * b->dx0 + uv1.x * b->dx1) + uv2.x * b->dx2) * sw;
    floatL ay = ((uv0.y * b->dx0 + uv1.y * b->dx1) + uv2.y * b->dx2) * sh;
    floatL bx = ((uv0.x * b->dy0 + uv1.x * b->dy1) + uv2.x * b->dy2) * sw;
    floatL by = ((uv0.y * b->dy0 + uv1.y * b->dy1) + uv2.y * b->dy2) * sh;
    floatL footprint = fmax(ax * ax + ay * ay, bx * bx + by * by);
    if (tex->wrap_s == CLR_WRAP_CLAMP) u += shift.x;
    if (tex->wrap_t == CLR_WRAP_CLAMP) v += shift.y;
    s->u = select(s->u, u, take);
    s->v = select(s->v, v, take);
    s->footprint = select(s->footprint, footprint, take);
}

/* The texel places of the last sample group sampled in one pass (slot: its source, -1: none):
 * the other maps of the group read their texels there. */
typedef struct {
    int slot;
    SampleTexels texels;
} SampleCache;

/* sample_slot for slot k in every active lane, from the gathered coordinates of its source slot.
 * Every call of one pass takes the same `active` lanes, so the cached places hold for them. */
float4L sample_slot_lanes(const SurfaceInputs* in, __global const MaterialRecord* material, bool lit, int k,
                          const SurfaceLanes* s, intL active, SampleCache* cache) {
    int from = sample_source(in->frame, material, lit, k);
    if (cache->slot != from) {
        const SlotLanes* c = &s->slot[from];
        sample_texels_lanes(&in->textures[material_slot(material, from)->texture], c->u, c->v,
                            0.5f * log2(c->footprint), active, in->frame, &cache->texels);
        cache->slot = from;
    }
    return sample_at_texels_lanes(in->texels, &in->textures[material_slot(material, k)->texture],
                                  &cache->texels);
}
#endif

/* Interpolates into the lanes `take` what the material's shading reads, from triangle f, whose
 * own lanes are `lanes` (take is every lane for a run's first triangle, so that no lane holds an
 * undefined value). */
void gather_surface_lanes(const SurfaceInputs* in, const Fragment* f, const Barycentrics* b, intL lanes,
                          intL take, SurfaceLanes* s) {
    __constant FrameParams* frame = in->frame;
    __global const MaterialRecord* material = f->material;
    bool lit = surface_is_lit(frame, material, f->flags);
    s->back = select(s->back, (intL)((f->flags & CLR_TRI_BACKFACE) ? -1 : 0), take);
#ifdef CLR_USE_VERTEX_COLORS
    if (VERTEX_COLORS(frame))
        s->vertex_color = select4(s->vertex_color, interpolate4_lanes(in->colors, f->src, b), take);
#endif
#ifdef CLR_TEXTURES
    for (int k = 0; k < 5; ++k)
        if (slot_sampled(frame, material, lit, k) && sample_source(frame, material, lit, k) == k)
            gather_slot_lanes(in, f, b, material_slot(material, k), take, &s->slot[k]);
#endif
    if (!lit) return;
    if (SHADING_MODE(frame) == CLR_SHADING_PHONG) {
        float3L n = interpolate3_lanes(in->world_nrm, f->v, b);
        floatL nl = length3(n);
        intL broken = !(nl > 1e-20f) | !isfinite(nl);
        if (any(broken & lanes)) {
            /* Zero or broken normals: the geometric normal of the front face instead. */
            float3 p0 = vload3(f->v.x, in->world_pos);
            float3 g = cross(vload3(f->v.y, in->world_pos) - p0, vload3(f->v.z, in->world_pos) - p0);
            float gl = length(g);
            if (f->draw->flags & CLR_DRAW_MIRRORED) g = -g;
            n = select3(n, splat3(g), broken);
            nl = select(nl, (floatL)(gl), broken);
        }
        s->normal = select3(s->normal, n, take);
        s->normal_length = select(s->normal_length, nl, take);
        s->position = select3(s->position, interpolate3_lanes(in->world_pos, f->v, b), take);
#if defined(CLR_NORMAL_MAPS) && defined(CLR_TEXTURES)
        if (material->normal_texture.texture >= 0)
            s->tangent = select4(s->tangent, interpolate4_lanes(in->world_tan, f->v, b), take);
#endif
    } else {
        /* Per-vertex lighting from vertex_transform, as shade_fragment reads it. */
        uint side = (f->flags & CLR_TRI_BACKFACE) ? 6 : 0;
        float3L diffuse, specular;
        if (SHADING_MODE(frame) == CLR_SHADING_FLAT) {
            diffuse = splat3(vload3(0, in->vtx_light + 12 * f->v.x + side));
            specular = splat3(vload3(0, in->vtx_light + 12 * f->v.x + side + 3));
        } else {
            diffuse = interpolate3_strided(in->vtx_light + side, f->v, 12, b);
            specular = interpolate3_strided(in->vtx_light + side + 3, f->v, 12, b);
        }
        s->lit_diffuse = select3(s->lit_diffuse, diffuse, take);
        s->lit_spec = select3(s->lit_spec, specular, take);
    }
}

#if defined(CLR_NORMAL_MAPS) && defined(CLR_TEXTURES)
/* mapped_normal (surface.cl) in every lane, from the gathered tangent and normal-map coordinates. */
float3L mapped_normal_lanes(const SurfaceInputs* in, __global const MaterialRecord* material, bool lit,
                            const SurfaceLanes* s, float3L n, intL active, SampleCache* cache) {
    float3L t = {s->tangent.x, s->tangent.y, s->tangent.z};
    floatL tw = s->tangent.w;
    t = sub3(t, scale3(n, dot3(n, t)));
    floatL tl = length3(t);
    intL usable = (tl > 1e-20f) & isfinite(tl);
    t = scale3(t, 1.0f / tl);
    floatL w = select((floatL)(1.0f), (floatL)(-1.0f), tw < 0.0f);
    float3L bt = {(n.y * t.z - n.z * t.y) * w, (n.z * t.x - n.x * t.z) * w, (n.x * t.y - n.y * t.x) * w};
    /* Sampled in every active lane (as the other maps, for the shared texel places): the lanes
     * without a usable tangent keep n. */
    float4L texel = sample_slot_lanes(in, material, lit, SLOT_NORMAL, s, active, cache);
    float scale = material->normal_scale;
    floatL mx = (2.0f * texel.x - 1.0f) * scale, my = (2.0f * texel.y - 1.0f) * scale,
           mz = 2.0f * texel.z - 1.0f;
    float3L p = add3(add3(scale3(t, mx), scale3(bt, my)), scale3(n, mz));
    floatL pl = length3(p);
    usable &= (pl > 1e-20f) & isfinite(pl);
    return select3(n, scale3(p, 1.0f / pl), usable);
}
#endif

/* base_color_at and shade_fragment in every active lane, for one material and kind of primitive
 * (`tri_flags`' CLR_TRI_LINE), from what gather_surface_lanes interpolated. */
float3L shade_surface_lanes(const SurfaceInputs* in, __global const MaterialRecord* material, uint tri_flags,
                            const SurfaceLanes* s, intL active) {
    __constant FrameParams* frame = in->frame;
    bool lit = surface_is_lit(frame, material, tri_flags);
#ifdef CLR_TEXTURES
    SampleCache cache;
    cache.slot = -1;
#endif
    float4 factor = vload4(0, material->base_color);
    float4L base = {(floatL)(factor.x), (floatL)(factor.y), (floatL)(factor.z), (floatL)(factor.w)};
#ifdef CLR_TEXTURES
    if (slot_sampled(frame, material, lit, SLOT_BASE_COLOR)) {
        float4L t = sample_slot_lanes(in, material, lit, SLOT_BASE_COLOR, s, active, &cache);
        base.x *= t.x;
        base.y *= t.y;
        base.z *= t.z;
        base.w *= t.w;
    }
#endif
#ifdef CLR_USE_VERTEX_COLORS
    if (VERTEX_COLORS(frame)) {
        base.x *= s->vertex_color.x;
        base.y *= s->vertex_color.y;
        base.z *= s->vertex_color.z;
        base.w *= s->vertex_color.w;
    }
#endif
    float3L base3 = {base.x, base.y, base.z};
    if (!lit) return base3;
    floatL ks = (floatL)(material->specular);
    float3L color;
    /* The occlusion map's factor on the ambient term, as occlusion_at. */
    floatL ambient = (floatL)(frame->ambient);
#ifdef CLR_TEXTURES
    if (slot_sampled(frame, material, lit, SLOT_OCCLUSION))
        ambient *=
            1.0f + material->occlusion_strength *
                       (sample_slot_lanes(in, material, lit, SLOT_OCCLUSION, s, active, &cache).x - 1.0f);
#endif
    if (SHADING_MODE(frame) == CLR_SHADING_PHONG) {
        float3L pos = s->position;
        floatL nl = s->normal_length;
        float3L n = select3(splat3((float3)(0.0f, 0.0f, 1.0f)), scale3(s->normal, 1.0f / nl), nl > 0.0f);
#if defined(CLR_NORMAL_MAPS) && defined(CLR_TEXTURES)
        if (slot_sampled(frame, material, lit, SLOT_NORMAL))
            n = mapped_normal_lanes(in, material, lit, s, n, active, &cache);
#endif
        n = select3(n, scale3(n, (floatL)(-1.0f)), s->back);
        floatL shininess = (floatL)(material->shininess);
#ifdef CLR_TEXTURES
        if (slot_sampled(frame, material, lit, SLOT_METALLIC_ROUGHNESS)) {
            floatL r =
                clamp(material->roughness *
                          sample_slot_lanes(in, material, lit, SLOT_METALLIC_ROUGHNESS, s, active, &cache).y,
                      0.0f, 1.0f);
            ks = 0.04f * (1.0f - r);
            shininess = clamp(2.0f / fmax(r * r * r * r, 1e-8f) - 2.0f, 1.0f, 10000.0f);
        }
#endif
        float3L diffuse, specular;
        accumulate_lights_lanes(in->lights, frame, n, pos, view_direction_lanes(frame, pos, n), shininess,
                                &diffuse, &specular);
        color.x = base.x * (ambient + diffuse.x) + ks * specular.x;
        color.y = base.y * (ambient + diffuse.y) + ks * specular.y;
        color.z = base.z * (ambient + diffuse.z) + ks * specular.z;
    } else {
        /* The stored sums hold the unoccluded ambient: replace it, as shade_fragment. */
        floatL occluded = ambient - frame->ambient;
        color.x = base.x * (s->lit_diffuse.x + occluded) + ks * s->lit_spec.x;
        color.y = base.y * (s->lit_diffuse.y + occluded) + ks * s->lit_spec.y;
        color.z = base.z * (s->lit_diffuse.z + occluded) + ks * s->lit_spec.z;
    }
#ifdef CLR_USE_EMISSIVE
    if (SCENE_LIGHTING(frame)) {
        float3L emissive = splat3(vload3(0, material->emissive));
#ifdef CLR_TEXTURES
        if (slot_sampled(frame, material, lit, SLOT_EMISSIVE)) {
            float4L t = sample_slot_lanes(in, material, lit, SLOT_EMISSIVE, s, active, &cache);
            emissive.x *= t.x;
            emissive.y *= t.y;
            emissive.z *= t.z;
        }
#endif
        color = add3(color, emissive);
    }
#endif
    return min_max3(color, 0.0f, 3.0e38f);
}

/* The smallest value of the lanes. */
uint min_of_lanes(uintL v) {
#if LANES == 16
    uint8 m8 = min(v.lo, v.hi);
#else
    uint8 m8 = v;
#endif
    uint4 m4 = min(m8.lo, m8.hi);
    uint2 m2 = min(m4.lo, m4.hi);
    return min(m2.x, m2.y);
}

/* The linear colours of the run of LANES pixels from (x0, py); lanes beyond the row's end hold
 * the background. Each pass takes the material of the lowest triangle id still pending, gathers
 * every pending triangle of that material (and kind) into its lanes, and shades those lanes once:
 * a run showing one material, the common case, is one pass however many triangles it shows. */
float3L shade_run(const SurfaceInputs* in, __global const ulong* visibility, int x0, int py) {
    __constant FrameParams* frame = in->frame;
    int width = frame->width, count = min(LANES, width - x0);
    __global const ulong* keys = visibility + (size_t)py * width + x0;
    uintL tri; /* the keys' low 32 bits: the triangle */
    if (count == LANES) {
        tri = convert_uintL(vloadL(0, keys));
    } else {
#define TAIL_TRIANGLE(i) ((i) < count ? (uint)keys[i] : CLR_NO_TRIANGLE)
        tri = (uintL)PER_LANE(TAIL_TRIANGLE);
#undef TAIL_TRIANGLE
    }
    intL todo = tri < frame->triangle_count; /* CLR_NO_TRIANGLE: the background */
    float3L color = splat3(vload3(0, frame->background));
    intL px = x0 + LANE_INDEX;
    /* The run's distinct triangles in ascending order, their records fetched before any is
     * interpolated: on a big mesh each is a likely cache miss, and fetched together the misses
     * overlap instead of following one another through the passes. */
    uint ids[LANES];
    Fragment fragments[LANES];
    TriAttributes planes[LANES];
    int count_ids = 0;
    for (intL pending = todo; any(pending); ++count_ids) {
        uint t = min_of_lanes(select((uintL)(CLR_NO_TRIANGLE), tri, pending));
        pending &= ~(tri == t);
        ids[count_ids] = t;
        fragments[count_ids] = fragment_of(in, t);
        planes[count_ids] = in->tri_attrib[t];
    }
    for (int done = 0; done < count_ids;) {
        SurfaceLanes s;
        __global const MaterialRecord* material = 0;
        uint kind = 0;
        intL group = (intL)(0);
        for (int i = done; i < count_ids; ++i) {
            const Fragment* f = &fragments[i];
            if (!f->material) continue; /* shaded by an earlier pass */
            bool first = material == 0;
            if (first) {
                material = f->material;
                kind = f->flags & CLR_TRI_LINE;
            } else if (f->material != material || (f->flags & CLR_TRI_LINE) != kind) {
                continue; /* a later pass */
            }
            intL lanes = tri == ids[i];
            Barycentrics b = barycentrics_at(&planes[i], px, py);
            gather_surface_lanes(in, f, &b, lanes, first ? (intL)(-1) : lanes, &s);
            group |= lanes;
            fragments[i].material = 0;
        }
        color = select3(color, shade_surface_lanes(in, material, kind, &s, group), group);
        while (done < count_ids && !fragments[done].material) ++done;
    }
    return color;
}

/* shade_run's colours lane by lane, for the per-pixel stores. */
void shade_run_lanes(const SurfaceInputs* in, __global const ulong* visibility, int x0, int py, float3* rgb) {
    float3L c = shade_run(in, visibility, x0, py);
    float r[LANES], g[LANES], b[LANES];
    vstoreL(c.x, 0, r);
    vstoreL(c.y, 0, g);
    vstoreL(c.z, 0, b);
    for (int l = 0; l < LANES; ++l) rgb[l] = (float3)(r[l], g[l], b[l]);
}

/* Linear colour into `color_out`, as shade_pixels. A 2D launch: x = run of LANES columns,
 * y = window row. */
__kernel void shade_spans(SURFACE_PARAMS, __global const ulong* visibility, __global float4* color_out) {
    int x0 = get_global_id(0) * LANES, py = get_global_id(1);
    if (x0 >= frame->width || py >= frame->height) return;
    SurfaceInputs in = SURFACE_INPUTS;
    float3 rgb[LANES];
    shade_run_lanes(&in, visibility, x0, py, rgb);
    __global float4* out = color_out + (size_t)py * frame->width + x0;
    for (int l = 0, count = min(LANES, frame->width - x0); l < count; ++l) out[l] = (float4)(rgb[l], 1.0f);
}

/* srgb8_from_linear (raster_common.cl) in every lane: the same table and comparison, the table
 * read one per lane, everything around it vector-wide. */
uintL srgb8_lanes(floatL c, __constant const uint* codes) {
    intL coded = (c >= 0x1p-13f) & (c < 1.0f); /* false for NaN too */
    uintL bits = as_uintL(c);
    uintL interval = select((uintL)(0u), (bits - CLR_SRGB8_FIRST_BITS) >> 15, coded);
#define CODE_ENTRY(i) codes[LANE_OF(interval, i)]
    uintL entry = (uintL)PER_LANE(CODE_ENTRY);
#undef CODE_ENTRY
    uintL code = (entry & 0xFFu) + select((uintL)(0u), (uintL)(1u), (bits & 0x7FFFu) >= (entry >> 8));
    code = select((uintL)(0u), code, coded);
    return select(code, (uintL)(255u), c >= 1.0f);
}

/* Shading and the 8-bit encode fused, as shade_pixels_srgb8: the same codes, encoded and packed
 * into RGBA8 words in vectors, a whole run stored at once. */
__kernel void shade_spans_srgb8(SURFACE_PARAMS, __global const ulong* visibility,
                                __constant const uint* srgb8_codes, __global uchar4* rgba8) {
    int x0 = get_global_id(0) * LANES, py = get_global_id(1);
    if (x0 >= frame->width || py >= frame->height) return;
    SurfaceInputs in = SURFACE_INPUTS;
    float3L c = shade_run(&in, visibility, x0, py);
    uintL r = srgb8_lanes(c.x, srgb8_codes), g = srgb8_lanes(c.y, srgb8_codes),
          b = srgb8_lanes(c.z, srgb8_codes);
#ifdef __ENDIAN_LITTLE__
    uintL words = ((r | (g << 8)) | (b << 16)) | 0xFF000000u; /* uchar4 (r, g, b, 255) */
#else
    uintL words = (((r << 24) | (g << 16)) | (b << 8)) | 0xFFu;
#endif
    __global uchar4* out = rgba8 + (size_t)(frame->height - 1 - py) * frame->width + x0;
    int count = min(LANES, frame->width - x0);
    if (count == LANES) {
        vstoreL(words, 0, (__global uint*)out);
    } else {
        uint w[LANES];
        vstoreL(words, 0, w);
        for (int l = 0; l < count; ++l) ((__global uint*)out)[l] = w[l];
    }
}
