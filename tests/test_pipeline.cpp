// End-to-end checks of the four stages on inputs whose answers are worked out here, independently
// of the kernels: the exact pixel set of a triangle under the top-left rule, depth winners and
// ties, a triangle crossing the near plane, and a lit sphere against the shading formula.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <glm/gtc/matrix_transform.hpp>

#include "common/srgb.h"
#include "scene/synthetic_scenes.h"
#include "test_support.h"

using namespace test_support;

namespace {

// Reference coverage of one triangle given in 1/256-pixel window coordinates: a pixel centre is
// inside when every edge function (counter-clockwise) is > 0, or == 0 on a top or left edge
// (image orientation: rows top first, so "top" is the edge with the interior below it in window y).
bool covers(const int64_t (&x)[3], const int64_t (&y)[3], int px, int py) {
    int64_t area = (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0]);
    int order[3] = {0, 1, 2};
    if (area < 0) std::swap(order[1], order[2]);
    int64_t cx = int64_t(px) * 256 + 128, cy = int64_t(py) * 256 + 128;
    for (int e = 0; e < 3; ++e) {
        int a = order[e], b = order[(e + 1) % 3];
        int64_t dx = x[b] - x[a], dy = y[b] - y[a];
        int64_t edge = dx * (cy - y[a]) - dy * (cx - x[a]);
        bool horizontal_top = dy == 0 && dx < 0;  // interior below it, in window y
        bool left = dy < 0;                       // interior to its right
        if (edge < 0 || (edge == 0 && !(horizontal_top || left))) return false;
    }
    return true;
}

}  // namespace

TEST_CASE("a single triangle covers exactly the pixels the top-left rule gives", "[pipeline][coverage]") {
    // The reference coverage holds in any viewport: the simulator checks the 64 x 64 corner.
    const int w = running_on_simulator() ? 64 : 256, h = w;
    // Vertices on binary fractions of a pixel, some on pixel centres, edges through centres.
    struct Case {
        double v[3][2];
    };
    std::vector<Case> cases = {
        {{{10.5, 10.5}, {200.25, 30.75}, {60.0, 220.5}}},
        {{{10.5, 10.5}, {20.5, 10.5}, {10.5, 20.5}}},        // axis-aligned edges through centres
        {{{20.5, 20.5}, {10.5, 20.5}, {20.5, 10.5}}},        // the other half of that square
        {{{0.0, 0.0}, {256.0, 0.0}, {0.0, 256.0}}},          // diagonal through every centre row
        {{{3.125, 250.0}, {3.25, 2.0}, {3.375, 128.0}}},     // sliver, no pixel centre at all
        {{{100.5, 100.5}, {140.5, 100.5}, {100.5, 100.5}}},  // zero area
    };
    int half_square_pixels = 0;
    for (const Case& c : cases) {
        std::vector<glm::vec3> pos;
        int64_t x[3], y[3];
        for (int i = 0; i < 3; ++i) {
            pos.push_back(ndc(c.v[i][0], c.v[i][1], 0.0, w, h));
            x[i] = int64_t(std::llround(c.v[i][0] * 256));
            y[i] = int64_t(std::llround(c.v[i][1] * 256));
        }
        // Both windings: the material is double-sided.
        for (bool reversed : {false, true}) {
            std::vector<uint32_t> idx =
                reversed ? std::vector<uint32_t>{0, 2, 1} : std::vector<uint32_t>{0, 1, 2};
            Rendered r = render(triangles_scene(pos, idx), identity_view(), w, h);
            int mismatches = 0, covered = 0;
            for (int py = 0; py < h; ++py)
                for (int px = 0; px < w; ++px) {
                    bool expected = covers(x, y, px, py);
                    bool got = triangle_of(r.visibility[size_t(py) * w + px]) == 0;
                    mismatches += expected != got;
                    covered += got;
                }
            INFO("triangle (" << c.v[0][0] << "," << c.v[0][1] << ") (" << c.v[1][0] << "," << c.v[1][1]
                              << ") (" << c.v[2][0] << "," << c.v[2][1] << ") reversed " << reversed);
            CHECK(mismatches == 0);
            if ((&c == &cases[1] || &c == &cases[2]) && !reversed) half_square_pixels += covered;
        }
    }
    // The two halves of the square [10.5, 20.5]^2: left and top edges in, right and bottom out,
    // so pixels [10, 19] x [11, 20], each exactly once.
    CHECK(half_square_pixels == 100);
}

TEST_CASE("two triangles sharing an edge cover every pixel exactly once", "[pipeline][coverage]") {
    const int w = 64, h = 64;
    // A quad split along a diagonal with a non-axis direction; edges pass through pixel centres.
    std::vector<glm::vec3> pos = {ndc(4.5, 3.5, 0, w, h), ndc(60.5, 7.5, 0, w, h), ndc(50.5, 61.5, 0, w, h),
                                  ndc(2.5, 40.5, 0, w, h)};
    clr::Scene scene = triangles_scene(pos, {0, 1, 2, 0, 2, 3});
    std::vector<uint32_t> counts = rendered_frame(scene, identity_view(), w, h)->read_coverage_counts();
    int doubles = 0, inside = 0;
    for (uint32_t c : counts) {
        doubles += c > 1;
        inside += c == 1;
    }
    CHECK(doubles == 0);
    CHECK(inside > 1500);
}

TEST_CASE("the nearer triangle wins the depth test, and ties go to the lower index", "[pipeline][depth]") {
    const int w = 64, h = 64;
    auto quad_triangle = [&](double z) {
        return std::vector<glm::vec3>{ndc(8, 8, z, w, h), ndc(56, 8, z, w, h), ndc(8, 56, z, w, h)};
    };
    SECTION("nearer wins in either submission order") {
        for (bool near_first : {true, false}) {
            std::vector<glm::vec3> pos = quad_triangle(near_first ? -0.5 : 0.25);
            std::vector<glm::vec3> b = quad_triangle(near_first ? 0.25 : -0.5);
            pos.insert(pos.end(), b.begin(), b.end());
            Rendered r = render(triangles_scene(pos, {0, 1, 2, 3, 4, 5}), identity_view(), w, h);
            uint32_t nearer = near_first ? 0 : 1;
            uint64_t key = r.visibility[size_t(20) * w + 20];
            CHECK(triangle_of(key) == nearer);
            float depth;
            uint32_t bits = uint32_t(key >> 32);
            std::memcpy(&depth, &bits, 4);
            CHECK(depth == Approx(0.25).margin(1e-6));  // window z = 0.5 * z_ndc + 0.5
        }
    }
    SECTION("coplanar duplicates: the lower index wins, with 64-bit and 32-bit atomics alike") {
        std::vector<glm::vec3> pos = quad_triangle(0.1);
        std::vector<glm::vec3> again = quad_triangle(0.1);
        pos.insert(pos.end(), again.begin(), again.end());
        for (bool atomic32 : {false, true}) {
            clr::RenderSettings s;
            s.coverage = atomic32 ? clr::CoverageChoice::Atomic32 : clr::CoverageChoice::Atomic;
            Rendered r = render(triangles_scene(pos, {3, 4, 5, 0, 1, 2}), identity_view(), w, h, s);
            int covered = 0, wrong = 0;
            for (uint64_t key : r.visibility) {
                if (triangle_of(key) == CLR_NO_TRIANGLE) continue;
                ++covered;
                wrong += triangle_of(key) != 0;
            }
            CHECK(covered > 1000);
            CHECK(wrong == 0);
        }
    }
}

TEST_CASE("the 32-bit fallback produces the same visibility buffer as 64-bit atomics", "[pipeline][depth]") {
    const int w = 320, h = 240;
    clr::Scene scene = clr::make_synthetic_scene("sphere:2000", w, h);
    clr::View view = clr::make_view(scene, clr::kAutoCamera, w, h);
    clr::RenderSettings s64, s32;
    s32.coverage = clr::CoverageChoice::Atomic32;
    Rendered a = render(scene, view, w, h, s64), b = render(scene, view, w, h, s32);
    CHECK(a.visibility == b.visibility);
    CHECK(a.rgba8 == b.rgba8);
}

TEST_CASE("a ground plane crossing the near plane and w = 0 covers exactly what lies in front",
          "[pipeline][clipping]") {
    const int w = 128, h = 128;
    // Camera at the origin looking down -Z, 90 degree field of view; the ground y = -1 runs from
    // z = +50 (behind the eye, where w < 0) to z = -100.
    clr::View view;
    view.eye = glm::vec3(0.0f);
    view.forward = glm::vec3(0.0f, 0.0f, -1.0f);
    view.view = glm::lookAt(glm::vec3(0.0f), glm::vec3(0.0f, 0.0f, -1.0f), glm::vec3(0.0f, 1.0f, 0.0f));
    view.proj = glm::perspective(glm::radians(90.0f), 1.0f, 0.1f, 1000.0f);
    std::vector<glm::vec3> pos = {{-100, -1, 50}, {100, -1, 50}, {100, -1, -100}, {-100, -1, -100}};
    clr::Scene scene = triangles_scene(pos, {0, 1, 2, 0, 2, 3});
    scene.meshes[0].normals.assign(4, glm::vec3(0.0f, 1.0f, 0.0f));
    Rendered r = render(scene, view, w, h);
    // A pixel ray (x_ndc, y_ndc, -1) meets y = -1 at distance t = -1 / y_ndc, in front of the far
    // edge z = -100 when y_ndc < -0.01, and within |x| <= 100 there.
    int wrong = 0, covered = 0;
    for (int py = 0; py < h; ++py)
        for (int px = 0; px < w; ++px) {
            double xn = (px + 0.5) * 2.0 / w - 1.0, yn = (py + 0.5) * 2.0 / h - 1.0;
            bool far_inside = yn < -0.01 - 2.0 / h && std::abs(xn) * (-1.0 / yn) < 100.0;
            bool far_outside = yn > -0.01 + 2.0 / h;
            bool got = triangle_of(r.visibility[size_t(py) * w + px]) != CLR_NO_TRIANGLE;
            covered += got;
            if ((far_inside && !got) || (far_outside && got)) ++wrong;
        }
    CHECK(wrong == 0);
    CHECK(covered > w * h / 2 - 2 * w);
    for (float c : r.color) REQUIRE(std::isfinite(c));
}

TEST_CASE("a lit sphere matches the Blinn-Phong formula at sampled pixels", "[pipeline][shading]") {
    const int w = 256, h = 256;
    clr::Scene scene = clr::make_synthetic_scene("sphere:40000", w, h);
    clr::View view = clr::make_view(scene, clr::kAutoCamera, w, h);
    clr::RenderSettings settings;
    settings.light = clr::LightMode::Headlight;
    Rendered r = render(scene, view, w, h, settings);
    // Ray-cast the exact unit sphere in double and evaluate CONVENTIONS.md's formula there.
    glm::dmat4 inv = glm::inverse(glm::dmat4(view.proj) * glm::dmat4(view.view));
    glm::dvec3 eye(view.eye), light = glm::normalize(glm::dvec3(view.eye));  // target is the origin
    glm::dvec3 base(0.8, 0.35, 0.2);
    const double r_rough = 0.4, ks = 0.04 * (1 - r_rough), s = 2 / std::pow(r_rough, 4) - 2;
    int sampled = 0;
    for (int py = 8; py < h; py += 16)
        for (int px = 8; px < w; px += 16) {
            glm::dvec4 p_far = inv * glm::dvec4((px + 0.5) * 2 / w - 1, (py + 0.5) * 2 / h - 1, 1, 1);
            glm::dvec3 dir = glm::normalize(glm::dvec3(p_far) / p_far.w - eye);
            double b = glm::dot(eye, dir), c = glm::dot(eye, eye) - 1, disc = b * b - c;
            size_t image_index = (size_t(h - 1 - py) * w + px) * 4;
            if (disc < 0.02) continue;  // skip silhouettes, where tessellation decides coverage
            glm::dvec3 hit = eye + (-b - std::sqrt(disc)) * dir, n = glm::normalize(hit);
            glm::dvec3 v = glm::normalize(eye - hit), half = glm::normalize(light + v);
            double ndl = glm::dot(n, light);
            double spec = ndl > 0 ? std::pow(std::max(glm::dot(n, half), 0.0), s) : 0.0;
            glm::dvec3 expected = base * (0.1 + std::max(ndl, 0.0)) + ks * spec;
            // Tolerance: sphere:40000 has 100 stacks, so facet positions and interpolated normals
            // are off the true sphere by up to ~5e-4 and the shininess-76 lobe amplifies that.
            for (int ch = 0; ch < 3; ++ch)
                CHECK(r.color[image_index + ch] == Approx(expected[ch]).margin(0.004));
            ++sampled;
        }
    CHECK(sampled > 50);
    // Background: sRGB byte 26.
    CHECK(int(r.rgba8[0]) == 26);
    CHECK(int(r.rgba8[1]) == 26);
}

// round(255 * srgb(c)) for the exact curve, in double.
static int exact_code(double c) {
    if (!(c > 0.0)) return 0;  // NaN, zero and negatives
    return int(std::floor(clr::srgb_encode(c) * 255 + 0.5));
}

TEST_CASE("encode_srgb8 gives the exact rounding of the exact sRGB curve", "[pipeline][output]") {
    // Every threshold, the float just below it, a dense sweep, and the edge cases, laid out as a
    // frame's colour buffer and run through the encode kernel alone.
    std::vector<float> t = clr::srgb8_thresholds(), values;
    for (int k = 1; k < 256; ++k) {
        values.push_back(t[size_t(k)]);
        values.push_back(std::nextafter(t[size_t(k)], 0.0f));
    }
    for (int i = 0; i <= 100000; ++i) values.push_back(float(i) / 100000.0f);
    for (float v : {0.0f, -0.0f, -1.0f, 1.0f, 2.0f, 1e-30f, 1e30f, std::nanf(""), 0.0031308f, 0.04045f})
        values.push_back(v);
    const int width = 512, height = int((values.size() + 3 * width - 1) / (3 * width));
    values.resize(size_t(width) * height * 3, 0.5f);

    clr::Scene scene = triangles_scene(
        {ndc(1, 1, 0, width, height), ndc(2, 1, 0, width, height), ndc(1, 2, 0, width, height)}, {0, 1, 2});
    clr::RenderSettings settings;
    settings.width = width;
    settings.height = height;
    clr::Renderer renderer(test_device());
    renderer.load(scene, settings);
    clr::Pipeline& p = renderer.pipeline();
    std::vector<float> rgba(size_t(width) * height * 4, 1.0f);
    for (size_t i = 0; i < size_t(width) * height; ++i)
        for (int c = 0; c < 3; ++c) rgba[4 * i + c] = values[3 * i + c];
    clr::ensure_color_buffer(p);
    p.queue.enqueueWriteBuffer(p.color, CL_TRUE, 0, rgba.size() * 4, rgba.data());
    clr::write_frame_params(p);
    clr::enqueue_encode_srgb8(p);
    p.queue.finish();
    std::vector<uint8_t> image = renderer.read_rgba8();  // rows flipped: image row 0 = window row h-1

    int mismatches = 0;
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
            for (int c = 0; c < 3; ++c) {
                float v = values[(size_t(y) * width + x) * 3 + c];
                int got = image[(size_t(height - 1 - y) * width + x) * 4 + c];
                if (got != exact_code(v)) {
                    if (mismatches++ < 5)
                        WARN("value " << v << " encoded " << got << ", exact " << exact_code(v));
                }
            }
    CHECK(mismatches == 0);
}

TEST_CASE("shading fused with the 8-bit encode gives the codes of the linear colour", "[pipeline][output]") {
    // A frame without blending is shaded straight into 8 bits; read_color_linear shades the same
    // visibility buffer into floats. Every code must be the exact encoding of that float.
    for (const char* spec : {"sphere:20000", "quads:4:tex"}) {
        clr::Scene scene = clr::make_synthetic_scene(spec, 160, 120);
        clr::RenderSettings settings;
        settings.light = clr::LightMode::Headlight;
        Rendered r = render(scene, clr::make_view(scene, clr::kAutoCamera, 160, 120), 160, 120, settings);
        int mismatches = 0, lit = 0;
        for (size_t i = 0; i < r.rgba8.size(); ++i) {
            if (i % 4 == 3) {
                CHECK(int(r.rgba8[i]) == 255);
                continue;
            }
            lit += r.rgba8[i] != 26;
            if (int(r.rgba8[i]) != exact_code(r.color[i])) ++mismatches;
        }
        INFO(spec);
        CHECK(lit > 1000);
        CHECK(mismatches == 0);
    }
}

TEST_CASE("device_bytes counts every buffer held: per pixel and per triangle at least what the stages need",
          "[pipeline][memory]") {
    // The buffers' own sizes (CL_MEM_SIZE), so a buffer added later is never left out: at least the
    // visibility (8) and 8-bit colour (4) bytes per pixel and the triangle setup (112) per triangle.
    clr::Scene scene = clr::make_synthetic_scene("sphere:2000", 64, 48);
    clr::View view = clr::make_view(scene, clr::kAutoCamera, 64, 48);
    std::unique_ptr<clr::Renderer> small = rendered_frame(scene, view, 64, 48);
    std::unique_ptr<clr::Renderer> large = rendered_frame(scene, view, 256, 192);
    const uint64_t triangles = small->triangle_count();
    CHECK(small->device_bytes() >= 64 * 48 * 12 + triangles * sizeof(TriSetup));
    const uint64_t more_pixels = 256 * 192 - 64 * 48;
    CHECK(large->device_bytes() - small->device_bytes() >= more_pixels * 12);
    CHECK(large->device_bytes() - small->device_bytes() <=
          more_pixels * 64);  // nothing unaccounted per pixel
    // Shaded straight to 8 bits: no linear colour buffer until something reads linear colour.
    CHECK(small->pipeline().color() == nullptr);
    const uint64_t before = small->device_bytes();
    small->read_color_linear();
    CHECK(small->device_bytes() == before + 64 * 48 * 16);
}
