// cache_command.cpp: clraster cache info|clear|warm: the on-disk cache of compiled programs
// (host/pipeline/program_cache.h).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "cli/cli_common.h"
#include "common/error.h"
#include "pipeline/opencl_device.h"
#include "pipeline/program_cache.h"
#include "pipeline/renderer.h"
#include "scene/camera.h"
#include "scene/gltf_loader.h"
#include "scene/synthetic_scenes.h"

namespace cli {

using clr::Error;

namespace {

// The size warm renders at: small, since only the programs matter.
constexpr int kWarmSize = 64;
// What stands for every scene when warming the general program: it is built the same for all.
constexpr const char* kGeneralProgramScene = "sphere:8";

struct WarmArgs {
    std::vector<std::string> scenes, synthetic;
    std::string device;
};

std::string directory_text(const clr::ProgramCacheInfo& info) {
    return info.directory.empty() ? std::string("none (CLRASTER_CACHE_DIR is empty: the cache is off)")
                                  : info.directory.string();
}

int run_info() {
    const clr::ProgramCacheInfo info = clr::program_cache_info();
    std::printf("directory  %s\n", directory_text(info).c_str());
    std::printf("entries    %zu\n", info.entries);
    std::printf("bytes      %llu\n", static_cast<unsigned long long>(info.bytes));
    // One line per cached program: its group, key, size, the compile that wrote it, its options.
    if (!info.programs.empty())
        std::printf("%-9s %-16s %10s %12s  %s\n", "program", "key", "bytes", "compile", "options");
    for (const clr::CachedProgram& p : info.programs) {
        char compile[32] = "?";
        if (p.compile_ms >= 0.0) std::snprintf(compile, sizeof compile, "%.1f ms", p.compile_ms);
        std::printf("%-9s %-16s %10llu %12s  %s\n", p.group.c_str(), p.key.c_str(),
                    static_cast<unsigned long long>(p.bytes), compile, p.options.c_str());
    }
    return 0;
}

int run_clear() {
    const clr::ProgramCacheInfo removed = clr::clear_program_cache();
    std::printf("removed %zu %s (%llu bytes) from %s\n", removed.entries,
                removed.entries == 1 ? "program" : "programs", static_cast<unsigned long long>(removed.bytes),
                directory_text(removed).c_str());
    return 0;
}

// Loads `scene` with `settings` and renders one frame, so the program and the device compiler's
// per-size kernels are both cached; prints which program it was and whether it was compiled.
void warm_one(clr::Renderer& renderer, const clr::Scene& scene, const std::string& label,
              const clr::RenderSettings& settings) {
    renderer.load(scene, settings);
    renderer.render(clr::make_view(scene, clr::kAutoCamera, settings.width, settings.height));
    std::string compiled;
    for (const clr::ProgramBuild& b : renderer.program_builds())
        if (b.source == clr::ProgramSource::Compiled)
            compiled += std::string(compiled.empty() ? "" : ",") + clr::program_group_name(b.group);
    std::printf(
        "%-28s %-10s %-12s %-9s %9.1f ms  %s\n", label.c_str(),
        settings.general_kernels ? "any" : clr::find_setting_option("light")->format(settings).c_str(),
        renderer.general_program() ? "general" : "specialised",
        renderer.program_from_cache() ? "cached" : "compiled", renderer.compile_ms(), compiled.c_str());
}

int run_warm(const WarmArgs& args) {
    const auto start = std::chrono::steady_clock::now();
    struct Source {
        std::string label, path, synthetic;
    };
    std::vector<Source> sources;
    for (const std::string& path : args.scenes) sources.push_back({path, path, ""});
    for (const std::string& spec : args.synthetic) sources.push_back({spec, "", spec});
    // Every scene is read before anything compiles, so a bad path fails at once.
    std::vector<clr::Scene> scenes;
    for (const Source& s : sources) {
        scenes.push_back(s.path.empty() ? clr::make_synthetic_scene(s.synthetic, kWarmSize, kWarmSize)
                                        : clr::load_gltf(s.path));
        print_warnings(scenes.back());
        clr::validate_scene(scenes.back());
    }
    if (clr::program_cache_directory().empty())
        throw Error("cache warm: CLRASTER_CACHE_DIR is empty, so the program cache is off");
    const clr::DeviceInfo device = clr::select_device(args.device);
    std::printf("%-28s %-10s %-12s %-9s %12s  %s\n", "scene", "light", "program", "", "compile", "built now");
    clr::Renderer renderer(device);
    clr::RenderSettings settings;
    settings.width = settings.height = kWarmSize;
    for (size_t i = 0; i < scenes.size(); ++i)
        for (const auto& [word, mode] : clr::light_words()) {
            settings.light = mode;
            warm_one(renderer, scenes[i], sources[i].label, settings);
        }
    clr::RenderSettings general = settings;
    general.light = clr::LightMode::Scene;
    general.general_kernels = true;
    warm_one(renderer, clr::make_synthetic_scene(kGeneralProgramScene, kWarmSize, kWarmSize),
             "(general program)", general);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("total %.1f s on %s\n", seconds, device.label().c_str());
    return 0;
}

}  // namespace

CommandRun define_cache(CLI::App& command) {
    command.footer(
        "The cache is $CLRASTER_CACHE_DIR, else $XDG_CACHE_HOME/clraster, else ~/.cache/clraster.");
    command.require_subcommand(0, 1);
    CLI::App* info = command.add_subcommand("info", "the cache's directory, its entries and their bytes")
                         ->group("commands");
    info->set_help_flag("-h,--help", "this text");
    CLI::App* clear = command.add_subcommand("clear", "remove every cached program and say what was removed")
                          ->group("commands");
    clear->set_help_flag("-h,--help", "this text");
    CLI::App* warm = command
                         .add_subcommand("warm",
                                         "compile and cache every program the scenes need (each in both "
                                         "--light modes) and the general one")
                         ->group("commands");
    warm->set_help_flag("-h,--help", "this text");
    auto args = std::make_shared<WarmArgs>();
    add_positional(*warm, "SCENE", args->scenes, ".gltf or .glb file");
    warm->add_option("--synthetic", args->synthetic,
                     "also a built-in scene: sphere:N, quads:L[:tex]; repeatable")
        ->type_name("SPEC")
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
        ->allow_extra_args(false);
    warm->add_option("--device", args->device,
                     "OpenCL device: index or part of its name (see 'clraster devices')")
        ->type_name("D");
    warm->footer(
        "Each scene is loaded at 64x64 with default settings and one frame is rendered, so both\n"
        "clraster's cache and the OpenCL compiler's own hold what a render of it needs. Without SCENE,\n"
        "only the general program (--kernels general, the same for every scene).");
    return [info, clear, warm, args]() -> int {
        if (info->parsed()) return run_info();
        if (clear->parsed()) return run_clear();
        if (warm->parsed()) return run_warm(*args);
        throw Error("cache: expected info, clear or warm (see clraster cache --help)");
    };
}

}  // namespace cli
