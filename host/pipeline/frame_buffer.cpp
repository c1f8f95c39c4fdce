// frame_buffer.cpp: launches kernels/frame_buffer.cl (linear colour -> 8-bit sRGB, and the
// supersampling resolve).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <vector>

#include "common/srgb.h"
#include "pipeline/pipeline.h"

namespace clr {

std::vector<float> srgb8_thresholds() {
    // 257 entries: t[256] = +inf ends the search at 255.
    std::vector<float> t(257, 0.0f);
    t[256] = std::numeric_limits<float>::infinity();
    for (int k = 1; k < 256; ++k) {
        // The linear value where 255 * srgb(c) reaches k - 0.5, inverted in double...
        double e = (k - 0.5) / 255.0;
        double linear = srgb_decode(e);
        // ...then the smallest float at or above it, so `c >= t[k]` is exact for every float c.
        float f = float(linear);
        if (double(f) < linear) f = std::nextafter(f, 2.0f);
        t[size_t(k)] = f;
    }
    return t;
}

std::vector<uint32_t> srgb8_codes(const std::vector<float>& thresholds) {
    auto bits_of = [](float f) {
        uint32_t b;
        std::memcpy(&b, &f, 4);
        return b;
    };
    std::vector<uint32_t> codes(CLR_SRGB8_INTERVALS);
    for (uint32_t i = 0; i < CLR_SRGB8_INTERVALS; ++i) {
        const uint32_t start = CLR_SRGB8_FIRST_BITS + (i << 15), end = start + 0x8000u;
        float c;
        std::memcpy(&c, &start, 4);
        uint32_t code = 0;
        while (code < 255 && thresholds[size_t(code + 1)] <= c) ++code;
        // The next code's threshold: inside the interval (its offset there) or beyond it.
        const uint32_t next = code < 255 ? bits_of(thresholds[size_t(code + 1)]) : end;
        if (code < 254 && bits_of(thresholds[size_t(code + 2)]) < end)
            throw std::logic_error("sRGB table: two thresholds in one interval");
        codes[i] = code | (std::min(next, end) - start) << 8;
    }
    return codes;
}

std::vector<cl::Event> enqueue_encode_srgb8(Pipeline& p) {
    const Pipeline::PixelRect whole{0, 0, int(p.params.width) - 1, int(p.params.height) - 1};
    return enqueue_encode_srgb8(p, whole);
}

std::vector<cl::Event> enqueue_encode_srgb8(Pipeline& p, const Pipeline::PixelRect& r) {
    if (r.x1 < r.x0 || r.y1 < r.y0) return {};
    cl::Kernel& k = p.encode_srgb8;
    set_args(k, 0, p.color, p.frame, p.srgb8_codes, p.rgba8);
    return {
        launch_pixels(p, k, size_t(r.x1 - r.x0 + 1), size_t(r.y1 - r.y0 + 1), size_t(r.x0), size_t(r.y0))};
}

std::vector<cl::Event> enqueue_fill_background_srgb8(Pipeline& p) {
    using Rect = Pipeline::PixelRect;
    const Rect& r = p.shaded;
    auto empty = [](const Rect& a) { return a.x1 < a.x0 || a.y1 < a.y0; };
    // The pixels that may not hold the background yet: inside the last frame's rectangle when
    // the rest is known to, else all of them; minus this frame's rectangle (the kernel skips it).
    Rect todo{0, 0, int(p.params.width) - 1, int(p.params.height) - 1};
    if (p.background_known) todo = p.background_outside;
    const bool inside_shaded =
        !empty(todo) && !empty(r) && todo.x0 >= r.x0 && todo.x1 <= r.x1 && todo.y0 >= r.y0 && todo.y1 <= r.y1;
    p.background_known = true;
    p.background_outside = r;
    if (empty(todo) || inside_shaded) return {};
    cl::Kernel& k = p.fill_background_srgb8;
    set_args(k, 0, p.frame, cl_int4{{r.x0, r.y0, r.x1, r.y1}}, p.srgb8_codes, p.rgba8);
    const size_t first_run = size_t(todo.x0) / CLR_FILL_RUN,
                 runs = size_t(todo.x1) / CLR_FILL_RUN + 1 - first_run;
    return {launch_pixels(p, k, runs, size_t(todo.y1 - todo.y0 + 1), first_run, size_t(todo.y0))};
}

// The resolve kernels run over the output pixels: the sample grid's size divided by k.
static cl::Event launch_resolve(Pipeline& p, cl::Kernel& k) {
    const int per_axis = p.samples_per_axis;
    return launch_pixels(p, k, size_t(p.params.width / per_axis), size_t(p.params.height / per_axis));
}

std::vector<cl::Event> enqueue_resolve_samples(Pipeline& p) {
    cl::Kernel& k = p.resolve_samples;
    set_args(k, 0, p.color, p.frame, cl_int(p.samples_per_axis), p.resolved);
    return {launch_resolve(p, k)};
}

std::vector<cl::Event> enqueue_resolve_samples_srgb8(Pipeline& p) {
    cl::Kernel& k = p.resolve_samples_srgb8;
    set_args(k, 0, p.color, p.frame, cl_int(p.samples_per_axis), p.srgb8_codes, p.rgba8);
    return {launch_resolve(p, k)};
}

}  // namespace clr
