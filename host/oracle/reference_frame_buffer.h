// reference_frame_buffer.h: the oracle's frame-buffer rules (kernels/frame_buffer.cl): the
// 8-bit encode and the background.
#pragma once

#include <cstdint>

namespace clr {

// Exact 8-bit sRGB code of a linear value (CONVENTIONS.md's curve, round to nearest).
uint8_t reference_srgb8(double linear);
// The linear background: sRGB byte 26.
double reference_background();

}  // namespace clr
