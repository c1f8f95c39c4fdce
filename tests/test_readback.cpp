// Readback: the linear colour of a frame that shaded only its geometry's rectangle (shaded again
// there only, the background filled in on the host) is the whole frame shaded, bit for bit; and
// a frame read while the next one renders (start_read_rgba8, two colour buffers) is the image a
// blocking read gives, for every frame of an orbit. A frame to be read as linear colour (EXR) is
// shaded once, linear, and its 8-bit image encoded from that is the 8-bit frame's, byte for byte.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <glm/glm.hpp>

#include "common/srgb.h"
#include "scene/gltf_loader.h"
#include "test_support.h"

using namespace test_support;

namespace {

const std::string kDuck = std::string(CLRASTER_SOURCE_DIR) + "/scenes/Duck/Duck.gltf";

clr::RenderSettings settings_of(int w, int h) {
    clr::RenderSettings settings;
    settings.width = w;
    settings.height = h;
    return settings;
}

// Views circling the centre of the scene's world box from the auto camera's distance, farther
// away on odd frames (the shaded rectangle moves and changes size).
std::vector<clr::View> orbit_views(const clr::Scene& scene, int n, int w, int h) {
    glm::vec3 lo(1e30f), hi(-1e30f);
    for (const clr::Draw& d : scene.draws)
        for (const glm::vec3& v : scene.meshes[size_t(d.mesh)].positions) {
            const glm::vec3 p = glm::vec3(d.world * glm::vec4(v, 1.0f));
            lo = glm::min(lo, p);
            hi = glm::max(hi, p);
        }
    const glm::vec3 target = 0.5f * (lo + hi);
    const glm::vec3 offset = clr::make_view(scene, clr::kAutoCamera, w, h).eye - target;
    std::vector<clr::View> views;
    for (int i = 0; i < n; ++i) {
        const float a = 6.2831853f * float(i) / float(n);
        const glm::vec3 eye(std::cos(a) * offset.x - std::sin(a) * offset.z, offset.y,
                            std::sin(a) * offset.x + std::cos(a) * offset.z);
        views.push_back(clr::make_look_at_view(target + eye * (i % 2 ? 2.5f : 1.0f), target,
                                               glm::vec3(0.0f, 1.0f, 0.0f), 0.8f, w, h));
    }
    return views;
}

}  // namespace

TEST_CASE("readback: the linear colour of a frame that shaded only its rectangle is the whole frame's",
          "[pipeline][readback]") {
    const bool simulator = running_on_simulator();
    const int w = simulator ? 45 : 203, h = simulator ? 31 : 117;  // runs end inside rows
    const clr::Scene scene = clr::load_gltf(kDuck);
    clr::Renderer renderer(test_device());
    renderer.load(scene, settings_of(w, h));
    const float background = float(clr::srgb_decode(26.0 / 255.0));  // CONVENTIONS.md: sRGB byte 26
    int partial_frames = 0;
    for (const clr::View& view : orbit_views(scene, 4, w, h)) {
        renderer.render(view);
        clr::Pipeline& p = renderer.pipeline();
        const bool partial = !p.shade_whole_frame;
        const clr::Pipeline::PixelRect rect = p.shaded;
        partial_frames += partial ? 1 : 0;
        const std::vector<float> image = renderer.read_color_linear();
        REQUIRE(image.size() == size_t(w) * size_t(h) * 4);
        // Every pixel shaded, as a blocking whole-frame read of `color` (window rows, bottom first).
        clr::enqueue_shade_pixels(p);
        std::vector<float> window(size_t(w) * size_t(h) * 4);
        p.queue.enqueueReadBuffer(p.color, CL_TRUE, 0, window.size() * sizeof(float), window.data());
        size_t differing = 0, background_pixels = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const float* got = &image[(size_t(h - 1 - y) * size_t(w) + size_t(x)) * 4];
                const float* want = &window[(size_t(y) * size_t(w) + size_t(x)) * 4];
                if (std::memcmp(got, want, 4 * sizeof(float)) != 0) ++differing;
                const bool outside = x < rect.x0 || x > rect.x1 || y < rect.y0 || y > rect.y1;
                if (partial && outside) {
                    ++background_pixels;
                    CHECK(want[0] == background);
                }
            }
        INFO("rectangle " << rect.x0 << "," << rect.y0 << " .. " << rect.x1 << "," << rect.y1);
        CHECK(differing == 0);
        if (partial) CHECK(background_pixels > 0);
    }
    CHECK(partial_frames > 0);  // the case this is about happened
}

TEST_CASE("readback: frames read while the next renders are the blocking reads' images",
          "[pipeline][readback]") {
    const bool simulator = running_on_simulator();
    const int w = simulator ? 40 : 160, h = simulator ? 30 : 96;
    const int frames = simulator ? 3 : 6;
    const clr::Scene scene = clr::load_gltf(kDuck);
    const std::vector<clr::View> views = orbit_views(scene, frames, w, h);

    clr::Renderer blocking(test_device());
    blocking.load(scene, settings_of(w, h));
    std::vector<std::vector<uint8_t>> expected;
    for (const clr::View& view : views) {
        blocking.render(view);
        expected.push_back(blocking.read_rgba8());
    }

    clr::Renderer overlapped(test_device());
    overlapped.load(scene, settings_of(w, h));
    std::vector<std::vector<uint8_t>> got(views.size());
    std::vector<cl::Event> reads(views.size());
    for (size_t i = 0; i < views.size(); ++i) {
        overlapped.render(views[i]);
        reads[i] = overlapped.start_read_rgba8(got[i]);
    }
    for (size_t i = 0; i < views.size(); ++i) {
        reads[i].wait();
        INFO("frame " << i);
        CHECK(got[i] == expected[i]);
        // Consecutive frames differ, so a read of the wrong buffer would show.
        if (i > 0) CHECK(expected[i] != expected[i - 1]);
    }
}

namespace {

// Every pixel's key empty, as if nothing were drawn: a read that shades again sees only background.
void forget_visibility(clr::Renderer& renderer) {
    clr::Pipeline& p = renderer.pipeline();
    p.queue.enqueueFillBuffer(p.visibility, cl_ulong(CLR_EMPTY_KEY), 0, p.pixel_count() * sizeof(cl_ulong));
    p.queue.finish();
}

bool same_floats(const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

}  // namespace

TEST_CASE("readback: a frame read as linear colour is shaded once; its 8-bit image is the 8-bit frame's",
          "[pipeline][readback]") {
    const bool simulator = running_on_simulator();
    const int w = simulator ? 45 : 203, h = simulator ? 31 : 117;  // runs end inside rows
    int partial_frames = 0, whole_frames = 0;
    // The Duck shades only its rectangle; lines and points reach beyond their vertices, so that
    // scene shades whole frames.
    // Shading one pixel per work-item and (width 0: the device's choice) in runs of lanes.
    for (const auto& [name, shading_width] :
         {std::pair<std::string, int>{"Duck", 0}, {"Duck", 1}, {"LinesAndPoints", 0}}) {
        const clr::Scene scene =
            clr::load_gltf(std::string(CLRASTER_SOURCE_DIR) + "/scenes/" + name + "/" + name + ".gltf");
        clr::RenderSettings settings = settings_of(w, h);
        settings.shading_width = shading_width;
        clr::Renderer eight_bit(test_device()), linear(test_device());
        eight_bit.load(scene, settings);
        linear.load(scene, settings);
        linear.set_linear_readback(true);
        int frame = 0;
        for (const clr::View& view : orbit_views(scene, 4, w, h)) {
            INFO(name << ", shading width " << shading_width << ", frame " << frame);
            eight_bit.render(view);
            const std::vector<uint8_t> want_rgba8 = eight_bit.read_rgba8();
            const std::vector<float> want_linear = eight_bit.read_color_linear();
            // The control: an 8-bit frame's linear colour is shaded when read, so with the keys
            // gone it is the background alone.
            eight_bit.render(view);
            forget_visibility(eight_bit);
            CHECK(!same_floats(eight_bit.read_color_linear(), want_linear));

            // Shaded by render alone: reads after the keys are gone still see the frame.
            linear.render(view);
            const bool partial = !linear.pipeline().shade_whole_frame;
            (partial ? partial_frames : whole_frames) += 1;
            forget_visibility(linear);
            std::vector<uint8_t> got_rgba8;
            std::vector<float> got_linear;
            if (frame % 2) {  // either read first
                got_rgba8 = linear.read_rgba8();
                got_linear = linear.read_color_linear();
            } else {
                got_linear = linear.read_color_linear();
                got_rgba8 = linear.read_rgba8();
            }
            CHECK(got_rgba8 == want_rgba8);
            CHECK(same_floats(got_linear, want_linear));
            ++frame;
        }
    }
    // Both cases happened: the rectangle's encode and fill, and the whole frame's encode.
    CHECK(partial_frames > 0);
    CHECK(whole_frames > 0);
}
