/* lighting.cl: Blinn-Phong with N lights, shared by per-vertex (flat, Gouraud) and per-fragment
 * (Phong) shading. For each light i with radiance I_i, attenuation att_i and direction l_i:
 *     diffuse  += I_i att_i max(0, n.l_i)
 *     specular += I_i att_i max(0, n.b_i)^x     (only where n.l_i > 0, as CONVENTIONS.md)
 * and the colour is base * (ambient + diffuse) + ks * specular (+ emissive).
 *
 * Build options (host/pipeline/specialization.cpp): CLR_LIGHT_COUNT fixes the number of lights (one light
 * runs no loop); CLR_DIRECTIONAL_LIGHTS_ONLY drops point and spot code; CLR_SPECULAR 0/1 fixes
 * Lambert-only or Blinn-Phong. Without them (the general program) FrameParams decides. */

#ifdef CLR_LIGHT_COUNT
#define LIGHT_COUNT(frame) CLR_LIGHT_COUNT
#else
#define LIGHT_COUNT(frame) ((frame)->light_count)
#endif
#ifdef CLR_SPECULAR
#define SPECULAR_ON(frame) CLR_SPECULAR
#else
#define SPECULAR_ON(frame) ((frame)->specular != 0)
#endif

/* x^y for x in [0, 1] and y >= 1 (the specular lobe), in plain float arithmetic with no library
 * call: every IEEE device computes the same bits (the library pow may differ by a few ulp between
 * devices), and it is about ten times faster than PoCL's pow. x = m 2^e with m in [sqrt(1/2),
 * sqrt(2)); log2 m = 2/ln2 atanh(s), s = (m-1)/(m+1), |s| < 0.172, by its series to s^9; then
 * 2^v = 2^k e^(g), |g| <= ln2/2, by Taylor to g^7. Relative error below 2e-7 (1 + |y log2 x|),
 * so the absolute error of the lobe stays below 3e-7; results below 2^-126 flush to 0. */
float pow_unit(float x, float y) {
    if (!(x < 1.0f)) return 1.0f;
    if (!(x >= 0x1p-126f)) return 0.0f; /* also NaN */
    uint bits = as_uint(x);
    int e = (int)(bits >> 23) - 127;
    float m = as_float((bits & 0x007FFFFFu) | 0x3F800000u);
    if (m > 1.41421356f) {
        m *= 0.5f;
        e += 1;
    }
    /* Both polynomials in Estrin's form: independent halves, a short dependency chain. */
    float s = (m - 1.0f) / (m + 1.0f), s2 = s * s, s4 = s2 * s2;
    float series = (0.333333333f + s2 * 0.2f) + s4 * (0.142857143f + s2 * 0.111111111f);
    float v = y * ((float)e + (s + s * s2 * series) * 2.88539008f); /* y log2 x */
    if (!(v > -126.0f)) return 0.0f;
    /* v <= 0: truncating v - 1/2 rounds v to a nearest integer k (no library rint), |v - k| <= 1/2. */
    int k = (int)(v - 0.5f);
    float g = (v - (float)k) * 0.693147181f, g2 = g * g, g4 = g2 * g2;
    float p = ((1.0f + g) + g2 * (0.5f + g * 0.166666667f)) +
              g4 * ((0.0416666667f + g * 0.00833333333f) + g2 * (0.00138888889f + g * 0.000198412698f));
    return p * as_float((uint)(k + 127) << 23);
}

/* The attenuated direction towards light `light` from p; returns the attenuation. */
float light_direction(__global const LightRecord* light, float3 p, float3 n, float3* l) {
#ifndef CLR_DIRECTIONAL_LIGHTS_ONLY
    if (light->type != CLR_LIGHT_DIRECTIONAL) {
        float3 to_light = vload3(0, light->position) - p;
        float c = length(to_light);
        *l = c > 0.0f ? to_light * (1.0f / c) : n; /* a light exactly at the surface lights it head-on */
        float kc = light->attenuation[0], kl = light->attenuation[1], kq = light->attenuation[2];
        /* The floor keeps a light at distance 0 finite, however bright. */
        float attenuation = 1.0f / fmax(kc + kl * c + kq * c * c, 1e-6f);
        if (light->range > 0.0f) {
            float r = c / light->range;
            /* KHR_lights_punctual's recommended window: max(min(1 - (c / range)^4, 1), 0). */
            attenuation *= clamp(1.0f - r * r * r * r, 0.0f, 1.0f);
        }
        if (light->type == CLR_LIGHT_SPOT) {
            float cd = dot(vload3(0, light->direction), -*l);
            float cone = clamp((cd - light->cos_outer) / fmax(light->cos_inner - light->cos_outer, 1e-4f), 0.0f, 1.0f);
            attenuation *= cone * cone;
        }
        return attenuation;
    }
#endif
    *l = vload3(0, light->direction);
    return 1.0f;
}

/* Sums the diffuse and specular terms of every light at p with unit normal n and unit view
 * direction view. */
void accumulate_lights(__global const LightRecord* lights, __constant FrameParams* frame, float3 n, float3 p,
                       float3 view, float shininess, float3* diffuse, float3* specular) {
    float3 d = (float3)(0.0f), s = (float3)(0.0f);
    for (uint i = 0; i < LIGHT_COUNT(frame); ++i) {
        __global const LightRecord* light = &lights[i];
        float3 l;
        float attenuation = light_direction(light, p, n, &l);
        float3 radiance = fmin(vload3(0, light->radiance) * attenuation, 3.0e38f); /* inf x 0 = NaN */
        float ndl = dot(n, l);
        d += radiance * fmax(ndl, 0.0f);
        if (SPECULAR_ON(frame) && ndl > 0.0f) {
            float3 h = l + view;
            float hl = length(h);
            h = hl > 0.0f ? h * (1.0f / hl) : n;
            s += radiance * pow_unit(fmax(dot(n, h), 0.0f), shininess);
        }
    }
    /* However bright the lights, the sums stay finite, so ks = 0 times them is 0, not NaN. */
    *diffuse = fmin(d, 3.0e38f);
    *specular = fmin(s, 3.0e38f);
}

/* The unit direction towards the viewer. */
float3 view_direction(__constant FrameParams* frame, float3 p, float3 n) {
    if (frame->orthographic) return vload3(0, frame->view_dir);
    float3 v = vload3(0, frame->eye) - p;
    float vl = length(v);
    return vl > 0.0f ? v * (1.0f / vl) : n;
}
