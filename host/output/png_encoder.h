// png_encoder.h: PNG files through libspng, which is several times faster than OpenImageIO's
// libpng path at the same zlib level (docs/ARCHITECTURE.md, "Image output").
#pragma once

#include <cstdint>
#include <string>

namespace clr {

// Encodes rows (top first) of 8- or 16-bit samples (host-endian uint16 for 16; libspng stores them
// big-endian) with `channels` 1..4, zlib level 0..9, and writes the file through write_atomically. `srgb`
// adds the sRGB chunk (colour images; data passes have none). Throws clr::Error naming `path`.
void write_png(const std::string& path, int width, int height, int channels, int bit_depth,
               const void* pixels, int compression_level, bool srgb);

}  // namespace clr
