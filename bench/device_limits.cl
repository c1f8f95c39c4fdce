/* device_limits.cl: what the device can do at best, for scripts/bench --limits
 * (clraster-device-limits). Streams of float16 give the achievable memory bandwidth; independent
 * chains of multiply-adds at the device's preferred float vector width give the arithmetic rate.
 * Neither result is used by the renderer. */

#ifndef LIMITS_LANES
#define LIMITS_LANES 16
#endif
#if LIMITS_LANES == 16
typedef float16 floatL;
#elif LIMITS_LANES == 8
typedef float8 floatL;
#elif LIMITS_LANES == 4
typedef float4 floatL;
#else
typedef float floatL;
#endif

/* b = a: 2 x 64 bytes per work-item. */
__kernel void stream_copy(__global const float16* a, __global float16* b) {
    size_t i = get_global_id(0);
    b[i] = a[i];
}

/* a = b + s c: 3 x 64 bytes per work-item. */
__kernel void stream_triad(__global float16* a, __global const float16* b, __global const float16* c, float s) {
    size_t i = get_global_id(0);
    a[i] = b[i] + s * c[i];
}

/* Eight independent chains of `iterations` fused multiply-adds per work-item, LIMITS_LANES lanes
 * each: 8 x iterations x LIMITS_LANES FMAs (two floating-point operations each). The result is
 * stored so that nothing is optimised away. */
__kernel void fma_chains(__global float* out, int iterations, float m, float k) {
    size_t i = get_global_id(0);
    floatL x0 = (floatL)(i * 1e-9f), x1 = x0 + 1.0f, x2 = x0 + 2.0f, x3 = x0 + 3.0f;
    floatL x4 = x0 + 4.0f, x5 = x0 + 5.0f, x6 = x0 + 6.0f, x7 = x0 + 7.0f;
    for (int n = 0; n < iterations; ++n) {
        x0 = fma(x0, m, k);
        x1 = fma(x1, m, k);
        x2 = fma(x2, m, k);
        x3 = fma(x3, m, k);
        x4 = fma(x4, m, k);
        x5 = fma(x5, m, k);
        x6 = fma(x6, m, k);
        x7 = fma(x7, m, k);
    }
    floatL sum = ((x0 + x1) + (x2 + x3)) + ((x4 + x5) + (x6 + x7));
#if LIMITS_LANES == 1
    out[i] = sum;
#else
    float lanes[LIMITS_LANES];
    *(floatL*)lanes = sum;
    float total = 0.0f;
    for (int l = 0; l < LIMITS_LANES; ++l) total += lanes[l];
    out[i] = total;
#endif
}
