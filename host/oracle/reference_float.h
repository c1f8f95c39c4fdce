// reference_float.h: the float32 rounding model the oracle's error bounds are stated in (oracle-internal).
#pragma once

#include <cstdint>

namespace clr {

// Unit roundoff of float32 (round to nearest): every correctly rounded float operation returns
// x (1 + e) with |e| <= 2^-24.
inline constexpr double kFloatRoundoff = 0x1p-24;

}  // namespace clr
