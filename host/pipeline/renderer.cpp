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
#include "scene/posed_geometry.h"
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
        if (!mesh.tangents.empty() && mesh.tangents.size() != n)
            throw Error(name + ": " + where + " has a tangent count different from its positions");
        for (const std::vector<glm::vec2>* uv : {&mesh.emissive_texcoords, &mesh.roughness_texcoords,
                                                 &mesh.normal_texcoords, &mesh.occlusion_texcoords})
            if (!uv->empty() && uv->size() != n)
                throw Error(name + ": " + where +
                            " has a texture coordinate count different from its positions");
        const size_t per_primitive = mesh.topology == Topology::Triangles ? 3
                                     : mesh.topology == Topology::Lines   ? 2
                                                                          : 1;
        if (mesh.indices.size() % per_primitive != 0)
            throw Error(name + ": " + where + " has " + std::to_string(mesh.indices.size()) +
                        " indices, not a multiple of " + std::to_string(per_primitive));
        for (uint32_t index : mesh.indices)
            if (index >= n)
                throw Error(name + ": " + where + ": index " + std::to_string(index) + " out of range for " +
                            std::to_string(n) + " vertices");
        for (int set = 0; set < 2; ++set) {
            const std::string joints = "JOINTS_" + std::to_string(set),
                              weights = "WEIGHTS_" + std::to_string(set);
            if (!mesh.joints[set].empty() && mesh.joints[set].size() != n)
                throw Error(name + ": " + where + " has a " + joints + " count different from its positions");
            if (mesh.weights[set].size() != mesh.joints[set].size())
                throw Error(name + ": " + where + " has " + joints + " and " + weights +
                            " of different counts");
        }
        if (!mesh.joints[1].empty() && mesh.joints[0].empty())
            throw Error(name + ": " + where + " has JOINTS_1 without JOINTS_0");
        for (size_t t = 0; t < mesh.morph_targets.size(); ++t) {
            const MorphTarget& target = mesh.morph_targets[t];
            if ((!target.positions.empty() && target.positions.size() != n) ||
                (!target.normals.empty() && target.normals.size() != n) ||
                (!target.tangents.empty() && target.tangents.size() != n))
                throw Error(name + ": " + where + ": morph target " + std::to_string(t) +
                            " has a displacement count different from its positions");
        }
        if (!mesh.default_weights.empty() && mesh.default_weights.size() != mesh.morph_targets.size())
            throw Error(name + ": " + where + " has " + std::to_string(mesh.default_weights.size()) +
                        " default morph weights for " + std::to_string(mesh.morph_targets.size()) +
                        " targets");
        if (mesh.material < -1 || mesh.material >= int(scene.materials.size()))
            throw Error(name + ": " + where + " refers to material " + std::to_string(mesh.material) +
                        " of " + std::to_string(scene.materials.size()));
    }
    for (size_t d = 0; d < scene.draws.size(); ++d) {
        if (scene.draws[d].mesh < 0 || scene.draws[d].mesh >= int(scene.meshes.size()))
            throw Error(name + ": draw " + std::to_string(d) + " refers to mesh " +
                        std::to_string(scene.draws[d].mesh) + " of " + std::to_string(scene.meshes.size()));
        const size_t weights = scene.draws[d].morph_weights.size(),
                     targets = scene.meshes[size_t(scene.draws[d].mesh)].morph_targets.size();
        if (weights != 0 && weights != targets)
            throw Error(name + ": draw " + std::to_string(d) + " has " + std::to_string(weights) +
                        " morph weights for " + std::to_string(targets) + " morph targets");
    }
    if (scene.primitive_count() == 0)
        throw Error(name + ": the scene has no triangles, lines or points to draw");
    if (scene.primitive_count() >= CLR_NO_TRIANGLE || scene.vertex_count() >= 0xFFFFFFFFull)
        throw Error(name + ": " + std::to_string(scene.primitive_count()) +
                    " primitives exceed the 32-bit primitive ids of the visibility buffer");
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
            f.textures |= material.occlusion_texture >= 0 && !mesh.occlusion_texcoords.empty();
            f.normal_maps |= has_normal_map(mesh, material);
        }
    }
    f.textures |= f.normal_maps;
    for (const Draw& d : scene.draws) {
        const Mesh& mesh = scene.meshes[size_t(d.mesh)];
        if (mesh.indices.empty()) continue;
        f.skinning |= draw_is_skinned(mesh, d);
        f.morphing |= !mesh.morph_targets.empty();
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

int setup_lanes_for(int setup_width, const DeviceInfo& device) {
    if (setup_width != 0) return setup_width;
    if (!(device.type & CL_DEVICE_TYPE_CPU)) return 1;  // GPUs: one vertex or triangle per work-item
    // CPU devices: the vector kernels, tested bit for bit against the scalar ones on PoCL and
    // Oclgrind.
    return device.device.getInfo<CL_DEVICE_NATIVE_VECTOR_WIDTH_FLOAT>() >= 16 ? 16 : 8;
}

// The vertex and setup groups' kernels are built for the setup width (8 unless CLR_SETUP_LANES
// says 16).
static ProgramOptions with_setup_lanes(ProgramOptions options, int setup_lanes) {
    if (setup_lanes == 16) {
        options[ProgramGroup::Vertex] += " -DCLR_SETUP_LANES=16";
        options[ProgramGroup::Setup] += " -DCLR_SETUP_LANES=16";
    }
    return options;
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
    if (settings.setup_width != 0 && settings.setup_width != 1 && settings.setup_width != 8 &&
        settings.setup_width != 16)
        throw Error("setup width " + std::to_string(settings.setup_width) + ": expected auto, 1, 8 or 16");
}

void Renderer::load(const Scene& scene, const RenderSettings& settings) {
    validate_settings(settings);
    validate_scene(scene);
    settings_ = settings;
    const SceneFeatures features = scene_features(scene, settings);
    pipeline_.shading_lanes = shading_lanes_for(settings.shading_width, pipeline_.device);
    pipeline_.setup_lanes = setup_lanes_for(settings.setup_width, pipeline_.device);
    program_builds_ =
        build_kernels(pipeline_, with_setup_lanes(choose_program(features), pipeline_.setup_lanes));
    pipeline_.coverage_path = coverage_path_for(settings.coverage, pipeline_.device);

    auto start = Clock::now();
    PackedScene packed = pack_scene(scene, settings, features);
    const TextureUpload textures = build_texture_upload(scene, packed.texture_uses);
    assign_sample_groups(packed.materials, textures.records);
    upload_scene(packed, textures, scene.source);
    upload_ms_ = ms_since(start);
    // The buffers may be new: no frame's colour in them to read or encode until one renders.
    linear_color_current_ = linear_rect_current_ = resolved_current_ = false;
    rgba8_current_ = true;
    scene_lights_ = std::move(packed.lights);
    blend_draws_ = std::move(packed.blend_draws);
    set_scene_params(packed, features);
    features_ = features;
    const float inf = std::numeric_limits<float>::infinity();
    mesh_boxes_.assign(scene.meshes.size(), {glm::vec3(inf), glm::vec3(-inf)});
    for (size_t m = 0; m < scene.meshes.size(); ++m)
        for (const glm::vec3& v : scene.meshes[m].positions) {
            mesh_boxes_[m].first = glm::min(mesh_boxes_[m].first, v);
            mesh_boxes_[m].second = glm::max(mesh_boxes_[m].second, v);
        }
    draw_records_ = std::move(packed.draws);
    joint_matrices_ = std::move(packed.joint_matrices);
    morph_weights_ = std::move(packed.morph_weights);
    find_geometry_bounds(scene);
}

// Only what a pose changes is packed and checked again (pack_pose): the draw records kept from
// the load get the new transforms and mirroring, with the joint matrices, morph weights, lights
// and BLEND centres; meshes, materials and streams stay as validated and uploaded.
void Renderer::set_pose(const Scene& scene) {
    const auto start = Clock::now();
    if (scene.meshes.size() != mesh_boxes_.size())
        throw Error(scene.source + ": posed scene has " + std::to_string(scene.meshes.size()) +
                    " meshes where the loaded one has " + std::to_string(mesh_boxes_.size()));
    pack_pose(scene, settings_, mesh_boxes_,
              {draw_records_, joint_matrices_, morph_weights_, scene_lights_, blend_draws_});
    Pipeline& p = pipeline_;
    with_device_errors(p, "pose upload", [&] {
        // Blocking: the host vectors are rewritten by the next update.
        p.queue.enqueueWriteBuffer(p.draws, CL_TRUE, 0, draw_records_.size() * sizeof(DrawRecord),
                                   draw_records_.data());
        if (!joint_matrices_.empty())
            p.queue.enqueueWriteBuffer(p.joint_matrices, CL_TRUE, 0, joint_matrices_.size() * sizeof(float),
                                       joint_matrices_.data());
        if (!morph_weights_.empty())
            p.queue.enqueueWriteBuffer(p.morph_weights, CL_TRUE, 0, morph_weights_.size() * sizeof(float),
                                       morph_weights_.data());
    });
    linear_color_current_ = linear_rect_current_ = resolved_current_ = false;
    find_geometry_bounds(scene);
    pose_ms_ = ms_since(start);
}

void Renderer::find_geometry_bounds(const Scene& scene) {
    // Only where vertex_transform places every vertex by its draw's matrix (no skin, no morph
    // target) and every primitive is a triangle (points and lines reach beyond their vertices).
    geometry_bounds_known_ = true;
    glm::vec3 lo(std::numeric_limits<float>::infinity()), hi(-std::numeric_limits<float>::infinity());
    for (const Draw& draw : scene.draws) {
        const Mesh& mesh = scene.meshes[size_t(draw.mesh)];
        if (mesh.indices.empty()) continue;
        if (!draw.joint_matrices.empty() || !mesh.morph_targets.empty() ||
            mesh.topology != Topology::Triangles) {
            geometry_bounds_known_ = false;
            return;
        }
        const auto& [mesh_lo, mesh_hi] = mesh_boxes_[size_t(draw.mesh)];
        for (int corner = 0; corner < 8; ++corner) {
            glm::vec3 c((corner & 1) ? mesh_hi.x : mesh_lo.x, (corner & 2) ? mesh_hi.y : mesh_lo.y,
                        (corner & 4) ? mesh_hi.z : mesh_lo.z);
            glm::vec3 w = glm::vec3(draw.world * glm::vec4(c, 1.0f));
            lo = glm::min(lo, w);
            hi = glm::max(hi, w);
        }
    }
    geometry_lo_ = lo;
    geometry_hi_ = hi;
    geometry_bounds_known_ = std::isfinite(lo.x) && std::isfinite(lo.y) && std::isfinite(lo.z) &&
                             std::isfinite(hi.x) && std::isfinite(hi.y) && std::isfinite(hi.z);
}

// The window pixels the frame's triangles can cover: the projection of the geometry's box, when
// all of it lies in front of the eye (w > 0: the projection of a convex box is then inside the
// hull of its projected corners), widened by 2 pixels for the float rounding of both the box and
// the vertex stage. Else, or with blending or supersampling (the linear colour path), the whole
// frame.
void Renderer::choose_shaded_rect(const View& view) {
    Pipeline& p = pipeline_;
    p.shade_whole_frame = true;
    if (!geometry_bounds_known_ || p.params.blend_count > 0 || p.samples_per_axis > 1) return;
    const glm::dmat4 m = glm::dmat4(view.proj) * glm::dmat4(view.view);
    const double w_pixels = p.params.width, h_pixels = p.params.height;
    double x_lo = 1e300, x_hi = -1e300, y_lo = 1e300, y_hi = -1e300;
    for (int corner = 0; corner < 8; ++corner) {
        glm::dvec4 c((corner & 1) ? geometry_hi_.x : geometry_lo_.x,
                     (corner & 2) ? geometry_hi_.y : geometry_lo_.y,
                     (corner & 4) ? geometry_hi_.z : geometry_lo_.z, 1.0);
        glm::dvec4 clip = m * c;
        if (!(clip.w > 1e-6 * (std::abs(clip.x) + std::abs(clip.y) + std::abs(clip.z) + 1e-30))) return;
        const double x = (clip.x / clip.w + 1.0) * 0.5 * w_pixels,
                     y = (clip.y / clip.w + 1.0) * 0.5 * h_pixels;
        x_lo = std::min(x_lo, x);
        x_hi = std::max(x_hi, x);
        y_lo = std::min(y_lo, y);
        y_hi = std::max(y_hi, y);
    }
    Pipeline::PixelRect r;
    r.x0 = int(std::max(0.0, std::floor(x_lo) - 2.0));
    r.y0 = int(std::max(0.0, std::floor(y_lo) - 2.0));
    r.x1 = int(std::min(w_pixels - 1.0, std::ceil(x_hi) + 2.0));
    r.y1 = int(std::min(h_pixels - 1.0, std::ceil(y_hi) + 2.0));
    if (x_hi < -2.0 || y_hi < -2.0 || x_lo > w_pixels + 2.0 || y_lo > h_pixels + 2.0)
        r = Pipeline::PixelRect{};
    // Worth it only when a good part of the frame is background.
    const double shaded =
        r.x1 < r.x0 || r.y1 < r.y0 ? 0.0 : double(r.x1 - r.x0 + 1) * double(r.y1 - r.y0 + 1);
    if (shaded > 0.9 * w_pixels * h_pixels) return;
    p.shaded = r;
    p.shade_whole_frame = false;
}

// Every group's options: shading specialised, or the general shading program when the policy
// prefers a cached general program to compiling the specialisation (the image is the same).
ProgramOptions Renderer::choose_program(const SceneFeatures& features) {
    general_program_ = settings_.general_kernels;
    const std::string lanes = lanes_option(pipeline_.shading_lanes);
    specialised_options_ = program_options(features, settings_) + lanes;
    vertex_options_ = vertex_program_options(features);
    auto ready = [&](const std::string& shading) {
        return pipeline_.programs_built.count({ProgramGroup::Shading, shading}) ||
               program_is_cached(pipeline_.device, ProgramGroup::Shading, shading);
    };
    if (general_program_ || policy_ != ProgramPolicy::PreferCached || ready(specialised_options_))
        return group_options(specialised_options_, vertex_options_);
    const std::string general_options = general_program_options() + lanes;
    if (!ready(general_options)) return group_options(specialised_options_, vertex_options_);
    general_program_ = true;
    return group_options(general_options, vertex_options_);
}

bool Renderer::use_ready_specialisation() {
    if (!general_program_ || settings_.general_kernels) return false;
    const std::pair<ProgramGroup, std::string> key{ProgramGroup::Shading, specialised_options_};
    if (!pipeline_.programs_built.count(key) &&
        !program_is_cached(pipeline_.device, ProgramGroup::Shading, specialised_options_))
        return false;
    std::vector<ProgramBuild> builds = build_kernels(
        pipeline_,
        with_setup_lanes(group_options(specialised_options_, vertex_options_), pipeline_.setup_lanes));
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
        upload(p.tangents, packed.tangents, "vertex tangents");
        if (!packed.tangents.empty()) allocate_tangent_buffer(p, packed.vertex_total);
        upload(p.indices, packed.indices, "indices");
        upload(p.skin_joints, packed.skin_joints, "skin joints");
        upload(p.skin_weights, packed.skin_weights, "skin weights");
        upload(p.morph_deltas, packed.morph_deltas, "morph target displacements");
        upload(p.joint_matrices, packed.joint_matrices, "joint matrices");
        upload(p.morph_weights, packed.morph_weights, "morph weights");
        upload(p.draws, packed.draws, "draws");
        upload(p.materials, packed.materials, "materials");
        upload(p.textures, textures.records, "texture descriptors");
        upload(p.texels, textures.texels, "texels");
        texel_bytes_ = textures.texels.size();
        upload(p.line_draws, packed.line_draws, "line and point draws");
        p.line_draw_count = uint32_t(packed.line_draws.size());
        p.line_count = packed.line_total;
        p.line_setup = make_buffer(p, CL_MEM_READ_WRITE,
                                   std::max<size_t>(packed.line_total, 1) * sizeof(LineSetup), "line setup");
        allocate_frame_buffers(p, packed.vertex_total, packed.triangle_total, settings_.width,
                               settings_.height, uint32_t(std::max<size_t>(packed.lights.size(), 1)),
                               settings_.shading != ShadingMode::Phong || general_program_,
                               samples_per_axis(settings_.samples));
        // A new load may bring another background colour: neither colour buffer's is known.
        p.background_known = false;
        spare_background_known_ = false;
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
    f.normal_maps = features.normal_maps ? 1u : 0u;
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
        choose_shaded_rect(view);
        write_frame_params(p);
        std::vector<std::pair<const char*, std::vector<cl::Event>>> stages;
        // Once, unless the binned path's bins outgrew their buffer: then they have grown and the
        // frame runs again (a host check after the frame, never a wait inside it).
        do {
            stages.clear();
            p.launched_kernels.clear();
            stages.emplace_back("vertex_transform", enqueue_vertex_transform(p));
            // Setup: edges and depth planes, then the barycentric planes shading reads (which
            // setup_triangle_groups writes itself).
            std::vector<cl::Event> setup = enqueue_setup_triangles(p),
                                   attributes = p.setup_lanes > 1 ? std::vector<cl::Event>{}
                                                                  : enqueue_setup_attributes(p);
            setup.insert(setup.end(), attributes.begin(), attributes.end());
            stages.emplace_back("setup_triangles", setup);
            if (p.line_count > 0) stages.emplace_back("setup_lines", enqueue_setup_lines(p));
            stages.emplace_back("rasterize", enqueue_coverage(p));
            if (p.line_count > 0) stages.emplace_back("rasterize_lines", enqueue_line_coverage(p));
            // Without blending, shading writes 8-bit sRGB directly; the linear colour is shaded again
            // only if someone reads it (read_color_linear). A frame to be read as linear colour
            // is shaded linear instead, and its 8-bit image encoded from that only if read.
            linear_color_current_ = p.params.blend_count > 0 || p.samples_per_axis > 1;
            linear_rect_current_ = false;
            rgba8_current_ = true;
            resolved_current_ = false;
            if (p.samples_per_axis > 1) {
                // Supersampled: linear samples (blended), then the box filter fused with the encode.
                stages.emplace_back("shade_pixels", enqueue_shade_pixels(p));
                stages.emplace_back("resolve_samples", enqueue_resolve_samples_srgb8(p));
            } else if (linear_color_current_) {
                stages.emplace_back("shade_pixels", enqueue_shade_pixels(p));
                stages.emplace_back("encode_srgb8", enqueue_encode_srgb8(p));
            } else if (linear_readback_) {
                rgba8_current_ = false;
                if (p.shade_whole_frame) {
                    stages.emplace_back("shade_pixels", enqueue_shade_pixels(p));
                    linear_color_current_ = true;
                } else {
                    stages.emplace_back("shade_pixels", enqueue_shade_pixels_shaded_rect(p));
                    linear_rect_current_ = true;
                }
            } else {
                stages.emplace_back("shade_pixels", enqueue_shade_pixels_srgb8(p));
            }
            // Only the rectangle's fill keeps rgba8's background outside it known.
            if (p.shade_whole_frame && rgba8_current_) p.background_known = false;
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
            times.kernels_ms += stage.ms;
            times.stages.push_back(std::move(stage));
        }
        times.host_gap_ms = std::max(0.0, times.frame_ms - times.kernels_ms);
    } catch (const cl::Error& e) {
        throw Error("render: " + describe_cl_error(e, p.device));
    }
    return times;
}

template <typename T>
static std::vector<T> read_buffer(Pipeline& p, const cl::Buffer& buffer, size_t count) {
    std::vector<T> out(count);
    with_device_errors(p, "readback",
                       [&] { p.queue.enqueueReadBuffer(buffer, CL_TRUE, 0, count * sizeof(T), out.data()); });
    return out;
}

void Renderer::encode_rgba8_from_linear() {
    if (rgba8_current_) return;
    Pipeline& p = pipeline_;
    with_device_errors(p, "render", [&] {
        p.background_known = false;
        if (linear_color_current_) {
            enqueue_encode_srgb8(p);
        } else {
            // What the fused kernels write: the rectangle's colour, the background elsewhere,
            // all of it (over what the encode wrote past the rectangle's right edge).
            enqueue_encode_srgb8(p, p.shaded);
            enqueue_fill_background_srgb8(p);
        }
    });
    rgba8_current_ = true;
}

std::vector<uint8_t> Renderer::read_rgba8() {
    std::vector<uint8_t> out;
    read_rgba8(out);
    return out;
}

void Renderer::read_rgba8(std::vector<uint8_t>& out) {
    encode_rgba8_from_linear();
    Pipeline& p = pipeline_;
    out.resize(p.output_pixel_count() * 4);
    with_device_errors(p, "readback",
                       [&] { p.queue.enqueueReadBuffer(p.rgba8, CL_TRUE, 0, out.size(), out.data()); });
}

cl::Event Renderer::start_read_rgba8(std::vector<uint8_t>& out) {
    encode_rgba8_from_linear();
    Pipeline& p = pipeline_;
    const size_t bytes = p.output_pixel_count() * 4;
    out.resize(bytes);
    cl::Event read;
    with_device_errors(p, "readback", [&] {
        if (!readback_queue_()) readback_queue_ = cl::CommandQueue(p.context, p.device.device);
        // After everything queued so far (the frame), but not in the frame queue's order: the next
        // frame's kernels need not wait for the copy.
        cl::Event frame_done;
        p.queue.enqueueMarkerWithWaitList(nullptr, &frame_done);
        p.queue.flush();
        const std::vector<cl::Event> after{frame_done};
        readback_queue_.enqueueReadBuffer(p.rgba8, CL_FALSE, 0, bytes, out.data(), &after, &read);
        readback_queue_.flush();
        if (rgba8_read_()) rgba8_read_.wait();  // it read the buffer the next frame writes
        if (!spare_rgba8_() || spare_rgba8_.getInfo<CL_MEM_SIZE>() != p.rgba8.getInfo<CL_MEM_SIZE>()) {
            spare_rgba8_ = make_buffer(p, CL_MEM_WRITE_ONLY, bytes, "8-bit colour buffer");
            spare_background_known_ = false;
        }
        std::swap(p.rgba8, spare_rgba8_);
        std::swap(p.background_known, spare_background_known_);
        std::swap(p.background_outside, spare_background_outside_);
    });
    rgba8_read_ = read;
    return read;
}

std::vector<float> Renderer::read_color_linear() {
    Pipeline& p = pipeline_;
    if (p.samples_per_axis > 1) {
        // The samples' linear colour is current after every frame; the filter runs on demand.
        if (!resolved_current_) {
            with_device_errors(p, "render", [&] { enqueue_resolve_samples(p); });
            resolved_current_ = true;
        }
        std::vector<float> window = read_buffer<float>(p, p.resolved, p.output_pixel_count() * 4);
        return flip_rows(window, settings_.width, settings_.height, 4);
    }
    const int width = p.params.width, height = p.params.height;
    // A frame whose linear colour render() did not keep, and which shaded only the rectangle its
    // geometry can reach, is shaded again there only: outside it every pixel is the background
    // (what shade_pixels writes where no triangle is), so neither the kernels nor the transfer
    // touch it.
    if (!linear_color_current_ && !linear_rect_current_) {
        // The same kernels on the same visibility buffer: the colours the 8-bit frame encoded.
        with_device_errors(p, "render", [&] {
            if (p.shade_whole_frame)
                enqueue_shade_pixels(p);
            else
                enqueue_shade_pixels_shaded_rect(p);
        });
        (p.shade_whole_frame ? linear_color_current_ : linear_rect_current_) = true;
    }
    Pipeline::PixelRect rect{0, 0, width - 1, height - 1};
    if (!linear_color_current_) rect = p.shaded;
    // Only the rectangle comes back (one rectangular read), each of its rows to its image row (top
    // first); every other pixel is the background, written once.
    const float background = background_linear();
    const float background_pixel[4] = {background, background, background, 1.0f};
    const bool empty = rect.x1 < rect.x0 || rect.y1 < rect.y0;
    const size_t row_floats = size_t(width) * 4;
    const size_t rect_width = empty ? 0 : size_t(rect.x1 - rect.x0 + 1),
                 rect_rows = empty ? 0 : size_t(rect.y1 - rect.y0 + 1);
    std::vector<float> inside(rect_width * rect_rows * 4);
    if (!empty)
        with_device_errors(p, "readback", [&] {
            const size_t pixel = 4 * sizeof(float);
            p.queue.enqueueReadBufferRect(p.color, CL_TRUE, {size_t(rect.x0) * pixel, size_t(rect.y0), 0},
                                          {0, 0, 0}, {rect_width * pixel, rect_rows, 1},
                                          row_floats * sizeof(float), 0, rect_width * pixel, 0,
                                          inside.data());
        });
    std::vector<float> image(row_floats * size_t(height));
    auto fill_background = [&](size_t from, size_t to) {  // floats [from, to) of the image
        for (size_t i = from; i < to; i += 4) std::copy_n(background_pixel, 4, image.begin() + i);
    };
    for (int y = 0; y < height; ++y) {  // window row y is image row height - 1 - y
        const size_t row = size_t(height - 1 - y) * row_floats;
        if (empty || y < rect.y0 || y > rect.y1) {
            fill_background(row, row + row_floats);
            continue;
        }
        const size_t x0 = size_t(rect.x0) * 4, span = rect_width * 4;
        fill_background(row, row + x0);
        std::copy_n(inside.begin() + size_t(y - rect.y0) * span, span, image.begin() + row + x0);
        fill_background(row + x0 + span, row + row_floats);
    }
    return image;
}

std::vector<uint64_t> Renderer::read_visibility() {
    return read_buffer<uint64_t>(pipeline_, pipeline_.visibility, pipeline_.pixel_count());
}

std::vector<uint32_t> Renderer::read_coverage_counts() {
    with_device_errors(pipeline_, "coverage count", [&] { enqueue_coverage_count(pipeline_); });
    return read_buffer<uint32_t>(pipeline_, pipeline_.coverage, pipeline_.pixel_count());
}

std::vector<TriSetup> Renderer::read_tri_setup() {
    with_device_errors(pipeline_, "triangle setup", [&] { enqueue_culled_record_completion(pipeline_); });
    return read_buffer<TriSetup>(pipeline_, pipeline_.tri_setup, pipeline_.params.triangle_count);
}

std::vector<TriAttributes> Renderer::read_tri_attributes() {
    return read_buffer<TriAttributes>(pipeline_, pipeline_.tri_attrib, pipeline_.params.triangle_count);
}

std::vector<int32_t> Renderer::read_tri_bounds() {
    return read_buffer<int32_t>(pipeline_, pipeline_.tri_bounds, size_t(pipeline_.params.triangle_count) * 4);
}

std::vector<WindowVertex> Renderer::read_window_vertices() {
    return read_buffer<WindowVertex>(pipeline_, pipeline_.window_pos, pipeline_.params.vertex_count);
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

std::vector<float> Renderer::read_world_tangents() {
    if (pipeline_.tangent_capacity < pipeline_.params.vertex_count) return {};  // a placeholder
    return read_buffer<float>(pipeline_, pipeline_.world_tan, size_t(pipeline_.params.vertex_count) * 4);
}

}  // namespace clr
