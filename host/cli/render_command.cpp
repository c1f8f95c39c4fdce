// render_command.cpp: clraster render SCENE -o OUT.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_common.h"
#include "common/error.h"
#include "common/json_reader.h"
#include "output/aov.h"
#include "output/image_output.h"
#include "pipeline/opencl_device.h"
#include "pipeline/renderer.h"
#include "scene/camera.h"
#include "scene/textures.h"

namespace cli {

using clr::Error;

namespace {

// The render passes' section of --help.
const char* kRenderPassesHelp =
    "render passes (--aov); empty pixels show no opaque surface:\n"
    "  depth     linear eye depth (+inf where empty) and window z (0 near .. 1 far, 1 where empty)\n"
    "  normal    world-space unit shading normal (back faces negated; 0 where empty)\n"
    "  triangle  visible triangle's index over all draws in draw order (0xFFFFFFFF where empty)\n"
    "  material  glTF material index (0xFFFFFFFE: default material; 0xFFFFFFFF where empty)\n"
    "  coverage  triangles passing the edge test at the pixel, whatever their depth\n"
    "  .exr OUT: extra channels of OUT: depth.Z depth.window N.X N.Y N.Z (float), id.triangle\n"
    "            id.material coverage (32-bit uint)\n"
    "  otherwise one 16-bit PNG per pass, OUT-STEM.PASS.png:\n"
    "    depth.png         65535 x depth / far plane (/ farthest visible depth if the far plane is\n"
    "                      infinite), 0 where empty; depth-window.png: 65535 x window z\n"
    "    normal.png        RGB 65535 x (n + 1) / 2, 0 where empty\n"
    "    triangle.png, material.png  (id + 1) & 0xFFFF, so 0 where empty\n"
    "    coverage.png      the raw count\n"
    "\n"
    "Without --kernels, a scene whose specialised program is not cached yet renders with the cached\n"
    "general program when there is one (the same image, no compile wait); --kernels decides.";

// Everything `render` reads from the command line.
struct RenderArgs {
    std::string scene, synthetic, device;
    TextOption output, aov, frames, stats, png_compression, exr_compression;
    SettingsOptions settings;
    PoseOptions pose;
};

// Wall time of each phase of one render, in order, for --stats: where a first run's time goes.
class PhaseClock {
  public:
    void end(const char* phase) {
        const auto now = std::chrono::steady_clock::now();
        phases_.push_back({phase, std::chrono::duration<double, std::milli>(now - last_).count()});
        last_ = now;
    }
    // Splits `ms` of the phase just ended off into a phase of its own, placed before it.
    void split_last(const char* phase, double ms) {
        phases_.back().second -= ms;
        phases_.insert(phases_.end() - 1, {phase, ms});
    }
    const std::vector<std::pair<const char*, double>>& phases() const { return phases_; }

  private:
    std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
    std::vector<std::pair<const char*, double>> phases_;
};

int run_render(const RenderArgs& args) {
    PhaseClock clock;
    const std::string output = checked_output_path(args.output.text, "render");
    std::vector<clr::AovPass> aovs;
    if (args.aov.given()) {
        try {
            aovs = clr::parse_aov_list(args.aov.text);
        } catch (const Error& e) {
            throw Error(std::string("--aov ") + e.what());
        }
    }
    for (const std::string& file : clr::frame_output_files(output, aovs)) clr::check_output_path(file);

    clr::RenderSettings settings;
    const clr::batch::CameraSpec camera = read_settings_options(args.settings, settings);
    if (!aovs.empty() && settings.samples > 1)
        throw Error("--aov: render passes need --samples 1 (they are per sample, not per pixel)");
    const int frames = args.frames.given() ? parse_int(args.frames.text, "--frames", 1, 100000) : 1;
    const bool stats = args.stats.given();
    const bool stats_json = stats && args.stats.text == "json";
    if (stats && !stats_json && !args.stats.text.empty())
        throw Error("--stats '" + args.stats.text + "': expected nothing or json");
    clr::ImageWriteOptions write_options;
    if (args.png_compression.given())
        write_options.png_compression = parse_int(args.png_compression.text, "--png-compression", 0, 9);
    if (args.exr_compression.given())
        write_options.exr_compression = exr_compression(args.exr_compression.text);

    clock.end("arguments");
    clr::Scene scene = load_scene(args.scene, args.synthetic, settings.width, settings.height);
    print_warnings(scene);
    apply_pose_options(args.pose, scene);
    clr::View view = clr::batch::make_frame_view(scene, camera, 0, settings.width, settings.height);
    clock.end("scene load");
    clr::DeviceInfo device = clr::select_device(args.device);
    clr::Renderer renderer(device);
    clock.end("device");
    // One render should not wait for a compile the cached general program makes unnecessary,
    // unless --kernels chose the program.
    if (!args.settings.values.at("kernels").given())
        renderer.set_program_policy(clr::ProgramPolicy::PreferCached);
    renderer.load(scene, settings);
    clock.end("upload");
    clock.split_last("programs", renderer.compile_ms());

    // An EXR output reads linear colour: the frames shade it once, not 8-bit colour first.
    renderer.set_linear_readback(clr::encoding_for_path(output) == clr::ImageEncoding::LinearFloat);
    renderer.render(view);  // warm-up: first launches pay PoCL's per-size specialisation
    clock.end("first frame");
    std::vector<double> frame_ms, kernels_ms, host_gap_ms;
    std::map<std::string, std::vector<double>> stage_ms;
    std::vector<std::string> stage_order;
    // Per stage, its kernels in order and each kernel's times over the frames.
    std::map<std::string, std::vector<std::string>> kernel_order;
    std::map<std::string, std::map<std::string, std::vector<double>>> kernel_ms;
    if (frames > 1 || stats) {
        for (int i = 0; i < frames; ++i) {
            clr::FrameTimes t = renderer.render(view);
            frame_ms.push_back(t.frame_ms);
            kernels_ms.push_back(t.kernels_ms);
            host_gap_ms.push_back(t.host_gap_ms);
            for (const clr::StageTime& s : t.stages) {
                if (!stage_ms.count(s.stage)) stage_order.push_back(s.stage);
                stage_ms[s.stage].push_back(s.ms);
                for (const clr::KernelTime& k : s.kernels) {
                    if (!kernel_ms[s.stage].count(k.kernel)) kernel_order[s.stage].push_back(k.kernel);
                    kernel_ms[s.stage][k.kernel].push_back(k.ms);
                }
            }
        }
    }

    if (!frame_ms.empty()) clock.end("timed frames");

    const int w = settings.width, h = settings.height;
    // Colour and passes; readback_ms covers both.
    const clr::OutputTimes output_times =
        clr::write_frame_outputs(renderer, view, clr::SceneAovTables(scene), aovs, output, write_options);
    const double readback_ms = output_times.readback_ms;
    clock.end("write");
    clock.split_last("readback", readback_ms);
    if (stats_json) {
        using clr::json::Json;
        Json j = Json::object();
        j["frame_ms_median"] = median(frame_ms);
        j["frame_ms_min"] = frame_ms.empty() ? 0.0 : *std::min_element(frame_ms.begin(), frame_ms.end());
        j["frames"] = frame_ms.size();
        j["kernels_ms_median"] = median(kernels_ms);
        j["host_gap_ms_median"] = median(host_gap_ms);
        j["compile_ms"] = renderer.compile_ms();
        j["program"] = renderer.general_program() ? "general" : "specialised";
        j["program_from_cache"] = renderer.program_from_cache();
        Json programs = Json::object();
        for (const clr::ProgramBuild& b : renderer.program_builds()) {
            Json program = Json::object();
            program["source"] = clr::program_source_name(b.source);
            program["ms"] = b.ms;
            program["options"] = b.options;
            programs[clr::program_group_name(b.group)] = program;
        }
        j["programs"] = programs;
        j["upload_ms"] = renderer.upload_ms();
        j["readback_ms"] = readback_ms;
        Json phases = Json::object();
        for (const auto& [phase, ms] : clock.phases()) phases[phase] = ms;
        j["phases_ms"] = phases;
        Json stages = Json::object();
        for (const std::string& s : stage_order) stages[s] = median(stage_ms[s]);
        j["stages"] = stages;
        Json stage_kernels = Json::object();
        for (const std::string& s : stage_order) {
            Json kernels = Json::object();
            for (const std::string& k : kernel_order[s]) kernels[k] = median(kernel_ms[s][k]);
            stage_kernels[s] = kernels;
        }
        j["stage_kernels"] = stage_kernels;
        j["triangles"] = renderer.triangle_count();
        j["vertices"] = renderer.vertex_count();
        j["lines_and_points"] = renderer.line_and_point_count();
        j["width"] = w;
        j["height"] = h;
        j["samples"] = settings.samples;
        j["device_bytes"] = renderer.device_bytes();
        j["texel_bytes"] = renderer.texel_bytes();
        j["device"] = device.device_name;
        j["scene"] = scene.source;
        std::cout << clr::json::dump(j, -1) << "\n";
    } else if (stats) {
        std::printf("device       %s\n", device.label().c_str());
        std::printf("scene        %s: %llu triangles, %llu segments, %llu points, %dx%d\n",
                    scene.source.c_str(), static_cast<unsigned long long>(renderer.triangle_count()),
                    static_cast<unsigned long long>(scene.line_count()),
                    static_cast<unsigned long long>(scene.point_count()), w, h);
        std::printf("program      %s, %s (%.2f ms)\n", renderer.general_program() ? "general" : "specialised",
                    renderer.program_from_cache() ? "cached" : "compiled", renderer.compile_ms());
        for (const clr::ProgramBuild& b : renderer.program_builds())
            std::printf("  %-18s %-9s %9.2f ms\n", clr::program_group_name(b.group),
                        clr::program_source_name(b.source), b.ms);
        std::printf("upload       %.2f ms\n", renderer.upload_ms());
        if (renderer.texel_bytes())
            std::printf(
                "textures     %.2f MiB of texels, every mip level (colour 16-bit linear RGBA, "
                "data 8-bit with the channels read)\n",
                double(renderer.texel_bytes()) / (1024.0 * 1024.0));
        for (const std::string& s : stage_order) {
            std::printf("  %-18s %9.3f ms (median)\n", s.c_str(), median(stage_ms[s]));
            for (const std::string& k : kernel_order[s])
                std::printf("    %-25s %9.3f ms\n", k.c_str(), median(kernel_ms[s][k]));
        }
        std::printf("frame        %.3f ms median, %.3f ms min over %zu frames\n", median(frame_ms),
                    *std::min_element(frame_ms.begin(), frame_ms.end()), frame_ms.size());
        std::printf("  kernels    %.3f ms median (the commands above, summed per frame)\n",
                    median(kernels_ms));
        std::printf("  host gap   %.3f ms median (frame minus kernels: enqueueing, launch latency, waits)\n",
                    median(host_gap_ms));
        std::printf("readback     %.2f ms\n", readback_ms);
        std::printf("phases       wall time since the command started\n");
        for (const auto& [phase, ms] : clock.phases()) std::printf("  %-18s %9.2f ms\n", phase, ms);
    }
    return 0;
}

}  // namespace

CommandRun define_render(CLI::App& command) {
    auto args = std::make_shared<RenderArgs>();
    add_scene_options(command, args->scene, args->synthetic);
    add_text_option(command, args->output, "-o,--output", "OUT",
                    ".png .jpg .tif .bmp .tga (8-bit sRGB) or .exr (linear float)");
    add_settings_options(command, args->settings);
    add_pose_options(command, args->pose);
    command
        .add_option("--device", args->device,
                    "OpenCL device: index or part of its name (see 'clraster devices')")
        ->type_name("D");
    add_text_option(command, args->aov, "--aov", "PASS[,PASS]",
                    "render passes beside the colour: depth, normal, triangle, material, coverage, or all "
                    "(see below)");
    add_text_option(command, args->frames, "--frames", "N",
                    "render N timed frames after one warm-up frame (default 1)");
    add_text_option(command, args->stats, "--stats", "[json]",
                    "stage and kernel times, frame time (median, min), the program and its compile time; "
                    "json: one JSON object");
    args->stats.option->expected(0, 1);
    add_compression_options(command, args->png_compression, args->exr_compression, " (default 1)",
                            " (default zip)");
    command.footer(kRenderPassesHelp);
    return [args] { return run_render(*args); };
}

}  // namespace cli
