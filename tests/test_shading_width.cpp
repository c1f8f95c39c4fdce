// Shading at SIMD width (kernels/shade_spans.cl) against one pixel per work-item
// (kernels/shade_pixels.cl) and the double-precision oracle: every width must give the same
// visibility buffer, linear colour within the oracle's bound, and 8-bit codes at most one step
// from the per-pixel kernels'. Image sizes are not multiples of 8 or 16, so runs end inside rows.
#include <catch2/catch.hpp>
#include <glm/glm.hpp>

#include "scene/gltf_loader.h"
#include "scene/synthetic_scenes.h"
#include "test_support.h"

using namespace test_support;

namespace {

// The whole-scene colour tolerance of test_hard_cases.cpp (linear, relative to max(1, |c|)).
constexpr double kSceneColorTolerance = 1.5e-2;
constexpr int kWidths[] = {1, 8, 16};

struct WidthRender {
    std::vector<uint64_t> visibility;
    std::vector<float> color;
    std::vector<uint8_t> rgba8;
    OracleComparison oracle;
};

// Renders one frame at the given shading width and compares it with the oracle's frame.
WidthRender render_at_width(const clr::Scene& scene, const clr::View& view, clr::RenderSettings settings,
                            int width, const clr::ReferenceFrame* ref) {
    settings.shading_width = width;
    clr::Renderer renderer(test_device());
    renderer.load(scene, settings);
    renderer.render(view);
    WidthRender r;
    r.rgba8 = renderer.read_rgba8();  // the fused 8-bit kernel's output, before any linear re-shade
    r.visibility = renderer.read_visibility();
    r.color = renderer.read_color_linear();
    if (ref) r.oracle = compare_with_oracle(renderer, *ref, kSceneColorTolerance);
    return r;
}

// Every width against width 1 and the oracle, for one scene and settings.
void check_widths(const clr::Scene& scene, const clr::View& view, const clr::RenderSettings& settings,
                  const std::string& what) {
    const bool with_oracle = settings.samples == 1;
    clr::ReferenceFrame ref;
    if (with_oracle) ref = clr::reference_render(scene, view, settings);
    WidthRender one = render_at_width(scene, view, settings, 1, with_oracle ? &ref : nullptr);
    for (int width : kWidths) {
        WidthRender r =
            width == 1 ? one : render_at_width(scene, view, settings, width, with_oracle ? &ref : nullptr);
        INFO(what << ", shading width " << width << ": " << r.oracle.summary());
        CHECK(r.visibility == one.visibility);
        REQUIRE(r.color.size() == one.color.size());
        size_t far_apart = 0, code_steps = 0;
        for (size_t i = 0; i < r.color.size(); ++i) {
            double a = r.color[i], b = one.color[i];
            far_apart += !(std::abs(a - b) <= kSceneColorTolerance * std::max(1.0, std::abs(b)));
        }
        for (size_t i = 0; i < r.rgba8.size(); ++i)
            code_steps += std::abs(int(r.rgba8[i]) - int(one.rgba8[i])) > 1;
        CHECK(far_apart == 0);
        CHECK(code_steps == 0);
        if (with_oracle) {
            CHECK(r.oracle.id_mismatches == 0);
            CHECK(r.oracle.nonfinite == 0);
            CHECK(r.oracle.color_mismatches == 0);
            CHECK(r.oracle.color_checked > 0);
        }
    }
}

}  // namespace

TEST_CASE(
    "shading widths: every scene, both light modes, the same visibility and colour as one pixel per item",
    "[shading-width][scenes]") {
    // Not tagged [oracle]: too heavy for the per-device entries (Oclgrind); the synthetic test is.
    // Smaller on the Oclgrind simulator, still not a multiple of a run.
    const int w = running_on_simulator() ? 29 : 83, h = running_on_simulator() ? 21 : 61;
    std::vector<std::string> files = scene_files();
    REQUIRE(files.size() >= 4);
    for (const std::string& file : files) {
        clr::Scene scene = clr::load_gltf(file);
        clr::View view = clr::make_view(scene, clr::kAutoCamera, w, h);
        for (clr::LightMode light : {clr::LightMode::Headlight, clr::LightMode::Scene}) {
            clr::RenderSettings settings;
            settings.width = w;
            settings.height = h;
            settings.light = light;
            check_widths(scene, view, settings,
                         file + (light == clr::LightMode::Headlight ? " headlight" : " scene"));
        }
    }
}

TEST_CASE(
    "shading widths: synthetic scenes with point and spot lights, every shading mode, textures, "
    "supersampling",
    "[shading-width][synthetic][oracle]") {
    const int w = running_on_simulator() ? 27 : 77, h = running_on_simulator() ? 19 : 45;
    for (const char* spec : {"sphere:2000", "quads:6:tex", "quads:3"}) {
        clr::Scene scene = clr::make_synthetic_scene(spec, w, h);
        clr::View view = clr::make_view(scene, clr::kAutoCamera, w, h);
        // A warm point light beside the camera and a spot along its axis, so the cone's edge
        // crosses the image.
        clr::Light point;
        point.type = clr::Light::Type::Point;
        point.color = glm::vec3(1.0f, 0.8f, 0.6f);
        point.intensity = 4.0f;
        point.position = view.eye + glm::vec3(0.5f, 0.7f, 0.0f);
        clr::Light spot;
        spot.type = clr::Light::Type::Spot;
        spot.intensity = 6.0f;
        spot.position = view.eye;
        spot.direction = view.forward;
        spot.inner_cone = 0.05f;
        spot.outer_cone = 0.2f;
        scene.lights = {point, spot};
        for (clr::ShadingMode mode :
             {clr::ShadingMode::Phong, clr::ShadingMode::Gouraud, clr::ShadingMode::Flat}) {
            clr::RenderSettings settings;
            settings.width = w;
            settings.height = h;
            settings.shading = mode;
            check_widths(scene, view, settings, std::string(spec) + " shading " + std::to_string(int(mode)));
        }
        clr::RenderSettings supersampled;
        supersampled.width = w;
        supersampled.height = h;
        supersampled.samples = 4;
        check_widths(scene, view, supersampled, std::string(spec) + " 4 samples");
    }
}

TEST_CASE("shading widths: alpha blending over the SIMD-shaded opaque pass", "[shading-width][blend]") {
    const std::string file = shared_scene_path("AlphaBlendModeTest/AlphaBlendModeTest.gltf");
    if (!have_shared_scene("AlphaBlendModeTest/AlphaBlendModeTest.gltf")) return;
    const int w = 91, h = 53;
    clr::Scene scene = clr::load_gltf(file);
    clr::View view = clr::make_view(scene, clr::kAutoCamera, w, h);
    clr::RenderSettings settings;
    settings.width = w;
    settings.height = h;
    check_widths(scene, view, settings, file);
}

TEST_CASE("shading widths: a width other than auto, 1, 8 or 16 is refused", "[shading-width]") {
    clr::Scene scene = clr::make_synthetic_scene("quads:2", 16, 16);
    clr::RenderSettings settings;
    settings.width = settings.height = 16;
    settings.shading_width = 4;
    clr::Renderer renderer(test_device());
    CHECK_THROWS_WITH(renderer.load(scene, settings), Catch::Contains("shading width 4"));
}
