// renderer.cpp: scene validation and upload, per-frame parameters and lights, and the order in
// which the stages run.
#include "pipeline/renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

#include "common/error.h"
#include "common/srgb.h"
#include "pipeline/program_cache.h"
#include "pipeline/scene_packing.h"
#include "pipeline/specialization.h"
#include "scene/textures.h"

namespace clr {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// The shading kernels' vector width is a build option too.
std::string lanes_option(int lanes) {
    return lanes == 16 ? " -DCLR_SHADE_LANES=16" : "";
}

// The linear value of sRGB byte 26, CONVENTIONS.md's background.
float background_linear() {
    return float(srgb_decode(26.0 / 255.0));
}

template <typename T>
std::vector<T> flip_rows(const std::vector<T>& in, int width, int height, int per_pixel) {
    std::vector<T> out(in.size());
    size_t row = size_t(width) * per_pixel;
    for (int y = 0; y < height; ++y)
        std::copy_n(in.begin() + size_t(y) * row, row, out.begin() + size_t(height - 1 - y) * row);
    return out;
}

}  // namespace

void validate_scene(const Scene& scene) {
    const std::string& name = scene.source;
    for (size_t m = 0; m < scene.meshes.size(); ++m) {
        const Mesh& mesh = scene.meshes[m];
        std::string where = "mesh " + std::to_string(m) + (mesh.name.empty() ? "" : " '" + mesh.name + "'");
        size_t n = mesh.positions.size();
        if (mesh.normals.size() != n)
            throw Error(name + ": " + where + " has " + std::to_string(mesh.normals.size()) +
                        " normals for " + std::to_string(n) + " positions");
        if (!mesh.texcoords.empty() && mesh.texcoords.size() != n)
            throw Error(name + ": " + where + " has a texture coordinate count different from its positions");
        if (!mesh.colors.empty() && mesh.colors.size() != n)
            throw Error(name + ": " + where + " has a colour count different from its positions");
        if (mesh.indices.size() % 3 != 0)
            throw Error(name + ": " + where + " has " + std::to_string(mesh.indices.size()) +
                        " indices, not a multiple of 3");
        for (uint32_t index : mesh.indices)
            if (index >= n)
                throw Error(name + ": " + where + ": index " + std::to_string(index) + " out of range for " +
                            std::to_string(n) + " vertices");
        if (mesh.material < -1 || mesh.material >= int(scene.materials.size()))
            throw Error(name + ": " + where + " refers to material " + std::to_string(mesh.material) +
                        " of " + std::to_string(scene.materials.size()));
    }
    for (size_t d = 0; d < scene.draws.size(); ++d)
        if (scene.draws[d].mesh < 0 || scene.draws[d].mesh >= int(scene.meshes.size()))
            throw Error(name + ": draw " + std::to_string(d) + " refers to mesh " +
                        std::to_string(scene.draws[d].mesh) + " of " + std::to_string(scene.meshes.size()));
    if (scene.triangle_count() == 0) throw Error(name + ": the scene has no triangles to draw");
    if (scene.triangle_count() >= CLR_NO_TRIANGLE || scene.vertex_count() >= 0xFFFFFFFFull)
        throw Error(name + ": " + std::to_string(scene.triangle_count()) +
                    " triangles exceed the 32-bit triangle ids of the visibility buffer");
}

Renderer::Renderer(const DeviceInfo& device) {
    create_pipeline(pipeline_, device);
}

// What the scene uses when rendered with these settings (the specialisation's inputs).
static SceneFeatures scene_features(const Scene& scene, const RenderSettings& settings) {
    SceneFeatures f;
    const bool scene_lighting = settings.light == LightMode::Scene;
    for (const Mesh& mesh : scene.meshes) {
        if (mesh.indices.empty()) continue;
        const Material material = mesh.material >= 0 ? scene.materials[size_t(mesh.material)] : Material{};
        f.textures |= material.base_color_texture >= 0 && !mesh.texcoords.empty();
        if (scene_lighting) {
            f.textures |= material.emissive_texture >= 0 && !mesh.emissive_texcoords.empty();
            f.textures |= material.metallic_roughness_texture >= 0 && !mesh.roughness_texcoords.empty();
            f.vertex_colors |= !mesh.colors.empty();
            f.emissive |=
                material.emissive.x > 0.0f || material.emissive.y > 0.0f || material.emissive.z > 0.0f;
            f.unlit |= material.unlit;
            f.blend |= material.alpha_mode == AlphaMode::Blend;
        }
    }
    if (scene_lighting && !scene.lights.empty()) {
        f.light_count = uint32_t(scene.lights.size());
        for (const Light& l : scene.lights) f.directional_lights_only &= l.type == Light::Type::Directional;
    }
    return f;
}

CoveragePath coverage_path_for(CoverageChoice choice, const DeviceInfo& device) {
    const CoveragePath atomic = device.int64_atomics ? CoveragePath::Atomic64 : CoveragePath::Atomic32;
    switch (choice) {
        case CoverageChoice::Atomic:
            return atomic;
        case CoverageChoice::Atomic32:
            return CoveragePath::Atomic32;
        case CoverageChoice::Binned:
            return CoveragePath::Binned;
        case CoverageChoice::Auto:
            break;
    }
    // CPUs: one global atomic per fragment costs ~15x a private compare, and tiles vectorise.
    return (device.type & CL_DEVICE_TYPE_CPU) ? CoveragePath::Binned : atomic;
}

int shading_lanes_for(int shading_width, const DeviceInfo& device) {
    if (shading_width != 0) return shading_width;
    if (!(device.type & CL_DEVICE_TYPE_CPU)) return 1;  // GPUs: one pixel per work-item
    return device.device.getInfo<CL_DEVICE_NATIVE_VECTOR_WIDTH_FLOAT>() >= 16 ? 16 : 8;
}

// What is wrong with rendering at these settings, as one line; before anything is uploaded.
static void validate_settings(const RenderSettings& settings) {
    if (settings.width < 1 || settings.height < 1 || settings.width > CLR_MAX_VIEWPORT ||
        settings.height > CLR_MAX_VIEWPORT)
        throw Error("image size " + std::to_string(settings.width) + "x" + std::to_string(settings.height) +
                    ": width and height must be between 1 and " + std::to_string(CLR_MAX_VIEWPORT));
    const std::string samples_error = samples_problem(settings.samples, settings.width, settings.height);
    if (!samples_error.empty())
        throw Error("samples " + std::to_string(settings.samples) + ": " + samples_error);
    if (settings.shading_width != 0 && settings.shading_width != 1 && settings.shading_width != 8 &&
        settings.shading_width != 16)
        throw Error("shading width " + std::to_string(settings.shading_width) +
                    ": expected auto, 1, 8 or 16");
}

void Renderer::load(const Scene& scene, const RenderSettings& settings) {
    validate_settings(settings);
    validate_scene(scene);
    settings_ = settings;
    const SceneFeatures features = scene_features(scene, settings);
    pipeline_.shading_lanes = shading_lanes_for(settings.shading_width, pipeline_.device);
    program_builds_ = build_kernels(pipeline_, choose_program(features));
    pipeline_.coverage_path = coverage_path_for(settings.coverage, pipeline_.device);

    auto start = Clock::now();
    PackedScene packed = pack_scene(scene, settings, features);
    upload_scene(packed, build_texture_upload(scene, packed.texture_uses), scene.source);
    upload_ms_ = ms_since(start);
    scene_lights_ = std::move(packed.lights);
    blend_draws_ = std::move(packed.blend_draws);
    set_scene_params(packed, features);
}

// Every group's options: shading specialised, or the general shading program when the policy
// prefers a cached general program to compiling the specialisation (the image is the same).
ProgramOptions Renderer::choose_program(const SceneFeatures& features) {
    general_program_ = settings_.general_kernels;
    const std::string lanes = lanes_option(pipeline_.shading_lanes);
    specialised_options_ = program_options(features, settings_) + lanes;
    auto ready = [&](const std::string& shading) {
        return pipeline_.programs_built.count({ProgramGroup::Shading, shading}) ||
               program_is_cached(pipeline_.device, ProgramGroup::Shading, shading);
    };
    if (general_program_ || policy_ != ProgramPolicy::PreferCached || ready(specialised_options_))
        return group_options(specialised_options_);
    const std::string general_options = general_program_options() + lanes;
    if (!ready(general_options)) return group_options(specialised_options_);
    general_program_ = true;
    return group_options(general_options);
}

bool Renderer::use_ready_specialisation() {
    if (!general_program_ || settings_.general_kernels) return false;
    const std::pair<ProgramGroup, std::string> key{ProgramGroup::Shading, specialised_options_};
    if (!pipeline_.programs_built.count(key) &&
        !program_is_cached(pipeline_.device, ProgramGroup::Shading, specialised_options_))
        return false;
    std::vector<ProgramBuild> builds = build_kernels(pipeline_, group_options(specialised_options_));
    for (const ProgramBuild& b : builds)
        if (b.source != ProgramSource::Kept) program_builds_.push_back(b);
    general_program_ = false;
    return true;
}

bool Renderer::general_program_cached(const RenderSettings& settings) {
    const std::string options =
        general_program_options() + lanes_option(shading_lanes_for(settings.shading_width, pipeline_.device));
    return pipeline_.programs_built.count({ProgramGroup::Shading, options}) ||
           program_is_cached(pipeline_.device, ProgramGroup::Shading, options);
}

double Renderer::compile_ms() const {
    double ms = 0.0;
    for (const ProgramBuild& b : program_builds_) ms += b.ms;
    return ms;
}

bool Renderer::program_from_cache() const {
    for (const ProgramBuild& b : program_builds_)
        if (b.source == ProgramSource::Compiled) return false;
    return true;
}

void Renderer::upload_scene(const PackedScene& packed, const TextureUpload& textures,
                            const std::string& source) {
    Pipeline& p = pipeline_;
    auto upload = [&](cl::Buffer& buffer, const auto& data, const char* what) {
        using T = typename std::decay_t<decltype(data)>::value_type;
        if (!data.empty())
            buffer = make_buffer(p, CL_MEM_READ_ONLY, data.size() * sizeof(T), what, data.data());
        else
            buffer = make_buffer(p, CL_MEM_READ_ONLY, 16, what);
    };
    try {
        upload(p.positions, packed.positions, "vertex positions");
        upload(p.normals, packed.normals, "vertex normals");
        upload(p.colors, packed.colors, "vertex colours");
        upload(p.texcoords, packed.texcoords, "texture coordinates");
        upload(p.indices, packed.indices, "indices");
        upload(p.draws, packed.draws, "draws");
        upload(p.materials, packed.materials, "materials");
        upload(p.textures, textures.records, "texture descriptors");
        upload(p.texels, textures.texels, "texels");
        texel_bytes_ = textures.texels.size() * sizeof(uint16_t);
        allocate_frame_buffers(p, packed.vertex_total, packed.triangle_total, settings_.width,
                               settings_.height, uint32_t(std::max<size_t>(packed.lights.size(), 1)),
                               settings_.shading != ShadingMode::Phong || general_program_,
                               samples_per_axis(settings_.samples));
        p.queue.finish();
    } catch (const cl::Error& e) {
        throw Error(source + ": upload: " + describe_cl_error(e, p.device));
    }
}

// The per-scene part of the frame parameters; render() fills in the view.
void Renderer::set_scene_params(const PackedScene& packed, const SceneFeatures& features) {
    const RenderSettings& settings = settings_;
    const int k = samples_per_axis(settings.samples);  // the pipeline renders a k-times-larger viewport
    FrameParams& f = pipeline_.params;
    f = FrameParams{};
    f.width = settings.width * k;
    f.height = settings.height * k;
    f.ambient = settings.ambient;
    store3(f.background, glm::vec3(background_linear()));
    f.triangle_count = packed.triangle_total;
    f.vertex_count = packed.vertex_total;
    f.draw_count = uint32_t(packed.draws.size());
    f.shading_mode = shading_code(settings.shading);
    f.specular = settings.specular ? 1u : 0u;
    filter_codes(settings, &f.filter_min, &f.filter_mag);
    f.scene_lighting = settings.light == LightMode::Scene ? 1u : 0u;
    f.vertex_colors = features.vertex_colors ? 1u : 0u;
}

void Renderer::upload_blend_list(const View& view) {
    Pipeline& p = pipeline_;
    p.params.blend_count = 0;
    if (blend_draws_.empty()) return;
    // Back to front: farthest draw centre first; triangles in index order within a draw.
    std::vector<BlendDraw> order = blend_draws_;
    std::stable_sort(order.begin(), order.end(), [&](const BlendDraw& a, const BlendDraw& b) {
        return glm::distance(a.centre, view.eye) > glm::distance(b.centre, view.eye);
    });
    frame_blend_list_.clear();
    for (const BlendDraw& d : order)
        for (uint32_t t = 0; t < d.triangle_count; ++t) frame_blend_list_.push_back(d.first_triangle + t);
    if (frame_blend_list_.size() > p.blend_capacity) {
        p.blend_list = make_buffer(p, CL_MEM_READ_ONLY, frame_blend_list_.size() * 4, "blend list");
        p.blend_capacity = uint32_t(frame_blend_list_.size());
    }
    p.params.blend_count = uint32_t(frame_blend_list_.size());
    p.queue.enqueueWriteBuffer(p.blend_list, CL_FALSE, 0, frame_blend_list_.size() * 4,
                               frame_blend_list_.data());
}

void Renderer::upload_lights(const View& view) {
    Pipeline& p = pipeline_;
    // A member, not a local: the non-blocking write reads it until the command completes.
    std::vector<LightRecord>& lights = frame_lights_;
    lights = scene_lights_;
    if (lights.empty()) {
        // The headlight: a white directional light from the camera (CONVENTIONS.md).
        LightRecord h{};
        h.type = CLR_LIGHT_DIRECTIONAL;
        store3(h.direction, -view.forward);
        store3(h.radiance, glm::vec3(1.0f));
        store3(h.attenuation, glm::vec3(1.0f, 0.0f, 0.0f));
        lights.push_back(h);
    }
    p.params.light_count = uint32_t(lights.size());
    p.queue.enqueueWriteBuffer(p.lights, CL_FALSE, 0, lights.size() * sizeof(LightRecord), lights.data());
}

FrameTimes Renderer::render(const View& view) {
    Pipeline& p = pipeline_;
    FrameTimes times;
    try {
        auto start = Clock::now();
        copy_matrix(view.proj * view.view, p.params.view_proj);
        store3(p.params.eye, view.eye);
        p.params.orthographic = view.orthographic ? 1u : 0u;
        store3(p.params.view_dir, -view.forward);
        upload_lights(view);
        upload_blend_list(view);
        write_frame_params(p);
        std::vector<std::pair<const char*, std::vector<cl::Event>>> stages;
        // Once, unless the binned path's bins outgrew their buffer: then they have grown and the
        // frame runs again (a host check after the frame, never a wait inside it).
        do {
            stages.clear();
            p.launched_kernels.clear();
            stages.emplace_back("vertex_transform", enqueue_vertex_transform(p));
            // Setup: edges and depth planes, then the barycentric planes shading reads.
            std::vector<cl::Event> setup = enqueue_setup_triangles(p),
                                   attributes = enqueue_setup_attributes(p);
            setup.insert(setup.end(), attributes.begin(), attributes.end());
            stages.emplace_back("setup_triangles", setup);
            stages.emplace_back("rasterize", enqueue_coverage(p));
            // Without blending, shading writes 8-bit sRGB directly; the linear colour is shaded again
            // only if someone reads it (read_color_linear).
            linear_color_current_ = p.params.blend_count > 0 || p.samples_per_axis > 1;
            resolved_current_ = false;
            if (p.samples_per_axis > 1) {
                // Supersampled: linear samples (blended), then the box filter fused with the encode.
                stages.emplace_back("shade_pixels", enqueue_shade_pixels(p));
                stages.emplace_back("resolve_samples", enqueue_resolve_samples_srgb8(p));
            } else if (linear_color_current_) {
                stages.emplace_back("shade_pixels", enqueue_shade_pixels(p));
                stages.emplace_back("encode_srgb8", enqueue_encode_srgb8(p));
            } else {
                stages.emplace_back("shade_pixels", enqueue_shade_pixels_srgb8(p));
            }
            p.queue.finish();
        } while (!binned_coverage_complete(p));
        times.frame_ms = ms_since(start);
        for (auto& [name, events] : stages) {
            StageTime stage{name, 0.0, {}};
            for (const cl::Event& e : events) {
                const std::string kernel = command_name(p, e);
                const double ms = event_ms(e);
                auto same = std::find_if(stage.kernels.begin(), stage.kernels.end(),
                                         [&](const KernelTime& k) { return k.kernel == kernel; });
                if (same != stage.kernels.end())
                    same->ms += ms;
                else
                    stage.kernels.push_back({kernel, ms});
                stage.ms += ms;
            }
            times.stages.push_back(std::move(stage));
        }
    } catch (const cl::Error& e) {
        throw Error("render: " + describe_cl_error(e, p.device));
    }
    return times;
}

// Runs `enqueue`, turning an OpenCL failure into one line: "<what>: <call> on <device>: CL_...".
template <typename Enqueue>
static void with_device_errors(const Pipeline& p, const char* what, Enqueue&& enqueue) {
    try {
        enqueue();
    } catch (const cl::Error& e) {
        throw Error(std::string(what) + ": " + describe_cl_error(e, p.device));
    }
}

template <typename T>
static std::vector<T> read_buffer(Pipeline& p, const cl::Buffer& buffer, size_t count) {
    std::vector<T> out(count);
    with_device_errors(p, "readback",
                       [&] { p.queue.enqueueReadBuffer(buffer, CL_TRUE, 0, count * sizeof(T), out.data()); });
    return out;
}

std::vector<uint8_t> Renderer::read_rgba8() {
    return read_buffer<uint8_t>(pipeline_, pipeline_.rgba8, pipeline_.output_pixel_count() * 4);
}

std::vector<float> Renderer::read_color_linear() {
    if (pipeline_.samples_per_axis > 1) {
        // The samples' linear colour is current after every frame; the filter runs on demand.
        if (!resolved_current_) {
            with_device_errors(pipeline_, "render", [&] { enqueue_resolve_samples(pipeline_); });
            resolved_current_ = true;
        }
        std::vector<float> window =
            read_buffer<float>(pipeline_, pipeline_.resolved, pipeline_.output_pixel_count() * 4);
        return flip_rows(window, settings_.width, settings_.height, 4);
    }
    if (!linear_color_current_) {
        // The same kernels on the same visibility buffer: the colours the 8-bit frame encoded.
        with_device_errors(pipeline_, "render", [&] { enqueue_shade_pixels(pipeline_); });
        linear_color_current_ = true;
    }
    std::vector<float> window = read_buffer<float>(pipeline_, pipeline_.color, pipeline_.pixel_count() * 4);
    return flip_rows(window, pipeline_.params.width, pipeline_.params.height, 4);
}

std::vector<uint64_t> Renderer::read_visibility() {
    return read_buffer<uint64_t>(pipeline_, pipeline_.visibility, pipeline_.pixel_count());
}

std::vector<uint32_t> Renderer::read_coverage_counts() {
    with_device_errors(pipeline_, "coverage count", [&] { enqueue_coverage_count(pipeline_); });
    return read_buffer<uint32_t>(pipeline_, pipeline_.coverage, pipeline_.pixel_count());
}

std::vector<TriSetup> Renderer::read_tri_setup() {
    return read_buffer<TriSetup>(pipeline_, pipeline_.tri_setup, pipeline_.params.triangle_count);
}

std::vector<float> Renderer::read_clip_positions() {
    return read_buffer<float>(pipeline_, pipeline_.clip_pos, size_t(pipeline_.params.vertex_count) * 4);
}

std::vector<float> Renderer::read_world_positions() {
    return read_buffer<float>(pipeline_, pipeline_.world_pos, size_t(pipeline_.params.vertex_count) * 3);
}

std::vector<float> Renderer::read_world_normals() {
    return read_buffer<float>(pipeline_, pipeline_.world_nrm, size_t(pipeline_.params.vertex_count) * 3);
}

}  // namespace clr
