// aov.cpp: render passes: reading them back after a frame and writing them as EXR channels or
// 16-bit PNG files.
#include "output/aov.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>

#include "common/error.h"
#include "output/image_output.h"
#include "pipeline/renderer.h"

namespace clr {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

constexpr AovPass kAllPasses[] = {AovPass::Depth, AovPass::Normal, AovPass::Triangle, AovPass::Material,
                                  AovPass::Coverage};

bool has_pass(const std::vector<AovPass>& passes, AovPass pass) {
    return std::find(passes.begin(), passes.end(), pass) != passes.end();
}

bool is_exr(const std::string& path) {
    return encoding_for_path(path) == ImageEncoding::LinearFloat;
}

// OUT-STEM.SUFFIX.png beside the colour output.
std::string png_beside(const std::string& output, const std::string& suffix) {
    fs::path out(output);
    return (out.parent_path() / (out.stem().string() + "." + suffix + ".png")).string();
}

// Window row y (row 0 at the bottom) holds image row height - 1 - y.
size_t image_index(int px, int window_y, int width, int height) {
    return size_t(height - 1 - window_y) * size_t(width) + size_t(px);
}

glm::vec3 load3(const std::vector<float>& a, uint32_t vertex) {
    return glm::vec3(a[size_t(vertex) * 3], a[size_t(vertex) * 3 + 1], a[size_t(vertex) * 3 + 2]);
}

// The normal shade_fragment (kernels/surface.cl) lights the pixel with, in the same float steps:
// perspective-correct barycentrics from clip-space (x, y, w), interpolated world normals, the
// front face's geometric normal where they vanish, negated on a visible back face.
glm::vec3 surface_normal(const TriSetup& s, bool mirrored, int px, int py, int width, int height, bool flat,
                         const std::vector<float>& clip, const std::vector<float>& world_pos,
                         const std::vector<float>& world_nrm) {
    const uint32_t v[3] = {s.vertex[0], s.vertex[1], s.vertex[2]};
    glm::vec3 n;
    if (flat) {
        n = load3(world_nrm, v[0]);
    } else {
        float sx = 2.0f / float(width), sy = 2.0f / float(height);
        glm::vec3 p((float(px) + 0.5f) * sx - 1.0f, (float(py) + 0.5f) * sy - 1.0f, 1.0f);
        glm::vec3 r[3];
        for (int i = 0; i < 3; ++i) {
            const float* c = &clip[size_t(v[i]) * 4];
            r[i] = glm::vec3(c[0], c[1], c[3]);
        }
        glm::vec3 w(glm::dot(p, glm::cross(r[1], r[2])), glm::dot(p, glm::cross(r[2], r[0])),
                    glm::dot(p, glm::cross(r[0], r[1])));
        glm::vec3 b = w / (w.x + w.y + w.z);
        n = load3(world_nrm, v[0]) * b.x + load3(world_nrm, v[1]) * b.y + load3(world_nrm, v[2]) * b.z;
    }
    float length = glm::length(n);
    if (!(length > 1e-20f) || !std::isfinite(length)) {
        glm::vec3 p0 = load3(world_pos, v[0]);
        n = glm::cross(load3(world_pos, v[1]) - p0, load3(world_pos, v[2]) - p0);
        length = glm::length(n);
        if (mirrored) n = -n;
    }
    n = length > 0.0f ? n / length : glm::vec3(0.0f, 0.0f, 1.0f);
    return (s.flags & CLR_TRI_BACKFACE) ? -n : n;
}

uint16_t to_u16(double value) {
    return uint16_t(std::lround(std::clamp(value, 0.0, 65535.0)));
}

template <typename T>
std::vector<uint32_t> as_bits(const T* values, size_t count, size_t stride) {
    static_assert(sizeof(T) == 4, "EXR channels here are 32-bit");
    std::vector<uint32_t> bits(count);
    for (size_t i = 0; i < count; ++i) std::memcpy(&bits[i], &values[i * stride], 4);
    return bits;
}

}  // namespace

const char* aov_name(AovPass pass) {
    static const char* const names[] = {"depth", "normal", "triangle", "material", "coverage"};
    static_assert(sizeof names / sizeof names[0] == size_t(AovPass::Coverage) + 1, "a name per pass");
    return names[size_t(pass)];
}

std::vector<AovPass> parse_aov_list(const std::string& list) {
    std::vector<AovPass> chosen;
    // Every comma separates two names, so "depth," and ",depth" hold an empty (bad) one.
    for (size_t start = 0;;) {
        const size_t comma = list.find(',', start);
        const std::string word =
            list.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        bool known = word == "all";
        if (known) chosen.assign(std::begin(kAllPasses), std::end(kAllPasses));
        for (AovPass pass : kAllPasses)
            if (word == aov_name(pass)) {
                known = true;
                if (!has_pass(chosen, pass)) chosen.push_back(pass);
            }
        if (!known)
            throw Error("'" + word + "': expected depth, normal, triangle, material, coverage or all");
        if (comma == std::string::npos) break;
        start = comma + 1;
    }
    // The fixed order, whatever the order of the list.
    std::vector<AovPass> ordered;
    for (AovPass pass : kAllPasses)
        if (has_pass(chosen, pass)) ordered.push_back(pass);
    return ordered;
}

double linear_depth_from_window(double z_window, const View& view) {
    const double n = view.znear, f = view.zfar;
    if (view.orthographic) return n + z_window * (f - n);
    if (z_window >= 1.0) return std::numeric_limits<double>::infinity();
    if (f == 0.0) return n / (1.0 - z_window);  // glm::infinitePerspective
    return 2.0 * n * f / ((f + n) - (2.0 * z_window - 1.0) * (f - n));
}

SceneAovTables::SceneAovTables(const Scene& scene) {
    uint32_t first = 0;
    for (const Draw& d : scene.draws) {
        const Mesh& mesh = scene.meshes[size_t(d.mesh)];
        if (mesh.indices.empty()) continue;  // Renderer::load uploads no draw for it either
        DrawInfo info;
        info.first_triangle = first;
        info.triangle_count = uint32_t(mesh.indices.size() / 3);
        info.material = mesh.material >= 0 ? uint32_t(mesh.material) : kAovDefaultMaterial;
        draws_.push_back(info);
        first += info.triangle_count;
    }
}

uint32_t SceneAovTables::material_of_triangle(uint32_t triangle) const {
    auto after = std::upper_bound(draws_.begin(), draws_.end(), triangle,
                                  [](uint32_t t, const DrawInfo& d) { return t < d.first_triangle; });
    if (after == draws_.begin()) return kAovNoId;
    const DrawInfo& d = *(after - 1);
    return triangle - d.first_triangle < d.triangle_count ? d.material : kAovNoId;
}

AovImages read_aovs(Renderer& renderer, const View& view, const SceneAovTables& tables,
                    const std::vector<AovPass>& passes) {
    const FrameParams& params = renderer.pipeline().params;
    if (!passes.empty() && renderer.samples() > 1)
        throw Error("render passes: not available with " + std::to_string(renderer.samples()) +
                    " samples per pixel (they are per sample, not per pixel)");
    AovImages out;
    const int w = out.width = params.width, h = out.height = params.height;
    const size_t pixels = size_t(w) * size_t(h);
    const bool depth = has_pass(passes, AovPass::Depth), normal = has_pass(passes, AovPass::Normal);
    const bool triangle = has_pass(passes, AovPass::Triangle), material = has_pass(passes, AovPass::Material);

    if (depth || normal || triangle || material) {
        std::vector<uint64_t> visibility = renderer.read_visibility();
        std::vector<TriSetup> setup;
        std::vector<float> clip, world_pos, world_nrm;
        if (normal) {
            setup = renderer.read_tri_setup();
            clip = renderer.read_clip_positions();
            world_pos = renderer.read_world_positions();
            world_nrm = renderer.read_world_normals();
        }
        if (depth) {
            out.linear_depth.assign(pixels, std::numeric_limits<float>::infinity());
            out.window_depth.assign(pixels, 1.0f);
        }
        if (normal) out.normal.assign(pixels * 3, 0.0f);
        if (triangle) out.triangle.assign(pixels, kAovNoId);
        if (material) out.material.assign(pixels, kAovNoId);
        const bool flat = params.shading_mode == CLR_SHADING_FLAT;
        for (int py = 0; py < h; ++py)
            for (int px = 0; px < w; ++px) {
                uint64_t key = visibility[size_t(py) * size_t(w) + size_t(px)];
                uint32_t t = uint32_t(key & 0xFFFFFFFFu);
                if (t == CLR_NO_TRIANGLE) continue;
                size_t i = image_index(px, py, w, h);
                if (depth) {
                    uint32_t bits = uint32_t(key >> 32);
                    float z;
                    std::memcpy(&z, &bits, 4);
                    out.window_depth[i] = z;
                    out.linear_depth[i] = float(linear_depth_from_window(z, view));
                }
                if (triangle) out.triangle[i] = t;
                if (material) out.material[i] = tables.material_of_triangle(t);
                if (normal) {
                    const TriSetup& s = setup[t];
                    // The pose's handedness, as the device's records have it for this frame.
                    const bool mirrored = (renderer.draw_records()[s.draw].flags & CLR_DRAW_MIRRORED) != 0;
                    glm::vec3 n = surface_normal(s, mirrored, px, py, w, h, flat, clip, world_pos, world_nrm);
                    std::memcpy(&out.normal[i * 3], &n[0], 3 * sizeof(float));
                }
            }
    }
    if (has_pass(passes, AovPass::Coverage)) {
        std::vector<uint32_t> counts = renderer.read_coverage_counts();
        out.coverage.resize(pixels);
        for (int py = 0; py < h; ++py)
            std::copy_n(counts.begin() + size_t(py) * size_t(w), w,
                        out.coverage.begin() + image_index(0, py, w, h));
    }
    return out;
}

std::vector<std::string> frame_output_files(const std::string& output, const std::vector<AovPass>& passes) {
    std::vector<std::string> files{output};
    if (is_exr(output)) return files;
    for (AovPass pass : passes) {
        files.push_back(png_beside(output, aov_name(pass)));
        if (pass == AovPass::Depth) files.push_back(png_beside(output, "depth-window"));
    }
    return files;
}

size_t FrameImages::bytes() const {
    return rgba8.size() + linear.size() * sizeof(float) + aov.linear_depth.size() * sizeof(float) +
           aov.window_depth.size() * sizeof(float) + aov.normal.size() * sizeof(float) +
           (aov.triangle.size() + aov.material.size() + aov.coverage.size()) * sizeof(uint32_t);
}

FrameImages read_frame_images(Renderer& renderer, const View& view, const SceneAovTables& tables,
                              const std::vector<AovPass>& passes, const std::string& output,
                              std::vector<uint8_t> rgba8_buffer) {
    FrameImages images;
    images.output = output;
    images.width = renderer.output_width();
    images.height = renderer.output_height();
    images.passes = passes;
    images.far_plane = view.zfar;
    if (is_exr(output))
        images.linear = renderer.read_color_linear();
    else {
        images.rgba8 = std::move(rgba8_buffer);
        renderer.read_rgba8(images.rgba8);
    }
    images.aov = read_aovs(renderer, view, tables, passes);
    return images;
}

namespace {

void write_exr_with_passes(const FrameImages& images, const ImageWriteOptions& options) {
    const AovImages& aov = images.aov;
    const size_t pixels = size_t(images.width) * size_t(images.height);
    std::vector<ImageChannel> channels;
    const char* rgba[4] = {"R", "G", "B", "A"};
    for (size_t c = 0; c < 4; ++c)
        channels.push_back({rgba[c], false, as_bits(images.linear.data() + c, pixels, 4)});
    const bool f = false, u = true;
    for (AovPass pass : images.passes) {
        switch (pass) {
            case AovPass::Depth:
                channels.push_back({"depth.Z", f, as_bits(aov.linear_depth.data(), pixels, 1)});
                channels.push_back({"depth.window", f, as_bits(aov.window_depth.data(), pixels, 1)});
                break;
            case AovPass::Normal:
                channels.push_back({"N.X", f, as_bits(aov.normal.data(), pixels, 3)});
                channels.push_back({"N.Y", f, as_bits(aov.normal.data() + 1, pixels, 3)});
                channels.push_back({"N.Z", f, as_bits(aov.normal.data() + 2, pixels, 3)});
                break;
            case AovPass::Triangle:
                channels.push_back({"id.triangle", u, aov.triangle});
                break;
            case AovPass::Material:
                channels.push_back({"id.material", u, aov.material});
                break;
            case AovPass::Coverage:
                channels.push_back({"coverage", u, aov.coverage});
                break;
        }
    }
    write_image_channels(images.output, images.width, images.height, channels, options);
}

// One 16-bit PNG per pass beside the colour file, normalised as aov.h says.
void write_pass_pngs(const FrameImages& images, const ImageWriteOptions& options) {
    const AovImages& aov = images.aov;
    const int w = images.width, h = images.height;
    const size_t pixels = size_t(w) * size_t(h);
    const std::string& output = images.output;
    std::vector<uint16_t> plane(pixels);
    for (AovPass pass : images.passes) {
        switch (pass) {
            case AovPass::Depth: {
                // Finite far plane: depth / far. Infinite: the farthest visible depth instead.
                double far_plane = images.far_plane;
                if (!(far_plane > 0.0)) {
                    far_plane = 0.0;
                    for (float d : aov.linear_depth)
                        if (std::isfinite(d)) far_plane = std::max(far_plane, double(d));
                }
                for (size_t i = 0; i < pixels; ++i) {
                    float d = aov.linear_depth[i];
                    plane[i] = std::isfinite(d) && far_plane > 0.0 ? to_u16(65535.0 * d / far_plane) : 0;
                }
                write_image_u16(png_beside(output, "depth"), w, h, 1, plane.data(), options);
                for (size_t i = 0; i < pixels; ++i) plane[i] = to_u16(65535.0 * aov.window_depth[i]);
                write_image_u16(png_beside(output, "depth-window"), w, h, 1, plane.data(), options);
                break;
            }
            case AovPass::Normal: {
                std::vector<uint16_t> rgb16(pixels * 3);
                for (size_t i = 0; i < pixels; ++i) {
                    // Empty pixels stay black; a unit normal is never (0, 0, 0).
                    const float* n = &aov.normal[i * 3];
                    const bool empty = n[0] == 0.0f && n[1] == 0.0f && n[2] == 0.0f;
                    for (size_t c = 0; c < 3; ++c)
                        rgb16[i * 3 + c] = empty ? 0 : to_u16(65535.0 * (double(n[c]) + 1.0) * 0.5);
                }
                write_image_u16(png_beside(output, "normal"), w, h, 3, rgb16.data(), options);
                break;
            }
            case AovPass::Triangle:
            case AovPass::Material: {
                const std::vector<uint32_t>& ids = pass == AovPass::Triangle ? aov.triangle : aov.material;
                for (size_t i = 0; i < pixels; ++i) plane[i] = uint16_t((ids[i] + 1u) & 0xFFFFu);
                write_image_u16(png_beside(output, aov_name(pass)), w, h, 1, plane.data(), options);
                break;
            }
            case AovPass::Coverage:
                for (size_t i = 0; i < pixels; ++i)
                    plane[i] = uint16_t(std::min<uint32_t>(aov.coverage[i], 65535u));
                write_image_u16(png_beside(output, "coverage"), w, h, 1, plane.data(), options);
                break;
        }
    }
}

}  // namespace

void write_frame_images(const FrameImages& images, const ImageWriteOptions& options) {
    const int w = images.width, h = images.height;
    if (is_exr(images.output)) {
        if (images.passes.empty())
            write_image_float(images.output, w, h, 4, images.linear.data(), options);
        else
            write_exr_with_passes(images, options);
        return;
    }
    const size_t pixels = size_t(w) * size_t(h);
    std::vector<uint8_t> rgb(pixels * 3);
    for (size_t i = 0; i < pixels; ++i) std::memcpy(&rgb[3 * i], &images.rgba8[4 * i], 3);
    write_image_u8(images.output, w, h, 3, rgb.data(), options);
    write_pass_pngs(images, options);
}

OutputTimes write_frame_outputs(Renderer& renderer, const View& view, const SceneAovTables& tables,
                                const std::vector<AovPass>& passes, const std::string& output,
                                const ImageWriteOptions& options) {
    OutputTimes times;
    auto start = Clock::now();
    const FrameImages images = read_frame_images(renderer, view, tables, passes, output);
    times.readback_ms = ms_since(start);
    start = Clock::now();
    write_frame_images(images, options);
    times.write_ms = ms_since(start);
    return times;
}

}  // namespace clr
