// cli_common.h: what the clraster commands share: option parsing, scene loading, small helpers.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "pipeline/renderer.h"
#include "scene/scene.h"

namespace cli {

// Flags with one value, flags with an optional value, and positional arguments.
struct Args {
    std::vector<std::string> positional;
    std::map<std::string, std::string> options;
    bool help = false;
};

// Parses argv[first..]; throws clr::Error for unknown options or a missing value.
Args parse_args(int argc, char** argv, int first, const std::vector<std::string>& with_value,
                const std::vector<std::string>& optional_value);

int parse_int(const std::string& text, const std::string& what, long lo, long hi);
float parse_float(const std::string& text, const std::string& what);

// -o/--output, checked to be writable; throws "<command>: no output file (-o OUT)" without one.
std::string output_path(const Args& args, const std::string& command);

// The render options of settings/render_settings.h the command accepted (into settings; 64
// samples only with allow_64_samples) and --camera (its return value: an index, or
// clr::kAutoCamera).
int parse_frame_options(const Args& args, clr::RenderSettings& settings, bool allow_64_samples = false);

// SCENE (a .gltf/.glb path) or --synthetic SPEC.
clr::Scene load_scene(const Args& args, int width, int height);
void print_warnings(const clr::Scene& scene);

double median(std::vector<double> v);

// The commands; each returns the exit status.
int command_render(int argc, char** argv);
int command_batch(int argc, char** argv);
int command_merge_reports(int argc, char** argv);
int command_info(int argc, char** argv);
int command_devices(int argc, char** argv);
int command_check_devices(int argc, char** argv);
int command_reference_render(int argc, char** argv);  // hidden; scripts/accuracy-report uses it

}  // namespace cli
