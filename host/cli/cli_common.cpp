// cli_common.cpp: the settings-table options, value parsing and scene loading shared by the
// clraster commands.
#include "cli/cli_common.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>

#include "common/error.h"
#include "output/image_output.h"
#include "scene/animation.h"
#include "scene/camera.h"
#include "scene/gltf_loader.h"
#include "scene/synthetic_scenes.h"

namespace cli {

using clr::Error;

void add_text_option(CLI::App& command, TextOption& into, const std::string& names,
                     const std::string& value_form, const std::string& help) {
    into.option = command.add_option(names, into.text, help)->type_name(value_form);
}

void add_compression_options(CLI::App& command, TextOption& png, TextOption& exr, const std::string& png_note,
                             const std::string& exr_note) {
    add_text_option(command, png, "--png-compression", "0..9",
                    "zlib level of PNG output: 0 stored .. 9 smallest" + png_note);
    add_text_option(command, exr, "--exr-compression", exr_compression_form(),
                    "compression of EXR output" + exr_note);
}

void add_scene_options(CLI::App& command, std::string& scene, std::string& synthetic) {
    add_positional(command, "SCENE", scene, ".gltf or .glb file");
    command
        .add_option("--synthetic", synthetic,
                    "a built-in scene: sphere:N, quads:L[:tex] (CONVENTIONS.md), wireframe:N (sphere:N and "
                    "its edges as lines)")
        ->type_name("SPEC");
}

void add_settings_options(CLI::App& command, SettingsOptions& options, const std::vector<std::string>& only) {
    for (const clr::SettingOption& entry : clr::setting_options()) {
        if (!only.empty() && std::find(only.begin(), only.end(), entry.name) == only.end()) continue;
        add_text_option(command, options.values[entry.name], "--" + entry.name, entry.value_form, entry.help);
    }
    add_text_option(command, options.camera, "--camera", "auto|N|lookat:EX,EY,EZ,TX,TY,TZ[,UX,UY,UZ]",
                    "auto-fit camera (default; it fits the scene as posed), the scene's glTF camera N, or a "
                    "look-at camera from eye E to target T (up U, default 0,1,0)");
    add_text_option(command, options.fov, "--fov", "DEG",
                    "vertical field of view of the look-at camera in degrees (default 45)");
    add_text_option(command, options.znear, "--near", "N",
                    "near plane of the look-at camera (default |E - T| / 100)");
    add_text_option(command, options.zfar, "--far", "F",
                    "far plane of the look-at camera (default |E - T| x 10)");
}

namespace {

// --camera lookat:EX,EY,EZ,TX,TY,TZ[,UX,UY,UZ] with --fov, --near, --far.
clr::batch::CameraSpec look_at_camera(const SettingsOptions& options) {
    const std::string& text = options.camera.text;
    const std::string what = "--camera '" + text + "'";
    std::vector<float> numbers;
    std::string list = text.substr(7);
    size_t start = 0;
    while (true) {
        const size_t comma = list.find(',', start);
        const std::string item =
            list.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        char* end = nullptr;
        const float v = std::strtof(item.c_str(), &end);
        if (item.empty() || *end != '\0' || !std::isfinite(v))
            throw Error(what + ": '" + item +
                        "' is not a number (expected lookat:EX,EY,EZ,TX,TY,TZ[,UX,UY,UZ])");
        numbers.push_back(v);
        if (comma == std::string::npos) break;
        start = comma + 1;
    }
    if (numbers.size() != 6 && numbers.size() != 9)
        throw Error(what + ": " + std::to_string(numbers.size()) +
                    " numbers, expected 6 (eye, target) or 9 (eye, target, up)");
    clr::batch::CameraSpec camera;
    camera.kind = clr::batch::CameraSpec::Kind::LookAt;
    camera.eye = glm::vec3(numbers[0], numbers[1], numbers[2]);
    camera.target = glm::vec3(numbers[3], numbers[4], numbers[5]);
    if (numbers.size() == 9) camera.up = glm::vec3(numbers[6], numbers[7], numbers[8]);
    if (options.fov.given()) {
        camera.fov_degrees = parse_float(options.fov.text, "--fov");
        if (!(camera.fov_degrees > 0.0f && camera.fov_degrees < 180.0f))
            throw Error("--fov '" + options.fov.text + "': expected degrees between 0 and 180 (exclusive)");
    }
    auto plane = [](const TextOption& option, const char* name) {
        const float v = parse_float(option.text, name);
        if (!(v > 0.0f)) throw Error(std::string(name) + " '" + option.text + "': expected a number > 0");
        return v;
    };
    if (options.znear.given()) camera.znear = plane(options.znear, "--near");
    if (options.zfar.given()) camera.zfar = plane(options.zfar, "--far");
    try {
        // The checks every frame makes (distinct eye and target, up off the view axis, far > near),
        // before anything loads.
        clr::batch::make_frame_view(clr::Scene{}, camera, 0, 1, 1);
    } catch (const Error& e) {
        throw Error(what + ": " + e.what());
    }
    return camera;
}

}  // namespace

clr::batch::CameraSpec read_settings_options(const SettingsOptions& options, clr::RenderSettings& settings) {
    for (const clr::SettingOption& entry : clr::setting_options()) {
        auto value = options.values.find(entry.name);
        if (value == options.values.end() || !value->second.given()) continue;
        const std::string& text = value->second.text;
        std::string problem = entry.parse(text, settings);
        if (!problem.empty() && entry.name == "samples")
            problem = clr::samples_problem(0, 1, 1, options.allow_64_samples);
        if (!problem.empty()) throw Error("--" + entry.name + " '" + text + "': " + problem);
    }
    const auto [name, problem] = clr::settings_problem(settings, options.allow_64_samples);
    if (!name.empty()) {
        auto value = options.values.find(name);
        const std::string text = value != options.values.end() && value->second.given()
                                     ? value->second.text
                                     : clr::find_setting_option(name)->format(settings);
        throw Error("--" + name + " '" + text + "': " + problem);
    }
    const std::string& text = options.camera.text;
    if (options.camera.given() && text.rfind("lookat:", 0) == 0) return look_at_camera(options);
    const std::pair<const TextOption*, const char*> look_at_only[] = {
        {&options.fov, "--fov"}, {&options.znear, "--near"}, {&options.zfar, "--far"}};
    for (const auto& [option, name] : look_at_only) {
        if (option->given())
            throw Error(std::string(name) + " '" + option->text +
                        "': only for a look-at camera (--camera lookat:EX,EY,EZ,TX,TY,TZ)");
    }
    clr::batch::CameraSpec camera;
    if (!options.camera.given() || text == "auto") return camera;
    char* end = nullptr;
    const long index = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || *end != '\0' || index < 0 || index > (1 << 30))
        throw Error("--camera '" + text +
                    "': expected auto, a glTF camera index or lookat:EX,EY,EZ,TX,TY,TZ[,UX,UY,UZ]");
    camera.kind = clr::batch::CameraSpec::Kind::Gltf;
    camera.gltf_index = int(index);
    return camera;
}

void add_pose_options(CLI::App& command, PoseOptions& options) {
    add_text_option(command, options.animation, "--animation", "N|NAME",
                    "the glTF animation that poses the scene: its index or name (at its first key without "
                    "--time)");
    add_text_option(command, options.time, "--time", "SECONDS",
                    "pose the scene at this time of the animation, clamped to its keys (with one animation, "
                    "--animation may be left out); without either the scene is at rest");
}

void apply_pose_options(const PoseOptions& options, clr::Scene& scene) {
    if (!options.animation.given() && !options.time.given()) return;
    int animation = 0;
    if (options.animation.given()) {
        try {
            animation = clr::find_animation(scene, options.animation.text);
        } catch (const Error& e) {
            throw Error("--animation " + std::string(e.what()));
        }
    } else if (scene.animations.size() != 1) {
        throw Error("--time '" + options.time.text + "': " + scene.source +
                    (scene.animations.empty() ? std::string(" has no animations")
                                              : " has " + std::to_string(scene.animations.size()) +
                                                    " animations; choose one with --animation N|NAME"));
    }
    float time = scene.animations[size_t(animation)].start;
    if (options.time.given()) time = parse_float(options.time.text, "--time");
    clr::pose_scene(scene, animation, time);
}

int parse_int(const std::string& text, const std::string& what, long lo, long hi) {
    char* end = nullptr;
    long v = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || *end != '\0' || v < lo || v > hi)
        throw Error(what + " '" + text + "': expected an integer from " + std::to_string(lo) + " to " +
                    std::to_string(hi));
    return int(v);
}

float parse_float(const std::string& text, const std::string& what) {
    char* end = nullptr;
    float v = std::strtof(text.c_str(), &end);
    if (text.empty() || *end != '\0' || !std::isfinite(v))
        throw Error(what + " '" + text + "': expected a number");
    return v;
}

std::string exr_compression(const std::string& name) {
    const std::vector<std::string>& names = clr::exr_compressions();
    if (std::find(names.begin(), names.end(), name) == names.end())
        throw Error("--exr-compression '" + name + "': expected " + clr::allowed_words(names));
    return name;
}

std::string exr_compression_form() {
    std::string form;
    for (const std::string& name : clr::exr_compressions()) form += (form.empty() ? "" : "|") + name;
    return form;
}

std::string checked_output_path(const std::string& output, const std::string& command) {
    if (output.empty()) throw Error(command + ": no output file (-o OUT)");
    clr::check_output_path(output);
    return output;
}

clr::Scene load_scene(const std::string& scene_path, const std::string& synthetic, int width, int height) {
    if (!synthetic.empty()) {
        if (!scene_path.empty()) throw Error("give either SCENE or --synthetic, not both");
        return clr::make_synthetic_scene(synthetic, width, height);
    }
    if (scene_path.empty()) throw Error("expected one SCENE file (see --help)");
    return clr::load_gltf(scene_path);
}

void print_warnings(const clr::Scene& scene) {
    for (const std::string& w : scene.warnings)
        std::cerr << "warning: " << w << "\n";  // the loader names the file
}

double median(std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace cli
