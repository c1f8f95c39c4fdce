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
    clr::CoveragePath path, bool int64_atomics, int shading_lanes, int setup_lanes, bool fills_background,
    bool clears_keys) {
    // A frame shading a rectangle for the first time stores the background outside it and, on the
    // binned path, empties the keys outside the rectangle's tiles; one of the same view does neither.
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
            if (clears_keys) rasterize.insert("clear_keys_outside_grid");
            if (int64_atomics) rasterize.insert("rasterize_small_triangles");
            break;
    }
    std::set<std::string> shade = {shading_lanes == 1 ? "shade_pixels_srgb8" : "shade_spans_srgb8"};
    if (fills_background) shade.insert("fill_background_srgb8");
    return {
        {"vertex_transform", {setup_lanes == 1 ? "vertex_transform" : "vertex_transform_groups"}},
        // The vector setup writes the barycentric planes itself; the scalar one leaves them to
        // setup_attributes.
        {"setup_triangles",
         setup_lanes == 1 ? std::set<std::string>{"project_vertices", "setup_triangles", "setup_attributes"}
                          : std::set<std::string>{"project_vertex_groups", "setup_triangle_groups"}},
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
        // The first frame stores the background (and the binned path empty keys) outside the
        // shaded rectangle; the second, of the same view, finds them there and writes nothing.
        const clr::FrameTimes first = renderer.render(view);
        const clr::FrameTimes second = renderer.render(view);
        const bool rectangle = !renderer.pipeline().shade_whole_frame;
        CHECK(rectangle);  // the sphere leaves the frame's sides to the background
        // Keys to clear outside the binned grid only where its tiles leave some of the frame.
        const BinGrid& g = renderer.pipeline().bin_grid_params;
        const bool grid_inside_frame =
            g.origin_x > 0 || g.origin_y > 0 || int(g.tiles_x) * 8 < w || int(g.tiles_y) * 8 < h;
        for (int frame = 0; frame < 2; ++frame) {
            const clr::FrameTimes& times = frame == 0 ? first : second;
            INFO("frame " << frame);
            const auto expected = expected_kernels(
                path, device.int64_atomics, clr::shading_lanes_for(settings.shading_width, device),
                clr::setup_lanes_for(settings.setup_width, device), rectangle && frame == 0,
                rectangle && frame == 0 && grid_inside_frame);
            REQUIRE(times.stages.size() == expected.size());
            double kernels = 0.0;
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
                kernels += stage.ms;
            }
            // The host gap: the frame's wall time less its commands' device time.
            CHECK(std::abs(times.kernels_ms - kernels) <= 1e-9 * std::max(1.0, kernels));
            CHECK(times.kernels_ms <= times.frame_ms);
            CHECK(times.host_gap_ms >= 0.0);
            CHECK(std::abs(times.host_gap_ms - (times.frame_ms - times.kernels_ms)) <= 1e-9 * times.frame_ms);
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
    REQUIRE(stats.contains("host_gap_ms_median"));
    REQUIRE(stats.contains("kernels_ms_median"));
    // One frame: the gap is that frame's wall time less its kernels.
    CHECK(stats["host_gap_ms_median"].get<double>() >= 0.0);
    CHECK(std::abs(stats["host_gap_ms_median"].get<double>() + stats["kernels_ms_median"].get<double>() -
                   stats["frame_ms_median"].get<double>()) <= 1e-6 * 3);

    test_support::CliRun text_run = test_support::run_cli(render + " --frames 2 --stats");
    REQUIRE(text_run.status == 0);
    CHECK(text_run.out.find("  host gap ") != std::string::npos);
    for (const char* kernel :
         {"vertex_transform", "project_vertices", "scan_tiles", "scatter_bins", "rasterize_tiles"}) {
        INFO("kernel " << kernel);
        CHECK(text_run.out.find(std::string("    ") + kernel + " ") != std::string::npos);
    }
    // Fused shading and encode: a pixel per work-item, or a SIMD run (CPUs, by default).
    CHECK((text_run.out.find("    shade_pixels_srgb8 ") != std::string::npos ||
           text_run.out.find("    shade_spans_srgb8 ") != std::string::npos));
}
