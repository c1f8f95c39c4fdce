// Image output off the render path: the PNG encoder (levels, bit depths, the sRGB tag), EXR
// compression, and the writer queue (every frame written once, errors reported per frame with
// no partial file and the other frames written, the byte bound).
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "output/aov.h"
#include "output/frame_writer.h"
#include "output/image_output.h"
#include "test_support.h"

namespace fs = std::filesystem;
using test_support::TempDir;

namespace {

template <typename T>
std::vector<T> read_pixels(const std::string& path, OIIO::TypeDesc type, int* channels = nullptr,
                           std::string* color_space = nullptr) {
    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    const OIIO::ImageSpec& spec = in->spec();
    std::vector<T> pixels(size_t(spec.width) * size_t(spec.height) * size_t(spec.nchannels));
    REQUIRE(in->read_image(0, 0, 0, spec.nchannels, type, pixels.data()));
    if (channels) *channels = spec.nchannels;
    if (color_space) *color_space = spec.get_string_attribute("oiio:ColorSpace");
    in->close();
    return pixels;
}

// Pixels with structure (a gradient) and noise, so compression levels differ in size.
std::vector<uint8_t> test_rgb8(int w, int h, uint32_t seed) {
    std::mt19937 rng(seed);
    std::vector<uint8_t> p(size_t(w) * size_t(h) * 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c)
                p[(size_t(y) * w + x) * 3 + c] = uint8_t((x * 3 + y * (c + 1)) / 2 + (rng() % 4));
    return p;
}

// The chunk types of a PNG file, in order.
std::vector<std::string> png_chunks(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::vector<std::string> chunks;
    for (size_t at = 8; at + 8 <= bytes.size();) {
        const auto* b = reinterpret_cast<const unsigned char*>(bytes.data() + at);
        const size_t length = size_t(b[0]) << 24 | size_t(b[1]) << 16 | size_t(b[2]) << 8 | b[3];
        chunks.push_back(bytes.substr(at + 4, 4));
        at += 12 + length;
    }
    return chunks;
}

bool has_chunk(const std::string& path, const std::string& type) {
    const std::vector<std::string> chunks = png_chunks(path);
    return std::find(chunks.begin(), chunks.end(), type) != chunks.end();
}

size_t temporary_files_in(const fs::path& dir) {
    size_t n = 0;
    for (const auto& entry : fs::directory_iterator(dir))
        if (entry.path().filename().string().find(".tmp") != std::string::npos) ++n;
    return n;
}

clr::FrameImages frame_of(const std::string& output, int w, int h, uint32_t seed) {
    clr::FrameImages images;
    images.output = output;
    images.width = w;
    images.height = h;
    const std::vector<uint8_t> rgb = test_rgb8(w, h, seed);
    images.rgba8.resize(size_t(w) * size_t(h) * 4);
    for (size_t i = 0; i < size_t(w) * size_t(h); ++i) {
        for (int c = 0; c < 3; ++c) images.rgba8[4 * i + c] = rgb[3 * i + c];
        images.rgba8[4 * i + 3] = 255;
    }
    return images;
}

std::vector<uint8_t> rgb_of(const clr::FrameImages& images) {
    std::vector<uint8_t> rgb;
    for (size_t i = 0; i < images.rgba8.size(); i += 4)
        rgb.insert(rgb.end(), &images.rgba8[i], &images.rgba8[i + 3]);
    return rgb;
}

}  // namespace

TEST_CASE("PNG output: every compression level decodes to the same pixels, smaller as the level rises",
          "[output]") {
    TempDir dir;
    const int w = 203, h = 117;  // odd sizes: no row padding assumptions
    const std::vector<uint8_t> pixels = test_rgb8(w, h, 7);
    std::vector<uintmax_t> sizes;
    for (int level : {0, 1, 6, 9}) {
        clr::ImageWriteOptions options;
        options.png_compression = level;
        const std::string path = dir.file("level" + std::to_string(level) + ".png");
        clr::write_image_u8(path, w, h, 3, pixels.data(), options);
        int channels = 0;
        CHECK(read_pixels<uint8_t>(path, OIIO::TypeDesc::UINT8, &channels) == pixels);
        CHECK(channels == 3);
        CHECK(has_chunk(path, "sRGB"));  // 8-bit colour is tagged
        CHECK(png_chunks(path).front() == "IHDR");
        CHECK(png_chunks(path).back() == "IEND");
        sizes.push_back(fs::file_size(path));
    }
    // Level 0 stores: at least the raw pixels. Compression makes files smaller.
    CHECK(sizes[0] >= pixels.size());
    CHECK(sizes[1] < sizes[0]);
    CHECK(sizes[3] <= sizes[1]);
    CHECK(temporary_files_in(dir.path) == 0);
}

TEST_CASE("PNG output: 16-bit passes keep every value, big-endian on disk, with no sRGB tag", "[output]") {
    TempDir dir;
    const int w = 61, h = 9;
    std::vector<uint16_t> values(size_t(w) * size_t(h));
    for (size_t i = 0; i < values.size(); ++i) values[i] = uint16_t((i * 2654435761u) >> 7);
    values[0] = 0;
    values[1] = 65535;
    values[2] = 0x0102;
    const std::string path = dir.file("pass.png");
    clr::write_image_u16(path, w, h, 1, values.data());
    CHECK(read_pixels<uint16_t>(path, OIIO::TypeDesc::UINT16) == values);
    CHECK(!has_chunk(path, "sRGB"));
    // Big-endian samples: the value 0x0102 is the bytes 01 02 in the (stored, level 0) data.
    clr::ImageWriteOptions stored;
    stored.png_compression = 0;
    const std::string stored_path = dir.file("stored.png");
    clr::write_image_u16(stored_path, w, h, 1, values.data(), stored);
    std::ifstream in(stored_path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    CHECK(bytes.find(std::string("\x00\x00\xFF\xFF\x01\x02", 6)) != std::string::npos);
}

TEST_CASE("EXR output: the compression chosen is the one in the file, and the pixels are unchanged",
          "[output]") {
    TempDir dir;
    const int w = 33, h = 21;
    std::vector<float> pixels(size_t(w) * size_t(h) * 4);
    for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = float(i % 97) / 7.0f;
    REQUIRE(clr::exr_compressions().size() >= 5);
    for (const std::string& compression : {std::string("none"), std::string("zip"), std::string("piz")}) {
        clr::ImageWriteOptions options;
        options.exr_compression = compression;
        const std::string path = dir.file(compression + ".exr");
        clr::write_image_float(path, w, h, 4, pixels.data(), options);
        auto in = OIIO::ImageInput::open(path);
        REQUIRE(in);
        CHECK(in->spec().get_string_attribute("compression") == compression);
        in->close();
        CHECK(read_pixels<float>(path, OIIO::TypeDesc::FLOAT) == pixels);
    }
}

TEST_CASE("frame writer: every frame written once with its own pixels, results on the caller's thread",
          "[output][frame-writer]") {
    TempDir dir;
    const int w = 64, h = 40, frames = 12;
    std::vector<clr::FrameImages> expected;
    for (int f = 0; f < frames; ++f)
        expected.push_back(frame_of(dir.file("f" + std::to_string(f) + ".png"), w, h, f));
    std::vector<clr::FrameWriter::Done> done;
    {
        // A bound of two frames: submit must wait for writers, and nothing is lost.
        clr::FrameWriter writer(2, 2 * expected[0].bytes());
        for (int f = 0; f < frames; ++f) {
            CHECK(writer.submit(size_t(f), expected[size_t(f)]) >= 0.0);
            for (auto& d : writer.take_done()) done.push_back(d);
        }
        for (auto& d : writer.finish()) done.push_back(d);
    }
    REQUIRE(done.size() == size_t(frames));
    std::vector<int> seen(frames, 0);
    for (const auto& d : done) {
        REQUIRE(d.frame < size_t(frames));
        ++seen[d.frame];
        CHECK(d.error.empty());
        CHECK(d.write_ms >= 0.0);
    }
    for (int f = 0; f < frames; ++f) {
        CHECK(seen[size_t(f)] == 1);
        CHECK(read_pixels<uint8_t>(expected[size_t(f)].output, OIIO::TypeDesc::UINT8) ==
              rgb_of(expected[size_t(f)]));
    }
    CHECK(temporary_files_in(dir.path) == 0);
}

TEST_CASE("frame writer: written frames' buffers come back for the next frames, within the queue's bound",
          "[output][frame-writer]") {
    TempDir dir;
    const int w = 48, h = 32, frames = 40;
    const size_t bytes = size_t(w) * size_t(h) * 4, bound_frames = 3, bound = bound_frames * bytes;
    clr::FrameWriter writer(1, bound);
    std::vector<clr::FrameImages> expected;
    size_t reused = 0;
    for (int f = 0; f < frames; ++f) {
        expected.push_back(frame_of(dir.file("f" + std::to_string(f) + ".png"), w, h, uint32_t(f)));
        clr::FrameImages images = expected.back();
        images.rgba8 = writer.take_rgba8_buffer(bytes);
        REQUIRE(images.rgba8.size() == bytes);
        // A new buffer is zeros; a pooled one holds the frame written from it (alpha 255), which
        // this frame's pixels must replace.
        reused += images.rgba8 != std::vector<uint8_t>(bytes, 0);
        std::copy(expected.back().rgba8.begin(), expected.back().rgba8.end(), images.rgba8.begin());
        writer.submit(size_t(f), std::move(images));
        CHECK(writer.pooled_bytes() <= bound);
        CHECK(writer.pooled_bytes() % bytes == 0);
    }
    std::vector<clr::FrameWriter::Done> done = writer.finish();
    REQUIRE(done.size() == size_t(frames));
    for (const auto& d : done) CHECK(d.error.empty());
    // A new buffer only when the pool is empty: about the queue's frames and the caller's one
    // (one more each time the writer empties the queue while the caller holds no frame).
    CHECK(writer.rgba8_buffers_allocated() < size_t(frames) / 2);
    CHECK(reused + writer.rgba8_buffers_allocated() == size_t(frames));
    CHECK(writer.pooled_bytes() <= bound);
    for (int f = 0; f < frames; ++f)
        CHECK(read_pixels<uint8_t>(expected[size_t(f)].output, OIIO::TypeDesc::UINT8) ==
              rgb_of(expected[size_t(f)]));
    // Another frame size: the pool's buffers are not handed out for it, nor kept.
    const std::vector<uint8_t> other = writer.take_rgba8_buffer(bytes / 2);
    CHECK(other.size() == bytes / 2);
    CHECK(writer.pooled_bytes() == 0);
    CHECK(writer.rgba8_buffers_allocated() == frames + 1 - reused);
}

TEST_CASE("frame writer: without reuse every buffer is new and none is kept", "[output][frame-writer]") {
    TempDir dir;
    const int w = 16, h = 8, frames = 6;
    clr::FrameWriter writer(1, size_t(1) << 20, false);
    for (int f = 0; f < frames; ++f) {
        clr::FrameImages images = frame_of(dir.file("f" + std::to_string(f) + ".png"), w, h, uint32_t(f));
        std::vector<uint8_t> buffer = writer.take_rgba8_buffer(images.rgba8.size());
        CHECK(buffer == std::vector<uint8_t>(images.rgba8.size(), 0));  // new, not a written frame's
        std::copy(images.rgba8.begin(), images.rgba8.end(), buffer.begin());
        images.rgba8 = std::move(buffer);
        writer.submit(size_t(f), std::move(images));
        for (const auto& d : writer.take_done()) CHECK(d.error.empty());
    }
    for (const auto& d : writer.finish()) CHECK(d.error.empty());
    CHECK(writer.pooled_bytes() == 0);
    CHECK(writer.rgba8_buffers_allocated() == size_t(frames));
}

TEST_CASE("frame writer: a frame that cannot be written is reported on its own, with no partial file",
          "[output][frame-writer]") {
    TempDir dir;
    const int w = 32, h = 16;
    fs::create_directories(dir / "ok");
    // A path whose directory is a file, and one whose directory does not exist.
    { std::ofstream(dir.file("blocker")) << "x"; }
    const std::vector<std::string> outputs = {dir.file("ok/a.png"), dir.file("blocker/b.png"),
                                              dir.file("ok/c.png"), dir.file("missing/d.png"),
                                              dir.file("ok/e.png")};
    std::vector<clr::FrameWriter::Done> done;
    {
        clr::FrameWriter writer(1, size_t(1) << 30);
        for (size_t f = 0; f < outputs.size(); ++f) writer.submit(f, frame_of(outputs[f], w, h, uint32_t(f)));
        done = writer.finish();
    }
    REQUIRE(done.size() == outputs.size());
    for (const auto& d : done) {
        const bool bad = d.frame == 1 || d.frame == 3;
        INFO("frame " << d.frame << ": " << d.error);
        CHECK(d.error.empty() == !bad);
        if (bad) CHECK(d.error.find(outputs[d.frame]) != std::string::npos);  // names the file
        CHECK(fs::exists(outputs[d.frame]) == !bad);
    }
    CHECK(temporary_files_in(dir / "ok") == 0);
}
