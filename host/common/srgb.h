// srgb.h: the sRGB transfer curve (IEC 61966-2-1), in double precision, for the host's tables,
// texture uploads and the oracle. The kernels never evaluate it: they use tables built from it.
#pragma once

#include <algorithm>
#include <cmath>

namespace clr {

// Encoded value in [0, 1] to linear light.
inline double srgb_decode(double e) {
    return e <= 0.04045 ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4);
}

// Linear light to the encoded value in [0, 1]; clamps first.
inline double srgb_encode(double c) {
    c = std::clamp(c, 0.0, 1.0);
    return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
}

}  // namespace clr
