// textures.h: every texture of a scene in one device buffer: mip chains built on the host and a
// descriptor table (TextureRecord) the kernels index, so a scene with hundreds of textures needs
// no per-texture kernel argument.
#pragma once

#include <cstdint>
#include <vector>

#include "clraster_types.h"
#include "scene/scene.h"

namespace clr {

// One mip level of RGBA8 texels, rows top first.
struct MipLevel {
    int width = 0, height = 0;
    std::vector<uint8_t> rgba;
};

// The full chain (CONVENTIONS.md "Textures"): level k+1 is max(1, floor(w/2)) x max(1, floor(h/2));
// each texel averages the four level-k texels (2x+i, 2y+j) with coordinates clamped to the last
// row/column. srgb: RGB averaged in linear light (exact decode, mean, exact encode, rounded);
// alpha (and all channels of linear textures) averaged as integers, (a0+a1+a2+a3+2)/4.
// The kernels' CLR_WRAP_* and CLR_FILTER_* codes of a glTF sampler's modes.
uint32_t wrap_code(WrapMode wrap);
uint32_t filter_code(Filter filter);

std::vector<MipLevel> build_mip_chain(const Texture& texture, bool srgb);

// The texel formats the kernels filter (TextureRecord.format), chosen per record from how the
// scene's materials read the image:
//   sRGB colour (base colour, emissive): 16-bit linear RGBA, 8 bytes a texel. A colour byte b
//     becomes round(65535 decode(b / 255)) (off the exact decode by at most 2^-1 / 65535 =
//     7.6e-6); alpha becomes b * 257, which is b / 255 exactly. Decoding here takes the per-texel
//     table lookup off the kernels' filters, which blend integers in vectors instead.
//   linear data (normal, occlusion, metallic-roughness): the 8-bit bytes themselves (value
//     b / 255, what the oracle samples), only the channels some slot reads: 1, 2 or 4 bytes a texel
//     (CLR_TEXELS_R8, RG8, RGBA8), the first stored byte being channel first_channel.
constexpr size_t kColorTexelBytes = 8;

// Bit c set: some slot reads channel c (0 R .. 3 A) of a texture.
constexpr uint32_t kChannelR = 1, kChannelG = 2, kChannelB = 4, kChannelA = 8;

// One record of the texture table: an image and how materials read it. srgb: as colour
// (16-bit linear RGBA whatever `channels` says); otherwise as data, stored in the smallest format
// holding every channel in `channels`.
struct TextureUse {
    int texture = -1;
    bool srgb = true;
    uint32_t channels = kChannelR | kChannelG | kChannelB | kChannelA;
};

// The format, first stored channel and bytes per texel of a use's record.
struct TexelFormat {
    uint32_t format = CLR_TEXELS_RGBA16;
    uint32_t first_channel = 0, channel_count = 4;
    size_t bytes = kColorTexelBytes;
};
TexelFormat texel_format(const TextureUse& use);

struct TextureUpload {
    std::vector<TextureRecord> records;
    // Every level of every record, end to end, each record starting on an 8-byte boundary; the
    // total is a multiple of 8 bytes (the kernels read 8-bit formats a 32-bit word at a time).
    std::vector<uint8_t> texels;
};

// One record per use, in the order of `uses`.
TextureUpload build_texture_upload(const Scene& scene, const std::vector<TextureUse>& uses);

}  // namespace clr
