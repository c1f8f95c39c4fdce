// image_output.h: writing images, in the format their file extension names: PNG through libspng,
// the others through OpenImageIO.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace clr {

enum class ImageEncoding {
    Srgb8,        // .png .jpg .jpeg .tif .tiff .bmp .tga: 8-bit sRGB
    LinearFloat,  // .exr: 32-bit float, linear light
};

// The encoding for an output path. Throws clr::Error("<path>: unsupported output format ...").
ImageEncoding encoding_for_path(const std::string& path);

// Checks, before any rendering, that the path has a supported extension and that its directory
// exists and is writable. Throws clr::Error naming the path.
void check_output_path(const std::string& path);

// How files are compressed. PNG: zlib level 0 (stored) .. 9; EXR: one of exr_compressions().
struct ImageWriteOptions {
    int png_compression = 1;
    std::string exr_compression = "zip";
};
const std::vector<std::string>& exr_compressions();  // "none", "rle", "zip", "zips", "piz", ...

// Writes pixels (rows top first) to a temporary file beside `path` and renames it into place, so
// a failed or interrupted write never leaves a partial image. channels: 1..4.
void write_image_u8(const std::string& path, int width, int height, int channels, const uint8_t* pixels,
                    const ImageWriteOptions& options = {});
void write_image_u16(const std::string& path, int width, int height, int channels, const uint16_t* pixels,
                     const ImageWriteOptions& options = {});
void write_image_float(const std::string& path, int width, int height, int channels, const float* pixels,
                       const ImageWriteOptions& options = {});

// One image with named channels of 32-bit values, each float or unsigned int (EXR render
// passes): every channel a plane of width x height values in image rows, as raw bits.
struct ImageChannel {
    std::string name;
    bool is_uint = false;  // false: the bits are floats
    std::vector<uint32_t> bits;
};
void write_image_channels(const std::string& path, int width, int height,
                          const std::vector<ImageChannel>& channels, const ImageWriteOptions& options = {});

}  // namespace clr
