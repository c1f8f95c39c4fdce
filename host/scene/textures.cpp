// textures.cpp: mip chains and the texture descriptor table.
#include "scene/textures.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <future>
#include <limits>

#include "common/error.h"
#include "common/srgb.h"

namespace clr {

namespace {

// The byte sRGB encodes linear c to, rounded to nearest.
uint8_t linear_to_srgb8(double c) {
    return uint8_t(std::floor(srgb_encode(c) * 255.0 + 0.5));
}

// threshold[k] is the smallest double c with linear_to_srgb8(c) >= k (k = 1..255), found by
// bisection on the doubles themselves, so counting the thresholds at or below c gives exactly
// linear_to_srgb8(c) without a pow per texel.
const std::array<double, 256>& srgb8_thresholds_exact() {
    static const std::array<double, 256> thresholds = [] {
        std::array<double, 256> t{};
        t[0] = -std::numeric_limits<double>::infinity();
        for (int k = 1; k < 256; ++k) {
            double lo = 0.0, hi = 1.0;  // linear_to_srgb8(lo) < k <= linear_to_srgb8(hi)
            while (true) {
                const double mid = lo + (hi - lo) / 2.0;
                if (mid <= lo || mid >= hi) break;
                (linear_to_srgb8(mid) >= k ? hi : lo) = mid;
            }
            t[size_t(k)] = hi;
        }
        return t;
    }();
    return thresholds;
}

uint8_t linear_to_srgb8_by_table(double c) {
    const std::array<double, 256>& t = srgb8_thresholds_exact();
    return uint8_t(std::upper_bound(t.begin() + 1, t.end(), c) - t.begin() - 1);
}

// 8-bit sRGB code -> 16-bit linear, rounded to nearest.
const std::array<uint16_t, 256>& srgb8_to_linear16() {
    static const std::array<uint16_t, 256> decoded = [] {
        std::array<uint16_t, 256> t{};
        for (int k = 0; k < 256; ++k)
            t[size_t(k)] = uint16_t(std::floor(srgb_decode(k / 255.0) * 65535.0 + 0.5));
        return t;
    }();
    return decoded;
}

// One level's sRGB RGBA8 bytes as 16-bit linear texels in host byte order (alpha is linear);
// `out` need not be 2-byte aligned. Only colour textures are stored 16-bit (texel_format).
void decode_level(const std::vector<uint8_t>& bytes, uint8_t* out) {
    const std::array<uint16_t, 256>& decoded = srgb8_to_linear16();
    for (size_t i = 0; i + 3 < bytes.size(); i += 4) {
        uint16_t texel[4];
        for (size_t c = 0; c < 3; ++c) texel[c] = decoded[bytes[i + c]];
        texel[3] = uint16_t(bytes[i + 3] * 257);
        std::memcpy(out + 2 * i, texel, sizeof texel);
    }
}

}  // namespace

uint32_t wrap_code(WrapMode wrap) {
    // Indexed by WrapMode: Repeat, ClampToEdge, MirroredRepeat.
    static constexpr uint32_t codes[] = {CLR_WRAP_REPEAT, CLR_WRAP_CLAMP, CLR_WRAP_MIRROR};
    return codes[size_t(wrap)];
}

uint32_t filter_code(Filter filter) {
    // Indexed by Filter, in glTF's order.
    static constexpr uint32_t codes[] = {CLR_FILTER_NEAREST,
                                         CLR_FILTER_LINEAR,
                                         CLR_FILTER_NEAREST_MIPMAP_NEAREST,
                                         CLR_FILTER_LINEAR_MIPMAP_NEAREST,
                                         CLR_FILTER_NEAREST_MIPMAP_LINEAR,
                                         CLR_FILTER_LINEAR_MIPMAP_LINEAR};
    return codes[size_t(filter)];
}

std::vector<MipLevel> build_mip_chain(const Texture& texture, bool srgb) {
    if (texture.width < 1 || texture.height < 1 ||
        texture.rgba.size() != size_t(texture.width) * texture.height * 4)
        throw Error("texture '" + texture.name + "': " + std::to_string(texture.width) + "x" +
                    std::to_string(texture.height) + " does not match its " +
                    std::to_string(texture.rgba.size()) + " bytes");
    double decode[256];
    for (int b = 0; b < 256; ++b) decode[b] = srgb_decode(b / 255.0);
    std::vector<MipLevel> levels(1);
    levels[0] = {texture.width, texture.height, texture.rgba};
    while (levels.back().width > 1 || levels.back().height > 1) {
        const MipLevel& src = levels.back();
        MipLevel dst;
        dst.width = std::max(1, src.width / 2);
        dst.height = std::max(1, src.height / 2);
        dst.rgba.resize(size_t(dst.width) * dst.height * 4);
        for (int y = 0; y < dst.height; ++y)
            for (int x = 0; x < dst.width; ++x) {
                const uint8_t* t[4];
                for (int j = 0; j < 2; ++j)
                    for (int i = 0; i < 2; ++i) {
                        int sx = std::min(2 * x + i, src.width - 1), sy = std::min(2 * y + j, src.height - 1);
                        t[j * 2 + i] = &src.rgba[(size_t(sy) * src.width + sx) * 4];
                    }
                uint8_t* out = &dst.rgba[(size_t(y) * dst.width + x) * 4];
                for (int c = 0; c < 4; ++c) {
                    if (srgb && c < 3) {
                        double mean =
                            (decode[t[0][c]] + decode[t[1][c]] + decode[t[2][c]] + decode[t[3][c]]) / 4.0;
                        out[c] = linear_to_srgb8_by_table(mean);
                    } else {
                        out[c] = uint8_t((t[0][c] + t[1][c] + t[2][c] + t[3][c] + 2) / 4);
                    }
                }
            }
        levels.push_back(std::move(dst));
    }
    return levels;
}

TexelFormat texel_format(const TextureUse& use) {
    TexelFormat f;
    if (use.srgb) return f;
    // The smallest run of channels holding every channel read: one or two bytes, else all four.
    const uint32_t channels = use.channels & 0xFu;
    int first = 0, last = 3;
    while (first < 3 && !(channels >> first & 1u)) ++first;
    while (last > first && !(channels >> last & 1u)) --last;
    const int count = last - first + 1;
    if (channels != 0 && count == 1) return {CLR_TEXELS_R8, uint32_t(first), 1, 1};
    if (channels != 0 && count == 2) return {CLR_TEXELS_RG8, uint32_t(first), 2, 2};
    return {CLR_TEXELS_RGBA8, 0, 4, 4};
}

TextureUpload build_texture_upload(const Scene& scene, const std::vector<TextureUse>& uses) {
    TextureUpload upload;
    // The chains are independent: built on all cores (the device waits for the upload anyway).
    std::vector<std::future<std::vector<MipLevel>>> chains;
    for (const TextureUse& use : uses)
        chains.push_back(
            std::async(std::launch::async, [&texture = scene.textures.at(size_t(use.texture)),
                                            srgb = use.srgb] { return build_mip_chain(texture, srgb); }));
    // The records and level offsets first, then every level converted into its place in parallel:
    // the texels are sized once, not grown level by level.
    std::vector<std::vector<MipLevel>> levels_of(uses.size());
    std::vector<TexelFormat> formats(uses.size());
    size_t total = 0;  // bytes
    for (size_t u = 0; u < uses.size(); ++u) {
        const Texture& texture = scene.textures.at(size_t(uses[u].texture));
        std::vector<MipLevel>& levels = levels_of[u] = chains[u].get();
        if (levels.size() > CLR_MAX_MIP_LEVELS)
            throw Error(scene.source + ": texture '" + texture.name + "' is " +
                        std::to_string(texture.width) + "x" + std::to_string(texture.height) +
                        ", larger than the 32768 texels a side supported");
        const TexelFormat format = formats[u] = texel_format(uses[u]);
        TextureRecord r{};
        r.width = texture.width;
        r.height = texture.height;
        r.levels = uint32_t(levels.size());
        r.wrap_s = wrap_code(texture.wrap_s);
        r.wrap_t = wrap_code(texture.wrap_t);
        r.min_filter = filter_code(texture.min_filter);
        r.mag_filter = texture.mag_filter == Filter::Nearest ? CLR_FILTER_NEAREST : CLR_FILTER_LINEAR;
        r.srgb = uses[u].srgb ? 1u : 0u;
        r.format = format.format;
        r.first_channel = format.first_channel;
        // 8-byte aligned: a multiple of every format's texel size, so offsets count whole texels.
        total = (total + 7) / 8 * 8;
        for (size_t l = 0; l < levels.size(); ++l) {
            const size_t texels = levels[l].rgba.size() / 4;
            if (total / format.bytes + texels > 0xFFFFFFFFull)
                throw Error(scene.source + ": the scene's textures exceed 2^32 texels of one format");
            r.level_offset[l] = uint32_t(total / format.bytes);
            total += texels * format.bytes;
        }
        upload.records.push_back(r);
    }
    // 8 bytes past the last texel: shade_spans.cl's pair loads (a texel and the next in one load)
    // reach that far from the last texel.
    upload.texels.resize((total + 7) / 8 * 8 + 8);
    std::vector<std::future<void>> conversions;
    for (size_t u = 0; u < uses.size(); ++u)
        conversions.push_back(std::async(std::launch::async, [&, u] {
            const std::vector<MipLevel>& levels = levels_of[u];
            const TexelFormat& format = formats[u];
            for (size_t l = 0; l < levels.size(); ++l) {
                uint8_t* out = &upload.texels[size_t(upload.records[u].level_offset[l]) * format.bytes];
                const std::vector<uint8_t>& rgba = levels[l].rgba;
                if (format.format == CLR_TEXELS_RGBA16) {
                    decode_level(rgba, out);
                    continue;
                }
                for (size_t t = 0; t < rgba.size() / 4; ++t)
                    for (uint32_t c = 0; c < format.channel_count; ++c)
                        out[t * format.channel_count + c] = rgba[t * 4 + format.first_channel + c];
            }
        }));
    for (std::future<void>& c : conversions) c.get();
    return upload;
}

}  // namespace clr
