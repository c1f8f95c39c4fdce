// image_output.cpp: image files with write-then-rename: PNG through libspng, the other formats
// through the OpenImageIO plugin (oiio_plugin.h), opened on first use.
#include "output/image_output.h"

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <mutex>

#include "common/atomic_file.h"
#include "common/error.h"
#include "output/oiio_plugin.h"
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

namespace {

constexpr const char* kOiioPluginName = "libclraster-oiio.so";

// The plugin's entry point, opened once: beside the binary holding this code (the CLI, a test or
// bench program, libclraster.so), else where the build put it. Throws clr::Error naming the
// places tried.
ClrasterOiioWrite oiio_writer() {
    static std::once_flag once;
    static ClrasterOiioWrite write = nullptr;
    static std::string failure;
    std::call_once(once, [] {
        std::vector<fs::path> places;
        Dl_info self{};
        if (dladdr(reinterpret_cast<void*>(&encoding_for_path), &self) && self.dli_fname)
            places.push_back(fs::path(self.dli_fname).parent_path() / kOiioPluginName);
#ifdef CLRASTER_OIIO_PLUGIN_DIR
        places.push_back(fs::path(CLRASTER_OIIO_PLUGIN_DIR) / kOiioPluginName);
#endif
        std::string tried;
        for (const fs::path& place : places) {
            void* plugin = dlopen(place.c_str(), RTLD_NOW | RTLD_LOCAL);
            if (plugin) {
                write = reinterpret_cast<ClrasterOiioWrite>(dlsym(plugin, "clraster_oiio_write"));
                if (write) return;
            }
            const char* why = dlerror();
            tried += (tried.empty() ? "" : "; ") + place.string() + (why ? std::string(": ") + why : "");
        }
        failure = std::string("the OpenImageIO plugin ") + kOiioPluginName + " could not be opened (" +
                  (tried.empty() ? "nowhere to look" : tried) + ")";
    });
    if (!write) throw Error(failure);
    return write;
}

// Writes the image to a temporary file beside its path and renames it into place.
void write_with_plugin(const std::string& path, OiioImage image, const ImageWriteOptions& options) {
    check_output_path(path);
    image.exr_compression = options.exr_compression.c_str();
    ClrasterOiioWrite write;
    try {
        write = oiio_writer();
    } catch (const Error& e) {
        throw Error(path + ": " + e.what());
    }
    write_atomically(path, [&](const fs::path& tmp) {
        const std::string tmp_path = tmp.string();
        image.path = tmp_path.c_str();
        char error[512] = "";
        if (write(&image, error, sizeof error) != 0) throw Error(path + ": " + error);
    });
}

void write_image(const std::string& path, int width, int height, int channels, int type, const void* pixels,
                 const ImageWriteOptions& options) {
    // Colour images are 8-bit sRGB; 16-bit and float images are data passes or linear light.
    const bool srgb = type == kOiioUint8;
    if (extension_of(path) == ".png" && type != kOiioFloat) {
        check_output_path(path);
        write_png(path, width, height, channels, srgb ? 8 : 16, pixels, options.png_compression, srgb);
        return;
    }
    OiioImage image{};
    image.width = width;
    image.height = height;
    image.channels = channels;
    image.type = type;
    image.alpha_channel = -1;
    image.srgb = srgb ? 1 : 0;
    image.pixels = pixels;
    write_with_plugin(path, image, options);
}

}  // namespace

void write_image_channels(const std::string& path, int width, int height,
                          const std::vector<ImageChannel>& channels, const ImageWriteOptions& options) {
    const size_t pixels = size_t(width) * size_t(height), n = channels.size();
    std::vector<const char*> names;
    std::vector<unsigned char> is_uint;
    OiioImage image{};
    image.alpha_channel = -1;
    std::vector<uint32_t> interleaved(pixels * n);
    for (size_t c = 0; c < n; ++c) {
        names.push_back(channels[c].name.c_str());
        is_uint.push_back(channels[c].is_uint ? 1 : 0);
        if (channels[c].name == "A") image.alpha_channel = int(c);
        for (size_t i = 0; i < pixels; ++i) interleaved[i * n + c] = channels[c].bits[i];
    }
    image.width = width;
    image.height = height;
    image.channels = int(n);
    image.type = kOiioPerChannel32;
    image.channel_names = names.data();
    image.channel_is_uint = is_uint.data();
    image.pixels = interleaved.data();
    write_with_plugin(path, image, options);
}

void write_image_u8(const std::string& path, int width, int height, int channels, const uint8_t* pixels,
                    const ImageWriteOptions& options) {
    write_image(path, width, height, channels, kOiioUint8, pixels, options);
}

void write_image_u16(const std::string& path, int width, int height, int channels, const uint16_t* pixels,
                     const ImageWriteOptions& options) {
    write_image(path, width, height, channels, kOiioUint16, pixels, options);
}

void write_image_float(const std::string& path, int width, int height, int channels, const float* pixels,
                       const ImageWriteOptions& options) {
    write_image(path, width, height, channels, kOiioFloat, pixels, options);
}

}  // namespace clr
