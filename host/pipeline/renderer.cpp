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
#include "pipeline/specialization.h"
#include "scene/textures.h"

namespace clr {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

void copy_matrix(const glm::mat4& m, float* out) {
    std::memcpy(out, &m[0][0], 16 * sizeof(float));
}

void store3(float* out, glm::vec3 v) {
    out[0] = v.x;
    out[1] = v.y;
    out[2] = v.z;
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

float specular_from_roughness(float roughness) {
    return 0.04f * (1.0f - std::clamp(roughness, 0.0f, 1.0f));
}

float shininess_from_roughness(float roughness) {
    double r = std::clamp(double(roughness), 0.0, 1.0);
    return float(std::clamp(2.0 / std::max(r * r * r * r, 1e-8) - 2.0, 1.0, 10000.0));
}

int samples_per_axis(int samples, bool allow_64) {
    switch (samples) {
        case 1:
            return 1;
        case 4:
            return 2;
        case 16:
            return 4;
        case 64:
            return allow_64 ? 8 : 0;
        default:
            return 0;
    }
}

std::string samples_problem(int samples, int width, int height, bool allow_64) {
    const int k = samples_per_axis(samples, allow_64);
    if (k == 0) return allow_64 ? "expected 1, 4, 16 or 64" : "expected 1, 4 or 16";
    if (long(width) * k > CLR_MAX_VIEWPORT || long(height) * k > CLR_MAX_VIEWPORT)
        return "the sample grid of " + std::to_string(long(width) * k) + "x" +
               std::to_string(long(height) * k) + " for " + std::to_string(width) + "x" +
               std::to_string(height) + " exceeds the " + std::to_string(CLR_MAX_VIEWPORT) +
               "-pixel viewport limit";
    return "";
}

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

void Renderer::load(const Scene& scene, const RenderSettings& settings) {
    if (settings.width < 1 || settings.height < 1 || settings.width > CLR_MAX_VIEWPORT ||
        settings.height > CLR_MAX_VIEWPORT)
        throw Error("image size " + std::to_string(settings.width) + "x" + std::to_string(settings.height) +
                    ": width and height must be between 1 and " + std::to_string(CLR_MAX_VIEWPORT));
    const std::string samples_error = samples_problem(settings.samples, settings.width, settings.height);
    if (!samples_error.empty())
        throw Error("samples " + std::to_string(settings.samples) + ": " + samples_error);
    const int k = samples_per_axis(settings.samples);  // the pipeline renders a k-times-larger viewport
    validate_scene(scene);
    settings_ = settings;
    Pipeline& p = pipeline_;
    const bool scene_lighting = settings.light == LightMode::Scene;
    const SceneFeatures features = scene_features(scene, settings);

    if (settings.shading_width != 0 && settings.shading_width != 1 && settings.shading_width != 8 &&
        settings.shading_width != 16)
        throw Error("shading width " + std::to_string(settings.shading_width) +
                    ": expected auto, 1, 8 or 16");
    p.shading_lanes = shading_lanes_for(settings.shading_width, p.device);

    // Specialise the program for what this scene needs (and the shading kernels' vector width).
    std::string options = program_options(features, settings);
    if (p.shading_lanes == 16) options += " -DCLR_SHADE_LANES=16";
    compile_ms_ = build_kernels(p, options, &program_from_cache_);
    p.coverage_path = coverage_path_for(settings.coverage, p.device);

    auto start = Clock::now();
    // Textures: one record per (texture, colour space) a drawn slot samples.
    std::vector<std::pair<int, bool>> texture_uses;
    auto texture_record = [&](int texture, bool srgb) -> int {
        for (size_t i = 0; i < texture_uses.size(); ++i)
            if (texture_uses[i] == std::make_pair(texture, srgb)) return int(i);
        texture_uses.emplace_back(texture, srgb);
        return int(texture_uses.size() - 1);
    };

    // Mesh data, laid end to end; draws refer to it by offsets.
    std::vector<float> positions, normals, colors, texcoords;
    std::vector<uint32_t> indices;
    std::vector<uint32_t> mesh_vertex_offset(scene.meshes.size()), mesh_index_offset(scene.meshes.size());
    std::vector<uint32_t> mesh_material(scene.meshes.size());
    std::vector<MaterialRecord> materials;
    std::vector<std::pair<std::pair<int, int>, uint32_t>>
        material_variants;  // (material, slot mask) -> record
    for (size_t m = 0; m < scene.meshes.size(); ++m) {
        const Mesh& mesh = scene.meshes[m];
        mesh_vertex_offset[m] = uint32_t(positions.size() / 3);
        mesh_index_offset[m] = uint32_t(indices.size());
        const std::vector<glm::vec2>* uv[3] = {scene_lighting || mesh.untransformed_texcoords.empty()
                                                   ? &mesh.texcoords
                                                   : &mesh.untransformed_texcoords,
                                               &mesh.emissive_texcoords, &mesh.roughness_texcoords};
        for (size_t v = 0; v < mesh.positions.size(); ++v) {
            positions.insert(positions.end(),
                             {mesh.positions[v].x, mesh.positions[v].y, mesh.positions[v].z});
            normals.insert(normals.end(), {mesh.normals[v].x, mesh.normals[v].y, mesh.normals[v].z});
            if (features.vertex_colors) {
                glm::vec4 c = mesh.colors.empty() ? glm::vec4(1.0f) : mesh.colors[v];
                colors.insert(colors.end(), {c.r, c.g, c.b, c.a});
            }
            if (features.textures)
                for (int slot = 0; slot < 3; ++slot) {
                    glm::vec2 t = uv[slot]->empty() ? glm::vec2(0.0f) : (*uv[slot])[v];
                    texcoords.insert(texcoords.end(), {t.x, t.y});
                }
        }
        indices.insert(indices.end(), mesh.indices.begin(), mesh.indices.end());

        // The material record for this mesh: its material with only the slots it has UVs for
        // (the glTF default material for primitives without one).
        const Material material = mesh.material >= 0 ? scene.materials[size_t(mesh.material)] : Material{};
        int slot_texture[3] = {material.base_color_texture, scene_lighting ? material.emissive_texture : -1,
                               scene_lighting ? material.metallic_roughness_texture : -1};
        int mask = 0;
        for (int slot = 0; slot < 3; ++slot)
            if (slot_texture[slot] >= 0 && !uv[slot]->empty() && features.textures) mask |= 1 << slot;
        auto key = std::make_pair(mesh.material, mask);
        auto found = std::find_if(material_variants.begin(), material_variants.end(),
                                  [&](const auto& entry) { return entry.first == key; });
        if (found != material_variants.end()) {
            mesh_material[m] = found->second;
            continue;
        }
        MaterialRecord r{};
        std::memcpy(r.base_color, &material.base_color[0], sizeof r.base_color);
        store3(r.emissive, material.emissive);
        r.specular = specular_from_roughness(material.roughness);
        r.shininess = shininess_from_roughness(material.roughness);
        r.roughness = material.roughness;
        r.alpha_cutoff = material.alpha_cutoff;
        r.alpha_mode = material.alpha_mode == AlphaMode::Mask    ? CLR_ALPHA_MASK
                       : material.alpha_mode == AlphaMode::Blend ? CLR_ALPHA_BLEND
                                                                 : CLR_ALPHA_OPAQUE;
        r.flags = (material.double_sided ? CLR_MATERIAL_DOUBLE_SIDED : 0u) |
                  (material.unlit ? CLR_MATERIAL_UNLIT : 0u);
        TextureSlot* slots[3] = {&r.base_color_texture, &r.emissive_texture, &r.metallic_roughness_texture};
        for (int slot = 0; slot < 3; ++slot) {
            slots[slot]->texture = (mask >> slot & 1) ? texture_record(slot_texture[slot], slot != 2) : -1;
            slots[slot]->channel = uint32_t(slot);
        }
        mesh_material[m] = uint32_t(materials.size());
        material_variants.push_back({key, mesh_material[m]});
        materials.push_back(r);
    }
    TextureUpload textures = build_texture_upload(scene, texture_uses);

    std::vector<DrawRecord> draws;
    blend_draws_.clear();
    uint32_t vertex_total = 0, triangle_total = 0;
    for (const Draw& d : scene.draws) {
        const Mesh& mesh = scene.meshes[size_t(d.mesh)];
        if (mesh.indices.empty()) continue;
        DrawRecord r{};
        copy_matrix(d.world, r.world);
        glm::mat3 linear(d.world);
        glm::mat3 normal_matrix = glm::transpose(glm::inverse(linear));
        for (int c = 0; c < 3; ++c) store3(&r.normal_matrix[4 * c], normal_matrix[c]);
        r.src_vertex_offset = mesh_vertex_offset[size_t(d.mesh)];
        r.dst_vertex_offset = vertex_total;
        r.vertex_count = uint32_t(mesh.positions.size());
        r.src_index_offset = mesh_index_offset[size_t(d.mesh)];
        r.dst_triangle_offset = triangle_total;
        r.triangle_count = uint32_t(mesh.indices.size() / 3);
        r.material = mesh_material[size_t(d.mesh)];
        r.flags = glm::determinant(linear) < 0.0f ? CLR_DRAW_MIRRORED : 0u;
        if (features.blend && materials[r.material].alpha_mode == CLR_ALPHA_BLEND) {
            glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
            for (const glm::vec3& v : mesh.positions) {
                lo = glm::min(lo, v);
                hi = glm::max(hi, v);
            }
            blend_draws_.push_back(
                {triangle_total, r.triangle_count, glm::vec3(d.world * glm::vec4((lo + hi) * 0.5f, 1.0f))});
        }
        vertex_total += r.vertex_count;
        triangle_total += r.triangle_count;
        draws.push_back(r);
    }

    scene_lights_.clear();
    if (scene_lighting) {
        for (const Light& l : scene.lights) {
            LightRecord r{};
            r.type = l.type == Light::Type::Directional ? CLR_LIGHT_DIRECTIONAL
                     : l.type == Light::Type::Point     ? CLR_LIGHT_POINT
                                                        : CLR_LIGHT_SPOT;
            store3(r.position, l.position);
            // Directional lights store the direction towards the light; spots their axis.
            store3(r.direction, l.type == Light::Type::Directional ? -glm::normalize(l.direction)
                                                                   : glm::normalize(l.direction));
            r.range = l.range;
            store3(r.radiance, l.color * l.intensity);
            r.cos_inner = std::cos(l.inner_cone);
            r.cos_outer = std::cos(l.outer_cone);
            store3(r.attenuation,
                   l.type == Light::Type::Directional ? glm::vec3(1.0f, 0.0f, 0.0f) : settings.attenuation);
            scene_lights_.push_back(r);
        }
    }

    auto upload = [&](cl::Buffer& buffer, const auto& data, const char* what) {
        using T = typename std::decay_t<decltype(data)>::value_type;
        if (!data.empty())
            buffer = make_buffer(p, CL_MEM_READ_ONLY, data.size() * sizeof(T), what, data.data());
        else
            buffer = make_buffer(p, CL_MEM_READ_ONLY, 16, what);
    };
    try {
        upload(p.positions, positions, "vertex positions");
        upload(p.normals, normals, "vertex normals");
        upload(p.colors, colors, "vertex colours");
        upload(p.texcoords, texcoords, "texture coordinates");
        upload(p.indices, indices, "indices");
        upload(p.draws, draws, "draws");
        upload(p.materials, materials, "materials");
        upload(p.textures, textures.records, "texture descriptors");
        upload(p.texels, textures.texels, "texels");
        allocate_frame_buffers(p, vertex_total, triangle_total, settings.width, settings.height,
                               uint32_t(std::max<size_t>(scene_lights_.size(), 1)),
                               settings.shading != ShadingMode::Phong || settings.general_kernels, k);
        p.queue.finish();
    } catch (const cl::Error& e) {
        throw Error(scene.source + ": upload: " + describe_cl_error(e, p.device));
    }
    upload_ms_ = ms_since(start);

    FrameParams& f = p.params;
    f = FrameParams{};
    f.width = settings.width * k;
    f.height = settings.height * k;
    f.ambient = settings.ambient;
    float bg = background_linear();
    store3(f.background, glm::vec3(bg));
    f.triangle_count = triangle_total;
    f.vertex_count = vertex_total;
    f.draw_count = uint32_t(draws.size());
    f.shading_mode = settings.shading == ShadingMode::Flat      ? CLR_SHADING_FLAT
                     : settings.shading == ShadingMode::Gouraud ? CLR_SHADING_GOURAUD
                                                                : CLR_SHADING_PHONG;
    f.specular = settings.specular ? 1u : 0u;
    filter_codes(settings, &f.filter_min, &f.filter_mag);
    f.scene_lighting = scene_lighting ? 1u : 0u;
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
        for (auto& [name, events] : stages) times.stages.push_back({name, events_span_ms(events)});
    } catch (const cl::Error& e) {
        throw Error("render: " + describe_cl_error(e, p.device));
    }
    return times;
}

template <typename T>
static std::vector<T> read_buffer(Pipeline& p, const cl::Buffer& buffer, size_t count, double* ms) {
    auto start = Clock::now();
    std::vector<T> out(count);
    try {
        p.queue.enqueueReadBuffer(buffer, CL_TRUE, 0, count * sizeof(T), out.data());
    } catch (const cl::Error& e) {
        throw Error("readback: " + describe_cl_error(e, p.device));
    }
    *ms = ms_since(start);
    return out;
}

std::vector<uint8_t> Renderer::read_rgba8() {
    return read_buffer<uint8_t>(pipeline_, pipeline_.rgba8, pipeline_.output_pixel_count() * 4,
                                &readback_ms_);
}

std::vector<float> Renderer::read_color_linear() {
    if (pipeline_.samples_per_axis > 1) {
        // The samples' linear colour is current after every frame; the filter runs on demand.
        if (!resolved_current_) {
            try {
                enqueue_resolve_samples(pipeline_);
            } catch (const cl::Error& e) {
                throw Error("render: " + describe_cl_error(e, pipeline_.device));
            }
            resolved_current_ = true;
        }
        std::vector<float> window = read_buffer<float>(pipeline_, pipeline_.resolved,
                                                       pipeline_.output_pixel_count() * 4, &readback_ms_);
        return flip_rows(window, settings_.width, settings_.height, 4);
    }
    if (!linear_color_current_) {
        // The same kernels on the same visibility buffer: the colours the 8-bit frame encoded.
        try {
            enqueue_shade_pixels(pipeline_);
        } catch (const cl::Error& e) {
            throw Error("render: " + describe_cl_error(e, pipeline_.device));
        }
        linear_color_current_ = true;
    }
    std::vector<float> window =
        read_buffer<float>(pipeline_, pipeline_.color, pipeline_.pixel_count() * 4, &readback_ms_);
    return flip_rows(window, pipeline_.params.width, pipeline_.params.height, 4);
}

std::vector<uint64_t> Renderer::read_visibility() {
    return read_buffer<uint64_t>(pipeline_, pipeline_.visibility, pipeline_.pixel_count(), &readback_ms_);
}

std::vector<uint32_t> Renderer::read_coverage_counts() {
    try {
        enqueue_coverage_count(pipeline_);
    } catch (const cl::Error& e) {
        throw Error("coverage count: " + describe_cl_error(e, pipeline_.device));
    }
    return read_buffer<uint32_t>(pipeline_, pipeline_.coverage, pipeline_.pixel_count(), &readback_ms_);
}

std::vector<TriSetup> Renderer::read_tri_setup() {
    return read_buffer<TriSetup>(pipeline_, pipeline_.tri_setup, pipeline_.params.triangle_count,
                                 &readback_ms_);
}

std::vector<float> Renderer::read_clip_positions() {
    return read_buffer<float>(pipeline_, pipeline_.clip_pos, size_t(pipeline_.params.vertex_count) * 4,
                              &readback_ms_);
}

std::vector<float> Renderer::read_world_positions() {
    return read_buffer<float>(pipeline_, pipeline_.world_pos, size_t(pipeline_.params.vertex_count) * 3,
                              &readback_ms_);
}

std::vector<float> Renderer::read_world_normals() {
    return read_buffer<float>(pipeline_, pipeline_.world_nrm, size_t(pipeline_.params.vertex_count) * 3,
                              &readback_ms_);
}

}  // namespace clr
