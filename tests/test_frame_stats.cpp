// Frame statistics: every stage of a frame lists the kernels (and clears) it ran with their
// profiled times, on each coverage path, and `render --stats` prints that breakdown.
#include <catch2/catch.hpp>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "scene/synthetic_scenes.h"
#include "test_support.h"

namespace {

// The kernels each stage must list for a coverage path on this device.
std::vector<std::pair<std::string, std::set<std::string>>> expected_kernels(
    clr::CoveragePath path, bool int64_atomics, int shading_lanes, int setup_lanes, bool shade_whole_frame) {
    std::set<std::string> rasterize;
    switch (path) {
        case clr::CoveragePath::Atomic64:
            rasterize = {"fill_buffer", "rasterize_atomic"};
            break;
        case clr::CoveragePath::Atomic32:
            rasterize = {"fill_buffer", "rasterize_depth32", "rasterize_id32", "pack_visibility"};
            break;
        case clr::CoveragePath::Binned:
            rasterize = {"count_bins", "scan_bin_chunks", "scan_tiles", "scatter_bins", "rasterize_tiles"};
            if (int64_atomics) rasterize.insert("rasterize_small_triangles");
            break;
    }
    std::set<std::string> shade = {shading_lanes == 1 ? "shade_pixels_srgb8" : "shade_spans_srgb8"};
    if (!shade_whole_frame) shade.insert("fill_background_srgb8");
    return {{"vertex_transform", {"vertex_transform"}},
            {"setup_triangles",
             {setup_lanes == 1 ? "project_vertices" : "project_vertex_groups",
              setup_lanes == 1 ? "setup_triangles" : "setup_triangle_groups", "setup_attributes"}},
            {"rasterize", rasterize},
            {"shade_pixels", shade}};
}

}  // namespace

TEST_CASE("frame stats: each stage lists its kernels, each time >= 0, summing to the stage time",
          "[stats][pipeline]") {
    const clr::DeviceInfo device = test_support::test_device();
    // Small on the simulator: the breakdown, not the work, is under test.
    const bool simulator = test_support::running_on_simulator();
    const int w = simulator ? 24 : 96, h = simulator ? 16 : 64;
    clr::Scene scene = clr::make_synthetic_scene(simulator ? "sphere:200" : "sphere:2000", w, h);
    clr::View view = clr::make_view(scene, clr::kAutoCamera, w, h);
    for (clr::CoverageChoice choice :
         {clr::CoverageChoice::Atomic, clr::CoverageChoice::Atomic32, clr::CoverageChoice::Binned}) {
        const clr::CoveragePath path = clr::coverage_path_for(choice, device);
        INFO("coverage path " << int(path));
        clr::RenderSettings settings;
        settings.width = w;
        settings.height = h;
        settings.coverage = choice;
        clr::Renderer renderer(device);
        renderer.load(scene, settings);
        renderer.render(view);
        const clr::FrameTimes times = renderer.render(view);

        const auto expected = expected_kernels(
            path, device.int64_atomics, clr::shading_lanes_for(settings.shading_width, device),
            clr::setup_lanes_for(settings.setup_width, device), renderer.pipeline().shade_whole_frame);
        REQUIRE(times.stages.size() == expected.size());
        for (size_t i = 0; i < expected.size(); ++i) {
            const clr::StageTime& stage = times.stages[i];
            INFO("stage " << stage.stage);
            CHECK(stage.stage == expected[i].first);
            std::set<std::string> names;
            double sum = 0.0;
            for (const clr::KernelTime& k : stage.kernels) {
                INFO("kernel " << k.kernel);
                CHECK(names.insert(k.kernel).second);  // each name once
                CHECK(k.ms >= 0.0);
                sum += k.ms;
            }
            CHECK(names == expected[i].second);
            CHECK(std::abs(sum - stage.ms) <= 1e-9 * std::max(1.0, stage.ms));
            CHECK(stage.ms <= times.frame_ms);
        }
    }
}

TEST_CASE("render --stats: the per-kernel breakdown in the text and the json form", "[stats][cli]") {
    const std::string render =
        "render --synthetic sphere:2000 --width 96 --height 64 --coverage binned --setup-width 1 -o '" +
        (std::filesystem::temp_directory_path() / "clraster_stats.png").string() + "'";
    test_support::CliRun json_run = test_support::run_cli(render + " --frames 1 --stats json");
    INFO(json_run.err);
    REQUIRE(json_run.status == 0);
    const nlohmann::json stats = nlohmann::json::parse(json_run.out);
    REQUIRE(stats.contains("stage_kernels"));
    const nlohmann::json& stages = stats["stages"];
    const nlohmann::json& kernels = stats["stage_kernels"];
    CHECK(kernels.size() == stages.size());
    for (const auto& [stage, stage_ms] : stages.items()) {
        INFO("stage " << stage);
        REQUIRE(kernels.contains(stage));
        REQUIRE(!kernels[stage].empty());
        double sum = 0.0;
        for (const auto& [kernel, ms] : kernels[stage].items()) {
            INFO("kernel " << kernel);
            CHECK(ms.get<double>() >= 0.0);
            sum += ms.get<double>();
        }
        // One frame: each median is that frame's value, printed to 1e-6 ms.
        CHECK(std::abs(sum - stage_ms.get<double>()) <= 1e-6 * double(kernels[stage].size() + 1));
    }
    CHECK(kernels["setup_triangles"].contains("project_vertices"));
    CHECK(kernels["setup_triangles"].contains("setup_triangles"));
    CHECK(kernels["rasterize"].contains("count_bins"));
    CHECK(kernels["rasterize"].contains("rasterize_tiles"));

    test_support::CliRun text_run = test_support::run_cli(render + " --frames 2 --stats");
    REQUIRE(text_run.status == 0);
    for (const char* kernel :
         {"vertex_transform", "project_vertices", "scan_tiles", "scatter_bins", "rasterize_tiles"}) {
        INFO("kernel " << kernel);
        CHECK(text_run.out.find(std::string("    ") + kernel + " ") != std::string::npos);
    }
    // Fused shading and encode: a pixel per work-item, or a SIMD run (CPUs, by default).
    CHECK((text_run.out.find("    shade_pixels_srgb8 ") != std::string::npos ||
           text_run.out.find("    shade_spans_srgb8 ") != std::string::npos));
}
