// Frames that shade only the rectangle their geometry projects to (Renderer::choose_shaded_rect)
// and store the background elsewhere (fill_background_srgb8) must give the image that shading every
// pixel gives: compared with the same scene plus one far, zero-area triangle, whose bounds make
// the renderer shade the whole frame (appended last, so every other triangle keeps its id).
#include <catch2/catch.hpp>
#include <glm/glm.hpp>

#include "scene/gltf_loader.h"
#include "test_support.h"

using namespace test_support;

namespace {

struct Frame {
    std::vector<uint8_t> rgba8;
    std::vector<uint64_t> visibility;
    bool whole_frame = true;
    clr::Pipeline::PixelRect shaded;
};

Frame render_frame(const clr::Scene& scene, const clr::View& view, int w, int h, int shading_width) {
    clr::RenderSettings settings;
    settings.width = w;
    settings.height = h;
    settings.light = clr::LightMode::Headlight;
    settings.shading_width = shading_width;
    clr::Renderer renderer(test_device());
    renderer.load(scene, settings);
    renderer.render(view);
    Frame f{renderer.read_rgba8(), renderer.read_visibility(), renderer.pipeline().shade_whole_frame,
            renderer.pipeline().shaded};
    return f;
}

// The scene with a zero-area triangle far outside it (10^4 units), in the draw of mesh 0.
clr::Scene with_far_triangle(clr::Scene scene) {
    clr::Mesh& mesh = scene.meshes[0];
    const uint32_t first = uint32_t(mesh.positions.size());
    for (int i = 0; i < 3; ++i) {
        mesh.positions.push_back(glm::vec3(1e4f * float(i), -1e4f * float(i), 1e4f));
        mesh.normals.push_back(glm::vec3(0.0f, 0.0f, 1.0f));
        if (!mesh.texcoords.empty()) mesh.texcoords.push_back(mesh.texcoords.back());
        if (!mesh.colors.empty()) mesh.colors.push_back(mesh.colors.back());
    }
    mesh.indices.insert(mesh.indices.end(), {first, first, first + 1});
    return scene;
}

}  // namespace

TEST_CASE("shaded rectangle: shading only where the geometry projects gives the whole frame's image",
          "[pipeline][shaded-rect]") {
    const bool simulator = running_on_simulator();
    const int w = simulator ? 53 : 211, h = simulator ? 37 : 119;  // runs end inside rows
    const std::string duck = std::string(CLRASTER_SOURCE_DIR) + "/scenes/Duck/Duck.gltf";
    clr::Scene scene = clr::load_gltf(duck);
    const clr::Scene reference_scene = with_far_triangle(scene);
    glm::vec3 lo, hi;
    REQUIRE(scene.bounds(lo, hi));
    const glm::vec3 centre = 0.5f * (lo + hi), side(hi.x - lo.x, 0.0f, 0.0f);
    const float size = glm::length(hi - lo);
    const glm::vec3 up(0.0f, 1.0f, 0.0f), toward(0.0f, 0.0f, 1.0f);
    const float fov = 0.8f;
    struct Case {
        const char* name;
        clr::View view;
    };
    // The auto camera; the scene small in the middle; cut by the left edge; behind the camera
    // (nothing shaded); the eye inside the box (the whole frame).
    const std::vector<Case> cases = {
        {"auto camera", clr::make_view(scene, clr::kAutoCamera, w, h)},
        {"far away", clr::make_look_at_view(centre + 4.0f * size * toward, centre, up, fov, w, h)},
        {"cut by the left edge", clr::make_look_at_view(centre + 1.5f * size * toward + 0.9f * side,
                                                        centre + 0.9f * side, up, fov, w, h)},
        {"behind the camera",
         clr::make_look_at_view(centre + 2.0f * size * toward, centre + 4.0f * size * toward, up, fov, w, h)},
        {"inside the box", clr::make_look_at_view(centre, centre - toward, up, fov, w, h)},
    };
    // The simulator: two views, one width (the kernels' paths stay the same).
    const std::vector<int> widths = simulator ? std::vector<int>{16} : std::vector<int>{1, 16};
    for (size_t i = 0; i < cases.size(); ++i) {
        if (simulator && i != 1 && i != 2) continue;
        const Case& c = cases[i];
        for (int shading_width : widths) {
            INFO(c.name << ", shading width " << shading_width);
            Frame part = render_frame(scene, c.view, w, h, shading_width);
            Frame whole = render_frame(reference_scene, c.view, w, h, shading_width);
            CHECK(whole.whole_frame);
            CHECK(part.visibility == whole.visibility);
            CHECK(part.rgba8 == whole.rgba8);
            // Every covered pixel lies inside the shaded rectangle.
            if (!part.whole_frame) {
                size_t outside = 0;
                for (int y = 0; y < h; ++y)
                    for (int x = 0; x < w; ++x)
                        if (part.visibility[size_t(y) * w + x] != CLR_EMPTY_KEY &&
                            (x < part.shaded.x0 || x > part.shaded.x1 || y < part.shaded.y0 ||
                             y > part.shaded.y1))
                            ++outside;
                CHECK(outside == 0);
            }
        }
    }
    // The far and left-edge views shade a rectangle, not the whole frame: the test exercises the fill.
    for (int c : {1, 2}) {
        INFO(cases[size_t(c)].name);
        Frame part = render_frame(scene, cases[size_t(c)].view, w, h, 16);
        CHECK_FALSE(part.whole_frame);
        size_t covered = 0;
        for (uint64_t key : part.visibility) covered += key != CLR_EMPTY_KEY;
        CHECK(covered > 0);
    }
}

TEST_CASE("shaded rectangle: one renderer through changing views gives each view's fresh image",
          "[pipeline][shaded-rect]") {
    // The fill writes only what the last frame's rectangle leaves for the background, and the
    // binned grid leaves keys outside the rectangle unwritten: neither may show in a later frame.
    const bool simulator = running_on_simulator();
    const int w = simulator ? 53 : 211, h = simulator ? 37 : 119;
    const std::string duck = std::string(CLRASTER_SOURCE_DIR) + "/scenes/Duck/Duck.gltf";
    clr::Scene scene = clr::load_gltf(duck);
    const clr::View auto_view = clr::make_view(scene, clr::kAutoCamera, w, h);
    glm::vec3 lo, hi;
    REQUIRE(scene.bounds(lo, hi));
    const glm::vec3 middle = 0.5f * (lo + hi), side(hi.x - lo.x, 0.0f, 0.0f);
    const float size = glm::length(hi - lo);
    const glm::vec3 up(0.0f, 1.0f, 0.0f), toward(0.0f, 0.0f, 1.0f);
    const clr::View far_view = clr::make_look_at_view(middle + 4.0f * size * toward, middle, up, 0.8f, w, h),
                    left_view = clr::make_look_at_view(middle + 1.5f * size * toward + 0.9f * side,
                                                       middle + 0.9f * side, up, 0.8f, w, h),
                    inside_view = clr::make_look_at_view(middle, middle - toward, up, 0.8f, w, h);
    struct Step {
        const char* name;
        const clr::View* view;
        int fills;  // 1: the frame must store background pixels, 0: must not (the rectangle of
                    // the frame before), -1: either (it depends on how the rectangles overlap)
    };
    // Rectangle -> the same (no fill) -> another -> the whole frame -> a rectangle again.
    const std::vector<Step> steps = {
        {"far", &far_view, 1},        {"far again", &far_view, 0},        {"left edge", &left_view, -1},
        {"inside", &inside_view, -1}, {"far after inside", &far_view, 1}, {"auto", &auto_view, -1}};
    clr::RenderSettings settings;
    settings.width = w;
    settings.height = h;
    settings.light = clr::LightMode::Headlight;
    settings.coverage = clr::CoverageChoice::Binned;
    clr::Renderer renderer(test_device());
    renderer.load(scene, settings);
    for (const Step& step : steps) {
        INFO(step.name);
        const clr::FrameTimes times = renderer.render(*step.view);
        bool filled = false;
        for (const clr::StageTime& stage : times.stages)
            for (const clr::KernelTime& k : stage.kernels) filled |= k.kernel == "fill_background_srgb8";
        if (std::string(step.name) != "inside") {
            CHECK_FALSE(renderer.pipeline().shade_whole_frame);
            if (step.fills >= 0) CHECK(filled == (step.fills == 1));
        } else {
            CHECK(renderer.pipeline().shade_whole_frame);
        }
        const std::vector<uint8_t> rgba8 = renderer.read_rgba8();
        const std::vector<uint64_t> visibility = renderer.read_visibility();
        clr::Renderer fresh(test_device());
        fresh.load(scene, settings);
        fresh.render(*step.view);
        size_t covered = 0;
        for (uint64_t key : visibility) covered += key != CLR_EMPTY_KEY;
        if (std::string(step.name) != "inside") CHECK(covered > 0);  // inside: a small frame may see nothing
        CHECK(visibility == fresh.read_visibility());
        CHECK(rgba8 == fresh.read_rgba8());
    }
}
