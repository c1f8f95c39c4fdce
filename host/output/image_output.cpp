// image_output.cpp: OpenImageIO output with write-then-rename.
#include "output/image_output.h"

#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include "common/atomic_file.h"
#include "common/error.h"
#include "output/png_encoder.h"

namespace clr {

namespace fs = std::filesystem;

static std::string extension_of(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    return ext;
}

ImageEncoding encoding_for_path(const std::string& path) {
    std::string ext = extension_of(path);
    if (ext == ".exr") return ImageEncoding::LinearFloat;
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".tif" || ext == ".tiff" ||
        ext == ".bmp" || ext == ".tga")
        return ImageEncoding::Srgb8;
    throw Error(path + ": unsupported output format '" + ext +
                "' (use .png, .jpg, .tif, .bmp, .tga or .exr)");
}

void check_output_path(const std::string& path) {
    encoding_for_path(path);
    fs::path dir = fs::path(path).parent_path();
    if (dir.empty()) dir = ".";
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) throw Error(path + ": directory '" + dir.string() + "' does not exist");
    if (access(dir.c_str(), W_OK) != 0)
        throw Error(path + ": directory '" + dir.string() + "' is not writable");
    if (fs::is_directory(path, ec)) throw Error(path + ": is a directory");
}

const std::vector<std::string>& exr_compressions() {
    static const std::vector<std::string> names = {"none",  "rle", "zip",  "zips", "piz",
                                                   "pxr24", "b44", "b44a", "dwaa", "dwab"};
    return names;
}

// Writes `pixels` (laid out as buffer_type says) under `spec` to a temporary file beside `path`
// and renames it into place.
static void write_with_spec(const std::string& path, OIIO::ImageSpec spec, OIIO::TypeDesc buffer_type,
                            const void* pixels, const ImageWriteOptions& options) {
    check_output_path(path);
    if (extension_of(path) == ".exr") spec.attribute("compression", options.exr_compression);
    write_atomically(path, [&](const fs::path& tmp) {
        auto out = OIIO::ImageOutput::create(tmp.string());
        if (!out) throw Error(path + ": cannot create an image writer: " + OIIO::geterror());
        bool ok = out->open(tmp.string(), spec) && out->write_image(buffer_type, pixels) && out->close();
        if (!ok) throw Error(path + ": writing failed: " + out->geterror());
    });
}

static void write_image(const std::string& path, int width, int height, int channels, OIIO::TypeDesc type,
                        const void* pixels, const ImageWriteOptions& options) {
    // Colour images are 8-bit sRGB; 16-bit and float images are data passes or linear light.
    const bool srgb = type == OIIO::TypeDesc::UINT8;
    if (extension_of(path) == ".png" && type != OIIO::TypeDesc::FLOAT) {
        check_output_path(path);
        write_png(path, width, height, channels, srgb ? 8 : 16, pixels, options.png_compression, srgb);
        return;
    }
    OIIO::ImageSpec spec(width, height, channels, type);
    if (srgb) spec.attribute("oiio:ColorSpace", "sRGB");
    write_with_spec(path, spec, type, pixels, options);
}

void write_image_channels(const std::string& path, int width, int height,
                          const std::vector<ImageChannel>& channels, const ImageWriteOptions& options) {
    const size_t pixels = size_t(width) * size_t(height), n = channels.size();
    OIIO::ImageSpec spec(width, height, int(n), OIIO::TypeDesc::FLOAT);
    spec.channelnames.clear();
    spec.channelformats.clear();
    spec.alpha_channel = -1;
    std::vector<uint32_t> interleaved(pixels * n);
    for (size_t c = 0; c < n; ++c) {
        spec.channelnames.push_back(channels[c].name);
        spec.channelformats.push_back(channels[c].is_uint ? OIIO::TypeDesc::UINT : OIIO::TypeDesc::FLOAT);
        if (channels[c].name == "A") spec.alpha_channel = int(c);
        for (size_t i = 0; i < pixels; ++i) interleaved[i * n + c] = channels[c].bits[i];
    }
    // TypeUnknown: the buffer holds each channel in its own format (all 4 bytes wide here).
    write_with_spec(path, spec, OIIO::TypeUnknown, interleaved.data(), options);
}

void write_image_u8(const std::string& path, int width, int height, int channels, const uint8_t* pixels,
                    const ImageWriteOptions& options) {
    write_image(path, width, height, channels, OIIO::TypeDesc::UINT8, pixels, options);
}

void write_image_u16(const std::string& path, int width, int height, int channels, const uint16_t* pixels,
                     const ImageWriteOptions& options) {
    write_image(path, width, height, channels, OIIO::TypeDesc::UINT16, pixels, options);
}

void write_image_float(const std::string& path, int width, int height, int channels, const float* pixels,
                       const ImageWriteOptions& options) {
    write_image(path, width, height, channels, OIIO::TypeDesc::FLOAT, pixels, options);
}

}  // namespace clr
