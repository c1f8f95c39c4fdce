// cli_common.cpp: option parsing and scene loading for the clraster commands.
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

Args parse_args(int argc, char** argv, int first, const std::vector<std::string>& with_value,
                const std::vector<std::string>& optional_value) {
    Args args;
    for (int i = first; i < argc; ++i) {
        std::string a = argv[i];
        if (a == "--help" || a == "-h") {
            args.help = true;
        } else if (std::find(with_value.begin(), with_value.end(), a) != with_value.end()) {
            if (i + 1 >= argc) throw Error("option " + a + ": needs a value");
            args.options[a] = argv[++i];
        } else if (std::find(optional_value.begin(), optional_value.end(), a) != optional_value.end()) {
            bool has_value = i + 1 < argc && argv[i + 1][0] != '-';
            args.options[a] = has_value ? argv[++i] : "";
        } else if (a.size() > 1 && a[0] == '-') {
            throw Error("option " + a + ": unknown (see --help)");
        } else {
            args.positional.push_back(a);
        }
    }
    return args;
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

std::string output_path(const Args& args, const std::string& command) {
    auto o = args.options.find("-o");
    std::string output = o != args.options.end()          ? o->second
                         : args.options.count("--output") ? args.options.at("--output")
                                                          : std::string();
    if (output.empty()) throw Error(command + ": no output file (-o OUT)");
    clr::check_output_path(output);
    return output;
}

int parse_frame_options(const Args& args, clr::RenderSettings& settings, bool allow_64_samples) {
    // Every render option the command accepted (parse_args refused the others), from the table
    // batch jobs read too.
    for (const clr::SettingOption& option : clr::setting_options()) {
        auto given = args.options.find("--" + option.name);
        if (given == args.options.end()) continue;
        std::string problem = option.parse(given->second, settings);
        if (!problem.empty() && option.name == "samples")
            problem = clr::samples_problem(0, 1, 1, allow_64_samples);
        if (!problem.empty()) throw Error("--" + option.name + " '" + given->second + "': " + problem);
    }
    const auto [option, problem] = clr::settings_problem(settings, allow_64_samples);
    if (!option.empty()) throw Error("--" + option + " '" + args.options.at("--" + option) + "': " + problem);
    std::string camera = args.options.count("--camera") ? args.options.at("--camera") : "auto";
    return camera == "auto" ? clr::kAutoCamera : parse_int(camera, "--camera", 0, 1 << 30);
}

clr::Scene load_scene(const Args& args, int width, int height) {
    if (args.options.count("--synthetic")) {
        if (!args.positional.empty()) throw Error("give either SCENE or --synthetic, not both");
        return clr::make_synthetic_scene(args.options.at("--synthetic"), width, height);
    }
    if (args.positional.size() != 1) throw Error("expected one SCENE file (see --help)");
    return clr::load_gltf(args.positional[0]);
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
