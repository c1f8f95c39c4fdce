// render_command.cpp: clraster render SCENE -o OUT.
#include <algorithm>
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

namespace cli {

using clr::Error;

namespace {

const char* kRenderUsage =
    "usage: clraster render SCENE -o OUT [options]\n"
    "       clraster render --synthetic SPEC -o OUT [options]\n"
    "\n"
    "  SCENE                 .gltf or .glb file\n"
    "  --synthetic SPEC      a built-in scene: sphere:N, quads:L (CONVENTIONS.md)\n"
    "  -o, --output OUT      .png .jpg .tif .bmp .tga (8-bit sRGB) or .exr (linear float)\n"
    "  --width W --height H  image size in pixels (default 1024 x 768)\n"
    "  --samples 1|4|16      samples per pixel on an ordered 1x1, 2x2 or 4x4 grid, each shaded and\n"
    "                        box-filtered in linear light (default 1); W and H times 1, 2 or 4 must\n"
    "                        not exceed 16384; --aov needs 1\n"
    "  --camera auto|N       auto-fit camera (default) or the scene's glTF camera N\n"
    "  --light scene|headlight\n"
    "                        scene: the scene's lights (a headlight if none), vertex colours and\n"
    "                        emissive (default); headlight: exactly the reference conventions\n"
    "  --shading phong|gouraud|flat\n"
    "                        per-fragment lighting (default), per-vertex lighting interpolated, or\n"
    "                        per-vertex lighting of each triangle's first vertex\n"
    "  --specular on|off     off: Lambert only\n"
    "  --filter sampler|nearest|bilinear|trilinear\n"
    "                        texture filtering: the glTF samplers' (default; trilinear with\n"
    "                        --light headlight), or one filter for every texture\n"
    "  --kernels specialized|general\n"
    "                        kernels built for what the scene needs (default), or one program\n"
    "                        with every feature decided at run time (same image)\n"
    "  --attenuation KC,KL,KQ  point/spot light attenuation 1/(kc + kl c + kq c^2) (default 0,0,1)\n"
    "  --ambient A           ambient factor (default 0.1)\n"
    "  --device D            OpenCL device: index or part of its name (see 'clraster devices')\n"
    "  --coverage auto|binned|atomic|atomic32\n"
    "                        binned: triangles binned to 8x8 tiles, each tile resolved privately\n"
    "                        (auto on CPUs); atomic: one 64-bit atomic min per fragment (auto\n"
    "                        elsewhere); atomic32: the two-pass 32-bit fallback. Same image.\n"
    "  --shading-width auto|1|8|16\n"
    "                        pixels per shading work-item: runs of 8 or 16 in SIMD vectors (auto\n"
    "                        on CPUs), or one (auto elsewhere). Same image.\n"
    "  --aov PASS[,PASS]     render passes beside the colour: depth, normal, triangle, material,\n"
    "                        coverage, or all (see below)\n"
    "  --frames N            render N timed frames after one warm-up frame (default 1)\n"
    "  --stats [json]        stage and kernel times, frame time (median, min); json: one JSON object\n"
    "\n"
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
    "    coverage.png      the raw count\n";

}  // namespace

int command_render(int argc, char** argv) {
    Args args = parse_args(argc, argv, 2,
                           {"-o", "--output", "--width", "--height", "--camera", "--light", "--device",
                            "--frames", "--synthetic", "--aov", "--coverage", "--shading", "--specular",
                            "--filter", "--kernels", "--attenuation", "--ambient", "--samples",
                            "--shading-width"},
                           {"--stats"});
    if (args.help) {
        std::cout << kRenderUsage;
        return 0;
    }
    std::string output = output_path(args, "render");
    std::vector<clr::AovPass> aovs;
    if (args.options.count("--aov")) {
        try {
            aovs = clr::parse_aov_list(args.options["--aov"]);
        } catch (const Error& e) {
            throw Error(std::string("--aov ") + e.what());
        }
    }
    for (const std::string& file : clr::frame_output_files(output, aovs)) clr::check_output_path(file);

    clr::RenderSettings settings;
    const int camera_index = parse_frame_options(args, settings);
    if (!aovs.empty() && settings.samples > 1)
        throw Error("--aov: render passes need --samples 1 (they are per sample, not per pixel)");
    int frames =
        args.options.count("--frames") ? parse_int(args.options["--frames"], "--frames", 1, 100000) : 1;
    bool stats = args.options.count("--stats") > 0;
    bool stats_json = stats && args.options["--stats"] == "json";
    if (stats && !stats_json && !args.options["--stats"].empty())
        throw Error("--stats '" + args.options["--stats"] + "': expected nothing or json");

    clr::Scene scene = load_scene(args, settings.width, settings.height);
    print_warnings(scene);
    clr::View view = clr::make_view(scene, camera_index, settings.width, settings.height);
    clr::DeviceInfo device = clr::select_device(args.options["--device"]);
    clr::Renderer renderer(device);
    renderer.load(scene, settings);

    renderer.render(view);  // warm-up: first launches pay PoCL's per-size specialisation
    std::vector<double> frame_ms;
    std::map<std::string, std::vector<double>> stage_ms;
    std::vector<std::string> stage_order;
    // Per stage, its kernels in order and each kernel's times over the frames.
    std::map<std::string, std::vector<std::string>> kernel_order;
    std::map<std::string, std::map<std::string, std::vector<double>>> kernel_ms;
    if (frames > 1 || stats) {
        for (int i = 0; i < frames; ++i) {
            clr::FrameTimes t = renderer.render(view);
            frame_ms.push_back(t.frame_ms);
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

    const int w = settings.width, h = settings.height;
    // Colour and passes; readback_ms covers both.
    const double readback_ms =
        clr::write_frame_outputs(renderer, view, clr::SceneAovTables(scene), aovs, output).readback_ms;
    if (stats_json) {
        using clr::json::Json;
        Json j = Json::object();
        j["frame_ms_median"] = median(frame_ms);
        j["frame_ms_min"] = frame_ms.empty() ? 0.0 : *std::min_element(frame_ms.begin(), frame_ms.end());
        j["frames"] = frame_ms.size();
        j["compile_ms"] = renderer.compile_ms();
        j["program_from_cache"] = renderer.program_from_cache();
        j["upload_ms"] = renderer.upload_ms();
        j["readback_ms"] = readback_ms;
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
        j["width"] = w;
        j["height"] = h;
        j["samples"] = settings.samples;
        j["device_bytes"] = renderer.device_bytes();
        j["device"] = device.device_name;
        j["scene"] = scene.source;
        std::cout << clr::json::dump(j, -1) << "\n";
    } else if (stats) {
        std::printf("device       %s\n", device.label().c_str());
        std::printf("scene        %s: %llu triangles, %dx%d\n", scene.source.c_str(),
                    static_cast<unsigned long long>(renderer.triangle_count()), w, h);
        std::printf("compile      %.2f ms%s\n", renderer.compile_ms(),
                    renderer.program_from_cache() ? " (cached)" : "");
        std::printf("upload       %.2f ms\n", renderer.upload_ms());
        for (const std::string& s : stage_order) {
            std::printf("  %-18s %9.3f ms (median)\n", s.c_str(), median(stage_ms[s]));
            for (const std::string& k : kernel_order[s])
                std::printf("    %-25s %9.3f ms\n", k.c_str(), median(kernel_ms[s][k]));
        }
        std::printf("frame        %.3f ms median, %.3f ms min over %zu frames\n", median(frame_ms),
                    *std::min_element(frame_ms.begin(), frame_ms.end()), frame_ms.size());
        std::printf("readback     %.2f ms\n", readback_ms);
    }
    return 0;
}

}  // namespace cli
