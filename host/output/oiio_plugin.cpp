// oiio_plugin.cpp: the OpenImageIO writer plugin (oiio_plugin.h), built as a module of its own.
#include "output/oiio_plugin.h"

#include <OpenImageIO/imageio.h>

#include <cstdio>
#include <string>

namespace {

OIIO::TypeDesc type_of(int type) {
    switch (type) {
        case kOiioUint8:
            return OIIO::TypeDesc::UINT8;
        case kOiioUint16:
            return OIIO::TypeDesc::UINT16;
        case kOiioFloat:
            return OIIO::TypeDesc::FLOAT;
        default:
            return OIIO::TypeUnknown;
    }
}

bool ends_with_exr(const std::string& path) {
    if (path.size() < 4) return false;
    std::string ext = path.substr(path.size() - 4);
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    return ext == ".exr";
}

}  // namespace

extern "C" int clraster_oiio_write(const OiioImage* image, char* error, size_t error_size) {
    std::string message;
    try {
        const bool per_channel = image->type == kOiioPerChannel32;
        OIIO::ImageSpec spec(image->width, image->height, image->channels,
                             per_channel ? OIIO::TypeDesc::FLOAT : type_of(image->type));
        if (image->channel_names) {
            spec.channelnames.clear();
            spec.channelformats.clear();
            spec.alpha_channel = image->alpha_channel;
            for (int c = 0; c < image->channels; ++c) {
                spec.channelnames.push_back(image->channel_names[c]);
                if (per_channel)
                    spec.channelformats.push_back(image->channel_is_uint[c] ? OIIO::TypeDesc::UINT
                                                                            : OIIO::TypeDesc::FLOAT);
            }
        }
        if (image->srgb) spec.attribute("oiio:ColorSpace", "sRGB");
        const std::string path = image->path;
        // The temporary name's extension is the target's, so the plugin picks the same format.
        if (ends_with_exr(path)) spec.attribute("compression", image->exr_compression);
        auto out = OIIO::ImageOutput::create(path);
        if (!out) {
            message = "cannot create an image writer: " + OIIO::geterror();
        } else {
            // TypeUnknown: the buffer holds each channel in its own format (all 4 bytes wide here).
            const OIIO::TypeDesc buffer = per_channel ? OIIO::TypeUnknown : type_of(image->type);
            if (!(out->open(path, spec) && out->write_image(buffer, image->pixels) && out->close()))
                message = "writing failed: " + out->geterror();
        }
    } catch (const std::exception& e) {
        message = std::string("writing failed: ") + e.what();
    }
    if (message.empty()) return 0;
    for (char& c : message)
        if (c == '\n') c = ' ';
    std::snprintf(error, error_size, "%s", message.c_str());
    return 1;
}
