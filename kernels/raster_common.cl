/* raster_common.cl: helpers every stage shares. The host concatenates clraster_types.h, this file
 * and the stage files into one program. */

/* Bit-reproducibility: a*b+c is never contracted into an fma, so every IEEE device (and the host
 * oracle, built with -ffp-contract=off) computes the same float values. */
#pragma OPENCL FP_CONTRACT OFF

#ifdef CLR_HAVE_INT64_ATOMICS
#pragma OPENCL EXTENSION cl_khr_int64_base_atomics : enable
#pragma OPENCL EXTENSION cl_khr_int64_extended_atomics : enable
#endif

/* The draw owning transformed vertex (or triangle) `item`: the last draw whose first item is at
 * or below it. Draws are laid end to end, so offsets are sorted. */
uint find_draw_by_vertex(__global const DrawRecord* draws, uint draw_count, uint item) {
    uint lo = 0, hi = draw_count;
    while (hi - lo > 1) {
        uint mid = (lo + hi) / 2;
        if (draws[mid].dst_vertex_offset <= item)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

uint find_draw_by_triangle(__global const DrawRecord* draws, uint draw_count, uint item) {
    uint lo = 0, hi = draw_count;
    while (hi - lo > 1) {
        uint mid = (lo + hi) / 2;
        if (draws[mid].dst_triangle_offset <= item)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

/* Window depth of a triangle at the centre of pixel (px, py). Evaluated directly, never by
 * stepping, so every coverage path gets the same float for the same pixel. Clamped to >= +0 so
 * its bit pattern orders like its value. */
float depth_at(const TriSetup* s, int px, int py) {
    float z = s->z_ref + ((float)(px - s->min_x) * s->z_dx + (float)(py - s->min_y) * s->z_dy);
    return z > 0.0f ? z : 0.0f;
}

/* Edge function e of triangle setup s (a TriSetup value, or *pointer in any address space) at the
 * centre of pixel (px, py), in 1/65536 pixel^2: >= 0 inside, the top-left rule folded into
 * edge_c by setup_triangles. Exact in 64-bit integers. It steps by 256 edge_a per pixel in x and
 * 256 edge_b per row, which is how the vector rows of rasterize_tiles advance it. A macro, not a
 * function: OpenCL C 1.2 has no generic address space for a TriSetup in __global and private. */
#define EDGE_FUNCTION(s, e, px, py) \
    ((s).edge_c[e] + 256L * ((long)(s).edge_a[e] * (px) + (long)(s).edge_b[e] * (py)))

/* The pixels of row py that triangle s covers: [*lo, *hi], empty when *lo > *hi. Exact: each
 * edge function is linear in px with integer coefficients, so its sign change is found by integer
 * division instead of testing every pixel. */
void covered_span(const TriSetup* s, int py, int* lo_out, int* hi_out) {
    long lo = s->min_x, hi = s->max_x;
    for (int e = 0; e < 4; ++e) {
        long step = 256L * (long)s->edge_a[e];
        long e0 = EDGE_FUNCTION(*s, e, s->min_x, py);
        /* E(px) = e0 + step * (px - min_x) >= 0 */
        if (step > 0) {
            if (e0 < 0) lo = max(lo, (long)s->min_x + (-e0 + step - 1) / step);
        } else if (step < 0) {
            if (e0 < 0) {
                hi = lo - 1;
                break;
            }
            hi = min(hi, (long)s->min_x + e0 / (-step));
        } else if (e0 < 0) {
            hi = lo - 1;
            break;
        }
    }
    *lo_out = (int)lo;
    *hi_out = (int)max(hi, lo - 1);
}

/* Linear value -> 8-bit sRGB code, exactly round(255 * srgb(c)) for the exact curve, without a
 * pow. The floats from 2^-13 to 1 fall in intervals sharing exponent and top 8 mantissa bits
 * (relative width 1/256, narrower than any gap between the codes' thresholds there), so at most
 * one threshold (the smallest float of the next code) lies inside an interval. codes[i] holds the
 * code at the start of interval i in its low 8 bits and, above them, the low 15 bits of that
 * threshold (0x8000 when it lies beyond the interval): one table read and one integer comparison
 * give the code (host/pipeline/frame_buffer.cpp builds the table from thresholds found in double).
 * NaN and values below 2^-13 give 0, values >= 1 give 255. */
uchar srgb8_from_linear(float c, __constant const uint* codes) {
    if (!(c >= 1.0f)) {
        if (!(c >= 0x1p-13f)) return 0; /* also NaN, negatives and -0 */
        uint bits = as_uint(c), entry = codes[(bits - CLR_SRGB8_FIRST_BITS) >> 15];
        return (uchar)((entry & 0xFFu) + ((bits & 0x7FFFu) >= (entry >> 8) ? 1u : 0u));
    }
    return 255;
}

/* Linear RGB -> 8-bit sRGB, alpha 255 (the 8-bit outputs are opaque). */
uchar4 rgba8_from_linear(float3 c, __constant const uint* codes) {
    return (uchar4)(srgb8_from_linear(c.x, codes), srgb8_from_linear(c.y, codes),
                    srgb8_from_linear(c.z, codes), (uchar)255);
}

/* Visits every pixel (px, py) whose centre triangle s covers, row by row. */
#define FOR_EACH_COVERED_PIXEL(s, px, py)                                      \
    for (int py = (s).min_y, span_lo = 0, span_hi = -1; py <= (s).max_y; ++py) \
        if (covered_span(&(s), py, &span_lo, &span_hi), span_lo <= span_hi)    \
            for (int px = span_lo; px <= span_hi; ++px)
