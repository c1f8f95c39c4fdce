// reference_texture_sampling.cpp: the oracle's mip chains and filters (see
// reference_texture_sampling.h).
#include "oracle/reference_texture_sampling.h"

#include <algorithm>
#include <cmath>

#include "common/srgb.h"
#include "scene/textures.h"

namespace clr {

namespace {

int wrap_texel(int i, int n, uint32_t mode) {
    if (mode == CLR_WRAP_CLAMP) return std::clamp(i, 0, n - 1);
    if (mode == CLR_WRAP_REPEAT) return ((i % n) + n) % n;
    int period = 2 * n, r = ((i % period) + period) % period;  // mirrored repeat
    return r < n ? r : period - 1 - r;
}

// One period of the wrap mode (clamp: anything beyond [-1, 2] clamps the same).
double reduce_coordinate(double u, uint32_t mode) {
    if (mode == CLR_WRAP_REPEAT) return u - std::floor(u);
    if (mode == CLR_WRAP_MIRROR) return u - 2.0 * std::floor(0.5 * u);
    return std::clamp(u, -1.0, 2.0);
}

glm::dvec4 fetch(const ReferenceTexture& tex, const ReferenceTexture::Level& level, int x, int y) {
    const uint8_t* t = &level.rgba[(size_t(y) * size_t(level.width) + size_t(x)) * 4];
    if (tex.srgb)
        return {srgb_decode(t[0] / 255.0), srgb_decode(t[1] / 255.0), srgb_decode(t[2] / 255.0),
                t[3] / 255.0};
    return glm::dvec4(t[0], t[1], t[2], t[3]) / 255.0;
}

glm::dvec4 sample_level(const ReferenceTexture& tex, size_t level_index, double u, double v, bool bilinear) {
    const ReferenceTexture::Level& level = tex.levels[level_index];
    const int w = level.width, h = level.height;
    if (!bilinear)
        return fetch(tex, level, wrap_texel(int(std::floor(u * w)), w, tex.wrap_s),
                     wrap_texel(int(std::floor(v * h)), h, tex.wrap_t));
    // Texel centres at (i + 0.5) / w: weights from the position relative to the four around.
    double x = u * w - 0.5, y = v * h - 0.5;
    double x0 = std::floor(x), y0 = std::floor(y), fx = x - x0, fy = y - y0;
    int ix0 = wrap_texel(int(x0), w, tex.wrap_s), ix1 = wrap_texel(int(x0) + 1, w, tex.wrap_s);
    int iy0 = wrap_texel(int(y0), h, tex.wrap_t), iy1 = wrap_texel(int(y0) + 1, h, tex.wrap_t);
    return (fetch(tex, level, ix0, iy0) * (1.0 - fx) + fetch(tex, level, ix1, iy0) * fx) * (1.0 - fy) +
           (fetch(tex, level, ix0, iy1) * (1.0 - fx) + fetch(tex, level, ix1, iy1) * fx) * fy;
}

}  // namespace

ReferenceTexture reference_texture(const Texture& texture, bool srgb) {
    ReferenceTexture r;
    r.srgb = srgb;
    r.wrap_s = wrap_code(texture.wrap_s);
    r.wrap_t = wrap_code(texture.wrap_t);
    r.min_filter = filter_code(texture.min_filter);
    r.mag_filter = texture.mag_filter == Filter::Nearest ? CLR_FILTER_NEAREST : CLR_FILTER_LINEAR;
    r.levels.push_back({texture.width, texture.height, texture.rgba});
    while (r.levels.back().width > 1 || r.levels.back().height > 1) {
        const ReferenceTexture::Level& src = r.levels.back();
        ReferenceTexture::Level dst;
        dst.width = std::max(1, src.width / 2);
        dst.height = std::max(1, src.height / 2);
        dst.rgba.resize(size_t(dst.width) * size_t(dst.height) * 4);
        for (int y = 0; y < dst.height; ++y)
            for (int x = 0; x < dst.width; ++x)
                for (int c = 0; c < 4; ++c) {
                    int bytes[4];
                    for (int k = 0; k < 4; ++k) {
                        int sx = std::min(2 * x + (k & 1), src.width - 1),
                            sy = std::min(2 * y + (k >> 1), src.height - 1);
                        bytes[k] = src.rgba[(size_t(sy) * size_t(src.width) + size_t(sx)) * 4 + size_t(c)];
                    }
                    uint8_t out;
                    if (srgb && c < 3) {
                        double mean = 0.0;
                        for (int b : bytes) mean += srgb_decode(b / 255.0) / 4.0;
                        out = uint8_t(std::floor(srgb_encode(mean) * 255.0 + 0.5));
                    } else {
                        out = uint8_t((bytes[0] + bytes[1] + bytes[2] + bytes[3] + 2) / 4);
                    }
                    dst.rgba[(size_t(y) * size_t(dst.width) + size_t(x)) * 4 + size_t(c)] = out;
                }
        r.levels.push_back(std::move(dst));
    }
    return r;
}

glm::dvec4 reference_sample(const ReferenceTexture& tex, double u, double v, double lod, uint32_t min_filter,
                            uint32_t mag_filter) {
    if (min_filter == CLR_FILTER_FROM_SAMPLER) {
        min_filter = tex.min_filter;
        mag_filter = tex.mag_filter;
    }
    double ur = reduce_coordinate(u, tex.wrap_s), vr = reduce_coordinate(v, tex.wrap_t);
    if (!(lod > 0.0)) return sample_level(tex, 0, ur, vr, mag_filter == CLR_FILTER_LINEAR);  // magnification
    if (min_filter == CLR_FILTER_NEAREST || min_filter == CLR_FILTER_LINEAR)
        return sample_level(tex, 0, ur, vr, min_filter == CLR_FILTER_LINEAR);
    const double max_level = double(tex.levels.size() - 1);
    lod = std::min(lod, max_level);
    bool bilinear =
        min_filter == CLR_FILTER_LINEAR_MIPMAP_NEAREST || min_filter == CLR_FILTER_LINEAR_MIPMAP_LINEAR;
    if (min_filter == CLR_FILTER_NEAREST_MIPMAP_NEAREST || min_filter == CLR_FILTER_LINEAR_MIPMAP_NEAREST)
        return sample_level(tex, lod <= 0.5 ? 0 : size_t(std::ceil(lod + 0.5)) - 1, ur, vr, bilinear);
    size_t level0 = size_t(std::floor(lod)), level1 = std::min(level0 + 1, tex.levels.size() - 1);
    double f = lod - double(level0);
    glm::dvec4 a = sample_level(tex, level0, ur, vr, bilinear);
    if (level1 == level0 || f == 0.0) return a;
    return a * (1.0 - f) + sample_level(tex, level1, ur, vr, bilinear) * f;
}

}  // namespace clr
