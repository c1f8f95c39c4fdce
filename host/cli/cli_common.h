// cli_common.h: what the clraster commands share: their CLI11 definitions, the render options of
// the settings table, scene loading and small helpers.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "batch/job.h"
#include "pipeline/renderer.h"
#include "scene/scene.h"

namespace cli {

// What runs a command once its options are parsed; returns the exit status.
using CommandRun = std::function<int()>;

// The whole command line: every command as a subcommand of the returned app, with `runs` filled
// with what runs each. Its --help and each command's are generated from these definitions.
std::unique_ptr<CLI::App> make_app(std::map<const CLI::App*, CommandRun>& runs);

// Parses argv and runs the chosen command: help and version on stdout (exit 0), every problem
// as one line "clraster: <problem>" on stderr (exit 1).
int run_command_line(int argc, char** argv);

// The commands' definitions: each adds its options to `command` and returns what runs it.
CommandRun define_render(CLI::App& command);
CommandRun define_batch(CLI::App& command);
CommandRun define_merge_reports(CLI::App& command);
CommandRun define_info(CLI::App& command);
CommandRun define_devices(CLI::App& command);
CommandRun define_check_devices(CLI::App& command);
CommandRun define_cache(CLI::App& command);
CommandRun define_reference_render(CLI::App& command);  // hidden; scripts/accuracy-report uses it

// A value the command reads after parsing: the text as given and whether it was given at all.
struct TextOption {
    std::string text;
    CLI::Option* option = nullptr;
    bool given() const { return option && option->count() > 0; }
};
// Adds --NAME VALUE_FORM (or "-o,--output": the names CLI11 takes) reading into `into`.
void add_text_option(CLI::App& command, TextOption& into, const std::string& names,
                     const std::string& value_form, const std::string& help);

// The render options of settings/render_settings.h, one CLI11 option per table entry (help from
// the entry), each value read after parsing by the entry's own parse, so messages match batch
// jobs'. Held by pointer: the options point into it.
struct SettingsOptions {
    std::map<std::string, TextOption> values;  // by table name
    TextOption camera, fov, znear, zfar;       // --camera and the look-at camera's --fov --near --far
    bool allow_64_samples = false;             // the oracle's 8x8 grid
};
// Adds every table option (or those named in `only`), --camera, --fov, --near and --far.
void add_settings_options(CLI::App& command, SettingsOptions& options,
                          const std::vector<std::string>& only = {});
// Reads the given values into `settings` and checks what depends on several of them; returns
// the camera: --camera auto (the default), N (the scene's glTF camera N) or
// lookat:EX,EY,EZ,TX,TY,TZ[,UX,UY,UZ] with --fov DEG --near N --far F, the look-at camera of
// batch jobs (make_frame_view renders it). Throws clr::Error "--NAME 'TEXT': problem".
clr::batch::CameraSpec read_settings_options(const SettingsOptions& options, clr::RenderSettings& settings);

// --animation N|NAME and --time SECONDS: which animation poses the scene, and when.
struct PoseOptions {
    TextOption animation, time;
};
void add_pose_options(CLI::App& command, PoseOptions& options);
// Poses `scene` as the options ask (pose_scene): at rest without either; --animation alone at
// the animation's first key; --time alone with the scene's only animation (an error when it has
// none or several). Throws clr::Error naming the option.
void apply_pose_options(const PoseOptions& options, clr::Scene& scene);

int parse_int(const std::string& text, const std::string& what, long lo, long hi);
float parse_float(const std::string& text, const std::string& what);

// --png-compression 0..9 and --exr-compression NAME; each help ends with its `*_note`.
void add_compression_options(CLI::App& command, TextOption& png, TextOption& exr, const std::string& png_note,
                             const std::string& exr_note);
// --exr-compression: NAME if it is one of clr::exr_compressions(), else a one-line clr::Error.
std::string exr_compression(const std::string& name);
std::string exr_compression_form();  // "none|rle|zip|...", for --help

// OUT, checked to be writable; throws "<command>: no output file (-o OUT)" when empty.
std::string checked_output_path(const std::string& output, const std::string& command);

// A positional argument (no value form in --help: its name says it).
template <typename T>
void add_positional(CLI::App& command, const std::string& name, T& into, const std::string& help) {
    command.add_option(name, into, help)->type_name("");
}

// The positional SCENE (a .gltf/.glb path) and --synthetic SPEC, read by load_scene.
void add_scene_options(CLI::App& command, std::string& scene, std::string& synthetic);
// SCENE (a .gltf/.glb path) or --synthetic SPEC.
clr::Scene load_scene(const std::string& scene_path, const std::string& synthetic, int width, int height);
void print_warnings(const clr::Scene& scene);

double median(std::vector<double> v);

}  // namespace cli
