// reference_frame_buffer.cpp: the oracle's 8-bit encode and background (see reference_frame_buffer.h).
#include "oracle/reference_frame_buffer.h"

#include <cmath>

#include "common/srgb.h"

namespace clr {

uint8_t reference_srgb8(double linear) {
    return uint8_t(std::floor(srgb_encode(linear) * 255.0 + 0.5));
}

double reference_background() {
    return srgb_decode(26.0 / 255.0);
}

}  // namespace clr
