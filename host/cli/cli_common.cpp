// cli_common.cpp: the settings-table options, value parsing and scene loading shared by the
// clraster commands.
#include "cli/cli_common.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>

#include "common/error.h"
#include "output/image_output.h"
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
    add_text_option(command, options.camera, "--camera", "auto|N",
                    "auto-fit camera (default) or the scene's glTF camera N");
}

int read_settings_options(const SettingsOptions& options, clr::RenderSettings& settings) {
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
    if (!options.camera.given() || options.camera.text == "auto") return clr::kAutoCamera;
    return parse_int(options.camera.text, "--camera", 0, 1 << 30);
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
