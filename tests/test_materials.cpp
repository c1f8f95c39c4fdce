// test_materials.cpp: materials on built scenes against CONVENTIONS.md worked out here (base colour
// = factor x texture x COLOR_0, emissive, unlit, double-sided back faces, alpha MASK and BLEND,
// what --light headlight ignores), and three Khronos test scenes of ../shared/scenes checked
// against expectations derived from their geometry and textures (never from our own output):
// TextureSettingsTest, TextureCoordinateTest and AlphaBlendModeTest.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <glm/gtc/matrix_transform.hpp>
#include <sstream>

#include "scene/gltf_loader.h"
#include "test_support.h"

using namespace test_support;

namespace {

const double kBackground = srgb_byte_to_linear(26);  // CONVENTIONS.md's clear colour, linear

// ---- built scenes in the identity view (clip = world, w = 1) -------------------------------------

constexpr int kSize = 64;  // image width and height

// A square of NDC half-size `half` in the plane z, normals n, UVs (0,0) (1,0) (1,1) (0,1);
// counter-clockwise in window coordinates (a front face) unless `clockwise`.
clr::Scene square_scene(float half = 0.75f, bool clockwise = false, glm::vec3 n = {0, 0, 1}, float z = 0.0f) {
    std::vector<uint32_t> indices =
        clockwise ? std::vector<uint32_t>{0, 2, 1, 0, 3, 2} : std::vector<uint32_t>{0, 1, 2, 0, 2, 3};
    clr::Scene scene = triangles_scene(
        {{-half, -half, z}, {half, -half, z}, {half, half, z}, {-half, half, z}}, indices, true);
    scene.meshes[0].normals.assign(4, n);
    scene.meshes[0].texcoords = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    return scene;
}

clr::Texture solid_texture(uint8_t r, uint8_t g, uint8_t b, uint8_t a) {
    clr::Texture t;
    t.name = "1x1";
    t.width = t.height = 1;
    t.rgba = {r, g, b, a};
    return t;
}

// Barycentrics of window pixel (px, py)'s centre in triangle t of mesh 0 in the identity view
// (NDC = position, so screen-linear = perspective-correct).
glm::dvec3 identity_barycentrics(const clr::Scene& scene, uint32_t t, int px, int py) {
    const clr::Mesh& m = scene.meshes[0];
    glm::dvec2 p((px + 0.5) * 2.0 / kSize - 1.0, (py + 0.5) * 2.0 / kSize - 1.0);
    glm::dvec2 v[3];
    for (int i = 0; i < 3; ++i) v[i] = glm::dvec2(m.positions[m.indices[3 * t + uint32_t(i)]]);
    auto cross2 = [](glm::dvec2 a, glm::dvec2 b) { return a.x * b.y - a.y * b.x; };
    double area = cross2(v[1] - v[0], v[2] - v[0]);
    return glm::dvec3(cross2(v[1] - p, v[2] - p), cross2(v[2] - p, v[0] - p), cross2(v[0] - p, v[1] - p)) /
           area;
}

glm::dvec4 interpolate_colors(const clr::Scene& scene, uint32_t t, glm::dvec3 b) {
    const clr::Mesh& m = scene.meshes[0];
    glm::dvec4 c(0.0);
    for (int i = 0; i < 3; ++i) c += glm::dvec4(m.colors[m.indices[3 * t + uint32_t(i)]]) * b[i];
    return c;
}

struct PixelCheck {
    int checked = 0, bad = 0;
    double worst = 0.0;
    std::string first;
    void compare(const float* got, glm::dvec3 want, double tolerance, int px, int py) {
        ++checked;
        double err = 0.0;
        for (int c = 0; c < 3; ++c) err = std::max(err, std::abs(double(got[c]) - want[c]));
        worst = std::max(worst, err);
        if (err <= tolerance) return;
        if (bad++ == 0) {
            std::ostringstream o;
            o << "pixel (" << px << ", " << py << "): got (" << got[0] << ", " << got[1] << ", " << got[2]
              << "), want (" << want.x << ", " << want.y << ", " << want.z << ")";
            first = o.str();
        }
    }
};

// Renders `scene` in the identity view and compares every covered pixel with expected(t, px, py);
// returns the check and the number of pixels covered.
template <typename Expected>
PixelCheck check_identity_render(const clr::Scene& scene, const clr::RenderSettings& settings,
                                 Expected expected, double tolerance = 1e-5) {
    Rendered r = render(scene, identity_view(), kSize, kSize, settings);
    PixelCheck check;
    for (int py = 0; py < kSize; ++py)
        for (int px = 0; px < kSize; ++px) {
            uint32_t t = triangle_of(visibility_at(r, kSize, px, py));
            if (t == CLR_NO_TRIANGLE) continue;
            check.compare(linear_at(r, kSize, kSize, px, py), expected(t, px, py), tolerance, px, py);
        }
    return check;
}

clr::RenderSettings light_mode(clr::LightMode mode, bool general = false) {
    clr::RenderSettings s;
    s.light = mode;
    s.general_kernels = general;
    return s;
}

// Headlight in the identity view: L = -forward = +Z, so a +Z normal gets A = 0.1 + 1.
constexpr double kFacingLight = 1.1;

}  // namespace

// Tolerance 1e-5 (linear) in these built-scene tests: a dozen float operations on values <= 1.1
// and the float sRGB decode table; anything wrong in the formula is off by far more.

TEST_CASE("base colour = baseColorFactor x texture x COLOR_0, and the headlight ignores COLOR_0",
          "[materials]") {
    clr::Scene scene = square_scene();
    scene.materials[0].base_color = {0.5f, 0.8f, 1.0f, 1.0f};
    scene.materials[0].base_color_texture = 0;
    scene.textures.push_back(solid_texture(200, 120, 60, 255));  // a 1x1 texture: any UV gives this texel
    scene.meshes[0].colors = {{1.0f, 0.5f, 0.25f, 1.0f},
                              {0.2f, 1.0f, 0.6f, 1.0f},
                              {0.9f, 0.1f, 1.0f, 1.0f},
                              {0.4f, 0.7f, 0.3f, 1.0f}};
    const glm::dvec3 factor(0.5, 0.8, 1.0);
    const glm::dvec3 texel(srgb_byte_to_linear(200), srgb_byte_to_linear(120), srgb_byte_to_linear(60));
    for (bool general : {false, true}) {
        INFO("general kernels " << general);
        PixelCheck lit = check_identity_render(
            scene, light_mode(clr::LightMode::Scene, general), [&](uint32_t t, int px, int py) {
                glm::dvec3 color =
                    glm::dvec3(interpolate_colors(scene, t, identity_barycentrics(scene, t, px, py)));
                return factor * texel * color * kFacingLight;
            });
        INFO(lit.first);
        CHECK(lit.bad == 0);
        CHECK(lit.checked > 2000);
        PixelCheck head =
            check_identity_render(scene, light_mode(clr::LightMode::Headlight, general),
                                  [&](uint32_t, int, int) { return factor * texel * kFacingLight; });
        INFO(head.first);
        CHECK(head.bad == 0);
        CHECK(head.checked > 2000);
    }
}

TEST_CASE("emissive is added with scene lighting and ignored by the headlight", "[materials]") {
    clr::Scene scene = square_scene();
    scene.materials[0].base_color = {0.3f, 0.2f, 0.1f, 1.0f};
    scene.materials[0].emissive = {0.05f, 0.4f, 0.2f};
    const glm::dvec3 base(0.3, 0.2, 0.1), emissive(0.05, 0.4, 0.2);
    for (bool general : {false, true}) {
        INFO("general kernels " << general);
        PixelCheck lit =
            check_identity_render(scene, light_mode(clr::LightMode::Scene, general),
                                  [&](uint32_t, int, int) { return base * kFacingLight + emissive; });
        INFO(lit.first);
        CHECK(lit.bad == 0);
        CHECK(lit.checked > 2000);
        PixelCheck head = check_identity_render(scene, light_mode(clr::LightMode::Headlight, general),
                                                [&](uint32_t, int, int) { return base * kFacingLight; });
        INFO(head.first);
        CHECK(head.bad == 0);
    }
}

TEST_CASE("unlit materials show the base colour unlit, and the headlight lights them", "[materials]") {
    clr::Scene scene = square_scene();
    scene.materials[0].base_color = {0.6f, 0.3f, 0.9f, 1.0f};
    scene.materials[0].unlit = true;
    scene.meshes[0].colors.assign(4, glm::vec4(0.5f, 1.0f, 0.25f, 1.0f));
    const glm::dvec3 base(0.6, 0.3, 0.9), vertex(0.5, 1.0, 0.25);
    for (bool general : {false, true}) {
        INFO("general kernels " << general);
        PixelCheck lit = check_identity_render(scene, light_mode(clr::LightMode::Scene, general),
                                               [&](uint32_t, int, int) { return base * vertex; });
        INFO(lit.first);
        CHECK(lit.bad == 0);
        CHECK(lit.checked > 2000);
        // CONVENTIONS.md: the reference ignores KHR_materials_unlit (and COLOR_0).
        PixelCheck head = check_identity_render(scene, light_mode(clr::LightMode::Headlight, general),
                                                [&](uint32_t, int, int) { return base * kFacingLight; });
        INFO(head.first);
        CHECK(head.bad == 0);
    }
}

TEST_CASE("double-sided back faces are lit with the negated normal in every shading mode", "[materials]") {
    const glm::dvec3 base(0.7, 0.5, 0.3);
    for (clr::ShadingMode mode :
         {clr::ShadingMode::Phong, clr::ShadingMode::Gouraud, clr::ShadingMode::Flat}) {
        for (bool general : {false, true}) {
            INFO("shading " << int(mode) << " general " << general);
            clr::RenderSettings settings = light_mode(clr::LightMode::Headlight, general);
            settings.shading = mode;
            // Clockwise in the window: a back face. Its normals point away (-Z), so the shading
            // normal -n = +Z faces the headlight: A = 1.1.
            clr::Scene away = square_scene(0.75f, true, {0, 0, -1});
            away.materials[0].base_color = {0.7f, 0.5f, 0.3f, 1.0f};
            PixelCheck facing = check_identity_render(
                away, settings, [&](uint32_t, int, int) { return base * kFacingLight; });
            INFO(facing.first);
            CHECK(facing.bad == 0);
            CHECK(facing.checked > 2000);
            // Normals towards the viewer on a back face: -n = -Z, N.L = -1: ambient only, 0.1.
            clr::Scene toward = square_scene(0.75f, true, {0, 0, 1});
            toward.materials[0].base_color = {0.7f, 0.5f, 0.3f, 1.0f};
            PixelCheck ambient =
                check_identity_render(toward, settings, [&](uint32_t, int, int) { return base * 0.1; });
            INFO(ambient.first);
            CHECK(ambient.bad == 0);
            CHECK(ambient.checked > 2000);
            // Single-sided: the back face is culled.
            toward.materials[0].double_sided = false;
            Rendered culled = render(toward, identity_view(), kSize, kSize, settings);
            int covered = 0;
            for (uint64_t key : culled.visibility) covered += triangle_of(key) != CLR_NO_TRIANGLE;
            CHECK(covered == 0);
        }
    }
}

TEST_CASE("alpha MASK without a texture keeps or discards the whole primitive", "[materials][alpha]") {
    struct Case {
        float alpha, cutoff;
        bool drawn;  // glTF: rendered where alpha >= alphaCutoff
    };
    const Case cases[] = {{0.4f, 0.5f, false},
                          {0.5f, 0.5f, true},
                          {0.7f, 0.75f, false},
                          {0.9f, 0.75f, true},
                          {0.0f, 0.0f, true}};
    for (const Case& c : cases)
        for (clr::LightMode mode : {clr::LightMode::Scene, clr::LightMode::Headlight})
            for (bool general : {false, true}) {
                INFO("alpha " << c.alpha << " cutoff " << c.cutoff << " headlight "
                              << (mode == clr::LightMode::Headlight) << " general " << general);
                clr::Scene scene = square_scene();
                scene.meshes[0].texcoords.clear();
                scene.materials[0].alpha_mode = clr::AlphaMode::Mask;
                scene.materials[0].base_color.a = c.alpha;
                scene.materials[0].alpha_cutoff = c.cutoff;
                Rendered r = render(scene, identity_view(), kSize, kSize, light_mode(mode, general));
                int covered = 0;
                for (uint64_t key : r.visibility) covered += triangle_of(key) != CLR_NO_TRIANGLE;
                // The square covers 48 x 48 pixel centres.
                CHECK(covered == (c.drawn ? 48 * 48 : 0));
            }
}

TEST_CASE("alpha MASK per fragment: texture alpha and COLOR_0 alpha, and the headlight ignores COLOR_0",
          "[materials][alpha]") {
    SECTION("texture alpha, nearest: the left half (u < 0.5) is opaque, the right half transparent") {
        clr::Scene scene = square_scene();
        scene.materials[0].alpha_mode = clr::AlphaMode::Mask;
        scene.materials[0].base_color_texture = 0;
        clr::Texture tex;
        tex.name = "2x1 alpha";
        tex.width = 2;
        tex.height = 1;
        tex.rgba = {255, 255, 255, 255, 255, 255, 255, 0};
        tex.min_filter = clr::Filter::Nearest;
        tex.mag_filter = clr::Filter::Nearest;
        scene.textures.push_back(tex);
        for (bool general : {false, true}) {
            Rendered r =
                render(scene, identity_view(), kSize, kSize, light_mode(clr::LightMode::Scene, general));
            int wrong = 0, kept = 0;
            for (int py = 8; py < 56; ++py)
                for (int px = 8; px < 56; ++px) {
                    // u = (x_ndc + 0.75) / 1.5 at the pixel centre; pixel 31's centre has u < 0.5.
                    const double u = ((px + 0.5) * 2.0 / kSize - 1.0 + 0.75) / 1.5;
                    const bool drawn = triangle_of(visibility_at(r, kSize, px, py)) != CLR_NO_TRIANGLE;
                    wrong += drawn != (u < 0.5);
                    kept += drawn;
                }
            CHECK(wrong == 0);
            CHECK(kept == 24 * 48);
        }
    }
    SECTION("COLOR_0 alpha ramping 0 -> 1 left to right, cutoff 0.3") {
        clr::Scene scene = square_scene();
        scene.meshes[0].texcoords.clear();
        scene.materials[0].alpha_mode = clr::AlphaMode::Mask;
        scene.materials[0].alpha_cutoff = 0.3f;
        scene.meshes[0].colors = {{1, 1, 1, 0}, {1, 1, 1, 1}, {1, 1, 1, 1}, {1, 1, 1, 0}};
        for (bool general : {false, true}) {
            Rendered lit =
                render(scene, identity_view(), kSize, kSize, light_mode(clr::LightMode::Scene, general));
            Rendered head =
                render(scene, identity_view(), kSize, kSize, light_mode(clr::LightMode::Headlight, general));
            int wrong = 0, kept = 0, head_kept = 0;
            for (int py = 8; py < 56; ++py)
                for (int px = 8; px < 56; ++px) {
                    const double alpha =
                        ((px + 0.5) * 2.0 / kSize - 1.0 + 0.75) / 1.5;  // COLOR_0 alpha there
                    const bool drawn = triangle_of(visibility_at(lit, kSize, px, py)) != CLR_NO_TRIANGLE;
                    if (std::abs(alpha - 0.3) > 1e-4) wrong += drawn != (alpha >= 0.3);
                    kept += drawn;
                    head_kept += triangle_of(visibility_at(head, kSize, px, py)) != CLR_NO_TRIANGLE;
                }
            INFO("general " << general);
            CHECK(wrong == 0);
            CHECK(kept > 30 * 48);
            CHECK(head_kept == 48 * 48);  // the headlight: no COLOR_0, factor alpha 1 >= 0.3
        }
    }
}

TEST_CASE("alpha BLEND composites back to front with scene lighting, and the headlight draws it opaque",
          "[materials][alpha]") {
    // A look-at camera (the blend order is by distance from the eye): two blend squares at z = 0
    // and z = 0.5 over an opaque one at z = -0.5, all facing the camera, nested so that each
    // pixel class below has a known stack.
    const int w = 64, h = 64;
    clr::View view = clr::make_look_at_view({0, 0, 4}, {0, 0, 0}, {0, 1, 0}, glm::radians(45.0f), w, h);
    clr::Scene scene;
    scene.source = "blend test";
    struct Layer {
        float half, z;
        glm::vec4 color;
        clr::AlphaMode mode;
    };
    const Layer layers[] = {{1.0f, -0.5f, {0.2f, 0.6f, 0.3f, 1.0f}, clr::AlphaMode::Opaque},
                            {0.8f, 0.0f, {0.9f, 0.1f, 0.1f, 0.25f}, clr::AlphaMode::Blend},
                            {0.4f, 0.5f, {0.1f, 0.2f, 0.9f, 0.5f}, clr::AlphaMode::Blend}};
    // Submitted nearest first, so that only the sort can put them back to front.
    for (int i = 2; i >= 0; --i) {
        const Layer& l = layers[i];
        clr::Mesh m;
        m.positions = {
            {-l.half, -l.half, l.z}, {l.half, -l.half, l.z}, {l.half, l.half, l.z}, {-l.half, l.half, l.z}};
        m.normals.assign(4, glm::vec3(0, 0, 1));
        m.indices = {0, 1, 2, 0, 2, 3};
        m.material = int(scene.materials.size());
        clr::Material mat;
        mat.base_color = l.color;
        mat.alpha_mode = l.mode;
        scene.materials.push_back(mat);
        scene.draws.push_back(clr::Draw{int(scene.meshes.size()), glm::mat4(1.0f)});
        scene.meshes.push_back(m);
    }
    // Headlight L = +Z, N = +Z: lit colour = 1.1 x base (roughness 1: no specular).
    auto lit = [&](int i) { return glm::dvec3(layers[i].color) * kFacingLight; };
    auto over = [&](int i, glm::dvec3 below) {
        double a = layers[i].color.a;
        return lit(i) * a + below * (1 - a);
    };
    // Sample points on the ray through each pixel class, as world points on the z = 0 plane.
    struct Probe {
        glm::dvec3 world;
        glm::dvec3 blended, opaque;  // expected with scene lighting / with the headlight
    };
    const glm::dvec3 bg(kBackground);
    const Probe probes[] = {
        {{0.0, 0.0, 0.5}, over(2, over(1, lit(0))), lit(2)},  // inside all three
        {{0.6, 0.0, 0.0}, over(1, lit(0)), lit(1)},           // the middle and the opaque one
        {{0.9, 0.9, -0.5}, lit(0), lit(0)},                   // the opaque one only
        {{1.6, 1.6, 0.0}, bg, bg},                            // nothing
    };
    for (bool general : {false, true})
        for (clr::LightMode mode : {clr::LightMode::Scene, clr::LightMode::Headlight}) {
            INFO("general " << general << " headlight " << (mode == clr::LightMode::Headlight));
            Rendered r = render(scene, view, w, h, light_mode(mode, general));
            for (const Probe& p : probes) {
                glm::dvec3 win = window_of(view, w, h, p.world);
                const int px = int(win.x), py = int(win.y);
                const float* got = linear_at(r, w, h, px, py);
                const glm::dvec3 want = mode == clr::LightMode::Scene ? p.blended : p.opaque;
                INFO("probe (" << p.world.x << ", " << p.world.y << ") pixel (" << px << ", " << py << ")");
                for (int c = 0; c < 3; ++c) CHECK(got[c] == Approx(want[c]).margin(1e-5));
            }
        }
}

// ---- the Khronos test scenes --------------------------------------------------------------------

namespace {

int material_index(const clr::Scene& scene, const std::string& name) {
    for (size_t i = 0; i < scene.materials.size(); ++i)
        if (scene.materials[i].name == name) return int(i);
    FAIL("no material named " << name);
    return -1;
}

// World-space positions of every vertex of the draws whose mesh uses `material`.
std::vector<glm::dvec3> world_vertices(const clr::Scene& scene, int material) {
    std::vector<glm::dvec3> out;
    for (const clr::Draw& d : scene.draws) {
        const clr::Mesh& m = scene.meshes[size_t(d.mesh)];
        if (m.material != material) continue;
        for (const glm::vec3& p : m.positions) out.push_back(glm::dvec3(d.world * glm::vec4(p, 1.0f)));
    }
    return out;
}

// For each draw, its first triangle in the renderer's numbering (draws of empty meshes skipped)
// and one past its last.
std::vector<std::pair<uint32_t, uint32_t>> draw_triangle_ranges(const clr::Scene& scene) {
    std::vector<std::pair<uint32_t, uint32_t>> ranges;
    uint32_t first = 0;
    for (const clr::Draw& d : scene.draws) {
        uint32_t n = uint32_t(scene.meshes[size_t(d.mesh)].indices.size() / 3);
        ranges.emplace_back(first, first + n);
        first += n;
    }
    return ranges;
}

int draw_of_triangle(const std::vector<std::pair<uint32_t, uint32_t>>& ranges, uint32_t t) {
    for (size_t d = 0; d < ranges.size(); ++d)
        if (t >= ranges[d].first && t < ranges[d].second) return int(d);
    return -1;
}

struct PixelBox {
    int x0, y0, x1, y1;  // window pixels, inclusive
};

// The window-space bounding box of world points, shrunk by `inset` of its size on every side.
PixelBox project_box(const clr::View& view, int w, int h, const std::vector<glm::dvec3>& points,
                     double inset) {
    double lo_x = 1e30, lo_y = 1e30, hi_x = -1e30, hi_y = -1e30;
    for (const glm::dvec3& p : points) {
        glm::dvec3 win = window_of(view, w, h, p);
        lo_x = std::min(lo_x, win.x);
        hi_x = std::max(hi_x, win.x);
        lo_y = std::min(lo_y, win.y);
        hi_y = std::max(hi_y, win.y);
    }
    const double dx = (hi_x - lo_x) * inset, dy = (hi_y - lo_y) * inset;
    return {int(std::ceil(lo_x + dx)), int(std::ceil(lo_y + dy)), int(std::floor(hi_x - dx)),
            int(std::floor(hi_y - dy))};
}

// "Green" and "red" as the test textures draw them (saturated marks on white), from sRGB bytes.
bool is_green(const uint8_t* c) {
    return c[1] > 100 && c[1] > c[0] + 60 && c[1] > c[2] + 60;
}
bool is_red(const uint8_t* c) {
    return c[0] > 100 && c[0] > c[1] + 60 && c[0] > c[2] + 60;
}

// Per-cell green fraction of a box split into n x n cells, and the box's red fraction.
struct BoxPattern {
    std::vector<double> green;
    double red = 0.0, green_total = 0.0;
};

BoxPattern box_pattern(const Rendered& r, int w, int h, const PixelBox& b, int n) {
    BoxPattern out;
    out.green.assign(size_t(n * n), 0.0);
    std::vector<int> counts(size_t(n * n), 0);
    int pixels = 0, red = 0, green = 0;
    for (int py = b.y0; py <= b.y1; ++py)
        for (int px = b.x0; px <= b.x1; ++px) {
            const int cx = std::min(n - 1, (px - b.x0) * n / (b.x1 - b.x0 + 1));
            const int cy = std::min(n - 1, (py - b.y0) * n / (b.y1 - b.y0 + 1));
            const uint8_t* c = rgba8_at(r, w, h, px, py);
            out.green[size_t(cy * n + cx)] += is_green(c);
            counts[size_t(cy * n + cx)]++;
            ++pixels;
            red += is_red(c);
            green += is_green(c);
        }
    for (size_t i = 0; i < counts.size(); ++i) out.green[i] /= std::max(1, counts[i]);
    out.red = double(red) / std::max(1, pixels);
    out.green_total = double(green) / std::max(1, pixels);
    return out;
}

}  // namespace

TEST_CASE("TextureSettingsTest: every box of the Test column looks like its Sample pass box",
          "[materials][shared]") {
    const std::string file = "TextureSettingsTest/TextureSettingsTest.gltf";
    if (!have_shared_scene(file)) return;
    const clr::Scene scene = clr::load_gltf(shared_scene_path(file));
    // The root node turns the model's XZ plane into the world's XY plane: every test box lies at
    // world z = 0 (front polygons of the sidedness tests at z = 0.1), facing +Z. Per mesh, the
    // "Test" column is the box at world x in [0, 0.9] and "Sample pass" the one at [2.15, 3.05]
    // (the label texture names them; the labels sit above the columns, at world y ~ 3.6).
    // The camera looks straight at both columns.
    const int w = 360, h = 640;
    clr::View view = clr::make_look_at_view({1.53f, -1.1f, 11.5f}, {1.53f, -1.1f, 0.0f}, {0, 1, 0},
                                            glm::radians(45.0f), w, h);
    struct Columns {
        BoxPattern test, sample;
        double worst_cell = 0.0;  // largest difference of a cell's green fraction
    };
    // The Test and Sample pass boxes of the mesh with material `name`, split into 3 x 3 cells
    // (each ~18 pixels: the scene's own UVs put a test mark up to 2 pixels off its sample's).
    auto columns = [&](const clr::Scene& s, const Rendered& r, const char* name) {
        std::vector<glm::dvec3> test_column, sample_column;
        for (const glm::dvec3& p : world_vertices(s, material_index(s, name)))
            (p.x < 1.5 ? test_column : sample_column).push_back(p);
        REQUIRE(test_column.size() >= 4);
        REQUIRE(sample_column.size() >= 4);
        Columns c;
        c.test = box_pattern(r, w, h, project_box(view, w, h, test_column, 0.06), 3);
        c.sample = box_pattern(r, w, h, project_box(view, w, h, sample_column, 0.06), 3);
        for (size_t i = 0; i < c.test.green.size(); ++i)
            c.worst_cell = std::max(c.worst_cell, std::abs(c.test.green[i] - c.sample.green[i]));
        return c;
    };
    const char* tests[] = {"SingleSidedMaterial",    "DoubleSidedMaterial",    "TextureClampMaterialS",
                           "TextureClampMaterialT",  "TextureRepeatMaterialS", "TextureRepeatMaterialT",
                           "TextureMirrorMaterialS", "TextureMirrorMaterialT"};
    for (clr::LightMode mode : {clr::LightMode::Scene, clr::LightMode::Headlight}) {
        INFO((mode == clr::LightMode::Scene ? "sampler filters" : "headlight (trilinear)"));
        Rendered r = render(scene, view, w, h, light_mode(mode));
        for (const char* name : tests) {
            Columns c = columns(scene, r, name);
            INFO(name << ": green fraction test " << c.test.green_total << " sample " << c.sample.green_total
                      << ", red test " << c.test.red << " sample " << c.sample.red << ", worst cell "
                      << c.worst_cell);
            // The sample shows green (a check mark or a solid box), neither shows red (the failure
            // marks), and the test's green sits where the sample's does.
            CHECK(c.sample.green_total > 0.08);
            CHECK(c.sample.red < 0.005);
            CHECK(c.test.red < 0.005);
            CHECK(c.worst_cell < 0.2);
        }
    }
    // Controls: each failure the README describes does turn the test box red by this criterion.
    clr::Scene broken = scene;
    broken.materials[size_t(material_index(broken, "DoubleSidedMaterial"))].double_sided = false;
    broken.materials[size_t(material_index(broken, "SingleSidedMaterial"))].double_sided = true;
    broken
        .textures[size_t(
            broken.materials[size_t(material_index(broken, "TextureRepeatMaterialS"))].base_color_texture)]
        .wrap_s = clr::WrapMode::MirroredRepeat;
    broken
        .textures[size_t(
            broken.materials[size_t(material_index(broken, "TextureMirrorMaterialT"))].base_color_texture)]
        .wrap_t = clr::WrapMode::Repeat;
    broken
        .textures[size_t(
            broken.materials[size_t(material_index(broken, "TextureClampMaterialS"))].base_color_texture)]
        .wrap_s = clr::WrapMode::Repeat;
    Rendered r = render(broken, view, w, h);
    for (const char* name : {"DoubleSidedMaterial", "SingleSidedMaterial", "TextureRepeatMaterialS",
                             "TextureMirrorMaterialT", "TextureClampMaterialS"}) {
        Columns c = columns(broken, r, name);
        INFO("control " << name << ": red test " << c.test.red);
        CHECK(c.test.red > 0.02);
    }
}

TEST_CASE("TextureCoordinateTest: each quad shows its corner of the texture, the right way up",
          "[materials][shared]") {
    const std::string file = "TextureCoordinateTest/TextureCoordinateTest.gltf";
    if (!have_shared_scene(file)) return;
    const clr::Scene scene = clr::load_gltf(shared_scene_path(file));
    REQUIRE(scene.textures.size() == 1);
    const clr::Texture& tex = scene.textures[0];
    // Straight on: the quads lie in z = 0, 1 unit wide for 0.4 of the texture (205 texels of 512),
    // and 1 unit is 640 / (2 x 3.5 tan 22.5 deg) = 221 pixels: magnified, level 0 bilinear.
    const int w = 640, h = 640;
    clr::View view = clr::make_look_at_view({0, 0, 3.5f}, {0, 0, 0}, {0, 1, 0}, glm::radians(45.0f), w, h);
    Rendered r = render(scene, view, w, h);
    struct Quad {
        const char* material;
        glm::dvec3 factor;  // baseColorFactor (the texture is white and black)
    };
    const Quad quads[] = {{"TopLeftMat", {0.8, 0.8, 0.0}},
                          {"TopRightMat", {0.8, 0.08, 0.0}},
                          {"BottomLeftMat", {0.0, 0.16, 0.8}},
                          {"BottomRightMat", {0.0, 0.8, 0.0}}};
    for (const Quad& q : quads) {
        INFO(q.material);
        const int material = material_index(scene, q.material);
        for (int c = 0; c < 3; ++c)
            CHECK(scene.materials[size_t(material)].base_color[c] == Approx(q.factor[c]).margin(1e-6));
        const clr::Mesh* mesh = nullptr;
        for (const clr::Mesh& m : scene.meshes)
            if (m.material == material) mesh = &m;
        REQUIRE(mesh != nullptr);
        PixelCheck check;
        int dark = 0;
        for (int py = 0; py < h; py += 2)
            for (int px = 0; px < w; px += 2) {
                glm::dvec3 origin, dir;
                ray_through(view, w, h, px + 0.5, py + 0.5, &origin, &dir);
                const glm::dvec3 hit = origin + dir * (-origin.z / dir.z);
                // uv on the quad: barycentric interpolation on whichever of its triangles holds the point.
                bool inside = false;
                glm::dvec2 uv;
                for (size_t t = 0; t + 2 < mesh->indices.size() && !inside; t += 3) {
                    glm::dvec2 p[3], tc[3];
                    for (int i = 0; i < 3; ++i) {
                        p[i] = glm::dvec2(mesh->positions[mesh->indices[t + size_t(i)]]);
                        tc[i] = glm::dvec2(mesh->texcoords[mesh->indices[t + size_t(i)]]);
                    }
                    auto cross2 = [](glm::dvec2 a, glm::dvec2 b) { return a.x * b.y - a.y * b.x; };
                    const glm::dvec2 x(hit);
                    const double area = cross2(p[1] - p[0], p[2] - p[0]);
                    const double b0 = cross2(p[1] - x, p[2] - x) / area,
                                 b1 = cross2(p[2] - x, p[0] - x) / area;
                    const double b2 = 1 - b0 - b1;
                    // 0.01 inside the edges, so that coverage at the quad's border is not in question.
                    if (b0 < 0.01 || b1 < 0.01 || b2 < 0.01) continue;
                    inside = true;
                    uv = tc[0] * b0 + tc[1] * b1 + tc[2] * b2;
                }
                if (!inside) continue;
                // Only where the bilinear footprint (and a texel of UV error around it) is one
                // colour: there the expected colour is that texel's, whatever the weights.
                const double tx = uv.x * tex.width - 0.5, ty = uv.y * tex.height - 0.5;
                const int x0 = int(std::floor(tx)) - 1, y0 = int(std::floor(ty)) - 1;
                if (x0 < 0 || y0 < 0 || x0 + 3 >= tex.width || y0 + 3 >= tex.height) continue;
                const uint8_t* first = &tex.rgba[(size_t(y0) * tex.width + x0) * 4];
                bool uniform = true;
                for (int j = 0; j < 4 && uniform; ++j)
                    for (int i = 0; i < 4 && uniform; ++i) {
                        const uint8_t* t = &tex.rgba[(size_t(y0 + j) * tex.width + x0 + i) * 4];
                        uniform = t[0] == first[0] && t[1] == first[1] && t[2] == first[2];
                    }
                if (!uniform) continue;
                const glm::dvec3 texel(srgb_byte_to_linear(first[0]), srgb_byte_to_linear(first[1]),
                                       srgb_byte_to_linear(first[2]));
                dark += first[0] < 64;
                // Headlight L = +Z = N (double-sided, front faces); roughness 1: no specular.
                check.compare(linear_at(r, w, h, px, py), q.factor * texel * kFacingLight, 1e-5, px, py);
            }
        INFO(check.first << "; " << check.checked << " points, " << dark << " on black texels");
        CHECK(check.bad == 0);
        CHECK(check.checked > 5000);
        // The black checker squares of the quad's corner and its label text are among them: a
        // flipped or mirrored texture would put white there.
        CHECK(dark > 50);
    }
}

namespace {

// Alpha of texels within `radius` texels of uv (the footprint of trilinear filtering there):
// min and max, so a pixel is classified only where every possible filtered alpha lies on one side.
void alpha_range(const clr::Texture& tex, glm::dvec2 uv, int radius, double* lo, double* hi) {
    const int cx = int(std::floor(uv.x * tex.width)), cy = int(std::floor(uv.y * tex.height));
    *lo = 1.0;
    *hi = 0.0;
    for (int y = cy - radius; y <= cy + radius; ++y)
        for (int x = cx - radius; x <= cx + radius; ++x) {
            const int xc = std::clamp(x, 0, tex.width - 1), yc = std::clamp(y, 0, tex.height - 1);
            const double a = tex.rgba[(size_t(yc) * tex.width + xc) * 4 + 3] / 255.0;
            *lo = std::min(*lo, a);
            *hi = std::max(*hi, a);
        }
}

// The draw of node `node_mesh_material` (by its material name) whose translation puts it at x.
int draw_with_material_at(const clr::Scene& scene, int material, double x) {
    for (size_t d = 0; d < scene.draws.size(); ++d)
        if (scene.meshes[size_t(scene.draws[d].mesh)].material == material &&
            std::abs(scene.draws[d].world[3][0] - x) < 1e-3)
            return int(d);
    return -1;
}

struct QuadHit {
    bool inside = false;
    glm::dvec2 uv;
};

// The test quads of AlphaBlendModeTest: 1.1 x 1.87 rectangles in z = 0 (node translation in x),
// uv (0.125 .. 0.675) x (0.985 .. 0.05) bottom to top; the pixel's ray against draw d's quad.
QuadHit hit_test_quad(const clr::Scene& scene, int d, const clr::View& view, int w, int h, int px, int py) {
    const clr::Mesh& m = scene.meshes[size_t(scene.draws[size_t(d)].mesh)];
    const glm::mat4& world = scene.draws[size_t(d)].world;
    glm::dvec3 origin, dir;
    ray_through(view, w, h, px + 0.5, py + 0.5, &origin, &dir);
    const glm::dvec3 hit = origin + dir * (-origin.z / dir.z);
    QuadHit out;
    for (size_t t = 0; t + 2 < m.indices.size(); t += 3) {
        glm::dvec2 p[3], tc[3];
        for (int i = 0; i < 3; ++i) {
            p[i] = glm::dvec2(glm::dvec3(world * glm::vec4(m.positions[m.indices[t + size_t(i)]], 1.0f)));
            tc[i] = glm::dvec2(m.texcoords[m.indices[t + size_t(i)]]);
        }
        auto cross2 = [](glm::dvec2 a, glm::dvec2 b) { return a.x * b.y - a.y * b.x; };
        const glm::dvec2 x(hit);
        const double area = cross2(p[1] - p[0], p[2] - p[0]);
        const double b0 = cross2(p[1] - x, p[2] - x) / area, b1 = cross2(p[2] - x, p[0] - x) / area;
        const double b2 = 1 - b0 - b1;
        if (b0 < 0.02 || b1 < 0.02 || b2 < 0.02) continue;
        out.inside = true;
        out.uv = tc[0] * b0 + tc[1] * b1 + tc[2] * b2;
    }
    return out;
}

// AlphaBlendModeTest, loaded and rendered once for the test cases below. Straight on from y = 1:
// the five test quads stand side by side in z = 0 (x = -3 opaque, -1.5 blend, 0 cutoff 0.25,
// 1.5 cutoff default, 3 cutoff 0.75), the bed's headboard behind them. 1.1 world units are ~60
// pixels for 563 texels: LOD ~3.2, so trilinear reads levels 3 and 4, whose bilinear taps lie
// within 32 texels: alpha_range's radius of 40 covers every texel that can contribute.
struct AlphaBlendFixture {
    static constexpr int w = 640, h = 400;
    clr::Scene scene;
    clr::View view;
    Rendered rendered;
    const clr::Texture* labels = nullptr;  // AlphaBlendLabels.png, the test quads' texture
    std::vector<std::pair<uint32_t, uint32_t>> ranges;
    int arrows = -1;  // GreenArrows (in front of the quads at z = 0.005, marking the cutoffs)

    static const AlphaBlendFixture* get() {
        static const std::string file = "AlphaBlendModeTest/AlphaBlendModeTest.gltf";
        if (!have_shared_scene(file)) return nullptr;
        static const AlphaBlendFixture fixture = [] {
            AlphaBlendFixture f;
            f.scene = clr::load_gltf(shared_scene_path(file));
            f.view =
                clr::make_look_at_view({0, 1.0f, 9.0f}, {0, 1.0f, 0}, {0, 1, 0}, glm::radians(45.0f), w, h);
            f.rendered = render(f.scene, f.view, w, h);
            const int quad_material = material_index(f.scene, "MatCutoff25");
            f.ranges = draw_triangle_ranges(f.scene);
            f.arrows = draw_with_material_at(f.scene, material_index(f.scene, "MatOpaque"), 0.5);
            f.labels = &f.scene.textures[size_t(f.scene.materials[size_t(quad_material)].base_color_texture)];
            return f;
        }();
        return &fixture;
    }
    int visible_draw(const Rendered& r, int px, int py) const {
        return draw_of_triangle(ranges, triangle_of(visibility_at(r, w, px, py)));
    }
};

}  // namespace

TEST_CASE("AlphaBlendModeTest MASK: drawn where alpha >= cutoff, what lies behind elsewhere",
          "[materials][shared][alpha]") {
    const AlphaBlendFixture* f = AlphaBlendFixture::get();
    if (!f) return;
    const int w = f->w, h = f->h;
    struct Mask {
        const char* material;
        double x, cutoff;
    };
    const Mask masks[] = {
        {"MatCutoff25", 0.0, 0.25}, {"MatCutoffDefault", 1.5, 0.5}, {"MatCutoff75", 3.0, 0.75}};
    for (const Mask& m : masks) {
        INFO(m.material);
        const int d = draw_with_material_at(f->scene, material_index(f->scene, m.material), m.x);
        REQUIRE(d >= 0);
        const clr::Material& material =
            f->scene.materials[size_t(f->scene.meshes[size_t(f->scene.draws[size_t(d)].mesh)].material)];
        CHECK(material.alpha_mode == clr::AlphaMode::Mask);
        CHECK(material.alpha_cutoff == Approx(m.cutoff));  // 0.5: glTF's default, not in the file
        int opaque = 0, opaque_bad = 0, clear = 0, clear_bad = 0;
        for (int py = 0; py < h; ++py)
            for (int px = 0; px < w; ++px) {
                QuadHit hit = hit_test_quad(f->scene, d, f->view, w, h, px, py);
                if (!hit.inside) continue;
                double lo, hi;
                alpha_range(*f->labels, hit.uv, 40, &lo, &hi);
                const int visible = f->visible_draw(f->rendered, px, py);
                if (lo >= m.cutoff + 0.01) {
                    ++opaque;
                    opaque_bad += visible != d && visible != f->arrows;
                } else if (hi < m.cutoff - 0.01) {
                    ++clear;
                    clear_bad += visible == d;
                }
            }
        INFO("opaque " << opaque << " (" << opaque_bad << " wrong), clear " << clear << " (" << clear_bad
                       << " wrong)");
        CHECK(opaque_bad == 0);
        CHECK(clear_bad == 0);
        CHECK(opaque > 300);
        CHECK(clear > 300);
    }
}

TEST_CASE("AlphaBlendModeTest OPAQUE: the whole quad is drawn, alpha 0 included",
          "[materials][shared][alpha]") {
    const AlphaBlendFixture* f = AlphaBlendFixture::get();
    if (!f) return;
    const int w = f->w, h = f->h;
    const int d = draw_with_material_at(f->scene, material_index(f->scene, "MatOpaque"), -3.0);
    REQUIRE(d >= 0);
    int inside = 0, bad = 0, transparent = 0;
    for (int py = 0; py < h; ++py)
        for (int px = 0; px < w; ++px) {
            QuadHit hit = hit_test_quad(f->scene, d, f->view, w, h, px, py);
            if (!hit.inside) continue;
            double lo, hi;
            alpha_range(*f->labels, hit.uv, 0, &lo, &hi);
            transparent += hi < 0.05;
            ++inside;
            bad += f->visible_draw(f->rendered, px, py) != d;
        }
    INFO(inside << " pixels, " << transparent << " on texels of alpha < 0.05");
    CHECK(bad == 0);
    CHECK(inside > 3000);
    CHECK(transparent > 100);
}

TEST_CASE("AlphaBlendModeTest BLEND: alpha x the quad's lit colour + (1 - alpha) x what lies behind",
          "[materials][shared][alpha]") {
    const AlphaBlendFixture* f = AlphaBlendFixture::get();
    if (!f) return;
    const int w = f->w, h = f->h;
    const int blend_material = material_index(f->scene, "MatBlend");
    const int d = draw_with_material_at(f->scene, blend_material, -1.5);
    REQUIRE(d >= 0);
    // The quad's own lit colour: the same scene with its material opaque.
    clr::Scene opaque_scene = f->scene;
    opaque_scene.materials[size_t(blend_material)].alpha_mode = clr::AlphaMode::Opaque;
    Rendered opaque = render(opaque_scene, f->view, w, h);
    // What lies behind: the scene without the quad (its mesh left with no triangles).
    clr::Scene behind_scene = f->scene;
    behind_scene.meshes[size_t(behind_scene.draws[size_t(d)].mesh)].indices.clear();
    Rendered behind = render(behind_scene, f->view, w, h);
    int checked = 0, bad = 0;
    double worst = 0.0;
    std::string first;
    for (int py = 0; py < h; ++py)
        for (int px = 0; px < w; ++px) {
            QuadHit hit = hit_test_quad(f->scene, d, f->view, w, h, px, py);
            if (!hit.inside) continue;
            double lo, hi;
            alpha_range(*f->labels, hit.uv, 40, &lo, &hi);
            const float* got = linear_at(f->rendered, w, h, px, py);
            const float* top = linear_at(opaque, w, h, px, py);
            const float* under = linear_at(behind, w, h, px, py);
            // "over" is linear in alpha: the result lies between its values at the smallest and the
            // largest alpha the filter can produce there (1e-5: float rounding of the blend).
            bool ok = true;
            for (int c = 0; c < 3; ++c) {
                const double a = top[c] * lo + under[c] * (1 - lo), b = top[c] * hi + under[c] * (1 - hi);
                const double err = std::max(0.0, std::max(std::min(a, b) - got[c], got[c] - std::max(a, b)));
                worst = std::max(worst, err);
                ok &= err <= 1e-5;
            }
            ++checked;
            if (!ok && bad++ == 0) {
                std::ostringstream o;
                o << "pixel (" << px << ", " << py << ") alpha " << lo << ".." << hi << ": got " << got[0]
                  << " " << got[1] << " " << got[2] << ", quad " << top[0] << " " << top[1] << " " << top[2]
                  << ", behind " << under[0] << " " << under[1] << " " << under[2];
                first = o.str();
            }
        }
    INFO(checked << " pixels, worst " << worst << "; " << first);
    CHECK(bad == 0);
    CHECK(checked > 3000);
}

TEST_CASE("AlphaBlendModeTest: the OPAQUE and BLEND labels show green check marks, no red X",
          "[materials][shared][alpha]") {
    const AlphaBlendFixture* f = AlphaBlendFixture::get();
    if (!f) return;
    // DecalOpaque holds both labels' marks (rotated 56 degrees back, in front of the quads'
    // feet): for OPAQUE a check mark drawn in front of a red X; for BLEND the DecalBlend quad, an
    // X of alpha 0, in front of a check mark. A close-up along the decals' normal resolves them.
    const glm::vec3 normal(0.0f, 0.832f, 0.555f);
    const glm::vec3 centre(-1.85f, 0.0f, 0.41f);
    const int w = 480, h = 160;
    clr::View view =
        clr::make_look_at_view(centre + 0.8f * normal, centre, {0, 1, 0}, glm::radians(45.0f), w, h);
    Rendered r = render(f->scene, view, w, h);
    std::vector<glm::dvec3> blend_mark, opaque_mark;
    for (const glm::dvec3& p : world_vertices(f->scene, material_index(f->scene, "MatBlend")))
        if (p.x > -1.3 && p.x < -0.9 && p.z > 0.1) blend_mark.push_back(p);
    for (const glm::dvec3& p : world_vertices(f->scene, material_index(f->scene, "MatOpaque")))
        if (p.x > -2.8 && p.x < -2.4 && p.z > 0.1) opaque_mark.push_back(p);
    REQUIRE(blend_mark.size() >= 4);
    REQUIRE(opaque_mark.size() >= 4);
    for (const auto* mark : {&opaque_mark, &blend_mark}) {
        const PixelBox b = project_box(view, w, h, *mark, 0.0);
        int green = 0, red = 0, pixels = 0;
        for (int py = std::max(0, b.y0); py <= std::min(h - 1, b.y1); ++py)
            for (int px = std::max(0, b.x0); px <= std::min(w - 1, b.x1); ++px) {
                green += is_green(rgba8_at(r, w, h, px, py));
                red += is_red(rgba8_at(r, w, h, px, py));
                ++pixels;
            }
        INFO((mark == &opaque_mark ? "OPAQUE" : "BLEND")
             << " label: " << pixels << " pixels, " << green << " green, " << red << " red");
        CHECK(green > 100);
        CHECK(red * 20 < green);
    }
    // Control: the headlight draws BLEND opaque (CONVENTIONS.md), so the BLEND label's X shows.
    Rendered opaque_blend = render(f->scene, view, w, h, light_mode(clr::LightMode::Headlight));
    const PixelBox b = project_box(view, w, h, blend_mark, 0.0);
    int red = 0;
    for (int py = std::max(0, b.y0); py <= std::min(h - 1, b.y1); ++py)
        for (int px = std::max(0, b.x0); px <= std::min(w - 1, b.x1); ++px)
            red += is_red(rgba8_at(opaque_blend, w, h, px, py));
    CHECK(red > 100);
}
