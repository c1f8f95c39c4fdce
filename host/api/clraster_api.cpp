// clraster_api.cpp: the public API (include/clraster/clraster.h) over the pipeline's Renderer,
// the scene loaders and the settings table, with the CLI's behaviour and messages.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>

#include "api/api_internal.h"
#include "output/aov.h"
#include "pipeline/renderer.h"
#include "scene/animation.h"
#include "scene/camera.h"
#include "scene/gltf_loader.h"
#include "scene/synthetic_scenes.h"

namespace clraster {

using api_detail::translate_errors;

// Degrees to radians in double, as batch jobs convert a look-at camera's field of view, so the
// same camera gives the same image.
constexpr double kPi = 3.14159265358979323846;

Error::Error(const std::string& message) : std::runtime_error(message) {}
Error::~Error() = default;

std::string version() {
    return CLRASTER_VERSION;
}

namespace api_detail {

uint64_t next_scene_id() {
    static std::atomic<uint64_t> counter{0};
    return ++counter;
}

Device public_device(const clr::DeviceInfo& info) {
    Device d;
    d.index = info.index;
    d.name = info.device_name;
    d.platform = info.platform_name;
    d.version = info.device_version;
    d.driver = info.driver_version;
    d.type = (info.type & CL_DEVICE_TYPE_GPU)           ? "gpu"
             : (info.type & CL_DEVICE_TYPE_CPU)         ? "cpu"
             : (info.type & CL_DEVICE_TYPE_ACCELERATOR) ? "accelerator"
                                                        : "other";
    d.int64_atomics = info.int64_atomics;
    d.global_memory_bytes = info.global_mem_bytes;
    d.max_allocation_bytes = info.max_alloc_bytes;
    d.compute_units = info.compute_units;
    d.label = info.label();
    return d;
}

// As the CLI reads its render options (cli_common.cpp): each value by its table entry, then the
// checks across options, each message naming the option and its text.
clr::RenderSettings checked_settings(const Settings& settings) {
    const Settings::Impl& s = settings.impl();
    const auto [name, problem] = clr::settings_problem(s.settings);
    if (!name.empty()) {
        auto given = s.given.find(name);
        const std::string text =
            given != s.given.end() ? given->second : clr::find_setting_option(name)->format(s.settings);
        throw Error("--" + name + " '" + text + "': " + problem);
    }
    return s.settings;
}

}  // namespace api_detail

std::vector<Device> devices() {
    return translate_errors([] {
        std::vector<Device> out;
        for (const clr::DeviceInfo& info : clr::list_devices())
            out.push_back(api_detail::public_device(info));
        return out;
    });
}

// ---- Scene

Scene::Scene(std::shared_ptr<Impl> impl) : impl_(std::move(impl)) {}

std::shared_ptr<const clr::Scene> Scene::Impl::at_size(int width, int height, uint64_t* id_out) const {
    std::lock_guard<std::mutex> lock(mutex);
    if (!synthetic_spec.empty() && (width != built_width || height != built_height)) {
        scene = std::make_shared<const clr::Scene>(clr::make_synthetic_scene(synthetic_spec, width, height));
        built_width = width;
        built_height = height;
        id = api_detail::next_scene_id();
    }
    *id_out = id;
    return scene;
}

static Scene make_scene(clr::Scene scene, const std::string& synthetic_spec, int width, int height) {
    auto impl = std::make_shared<Scene::Impl>();
    impl->id = api_detail::next_scene_id();
    impl->synthetic_spec = synthetic_spec;
    impl->built_width = width;
    impl->built_height = height;
    impl->scene = std::make_shared<const clr::Scene>(std::move(scene));
    impl->described = impl->scene;
    return Scene(std::move(impl));
}

Scene Scene::load(const std::string& path) {
    return translate_errors([&] { return make_scene(clr::load_gltf(path), "", 0, 0); });
}

Scene Scene::load_from_memory(const void* data, size_t size, const std::string& name,
                              const std::string& base_dir) {
    return translate_errors([&] {
        const auto* bytes = static_cast<const unsigned char*>(data);
        return make_scene(
            clr::load_gltf_from_memory(std::vector<unsigned char>(bytes, bytes + size), name, base_dir), "",
            0, 0);
    });
}

Scene Scene::synthetic(const std::string& spec) {
    // Built once now at the default viewport: a malformed spec fails here, not at render time.
    const clr::RenderSettings defaults;
    return translate_errors([&] {
        return make_scene(clr::make_synthetic_scene(spec, defaults.width, defaults.height), spec,
                          defaults.width, defaults.height);
    });
}

const std::string& Scene::source() const {
    return impl_->described->source;
}
uint64_t Scene::triangle_count() const {
    return impl_->described->triangle_count();
}
int Scene::camera_count() const {
    return int(impl_->described->cameras.size());
}
std::vector<AnimationInfo> Scene::animations() const {
    std::vector<AnimationInfo> out;
    for (const clr::Animation& a : impl_->described->animations) out.push_back({a.name, a.start, a.end});
    return out;
}
const std::vector<std::string>& Scene::warnings() const {
    return impl_->described->warnings;
}

// ---- Camera

Camera::Camera() = default;

Camera Camera::automatic() {
    return Camera();
}

Camera Camera::gltf(int index) {
    if (index < 0)
        throw Error("--camera '" + std::to_string(index) + "': expected auto or a camera index >= 0");
    Camera c;
    c.kind_ = Kind::Gltf;
    c.index_ = index;
    return c;
}

Camera Camera::look_at(const std::array<float, 3>& eye, const std::array<float, 3>& target,
                       const std::array<float, 3>& up, float yfov_degrees, float znear, float zfar) {
    auto finite = [](const std::array<float, 3>& v) {
        return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
    };
    if (!finite(eye) || !finite(target) || !finite(up))
        throw Error("look-at camera: eye, target and up must be finite");
    if (eye == target) throw Error("look-at camera: eye and target are the same point");
    if (!(yfov_degrees > 0.0f && yfov_degrees < 180.0f))
        throw Error("look-at camera: yfov " + std::to_string(yfov_degrees) +
                    ": expected degrees in (0, 180)");
    if (!(znear >= 0.0f) || !(zfar >= 0.0f) || !std::isfinite(znear) || !std::isfinite(zfar) ||
        (zfar > 0.0f && zfar <= znear))
        throw Error("look-at camera: near and far must be finite, >= 0, and far > near where given");
    Camera c;
    c.kind_ = Kind::LookAt;
    c.eye_ = eye;
    c.target_ = target;
    c.up_ = up;
    c.yfov_degrees_ = yfov_degrees;
    c.znear_ = znear;
    c.zfar_ = zfar;
    return c;
}

// ---- Settings

Settings::Settings() : impl_(std::make_unique<Impl>()) {}
Settings::Settings(const Settings& other) : impl_(std::make_unique<Impl>(*other.impl_)) {}
Settings& Settings::operator=(const Settings& other) {
    *impl_ = *other.impl_;
    return *this;
}
Settings::~Settings() = default;

static const clr::SettingOption& option_named(const std::string& name) {
    const clr::SettingOption* option = clr::find_setting_option(name);
    if (!option) {
        std::vector<std::string> names;
        for (const clr::SettingOption& o : clr::setting_options()) names.push_back(o.name);
        throw Error("'" + name + "': unknown render option; expected " + clr::allowed_words(names));
    }
    return *option;
}

Settings& Settings::set(const std::string& name, const std::string& value) {
    const clr::SettingOption& option = option_named(name);
    clr::RenderSettings changed = impl_->settings;
    std::string problem = option.parse(value, changed);
    if (!problem.empty() && option.name == "samples") problem = clr::samples_problem(0, 1, 1);
    if (!problem.empty()) throw Error("--" + option.name + " '" + value + "': " + problem);
    impl_->settings = changed;
    impl_->given[option.name] = value;
    return *this;
}

std::string Settings::get(const std::string& name) const {
    return option_named(name).format(impl_->settings);
}

bool Settings::is_set(const std::string& name) const {
    return impl_->given.count(option_named(name).name) > 0;
}

int Settings::width() const {
    return impl_->settings.width;
}
int Settings::height() const {
    return impl_->settings.height;
}

std::vector<OptionInfo> Settings::options() {
    const clr::RenderSettings defaults;
    std::vector<OptionInfo> out;
    for (const clr::SettingOption& o : clr::setting_options())
        out.push_back({o.name, o.value_form, o.help, o.format(defaults)});
    return out;
}

// ---- Passes

static clr::AovPass internal_pass(Pass pass) {
    switch (pass) {
        case Pass::Depth:
            return clr::AovPass::Depth;
        case Pass::Normal:
            return clr::AovPass::Normal;
        case Pass::Triangle:
            return clr::AovPass::Triangle;
        case Pass::Material:
            return clr::AovPass::Material;
        case Pass::Coverage:
            break;
    }
    return clr::AovPass::Coverage;
}

const char* pass_name(Pass pass) {
    return clr::aov_name(internal_pass(pass));
}

std::vector<Pass> parse_passes(const std::string& list) {
    return translate_errors([&] {
        std::vector<Pass> out;
        try {
            for (clr::AovPass p : clr::parse_aov_list(list)) out.push_back(Pass(int(p)));
        } catch (const clr::Error& e) {
            throw Error(std::string("--aov ") + e.what());
        }
        return out;
    });
}
static_assert(int(Pass::Coverage) == int(clr::AovPass::Coverage) &&
                  int(Pass::Depth) == int(clr::AovPass::Depth),
              "Pass and clr::AovPass list the passes in the same order");

// ---- Renderer

struct Renderer::Impl {
    explicit Impl(const clr::DeviceInfo& info) : device(api_detail::public_device(info)), renderer(info) {}

    Device device;
    clr::Renderer renderer;
    std::mutex mutex;
    // What is on the device now: the scene (kept alive), its settings and the program policy.
    uint64_t loaded_id = 0;
    std::shared_ptr<const clr::Scene> loaded_scene;
    clr::RenderSettings loaded_settings;
    bool loaded_prefer_cached = false;
    std::optional<double> loaded_time;  // the pose on the device: a time, or the rest pose
    std::unique_ptr<clr::SceneAovTables> tables;
    bool rendered = false;

    Image frame(const Scene& scene, const RenderOptions& options, ColorFormat color,
                const std::vector<Pass>& passes);
};

Image Renderer::Impl::frame(const Scene& scene, const RenderOptions& options, ColorFormat color,
                            const std::vector<Pass>& passes) {
    const clr::RenderSettings settings = api_detail::checked_settings(options.settings);
    if (!passes.empty() && settings.samples > 1)
        throw Error("--aov: render passes need --samples 1 (they are per sample, not per pixel)");
    if (options.time && !std::isfinite(*options.time))
        throw Error("time " + std::to_string(*options.time) + ": expected a finite number of seconds");
    uint64_t scene_id = 0;
    std::shared_ptr<const clr::Scene> posed =
        scene.impl().at_size(settings.width, settings.height, &scene_id);
    // At a time, a posed copy (as `clraster render --time` without --animation: the scene's one
    // animation); it replaces the pose on the device when the scene is already loaded.
    const bool timed = options.time && !posed->animations.empty();
    if (timed) {
        if (posed->animations.size() != 1)
            throw Error(posed->source + ": time " + std::to_string(*options.time) + ": the scene has " +
                        std::to_string(posed->animations.size()) +
                        " animations; a time needs a scene with exactly one");
        auto copy = std::make_shared<clr::Scene>(*posed);
        clr::pose_scene(*copy, 0, float(*options.time));
        posed = std::move(copy);
    }
    const std::optional<double> pose_time = timed ? options.time : std::nullopt;

    clr::View view;
    const Camera& camera = options.camera;
    if (camera.kind() == Camera::Kind::LookAt) {
        auto v3 = [](const std::array<float, 3>& a) { return glm::vec3(a[0], a[1], a[2]); };
        view = clr::make_look_at_view(v3(camera.eye()), v3(camera.target()), v3(camera.up()),
                                      float(double(camera.yfov_degrees()) * kPi / 180.0), settings.width,
                                      settings.height, camera.znear(), camera.zfar());
    } else {
        view = clr::make_view(*posed, camera.kind() == Camera::Kind::Gltf ? camera.index() : clr::kAutoCamera,
                              settings.width, settings.height);
    }

    // As `clraster render`: without an explicit kernels option, a cached general program is used
    // rather than waiting for the specialisation to compile (the same image either way).
    const bool prefer_cached = !options.settings.is_set("kernels");
    FrameStats stats;
    if (scene_id != loaded_id || settings != loaded_settings || prefer_cached != loaded_prefer_cached) {
        loaded_id = 0;  // a failed load leaves nothing usable on the device
        renderer.set_program_policy(prefer_cached ? clr::ProgramPolicy::PreferCached
                                                  : clr::ProgramPolicy::Specialised);
        renderer.load(*posed, settings);
        tables = std::make_unique<clr::SceneAovTables>(*posed);
        loaded_scene = posed;
        loaded_settings = settings;
        loaded_prefer_cached = prefer_cached;
        loaded_id = scene_id;
        loaded_time = pose_time;
        stats.compile_ms = renderer.compile_ms();
        stats.upload_ms = renderer.upload_ms();
    } else if (pose_time != loaded_time) {
        renderer.set_pose(*posed);
        loaded_scene = posed;
        loaded_time = pose_time;
    }
    renderer.set_linear_readback(color == ColorFormat::LinearFloat);  // shaded once, linear
    const clr::FrameTimes times = renderer.render(view);
    rendered = true;

    Image image;
    image.width = settings.width;
    image.height = settings.height;
    if (color == ColorFormat::Srgb8) image.rgba8 = renderer.read_rgba8();
    if (color == ColorFormat::LinearFloat) image.linear = renderer.read_color_linear();
    if (!passes.empty()) {
        std::vector<clr::AovPass> internal;
        for (Pass p : passes) internal.push_back(internal_pass(p));
        clr::AovImages aov = clr::read_aovs(renderer, view, *tables, internal);
        image.depth = std::move(aov.linear_depth);
        image.window_depth = std::move(aov.window_depth);
        image.normal = std::move(aov.normal);
        image.triangle = std::move(aov.triangle);
        image.material = std::move(aov.material);
        image.coverage = std::move(aov.coverage);
    }
    stats.frame_ms = times.frame_ms;
    stats.program_from_cache = renderer.program_from_cache();
    stats.general_program = renderer.general_program();
    stats.triangles = renderer.triangle_count();
    stats.device_bytes = renderer.device_bytes();
    image.stats = stats;
    return image;
}

static clr::DeviceInfo selected_device(const std::string& choice) {
    return translate_errors([&] { return clr::select_device(choice); });
}

Renderer::Renderer(const std::string& device)
    : impl_(translate_errors([&] { return std::make_unique<Impl>(selected_device(device)); })) {}

Renderer::Renderer(const Device& device) : Renderer(std::to_string(device.index)) {}
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;
Renderer::~Renderer() = default;

const Device& Renderer::device() const {
    return impl_->device;
}

// Passes asked for, each once, in the fixed order.
static std::vector<Pass> normalized_passes(std::vector<Pass> passes) {
    std::sort(passes.begin(), passes.end());
    passes.erase(std::unique(passes.begin(), passes.end()), passes.end());
    return passes;
}

Image Renderer::render(const Scene& scene, const RenderOptions& options) {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    return translate_errors(
        [&] { return impl_->frame(scene, options, options.color, normalized_passes(options.passes)); });
}

FrameStats Renderer::render(const Scene& scene, const RenderOptions& options, const OutputBuffers& out) {
    if (out.rgba8 && out.linear) throw Error("render: colour goes to rgba8 or linear, not both");
    if (out.window_depth && !out.depth)
        throw Error("render: window_depth comes with the depth pass: give depth too");
    std::vector<Pass> passes;
    if (out.depth) passes.push_back(Pass::Depth);
    if (out.normal) passes.push_back(Pass::Normal);
    if (out.triangle) passes.push_back(Pass::Triangle);
    if (out.material) passes.push_back(Pass::Material);
    if (out.coverage) passes.push_back(Pass::Coverage);
    const ColorFormat color = out.rgba8    ? ColorFormat::Srgb8
                              : out.linear ? ColorFormat::LinearFloat
                                           : ColorFormat::None;
    std::lock_guard<std::mutex> lock(impl_->mutex);
    Image image = translate_errors([&] { return impl_->frame(scene, options, color, passes); });
    auto copy = [](auto* to, const auto& from) {
        if (to && !from.empty()) std::memcpy(to, from.data(), from.size() * sizeof(from[0]));
    };
    copy(out.rgba8, image.rgba8);
    copy(out.linear, image.linear);
    copy(out.depth, image.depth);
    copy(out.window_depth, image.window_depth);
    copy(out.normal, image.normal);
    copy(out.triangle, image.triangle);
    copy(out.material, image.material);
    copy(out.coverage, image.coverage);
    return image.stats;
}

static void require_frame(const Renderer::Impl& impl, const char* what) {
    if (!impl.rendered || impl.loaded_id == 0)
        throw Error(std::string(what) + ": no frame rendered yet (call render first)");
}

std::vector<float> Renderer::clip_positions() {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    require_frame(*impl_, "clip_positions");
    return translate_errors([&] { return impl_->renderer.read_clip_positions(); });
}

static_assert(sizeof(TriangleSetup) == sizeof(TriSetup), "TriangleSetup mirrors TriSetup");
static_assert(offsetof(TriangleSetup, flags) == offsetof(TriSetup, flags), "TriangleSetup mirrors TriSetup");
static_assert(offsetof(TriangleSetup, z_ref) == offsetof(TriSetup, z_ref), "TriangleSetup mirrors TriSetup");
static_assert(kTriangleCulled == CLR_TRI_CULLED && kTriangleBackFace == CLR_TRI_BACKFACE &&
                  kTriangleClipped == CLR_TRI_CLIPPED && kTriangleNonFinite == CLR_TRI_NONFINITE &&
                  kTriangleAlphaTest == CLR_TRI_ALPHA_TEST && kTriangleBlend == CLR_TRI_BLEND &&
                  kEmptyKey == CLR_EMPTY_KEY && kNoId == clr::kAovNoId &&
                  kDefaultMaterial == clr::kAovDefaultMaterial,
              "the public constants are the pipeline's");

std::vector<TriangleSetup> Renderer::triangle_setup() {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    require_frame(*impl_, "triangle_setup");
    return translate_errors([&] {
        std::vector<TriSetup> setups = impl_->renderer.read_tri_setup();
        std::vector<TriangleSetup> out(setups.size());
        if (!setups.empty()) std::memcpy(out.data(), setups.data(), setups.size() * sizeof(TriSetup));
        return out;
    });
}

std::vector<uint64_t> Renderer::visibility() {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    require_frame(*impl_, "visibility");
    return translate_errors([&] { return impl_->renderer.read_visibility(); });
}

int Renderer::frame_width() const {
    return impl_->renderer.pipeline().params.width;
}
int Renderer::frame_height() const {
    return impl_->renderer.pipeline().params.height;
}

}  // namespace clraster
