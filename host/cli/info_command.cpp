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
    std::printf("animations  %zu\n", scene.animations.size());
    for (size_t i = 0; i < scene.animations.size(); ++i) {
        const clr::Animation& a = scene.animations[i];
        std::printf("  %zu %s %.3f .. %.3f s (%.3f s), %zu channel%s:", i,
                    a.name.empty() ? "(unnamed)" : a.name.c_str(), a.start, a.end, a.end - a.start,
                    a.channels.size(), a.channels.size() == 1 ? "" : "s");
        // Each target node once, with the paths animated on it, in channel order.
        std::vector<std::pair<int, std::string>> targets;
        for (const clr::AnimationChannel& c : a.channels) {
            static const char* const paths[] = {"translation", "rotation", "scale", "weights"};
            auto found = std::find_if(targets.begin(), targets.end(),
                                      [&](const auto& t) { return t.first == c.node; });
            if (found == targets.end()) found = targets.insert(targets.end(), {c.node, ""});
            found->second += std::string(found->second.empty() ? "" : "+") + paths[int(c.path)];
        }
        constexpr size_t kListed = 8;
        for (size_t t = 0; t < targets.size() && t < kListed; ++t) {
            const std::string& name = scene.nodes[size_t(targets[t].first)].name;
            std::printf("%s %s %s", t ? "," : "",
                        name.empty() ? ("node " + std::to_string(targets[t].first)).c_str() : name.c_str(),
                        targets[t].second.c_str());
        }
        if (targets.size() > kListed) std::printf(", ... (%zu nodes)", targets.size());
        std::printf("\n");
    }
    std::printf("skins       %zu\n", scene.skins.size());
    for (size_t i = 0; i < scene.skins.size(); ++i)
        std::printf("  %zu %s %zu joints\n", i, scene.skins[i].name.c_str(), scene.skins[i].joints.size());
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
    command.description(
        "prints triangles, meshes, materials, textures, cameras, lights, animations, skins and world bounds "
        "(at rest)");
    add_scene_options(command, args->scene, args->synthetic);
    add_text_option(command, args->width, "--width", "W",
                    "image width a synthetic scene is built for (default 1024)");
    add_text_option(command, args->height, "--height", "H",
                    "image height a synthetic scene is built for (default 768)");
    return [args] { return run_info(*args); };
}

}  // namespace cli
