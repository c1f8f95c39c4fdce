// oiio_plugin.h: the one entry point of the OpenImageIO writer plugin (libclraster-oiio.so, from
// oiio_plugin.cpp). OpenImageIO brings in a few hundred shared libraries whose loading and
// relocation would slow the start of every process, so the renderer does not link it:
// image_output.cpp opens the plugin on the first write of a format other than PNG.
#pragma once

#include <cstddef>

extern "C" {

// The pixel types of OiioImage::type.
enum OiioPixelType { kOiioUint8 = 0, kOiioUint16 = 1, kOiioFloat = 2, kOiioPerChannel32 = 3 };

// One image to write: `channels` interleaved samples per pixel, rows top first.
struct OiioImage {
    const char* path;  // written as it is (the caller renames it into place)
    int width, height, channels;
    int type;  // OiioPixelType; kOiioPerChannel32: 4-byte samples, float or uint by channel_is_uint
    const char* const* channel_names;      // null: OpenImageIO's defaults
    const unsigned char* channel_is_uint;  // kOiioPerChannel32 only
    int alpha_channel;                     // -1: none (channel_names only)
    int srgb;                              // tag the file as sRGB
    const char* exr_compression;           // for .exr
    const void* pixels;
};

// Writes the image; returns 0, or non-zero with a one-line reason in `error`.
int clraster_oiio_write(const OiioImage* image, char* error, size_t error_size);
typedef int (*ClrasterOiioWrite)(const OiioImage* image, char* error, size_t error_size);
}
