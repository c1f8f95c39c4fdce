// png_encoder.cpp: one libspng encode to memory, then one write.
#include "output/png_encoder.h"

#include <spng.h>

#include <cstdio>
#include <cstdlib>
#include <memory>

#include "common/atomic_file.h"
#include "common/error.h"

namespace clr {

namespace {

uint8_t color_type_for(int channels) {
    switch (channels) {
        case 1:
            return SPNG_COLOR_TYPE_GRAYSCALE;
        case 2:
            return SPNG_COLOR_TYPE_GRAYSCALE_ALPHA;
        case 3:
            return SPNG_COLOR_TYPE_TRUECOLOR;
        default:
            return SPNG_COLOR_TYPE_TRUECOLOR_ALPHA;
    }
}

struct SpngContextDeleter {
    void operator()(spng_ctx* ctx) const { spng_ctx_free(ctx); }
};

}  // namespace

void write_png(const std::string& path, int width, int height, int channels, int bit_depth,
               const void* pixels, int compression_level, bool srgb) {
    if (channels < 1 || channels > 4 || (bit_depth != 8 && bit_depth != 16) || compression_level < 0 ||
        compression_level > 9)
        throw Error(path + ": PNG encoding: unsupported layout");
    const size_t row_bytes = size_t(width) * size_t(channels) * size_t(bit_depth / 8);
    std::unique_ptr<spng_ctx, SpngContextDeleter> ctx(spng_ctx_new(SPNG_CTX_ENCODER));
    if (!ctx) throw Error(path + ": PNG encoding: out of memory");
    spng_set_option(ctx.get(), SPNG_ENCODE_TO_BUFFER, 1);
    spng_set_option(ctx.get(), SPNG_IMG_COMPRESSION_LEVEL, compression_level);
    // Row filters cost more time than they save bytes at the fast levels; level 0 stores.
    spng_set_option(ctx.get(), SPNG_FILTER_CHOICE,
                    compression_level >= 6 ? SPNG_FILTER_CHOICE_ALL : SPNG_DISABLE_FILTERING);
    spng_ihdr ihdr{};
    ihdr.width = uint32_t(width);
    ihdr.height = uint32_t(height);
    ihdr.bit_depth = uint8_t(bit_depth);
    ihdr.color_type = color_type_for(channels);
    int status = spng_set_ihdr(ctx.get(), &ihdr);
    if (status == 0 && srgb) status = spng_set_srgb(ctx.get(), 0);  // rendering intent: perceptual
    if (status == 0)
        status = spng_encode_image(ctx.get(), pixels, row_bytes * size_t(height), SPNG_FMT_PNG,
                                   SPNG_ENCODE_FINALIZE);
    if (status != 0) throw Error(path + ": PNG encoding failed: " + spng_strerror(status));
    size_t size = 0;
    int error = 0;
    std::unique_ptr<void, decltype(&std::free)> encoded(spng_get_png_buffer(ctx.get(), &size, &error),
                                                        &std::free);
    if (!encoded) throw Error(path + ": PNG encoding failed: " + spng_strerror(error));
    write_text_atomically(path, std::string(static_cast<const char*>(encoded.get()), size));
}

}  // namespace clr
