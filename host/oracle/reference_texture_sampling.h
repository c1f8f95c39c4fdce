// reference_texture_sampling.h: the oracle's textures, kernels/texture_sampling.cl's rules:
// its own mip chain and the glTF filters and wrap modes, in double.
#pragma once

#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

#include "clraster_types.h"
#include "scene/scene.h"

namespace clr {

// A texture as the oracle samples it: its own mip chain (CONVENTIONS.md), CLR_WRAP_* and
// CLR_FILTER_* codes.
struct ReferenceTexture {
    struct Level {
        int width = 0, height = 0;
        std::vector<uint8_t> rgba;  // rows top first
    };
    std::vector<Level> levels;
    uint32_t wrap_s = CLR_WRAP_REPEAT, wrap_t = CLR_WRAP_REPEAT;
    uint32_t min_filter = CLR_FILTER_LINEAR_MIPMAP_LINEAR, mag_filter = CLR_FILTER_LINEAR;
    bool srgb = true;  // RGB bytes decoded from sRGB before filtering
};

// Builds the chain: level k+1 is max(1, w/2) x max(1, h/2), each texel the mean of four (sRGB RGB
// averaged in linear light and re-encoded, other channels as integers with rounding).
ReferenceTexture reference_texture(const Texture& texture, bool srgb);

// Samples at (u, v) with level of detail lod, as the filters say (CLR_FILTER_FROM_SAMPLER: the
// texture's own), in double.
glm::dvec4 reference_sample(const ReferenceTexture& texture, double u, double v, double lod,
                            uint32_t min_filter, uint32_t mag_filter);

}  // namespace clr
