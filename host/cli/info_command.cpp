// info_command.cpp: clraster info SCENE.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_common.h"
#include "common/error.h"
#include "output/image_output.h"
#include "pipeline/opencl_device.h"
#include "pipeline/renderer.h"
#include "scene/camera.h"

namespace cli {

using clr::Error;

namespace {

struct InfoArgs {
    std::string scene, synthetic;
    TextOption width, height;
};

int run_info(const InfoArgs& args) {
    const int w = args.width.given() ? parse_int(args.width.text, "--width", 1, CLR_MAX_VIEWPORT) : 1024;
    const int h = args.height.given() ? parse_int(args.height.text, "--height", 1, CLR_MAX_VIEWPORT) : 768;
    clr::Scene scene = load_scene(args.scene, args.synthetic, w, h);
    print_warnings(scene);
    glm::vec3 lo(0.0f), hi(0.0f);
    bool has_bounds = scene.bounds(lo, hi);
    std::printf("scene       %s\n", scene.source.c_str());
    std::printf("triangles   %llu\n", static_cast<unsigned long long>(scene.triangle_count()));
    std::printf("vertices    %llu (transformed, over all draws)\n",
                static_cast<unsigned long long>(scene.vertex_count()));
    std::printf("meshes      %zu primitives in %zu draws\n", scene.meshes.size(), scene.draws.size());
    std::printf("lines       %llu segments\n", static_cast<unsigned long long>(scene.line_count()));
    std::printf("points      %llu\n", static_cast<unsigned long long>(scene.point_count()));
    std::printf("materials   %zu\n", scene.materials.size());
    for (size_t i = 0; i < scene.materials.size(); ++i) {
        const clr::Material& m = scene.materials[i];
        std::printf("  %zu %-20s base (%.3g %.3g %.3g %.3g) roughness %.3g%s%s%s\n", i, m.name.c_str(),
                    m.base_color.r, m.base_color.g, m.base_color.b, m.base_color.a, m.roughness,
                    m.double_sided ? " double-sided" : "",
                    m.alpha_mode == clr::AlphaMode::Mask    ? " MASK"
                    : m.alpha_mode == clr::AlphaMode::Blend ? " BLEND"
                                                            : "",
                    m.base_color_texture >= 0 ? " textured" : "");
    }
    std::printf("textures    %zu\n", scene.textures.size());
    for (size_t i = 0; i < scene.textures.size(); ++i)
        std::printf("  %zu %s %dx%d\n", i, scene.textures[i].name.c_str(), scene.textures[i].width,
                    scene.textures[i].height);
    std::printf("cameras     %zu\n", scene.cameras.size());
    for (size_t i = 0; i < scene.cameras.size(); ++i)
        std::printf("  %zu %s %s\n", i, scene.cameras[i].name.c_str(),
                    scene.cameras[i].type == clr::Camera::Type::Perspective ? "perspective" : "orthographic");
    std::printf("lights      %zu\n", scene.lights.size());
    for (size_t i = 0; i < scene.lights.size(); ++i) {
        const clr::Light& l = scene.lights[i];
        std::printf("  %zu %s %s intensity %.3g\n", i, l.name.c_str(),
                    l.type == clr::Light::Type::Directional ? "directional"
                    : l.type == clr::Light::Type::Point     ? "point"
                                                            : "spot",
                    l.intensity);
    }
    if (has_bounds)
        std::printf("bounds      (%.6g, %.6g, %.6g) .. (%.6g, %.6g, %.6g)\n", lo.x, lo.y, lo.z, hi.x, hi.y,
                    hi.z);
    else
        std::printf("bounds      none\n");
    return 0;
}

}  // namespace

CommandRun define_info(CLI::App& command) {
    auto args = std::make_shared<InfoArgs>();
    command.description("prints triangles, meshes, materials, textures, cameras, lights and world bounds");
    add_scene_options(command, args->scene, args->synthetic);
    add_text_option(command, args->width, "--width", "W",
                    "image width a synthetic scene is built for (default 1024)");
    add_text_option(command, args->height, "--height", "H",
                    "image height a synthetic scene is built for (default 768)");
    return [args] { return run_info(*args); };
}

}  // namespace cli
