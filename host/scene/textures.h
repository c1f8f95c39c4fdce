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

// The texel layout the kernels filter: 16-bit linear RGBA, 8 bytes a texel. An sRGB colour byte
// b becomes round(65535 decode(b / 255)) (off the exact decode by at most 2^-1 / 65535 = 7.6e-6);
// alpha and linear data become b * 257, which is b / 255 exactly. Decoding here takes the
// per-texel table lookup off the kernels' filters, which blend integers in vectors instead.
constexpr size_t kTexelBytes = 8;
uint16_t linear16_from_byte(uint8_t b, bool srgb);

struct TextureUpload {
    std::vector<TextureRecord> records;
    std::vector<uint16_t> texels;  // RGBA of every level of every record, end to end (kTexelBytes)
};

// One record per (texture, colour space) pair that materials use: uses[i] = {texture index, srgb}.
// Returns the records in the order of `uses`.
TextureUpload build_texture_upload(const Scene& scene, const std::vector<std::pair<int, bool>>& uses);

}  // namespace clr
