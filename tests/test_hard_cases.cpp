// The numerically hard cases, each against the double-precision oracle
// (host/oracle/reference_renderer.h): every scene of the repository, shared edges, fill-rule corner
// cases, slivers, huge and near-plane-crossing triangles, depth precision and ties, degenerate
// input and shading extremes. Geometry is generated here with fixed seeds.
#include <catch2/catch.hpp>
#include <filesystem>
#include <glm/gtc/matrix_transform.hpp>
#include <memory>
#include <random>

#include "scene/gltf_loader.h"
#include "scene/synthetic_scenes.h"
#include "test_support.h"

using namespace test_support;

namespace {

// Colour tolerance for whole scenes (linear, relative to max(1, |c|)). The shading stage test
// bounds float32 shading by 100 u (1 + |c|) plus ks s e, where e is the float error of n.h; e is
// ~20 u for ordinary triangles but grows with the conditioning of the barycentrics, and on the
// sub-pixel triangles of MetalRoughSpheresNoTextures (10^6 triangles, s = 10^4, ks = 0.04) the
// oracle's b_error reaches ~2e-6: 0.04 x 10^4 x 2e-6 = 8e-4 per unit radiance, times the
// lobe's pow slope, seen up to 8.8e-3. Texture weights from float UVs add ~1e-5.
constexpr double kSceneColorTolerance = 1.5e-2;

// A scene of one mesh whose positions are NDC (identity view: clip = position, w = 1).
clr::Scene ndc_scene(const std::vector<glm::vec3>& positions, const std::vector<uint32_t>& indices) {
    return triangles_scene(positions, indices);
}

// Asserts the usual agreement and returns the comparison for further checks.
OracleComparison check_against_oracle(const clr::Scene& scene, const clr::View& view, int w, int h,
                                      clr::RenderSettings settings = {}) {
    OracleComparison c = render_and_compare(scene, view, w, h, settings, kSceneColorTolerance);
    INFO(c.summary());
    CHECK(c.id_mismatches == 0);
    CHECK(c.coverage_mismatches == 0);
    CHECK(c.nonfinite == 0);
    CHECK(c.color_mismatches == 0);
    return c;
}

std::vector<uint32_t> coverage_counts(const clr::Scene& scene, const clr::View& view, int w, int h) {
    std::unique_ptr<clr::Renderer> frame = rendered_frame(scene, view, w, h);
    clr::Renderer& renderer = *frame;
    return renderer.read_coverage_counts();
}

}  // namespace

TEST_CASE("every scene: clraster and the oracle agree on coverage and triangle ids", "[oracle][scenes]") {
    const int w = 80, h = 60;
    std::vector<std::string> files = scene_files();
    REQUIRE(files.size() >= 4);
    for (const std::string& file : files) {
        clr::Scene scene = clr::load_gltf(file);
        for (clr::LightMode light : {clr::LightMode::Headlight, clr::LightMode::Scene}) {
            clr::RenderSettings settings;
            settings.light = light;
            clr::View view = clr::make_view(scene, clr::kAutoCamera, w, h);
            OracleComparison c = render_and_compare(scene, view, w, h, settings, kSceneColorTolerance);
            INFO(file << (light == clr::LightMode::Headlight ? " headlight: " : " scene lights: ")
                      << c.summary());
            CHECK(c.id_mismatches == 0);
            CHECK(c.coverage_mismatches == 0);
            CHECK(c.nonfinite == 0);
            CHECK(c.color_mismatches == 0);
            // Near edges and alpha cut-offs the oracle cannot decide: rare everywhere. Depth ties are
            // not rare where a scene has coincident surfaces (BoxAnimated at rest), so they only
            // must leave most of the image decided.
            CHECK(c.uncertain_edge + c.uncertain_alpha <= c.pixels / 100);
            CHECK(c.certain >= c.pixels * 3 / 4);
        }
    }
}

TEST_CASE("shared edges: a jittered screen-filling mesh under random transforms covers every pixel once",
          "[oracle][hard][shared-edges]") {
    const int w = 96, h = 80, n = 50;  // 50 x 50 cells, 5000 triangles
    std::mt19937 rng(4242);
    std::uniform_real_distribution<float> jitter(-0.2f, 0.2f), unit(-1.0f, 1.0f);
    // A grid over [-2.5, 2.5]^2 (the screen is [-1, 1]^2, so every transform below still covers it), interior
    // vertices jittered by up to 0.2 cells (cells stay convex: no fold); each cell split along a
    // random diagonal.
    std::vector<glm::vec3> pos;
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
            bool interior = i > 0 && j > 0 && i < n && j < n;
            float x = -2.5f + 5.0f * (i + (interior ? jitter(rng) : 0.0f)) / n;
            float y = -2.5f + 5.0f * (j + (interior ? jitter(rng) : 0.0f)) / n;
            pos.emplace_back(x, y, 0.02f * unit(rng));  // small: the tilt must not fold cells
        }
    std::vector<uint32_t> idx;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            uint32_t a = uint32_t(j * (n + 1) + i), b = a + 1, c = a + uint32_t(n + 1), d = c + 1;
            if (rng() & 1)
                idx.insert(idx.end(), {a, b, d, a, d, c});
            else
                idx.insert(idx.end(), {a, b, c, b, d, c});
        }
    clr::Scene scene = ndc_scene(pos, idx);
    const int transforms = running_on_simulator() ? 2 : 6;  // the simulator: the same mesh, fewer poses
    for (int transform = 0; transform < transforms; ++transform) {
        // Rotation about a random axis within 12 degrees of +z, scale 0.8..1, a small shift: the
        // mesh keeps covering the screen and stays between the near and far planes (|z| < 1).
        glm::vec3 axis = glm::normalize(glm::vec3(0.15f * unit(rng), 0.15f * unit(rng), 1.0f));
        glm::mat4 m = glm::translate(glm::mat4(1.0f), glm::vec3(0.1f * unit(rng), 0.1f * unit(rng), 0.0f)) *
                      glm::rotate(glm::mat4(1.0f), 3.14159f * unit(rng), axis) *
                      glm::scale(glm::mat4(1.0f), glm::vec3(0.9f + 0.1f * unit(rng)));
        scene.draws[0].world = m;
        INFO("transform " << transform);
        std::vector<uint32_t> counts = coverage_counts(scene, identity_view(), w, h);
        size_t not_once = 0;
        std::ostringstream where;
        for (size_t i = 0; i < counts.size(); ++i)
            if (counts[i] != 1 && not_once++ < 4)
                where << "(" << i % w << ", " << i / w << "): " << counts[i] << " ";
        INFO(where.str());
        CHECK(not_once == 0);
        check_against_oracle(scene, identity_view(), w, h);
    }
}

TEST_CASE("shared edges: triangle fans around a common vertex cover each pixel at most once",
          "[oracle][hard][shared-edges]") {
    const int w = 64, h = 64;
    // Fans of 3..64 triangles around a centre on a pixel centre, a pixel corner and an arbitrary
    // point; rims of radius 20..30 px. Inside, every pixel exactly once.
    const double centres[3][2] = {{32.5, 32.5}, {32.0, 32.0}, {31.3, 32.7}};
    for (const auto& centre : centres)
        for (int spokes : {3, 7, 16, 64}) {
            std::vector<glm::vec3> pos = {ndc(centre[0], centre[1], 0.0, w, h)};
            std::vector<uint32_t> idx;
            for (int k = 0; k < spokes; ++k) {
                double a = 2.0 * 3.14159265358979 * k / spokes, r = 20.0 + 10.0 * ((k * 7) % 5) / 4.0;
                pos.push_back(ndc(centre[0] + r * std::cos(a), centre[1] + r * std::sin(a), 0.0, w, h));
                idx.insert(idx.end(), {0u, uint32_t(1 + k), uint32_t(1 + (k + 1) % spokes)});
            }
            clr::Scene scene = ndc_scene(pos, idx);
            INFO("centre (" << centre[0] << ", " << centre[1] << "), " << spokes << " spokes");
            std::vector<uint32_t> counts = coverage_counts(scene, identity_view(), w, h);
            uint32_t most = *std::max_element(counts.begin(), counts.end());
            CHECK(most == 1);
            // The disc inside the rim's smallest inscribed circle (20 cos(pi / spokes)) is covered
            // everywhere.
            const double inside = 20.0 * std::cos(3.14159265358979 / spokes) - 1.0;
            size_t holes = 0;
            for (int py = 0; py < h; ++py)
                for (int px = 0; px < w; ++px)
                    if (std::hypot(px + 0.5 - centre[0], py + 0.5 - centre[1]) < inside &&
                        counts[size_t(py) * w + px] != 1)
                        ++holes;
            CHECK(holes == 0);
            check_against_oracle(scene, identity_view(), w, h);
        }
}

TEST_CASE("fill rule: vertices on pixel centres and edges through them, in every orientation",
          "[oracle][hard][fill-rule]") {
    const int w = 48, h = 48;
    // Squares and diamonds with corners on pixel centres, split into two triangles along either
    // diagonal, rotated by multiples of 45 degrees and both windings: every edge passes exactly
    // through pixel centres, so only the top-left rule decides those pixels.
    for (int orientation = 0; orientation < 8; ++orientation)
        for (bool other_diagonal : {false, true})
            for (bool reversed : {false, true}) {
                double a = orientation * 3.14159265358979 / 4.0;
                double cx = 24.5, cy = 24.5, r = orientation % 2 ? 14.0 * std::sqrt(2.0) : 14.0;
                std::vector<glm::vec3> pos;
                for (int k = 0; k < 4; ++k) {
                    // Corners rounded to pixel centres (the 45-degree ones land on centres exactly).
                    double x = std::floor(cx + r * std::cos(a + k * 3.14159265358979 / 2.0)) + 0.5;
                    double y = std::floor(cy + r * std::sin(a + k * 3.14159265358979 / 2.0)) + 0.5;
                    pos.push_back(ndc(x, y, 0.0, w, h));
                }
                std::vector<uint32_t> idx = other_diagonal ? std::vector<uint32_t>{0, 1, 3, 1, 2, 3}
                                                           : std::vector<uint32_t>{0, 1, 2, 0, 2, 3};
                if (reversed)
                    for (size_t i = 0; i < idx.size(); i += 3) std::swap(idx[i + 1], idx[i + 2]);
                clr::Scene scene = ndc_scene(pos, idx);
                INFO("orientation " << orientation << " diagonal " << other_diagonal << " reversed "
                                    << reversed);
                std::vector<uint32_t> counts = coverage_counts(scene, identity_view(), w, h);
                CHECK(*std::max_element(counts.begin(), counts.end()) == 1);
                check_against_oracle(scene, identity_view(), w, h);
            }
    // A pixel centre exactly on a vertex shared by 8 triangles of a star: exactly one owns it.
    std::vector<glm::vec3> pos = {ndc(20.5, 20.5, 0.0, w, h)};
    std::vector<uint32_t> idx;
    for (int k = 0; k < 8; ++k) {
        const int d[8][2] = {{1, 0}, {1, 1}, {0, 1}, {-1, 1}, {-1, 0}, {-1, -1}, {0, -1}, {1, -1}};
        pos.push_back(ndc(20.5 + 10 * d[k][0], 20.5 + 10 * d[k][1], 0.0, w, h));
        idx.insert(idx.end(), {0u, uint32_t(1 + k), uint32_t(1 + (k + 1) % 8)});
    }
    clr::Scene star = ndc_scene(pos, idx);
    std::vector<uint32_t> counts = coverage_counts(star, identity_view(), w, h);
    CHECK(counts[size_t(20) * w + 20] == 1);
    CHECK(*std::max_element(counts.begin(), counts.end()) == 1);
    check_against_oracle(star, identity_view(), w, h);
}

TEST_CASE("slivers, sub-pixel triangles and triangles covering no pixel centre", "[oracle][hard][slivers]") {
    const int w = 128, h = 96;
    std::mt19937 rng(1234);
    std::uniform_real_distribution<double> ux(0.0, w), uy(0.0, h), unit(0.0, 1.0);
    std::vector<glm::vec3> pos;
    std::vector<uint32_t> idx;
    auto add = [&](double x0, double y0, double x1, double y1, double x2, double y2) {
        uint32_t b = uint32_t(pos.size());
        double z = unit(rng) * 0.5;
        pos.push_back(ndc(x0, y0, z, w, h));
        pos.push_back(ndc(x1, y1, z, w, h));
        pos.push_back(ndc(x2, y2, z, w, h));
        idx.insert(idx.end(), {b, b + 1, b + 2});
    };
    for (int i = 0; i < 60; ++i) {
        // Slivers: 100+ px long, 0.01 px wide or less (aspect ratio >= 10^4).
        double x0 = ux(rng), y0 = uy(rng), a = unit(rng) * 6.2832, len = 100.0 + 50.0 * unit(rng);
        double nx = -std::sin(a), ny = std::cos(a), width = 0.01 * unit(rng);
        add(x0, y0, x0 + len * std::cos(a), y0 + len * std::sin(a), x0 + 0.5 * len * std::cos(a) + width * nx,
            y0 + 0.5 * len * std::sin(a) + width * ny);
    }
    for (int i = 0; i < 200; ++i) {
        // Sub-pixel triangles anywhere, some containing a pixel centre.
        double x = ux(rng), y = uy(rng);
        add(x, y, x + 0.7 * unit(rng), y + 0.2 * unit(rng), x + 0.3 * unit(rng), y + 0.8 * unit(rng));
    }
    const size_t first_empty = idx.size() / 3;
    for (int i = 0; i < 100; ++i) {
        // Inside one pixel's corner region, away from its centre: never covering any centre.
        double x = std::floor(ux(rng)) + 0.55, y = std::floor(uy(rng)) + 0.55;
        add(x, y, x + 0.4, y, x, y + 0.4 * unit(rng) + 0.01);
    }
    clr::Scene scene = ndc_scene(pos, idx);
    OracleComparison c = check_against_oracle(scene, identity_view(), w, h);
    CHECK(c.certain == c.pixels);  // unclipped: nothing is uncertain but depth ties
    clr::ReferenceFrame ref = clr::reference_render(scene, identity_view(), [&] {
        clr::RenderSettings s;
        s.width = w;
        s.height = h;
        return s;
    }());
    size_t empty_covering = 0;
    for (uint32_t id : ref.visibility.triangle) empty_covering += id != CLR_NO_TRIANGLE && id >= first_empty;
    CHECK(empty_covering == 0);
    CHECK(c.covered > 5);  // slivers and sub-pixel triangles do reach some centres
}

// Two triangles sharing a long edge, vertices `reach` NDC units out (NDC 1 = 64 pixels here).
clr::Scene huge_triangles(float reach) {
    std::vector<glm::vec3> pos = {{-reach, -reach * 0.5f, 0.1f},
                                  {reach, -reach * 0.3f, -0.2f},
                                  {0.3f, reach, 0.3f},
                                  {0.0f, -reach, 0.0f}};
    return ndc_scene(pos, {0, 1, 2, 1, 0, 3});
}

TEST_CASE("huge triangles: vertices at 10^6 pixels and beyond the fixed-point range",
          "[oracle][hard][huge]") {
    const int w = 128, h = 96;
    // 2e4 NDC is ~1.3e6 px (inside the 2^21 px guard band); 3e5 and 1e7 NDC lie beyond it and are
    // clipped to the guard band in homogeneous space.
    for (float reach : {2e4f, 3e5f, 1e7f}) {
        clr::Scene scene = huge_triangles(reach);
        INFO("reach " << reach);
        OracleComparison c = check_against_oracle(scene, identity_view(), w, h);
        INFO(c.summary());
        CHECK(c.covered > c.pixels / 4);
        if (reach < 1e6f) {
            // Guard-band clip vertices carry float error, but the edges through the viewport
            // pivot about exact on-screen vertices: few pixels are uncertain.
            CHECK(c.uncertain_edge < c.pixels / 50);
        } else {
            // Cutting an edge ~10^9 px long, the kernel's float t is off by up to ~6u: the clip
            // vertex may slide hundreds of pixels along the band, and the oracle's first-order
            // bound can no longer rule out the kernel dropping it (every pixel uncertain). The
            // corners lie far off screen: hold clraster to the exact frame regardless.
            CHECK(c.any_id_mismatches == 0);
            CHECK(c.any_coverage_mismatches == 0);
        }
    }
}

// 10^9 NDC units = 6.4e10 px: the float intersection with the guard band slides the clip vertices
// past the band itself and setup culls a triangle that covers the whole viewport.
TEST_CASE("huge triangles: a screen-covering triangle with vertices 6e10 pixels out is drawn",
          "[oracle][hard][huge]") {
    const int w = 128, h = 96;
    OracleComparison c =
        render_and_compare(huge_triangles(1e9f), identity_view(), w, h, {}, kSceneColorTolerance);
    INFO(c.summary());
    CHECK(c.covered == c.pixels);
    CHECK(c.any_id_mismatches == 0);
}

TEST_CASE("near plane and w: triangles crossing the near plane, vertices with w <= 0 and w just above 0",
          "[oracle][hard][near]") {
    const int w = 128, h = 96;
    SECTION("a ground plane from behind the eye to the far distance, under a perspective camera") {
        clr::View view = clr::make_look_at_view(glm::vec3(0.0f, 1.0f, 0.0f), glm::vec3(0.0f, 0.8f, -10.0f),
                                                glm::vec3(0.0f, 1.0f, 0.0f), 1.5f, w, h, 0.05f, 200.0f);
        std::mt19937 rng(31);
        std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
        // A 12 x 12 grid of quads on y = 0 from z = +30 (behind the eye) to z = -150, jittered.
        std::vector<glm::vec3> pos;
        std::vector<uint32_t> idx;
        const int n = 12;
        for (int j = 0; j <= n; ++j)
            for (int i = 0; i <= n; ++i) {
                bool interior = i > 0 && j > 0 && i < n && j < n;
                pos.emplace_back(-90.0f + 180.0f * (i + (interior ? 0.2f * unit(rng) : 0.0f)) / n, 0.0f,
                                 30.0f - 180.0f * (j + (interior ? 0.2f * unit(rng) : 0.0f)) / n);
            }
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                uint32_t a = uint32_t(j * (n + 1) + i), b = a + 1, c = a + uint32_t(n + 1), d = c + 1;
                idx.insert(idx.end(), {a, b, d, a, d, c});
            }
        clr::Scene scene = triangles_scene(pos, idx);
        scene.meshes[0].normals.assign(pos.size(), glm::vec3(0.0f, 1.0f, 0.0f));
        OracleComparison c = check_against_oracle(scene, view, w, h);
        CHECK(c.covered > c.pixels / 3);
        CHECK(c.uncertain_edge < c.pixels / 50);
        std::vector<uint32_t> counts = coverage_counts(scene, view, w, h);
        CHECK(*std::max_element(counts.begin(), counts.end()) == 1);  // clipped shared edges: no double hits
    }
    SECTION("w = z_world: vertices at w <= 0, w = 1e-7 and w = 1e-30, near plane at w = 1e-3") {
        // Clip = (x, y, w / 2 - 1.5e-3, w) with w = z: the near plane z >= -w lies at w = 1e-3, so
        // vertices with w <= 0 or just above 0 are clipped there (a near plane much closer to
        // w = 0 than float resolves, 1e-9 say, leaves the clip vertex's sign of w to rounding).
        clr::View view = identity_view();
        view.proj = glm::mat4(0.0f);
        view.proj[0][0] = 1.0f;
        view.proj[1][1] = 1.0f;
        view.proj[2][2] = 0.5f;      // z_clip = z / 2 ...
        view.proj[3][2] = -1.5e-3f;  // ... - 1.5e-3
        view.proj[2][3] = 1.0f;      // w_clip = z
        for (float small_w : {-1.0f, -1e-7f, 0.0f, 1e-7f, 1e-30f}) {
            std::vector<glm::vec3> pos = {
                {-0.9f, -0.8f, 1.0f}, {0.9f, -0.7f, 1.5f}, {0.1f, 0.02f, small_w}, {-0.8f, 0.9f, 2.0f}};
            clr::Scene scene = triangles_scene(pos, {0, 1, 2, 0, 2, 3});
            INFO("w of the shared vertex " << small_w);
            OracleComparison c = check_against_oracle(scene, view, w, h);
            INFO(c.summary());
            // Clip vertices at w = 1e-3 sit ~6e4 px out; the edges through the viewport pivot
            // about exact on-screen vertices.
            CHECK(c.uncertain_edge < c.pixels / 20);
            CHECK(c.covered > c.pixels / 10);
        }
    }
}

TEST_CASE("depth: coplanar ties, near/far ratios up to 10^6 and interpenetrating triangles",
          "[oracle][hard][depth]") {
    const int w = 96, h = 72;
    SECTION("coplanar duplicates: the lowest index wins, whatever the vertex order") {
        std::vector<glm::vec3> pos = {ndc(5, 5, 0.2, w, h), ndc(90, 10, -0.3, w, h), ndc(40, 70, 0.5, w, h)};
        clr::Scene scene = ndc_scene(pos, {1, 2, 0, 0, 1, 2, 0, 1, 2, 2, 0, 1});
        Rendered r = render(scene, identity_view(), w, h);
        size_t covered = 0, not_lowest = 0;
        for (uint64_t key : r.visibility) {
            if (triangle_of(key) == CLR_NO_TRIANGLE) continue;
            ++covered;
            // Triangles 1 and 2 are bit-identical (same vertex order): 2 never wins. 0 and 3 are
            // rotations, whose float planes may differ in the last bit: either may win.
            not_lowest += triangle_of(key) == 2;
        }
        CHECK(covered > 1500);
        CHECK(not_lowest == 0);
        check_against_oracle(scene, identity_view(), w, h);
    }
    SECTION("coplanar overlapping triangles: the winner is the same on every run") {
        std::vector<glm::vec3> pos = {ndc(2, 2, 0.1, w, h), ndc(94, 4, 0.1, w, h), ndc(30, 70, 0.7, w, h)};
        // A smaller triangle inside the first, on the same plane (its vertices are points of it).
        glm::dvec3 a(pos[0]), b(pos[1]), c(pos[2]);
        for (glm::dvec3 bary :
             {glm::dvec3(0.6, 0.2, 0.2), glm::dvec3(0.2, 0.6, 0.2), glm::dvec3(0.2, 0.2, 0.6)})
            pos.push_back(glm::vec3(bary.x * a + bary.y * b + bary.z * c));
        clr::Scene scene = ndc_scene(pos, {0, 1, 2, 3, 4, 5});
        Rendered first = render(scene, identity_view(), w, h);
        for (int run = 0; run < 3; ++run)
            CHECK(render(scene, identity_view(), w, h).visibility == first.visibility);
        check_against_oracle(scene, identity_view(), w, h);
    }
    SECTION("parallel planes at near/far = 10^6: every pixel the oracle resolves matches") {
        const float fovy = 1.2f;
        clr::View view = clr::make_look_at_view(glm::vec3(0.0f), glm::vec3(0.0f, 0.0f, -1.0f),
                                                glm::vec3(0, 1, 0), fovy, w, h, 0.01f, 1e4f);
        // Pairs of quads at distance d and d (1 + delta), the nearer drawn second, each pair
        // filling one cell of a 4 x 3 grid of the view. Window depth 1 - n/d resolves
        // delta >~ 32 u d / n: delta = 0.1 separates all but the farthest, 1e-4 only up close,
        // 1e-6 nothing but the nearest.
        std::vector<glm::vec3> pos;
        std::vector<uint32_t> idx;
        const double distances[4] = {0.05, 1.0, 100.0, 5000.0}, deltas[3] = {0.1, 1e-4, 1e-6};
        const double ty = std::tan(fovy / 2.0), tx = ty * w / h;
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 3; ++j)
                for (int layer = 1; layer >= 0; --layer) {
                    double d = distances[i] * (1.0 + layer * deltas[j]);
                    double x0 = (-1.0 + 0.5 * i) * tx * d, x1 = (-0.5 + 0.5 * i) * tx * d;
                    double y0 = (-1.0 + 2.0 * j / 3.0) * ty * d, y1 = (-1.0 + 2.0 * (j + 1) / 3.0) * ty * d;
                    uint32_t base = uint32_t(pos.size());
                    pos.insert(pos.end(), {glm::vec3(x0, y0, -d), glm::vec3(x1, y0, -d),
                                           glm::vec3(x1, y1, -d), glm::vec3(x0, y1, -d)});
                    idx.insert(idx.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
                }
        clr::Scene scene = triangles_scene(pos, idx);
        OracleComparison c = check_against_oracle(scene, view, w, h);
        CHECK(c.covered > c.pixels * 9 / 10);
        CHECK(c.certain > c.pixels / 5);  // the resolvable cells are certain, and match
        CHECK(c.uncertain_depth > 0);     // and the oracle does see where float depth runs out
    }
    SECTION("interpenetrating triangles: the intersection line matches the oracle") {
        std::mt19937 rng(808);
        std::uniform_real_distribution<double> ux(0.0, w), uy(0.0, h), uz(-0.9, 0.9);
        std::vector<glm::vec3> pos;
        std::vector<uint32_t> idx;
        for (int t = 0; t < 40; ++t) {
            uint32_t base = uint32_t(pos.size());
            for (int k = 0; k < 3; ++k) pos.push_back(ndc(ux(rng), uy(rng), uz(rng), w, h));
            idx.insert(idx.end(), {base, base + 1, base + 2});
        }
        clr::Scene scene = ndc_scene(pos, idx);
        OracleComparison c = check_against_oracle(scene, identity_view(), w, h);
        // Depth-uncertain pixels lie along intersection lines only: a thin set.
        CHECK(c.uncertain_depth < c.pixels / 50);
        CHECK(c.covered > c.pixels / 2);
    }
}

TEST_CASE("degenerate input: zero area, collinear, repeated vertices, NaN and Inf, bad normals",
          "[oracle][hard][degenerate]") {
    const int w = 64, h = 64;
    const float nan = std::nanf(""), inf = std::numeric_limits<float>::infinity();
    std::vector<glm::vec3> pos = {// 0: a good triangle, the background
                                  ndc(2, 2, 0.5, w, h),
                                  ndc(62, 3, 0.5, w, h),
                                  ndc(30, 62, 0.5, w, h),
                                  // 1: zero area (repeated vertex), 2: collinear, 3: all three equal
                                  ndc(10, 10, 0, w, h),
                                  ndc(10, 10, 0, w, h),
                                  ndc(40, 30, 0, w, h),
                                  ndc(5, 5, 0, w, h),
                                  ndc(20, 20, 0, w, h),
                                  ndc(35, 35, 0, w, h),
                                  ndc(20, 30, 0, w, h),
                                  ndc(20, 30, 0, w, h),
                                  ndc(20, 30, 0, w, h),
                                  // 4..6: NaN, +Inf, -Inf positions
                                  {nan, 0.1f, 0.0f},
                                  ndc(40, 40, 0, w, h),
                                  ndc(10, 50, 0, w, h),
                                  {inf, 0.0f, 0.0f},
                                  ndc(40, 40, 0, w, h),
                                  ndc(10, 50, 0, w, h),
                                  {0.0f, -inf, 0.0f},
                                  ndc(40, 40, 0, w, h),
                                  ndc(10, 50, 0, w, h)};
    std::vector<uint32_t> idx;
    for (uint32_t i = 0; i < pos.size(); ++i) idx.push_back(i);
    // 7..9: in front, with zero-length, tiny (1e-3) and large (1e3) normals.
    for (int k = 0; k < 3; ++k) {
        uint32_t base = uint32_t(pos.size());
        pos.insert(pos.end(), {ndc(5 + 18 * k, 30, -0.5, w, h), ndc(22 + 18 * k, 30, -0.5, w, h),
                               ndc(12 + 18 * k, 55, -0.5, w, h)});
        idx.insert(idx.end(), {base, base + 1, base + 2});
    }
    clr::Scene scene = ndc_scene(pos, idx);
    std::vector<glm::vec3>& n = scene.meshes[0].normals;
    for (int i = 0; i < 3; ++i) {
        n[size_t(21 + i)] = glm::vec3(0.0f);
        n[size_t(24 + i)] = glm::vec3(0.3f, 0.2f, 1.0f) * 1e-3f;
        n[size_t(27 + i)] = glm::vec3(-0.3f, 0.1f, 1.0f) * 1e3f;
    }
    n[0] = glm::vec3(nan, 0.0f, 1.0f);  // a NaN normal at one vertex of the background
    clr::RenderSettings settings;
    clr::ReferenceFrame ref;
    OracleComparison c =
        render_and_compare(scene, identity_view(), w, h, settings, kSceneColorTolerance, &ref);
    INFO(c.summary());
    CHECK(c.id_mismatches == 0);
    CHECK(c.coverage_mismatches == 0);
    CHECK(c.nonfinite == 0);
    CHECK(c.color_mismatches == 0);
    for (uint32_t t = 1; t <= 6; ++t) CHECK(!ref.triangles[t].visible());
    CHECK((ref.triangles[4].flags & CLR_TRI_NONFINITE) != 0);
    size_t degenerate_pixels = 0, normal_pixels = 0;
    for (uint32_t id : ref.visibility.triangle) {
        degenerate_pixels += id >= 1 && id <= 6;
        normal_pixels += id >= 7 && id <= 9;
    }
    CHECK(degenerate_pixels == 0);
    CHECK(normal_pixels > 300);
}

TEST_CASE("shading extremes: n.l < 0, a light at the surface, shininess 1 and 10^4",
          "[oracle][hard][shading]") {
    const int w = 64, h = 64;
    // A plane z = 0 facing +z (three materials side by side), lit by a directional light from
    // behind it (n.l < 0), a point light lying in the plane itself (c = 0 at its pixel) and one
    // just above; the camera looks straight down.
    std::vector<glm::vec3> pos;
    std::vector<uint32_t> idx;
    clr::Scene scene;
    scene.source = "shading extremes";
    const float roughness[3] = {1.0f, 0.5f, 0.05f};  // shininess 1, 30, 10^4
    for (int m = 0; m < 3; ++m) {
        clr::Mesh mesh;
        float x0 = -1.5f + m * 1.0f, x1 = x0 + 1.0f;
        mesh.positions = {{x0, -1.5f, 0.0f}, {x1, -1.5f, 0.0f}, {x1, 1.5f, 0.0f}, {x0, 1.5f, 0.0f}};
        mesh.normals.assign(4, glm::vec3(0.0f, 0.0f, 1.0f));
        mesh.indices = {0, 1, 2, 0, 2, 3};
        mesh.material = m;
        clr::Material material;
        material.roughness = roughness[m];
        material.base_color = glm::vec4(0.9f, 0.6f, 0.3f, 1.0f);
        scene.materials.push_back(material);
        scene.meshes.push_back(mesh);
        scene.draws.push_back(clr::Draw{m, glm::mat4(1.0f)});
    }
    clr::Light behind;
    behind.type = clr::Light::Type::Directional;
    behind.direction = glm::vec3(0.0f, 0.0f, 1.0f);  // travels +z: lights the back, n.l = -1
    clr::Light in_plane;
    in_plane.type = clr::Light::Type::Point;
    in_plane.position = glm::vec3(0.0f, 0.0f, 0.0f);
    in_plane.intensity = 1e-3f;
    clr::Light above;
    above.type = clr::Light::Type::Point;
    above.position = glm::vec3(0.3f, 0.2f, 0.5f);
    above.intensity = 2.0f;
    scene.lights = {behind, in_plane, above};
    clr::View view =
        clr::make_look_at_view(glm::vec3(0.0f, 0.0f, 3.0f), glm::vec3(0.0f), glm::vec3(0, 1, 0), 1.2f, w, h);
    clr::RenderSettings settings;
    settings.light = clr::LightMode::Scene;
    settings.attenuation = glm::vec3(0.0f, 0.0f, 1.0f);  // 1 / c^2, floored at 1e-6 at the light
    OracleComparison c = check_against_oracle(scene, view, w, h, settings);
    CHECK(c.covered > c.pixels / 2);
}

TEST_CASE("shading extremes: very bright lights never put NaN, Inf or a wrong colour in the image",
          "[oracle][hard][shading]") {
    const int w = 32, h = 32;
    std::vector<glm::vec3> pos = {{-2.0f, -2.0f, 0.0f}, {2.0f, -2.0f, 0.0f}, {0.0f, 2.0f, 0.0f}};
    clr::Scene scene = triangles_scene(pos, {0, 1, 2}, false);  // the default material: ks = 0, s = 1
    clr::Light bright;
    bright.type = clr::Light::Type::Point;
    bright.position = glm::vec3(0.0f, 0.0f, 0.01f);
    bright.intensity = 1e38f;  // x 1e4 attenuation: beyond float range in the kernel
    scene.lights = {bright};
    clr::View view =
        clr::make_look_at_view(glm::vec3(0.0f, 0.0f, 3.0f), glm::vec3(0.0f), glm::vec3(0, 1, 0), 1.2f, w, h);
    clr::RenderSettings settings;
    settings.light = clr::LightMode::Scene;
    // Linear values beyond float range cannot match the double oracle (the kernel saturates each
    // light's term at 3e38, the oracle only the sum), so compare what the image holds: every lit
    // pixel saturates to 255 and nothing is NaN or Inf.
    Rendered r = render(scene, view, w, h, settings);
    int covered = 0, not_saturated = 0;
    for (int py = 0; py < h; ++py)
        for (int px = 0; px < w; ++px) {
            if (triangle_of(r.visibility[size_t(py) * w + px]) == CLR_NO_TRIANGLE) continue;
            ++covered;
            const uint8_t* rgb = &r.rgba8[(size_t(h - 1 - py) * w + px) * 4];
            not_saturated += rgb[0] != 255 || rgb[1] != 255 || rgb[2] != 255;
        }
    for (float c : r.color) REQUIRE(std::isfinite(c));
    CHECK(covered > 100);
    CHECK(not_saturated == 0);
}
