// test_shading_modes.cpp: flat, Gouraud and Phong shading against CONVENTIONS.md's formulas
// evaluated here in double at every covered pixel (the headlight, coloured directional, point
// and spot lights, Lambert-only), and specialised against general kernels: the same images bit
// for bit.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <glm/gtc/matrix_transform.hpp>
#include <sstream>

#include "scene/gltf_loader.h"
#include "scene/synthetic_scenes.h"
#include "test_support.h"

using namespace test_support;

namespace {

// A light as CONVENTIONS.md and KHR_lights_punctual define it, in double.
struct ReferenceLight {
    clr::Light light;
    glm::dvec3 attenuation{0, 0, 1};   // kc, kl, kq of point and spot lights (RenderSettings)
    bool square_range_window = false;  // see range_window()
};

// KHR_lights_punctual's recommended range window, max(min(1 - (d / range)^4, 1), 0); squared when
// asked (the form some engines use).
double range_window(double distance, double range, bool squared) {
    if (range <= 0.0) return 1.0;
    const double r = distance / range;
    const double window = std::clamp(1.0 - r * r * r * r, 0.0, 1.0);
    return squared ? window * window : window;
}

// Unit direction towards the light from p and the light's attenuation there (distance, range and
// spot cone); KHR: cd = dot(spot axis, -l), angular = clamp((cd - cos outer) / (cos inner - cos
// outer), 0, 1)^2.
double light_at(const ReferenceLight& rl, glm::dvec3 p, glm::dvec3* l) {
    const clr::Light& light = rl.light;
    if (light.type == clr::Light::Type::Directional) {
        *l = -glm::normalize(glm::dvec3(light.direction));
        return 1.0;
    }
    const glm::dvec3 to_light = glm::dvec3(light.position) - p;
    const double c = glm::length(to_light);
    *l = to_light / c;
    double att = 1.0 / (rl.attenuation.x + rl.attenuation.y * c + rl.attenuation.z * c * c);
    att *= range_window(c, light.range, rl.square_range_window);
    if (light.type == clr::Light::Type::Spot) {
        const double cd = glm::dot(glm::normalize(glm::dvec3(light.direction)), -*l);
        const double ci = std::cos(double(light.inner_cone)), co = std::cos(double(light.outer_cone));
        const double cone = std::clamp((cd - co) / (ci - co), 0.0, 1.0);
        att *= cone * cone;
    }
    return att;
}

struct Lighting {
    glm::dvec3 a, s;  // ambient + diffuse factor and specular factor, per channel
};

// CONVENTIONS.md's Blinn-Phong term for unit normal n at point p, summed over the lights:
// A = ambient + sum I att max(N.L, 0), S = sum I att (N.L > 0 ? max(N.H, 0)^s : 0).
Lighting blinn_phong(const std::vector<ReferenceLight>& lights, glm::dvec3 n, glm::dvec3 p, glm::dvec3 eye,
                     double shininess, bool specular, double ambient) {
    Lighting out{glm::dvec3(ambient), glm::dvec3(0.0)};
    const glm::dvec3 v = glm::normalize(eye - p);
    for (const ReferenceLight& rl : lights) {
        glm::dvec3 l;
        const double att = light_at(rl, p, &l);
        const glm::dvec3 radiance = glm::dvec3(rl.light.color) * double(rl.light.intensity) * att;
        const double ndl = glm::dot(n, l);
        out.a += radiance * std::max(ndl, 0.0);
        if (specular && ndl > 0.0)
            out.s += radiance * std::pow(std::max(glm::dot(n, glm::normalize(l + v)), 0.0), shininess);
    }
    return out;
}

// The headlight of a view: directional, white, from the camera (CONVENTIONS.md).
ReferenceLight headlight(const clr::View& view) {
    ReferenceLight h;
    h.light.type = clr::Light::Type::Directional;
    h.light.direction = view.forward;  // the way the light travels: L = -forward
    return h;
}

// Perspective-correct barycentrics of window point (wx, wy) in the triangle with world vertices
// p[3]: screen-space weights divided by each vertex's clip w, renormalised.
glm::dvec3 perspective_barycentrics(const clr::View& view, int w, int h, const glm::dvec3 (&p)[3], double wx,
                                    double wy) {
    const glm::dmat4 vp = glm::dmat4(view.proj) * glm::dmat4(view.view);
    glm::dvec2 s[3];
    double inv_w[3];
    for (int i = 0; i < 3; ++i) {
        glm::dvec4 c = vp * glm::dvec4(p[i], 1.0);
        s[i] = glm::dvec2((c.x / c.w + 1) * 0.5 * w, (c.y / c.w + 1) * 0.5 * h);
        inv_w[i] = 1.0 / c.w;
    }
    auto cross2 = [](glm::dvec2 a, glm::dvec2 b) { return a.x * b.y - a.y * b.x; };
    const glm::dvec2 x(wx, wy);
    const double area = cross2(s[1] - s[0], s[2] - s[0]);
    glm::dvec3 screen(cross2(s[1] - x, s[2] - x) / area, cross2(s[2] - x, s[0] - x) / area,
                      cross2(s[0] - x, s[1] - x) / area);
    glm::dvec3 b(screen.x * inv_w[0], screen.y * inv_w[1], screen.z * inv_w[2]);
    return b / (b.x + b.y + b.z);
}

struct ShadingCheck {
    int checked = 0, bad = 0;
    double worst = 0.0;
    std::string first;
};

// Renders a one-draw, untextured scene and compares every covered pixel with the formula of the
// shading mode. Tolerance 2e-4 x max(1, |expected|), linear: the kernels interpolate and light in
// float (relative errors ~1e-6 in N, N.H and the attenuation), and the shininess-76 lobe scales
// an error in N.H by up to 76 before ks = 0.024 and the light's radiance (<= ~4 here) apply.
ShadingCheck check_shading(const clr::Scene& scene, const clr::View& view, int w, int h,
                           clr::RenderSettings settings, const std::vector<ReferenceLight>& lights) {
    REQUIRE(scene.draws.size() == 1);
    const clr::Mesh& mesh = scene.meshes[size_t(scene.draws[0].mesh)];
    const clr::Material material =
        mesh.material >= 0 ? scene.materials[size_t(mesh.material)] : clr::Material{};
    const glm::dmat4 world(scene.draws[0].world);
    const glm::dmat3 normal_matrix = glm::transpose(glm::inverse(glm::dmat3(world)));
    const double r = std::clamp(double(material.roughness), 0.0, 1.0);
    const double ks = 0.04 * (1 - r),
                 shininess = std::clamp(2 / std::max(r * r * r * r, 1e-8) - 2, 1.0, 10000.0);
    const glm::dvec3 base(material.base_color);
    const glm::dvec3 eye(view.eye);
    Rendered rendered = render(scene, view, w, h, settings);
    auto vertex_lighting = [&](uint32_t v) {
        const glm::dvec3 p = glm::dvec3(world * glm::dvec4(glm::dvec3(mesh.positions[v]), 1.0));
        const glm::dvec3 n = glm::normalize(normal_matrix * glm::dvec3(mesh.normals[v]));
        return blinn_phong(lights, n, p, eye, shininess, settings.specular, settings.ambient);
    };
    ShadingCheck check;
    for (int py = 0; py < h; ++py)
        for (int px = 0; px < w; ++px) {
            const uint32_t t = triangle_of(visibility_at(rendered, w, px, py));
            if (t == CLR_NO_TRIANGLE) continue;
            const uint32_t* vi = &mesh.indices[3 * size_t(t)];
            glm::dvec3 p[3];
            for (int i = 0; i < 3; ++i)
                p[i] = glm::dvec3(world * glm::dvec4(glm::dvec3(mesh.positions[vi[i]]), 1.0));
            const glm::dvec3 b = perspective_barycentrics(view, w, h, p, px + 0.5, py + 0.5);
            Lighting lit;
            if (settings.shading == clr::ShadingMode::Phong) {
                glm::dvec3 n(0.0), pos(0.0);
                for (int i = 0; i < 3; ++i) {
                    n += b[i] * (normal_matrix * glm::dvec3(mesh.normals[vi[i]]));
                    pos += b[i] * p[i];
                }
                lit = blinn_phong(lights, glm::normalize(n), pos, eye, shininess, settings.specular,
                                  settings.ambient);
            } else if (settings.shading == clr::ShadingMode::Gouraud) {
                lit = {glm::dvec3(0.0), glm::dvec3(0.0)};
                for (int i = 0; i < 3; ++i) {
                    Lighting v = vertex_lighting(vi[i]);
                    lit.a += b[i] * v.a;
                    lit.s += b[i] * v.s;
                }
            } else {
                lit = vertex_lighting(vi[0]);  // the triangle's first vertex (GL_FIRST_VERTEX_CONVENTION)
            }
            const glm::dvec3 want = base * lit.a + ks * lit.s;
            const float* got = linear_at(rendered, w, h, px, py);
            double err = 0.0;
            for (int c = 0; c < 3; ++c)
                err = std::max(err, std::abs(got[c] - want[c]) / std::max(1.0, std::abs(want[c])));
            ++check.checked;
            check.worst = std::max(check.worst, err);
            if (err > 2e-4 && check.bad++ == 0) {
                std::ostringstream o;
                o << "pixel (" << px << ", " << py << ") triangle " << t << ": got (" << got[0] << ", "
                  << got[1] << ", " << got[2] << "), want (" << want.x << ", " << want.y << ", " << want.z
                  << ")";
                check.first = o.str();
            }
        }
    return check;
}

const char* mode_name(clr::ShadingMode m) {
    return m == clr::ShadingMode::Flat ? "flat" : m == clr::ShadingMode::Gouraud ? "gouraud" : "phong";
}

clr::Light point_light(glm::vec3 position, glm::vec3 color, float intensity, float range = 0.0f) {
    clr::Light l;
    l.type = clr::Light::Type::Point;
    l.position = position;
    l.color = color;
    l.intensity = intensity;
    l.range = range;
    return l;
}

// sphere:200 (8 stacks, 16 slices): coarse enough that the three modes differ visibly.
constexpr int kW = 96, kH = 80;

}  // namespace

TEST_CASE("flat, Gouraud and Phong follow their formulas under the headlight", "[shading]") {
    clr::Scene scene = clr::make_synthetic_scene("sphere:200", kW, kH);
    const clr::View view = clr::make_view(scene, clr::kAutoCamera, kW, kH);
    // --light headlight uses the headlight alone, whatever lights the scene brings.
    scene.lights.push_back(point_light({1.5f, 1.0f, 2.0f}, {1.0f, 0.0f, 0.0f}, 20.0f));
    for (clr::ShadingMode mode : {clr::ShadingMode::Phong, clr::ShadingMode::Gouraud, clr::ShadingMode::Flat})
        for (bool specular : {true, false})
            for (bool general : {false, true}) {
                INFO(mode_name(mode) << " specular " << specular << " general " << general);
                clr::RenderSettings settings;
                settings.light = clr::LightMode::Headlight;
                settings.shading = mode;
                settings.specular = specular;
                settings.general_kernels = general;
                ShadingCheck c = check_shading(scene, view, kW, kH, settings, {headlight(view)});
                INFO(c.checked << " pixels, worst relative error " << c.worst << "; " << c.first);
                CHECK(c.bad == 0);
                CHECK(c.checked > 1000);
            }
}

TEST_CASE("flat, Gouraud and Phong with coloured directional, point and spot lights", "[shading]") {
    clr::Scene scene = clr::make_synthetic_scene("sphere:200", kW, kH);
    const clr::View view = clr::make_view(scene, clr::kAutoCamera, kW, kH);
    std::vector<ReferenceLight> lights(4);
    lights[0].light = point_light({1.5f, 1.0f, 2.0f}, {1.0f, 0.8f, 0.6f}, 6.0f);
    lights[1].light = point_light({-2.0f, -0.5f, 1.5f}, {0.3f, 0.5f, 1.0f}, 3.0f);
    lights[2].light.type = clr::Light::Type::Directional;
    lights[2].light.color = {0.5f, 0.5f, 0.4f};
    lights[2].light.direction = glm::normalize(glm::vec3(-1.0f, -1.0f, -1.0f));
    // A spot from above whose cone edge (inner 0.25, outer 0.5 rad) crosses the sphere.
    lights[3].light.type = clr::Light::Type::Spot;
    lights[3].light.position = {0.0f, 3.0f, 1.0f};
    lights[3].light.direction = glm::normalize(glm::vec3(0.3f, -3.0f, -1.0f));
    lights[3].light.color = {1.0f, 1.0f, 1.0f};
    lights[3].light.intensity = 8.0f;
    lights[3].light.inner_cone = 0.25f;
    lights[3].light.outer_cone = 0.5f;
    for (const ReferenceLight& l : lights) scene.lights.push_back(l.light);
    for (glm::vec3 attenuation : {glm::vec3(0, 0, 1), glm::vec3(1.0f, 0.5f, 0.25f)})
        for (clr::ShadingMode mode :
             {clr::ShadingMode::Phong, clr::ShadingMode::Gouraud, clr::ShadingMode::Flat})
            for (bool specular : {true, false})
                for (bool general : {false, true}) {
                    INFO(mode_name(mode)
                         << " specular " << specular << " general " << general << " attenuation "
                         << attenuation.x << "," << attenuation.y << "," << attenuation.z);
                    clr::RenderSettings settings;
                    settings.shading = mode;
                    settings.specular = specular;
                    settings.general_kernels = general;
                    settings.attenuation = attenuation;
                    settings.ambient = attenuation.x > 0.0f ? 0.25f : 0.1f;  // --ambient too
                    for (ReferenceLight& l : lights) l.attenuation = glm::dvec3(attenuation);
                    ShadingCheck c = check_shading(scene, view, kW, kH, settings, lights);
                    INFO(c.checked << " pixels, worst relative error " << c.worst << "; " << c.first);
                    CHECK(c.bad == 0);
                    CHECK(c.checked > 1000);
                }
}

TEST_CASE("a point light's range fades it out with KHR_lights_punctual's window", "[shading]") {
    // KHR_lights_punctual recommends attenuation = max(min(1 - (d / range)^4, 1), 0) / d^2. The
    // light sits 2.9 from the sphere's centre with range 3.5, so the window runs from ~1 on the
    // near side to 0 past the sphere's middle.
    clr::Scene scene = clr::make_synthetic_scene("sphere:200", kW, kH);
    const clr::View view = clr::make_view(scene, clr::kAutoCamera, kW, kH);
    ReferenceLight point;
    point.light = point_light({1.0f, 1.2f, 2.45f}, {1.0f, 1.0f, 1.0f}, 8.0f, 3.5f);
    scene.lights.push_back(point.light);
    for (clr::ShadingMode mode : {clr::ShadingMode::Phong, clr::ShadingMode::Gouraud}) {
        INFO(mode_name(mode));
        clr::RenderSettings settings;
        settings.shading = mode;
        ShadingCheck c = check_shading(scene, view, kW, kH, settings, {point});
        // What the squared window would give instead, to tell the two apart in the log.
        ReferenceLight squared = point;
        squared.square_range_window = true;
        ShadingCheck alt = check_shading(scene, view, kW, kH, settings, {squared});
        INFO(c.checked << " pixels, worst relative error " << c.worst << "; " << c.first
                       << " (with the window squared: " << alt.bad << " mismatches)");
        CHECK(c.bad == 0);
        CHECK(c.checked > 1000);
    }
}

// ---- specialised against general kernels ---------------------------------------------------------

namespace {

// A scene with what specialisation compiles in or out: COLOR_0, emissive, unlit, a textured
// MASK, a factor MASK, BLEND, double-sided back faces, two draws of one mesh.
clr::Scene feature_scene() {
    clr::Scene scene = clr::make_synthetic_scene("sphere:300:tex", 64, 64);
    clr::Mesh& sphere = scene.meshes[0];
    sphere.colors.resize(sphere.positions.size());
    for (size_t i = 0; i < sphere.positions.size(); ++i)
        sphere.colors[i] = glm::vec4(0.5f + 0.5f * sphere.normals[i], 0.2f + 0.8f * float(i % 7) / 6.0f);
    scene.materials[0].emissive = {0.05f, 0.0f, 0.1f};
    scene.materials[0].alpha_mode = clr::AlphaMode::Mask;
    scene.materials[0].alpha_cutoff = 0.4f;
    auto add_quad = [&](glm::vec3 centre, float half, clr::Material material, bool clockwise) {
        clr::Mesh m;
        m.positions = {centre + glm::vec3(-half, -half, 0), centre + glm::vec3(half, -half, 0),
                       centre + glm::vec3(half, half, 0), centre + glm::vec3(-half, half, 0)};
        m.normals.assign(4, glm::vec3(0, 0, 1));
        m.texcoords = {{0, 0}, {2, 0}, {2, 2}, {0, 2}};
        m.indices =
            clockwise ? std::vector<uint32_t>{0, 2, 1, 0, 3, 2} : std::vector<uint32_t>{0, 1, 2, 0, 2, 3};
        m.material = int(scene.materials.size());
        scene.materials.push_back(material);
        scene.draws.push_back(clr::Draw{int(scene.meshes.size()), glm::mat4(1.0f)});
        scene.meshes.push_back(m);
    };
    clr::Material blend;
    blend.base_color = {0.9f, 0.6f, 0.1f, 0.45f};
    blend.alpha_mode = clr::AlphaMode::Blend;
    blend.roughness = 0.5f;
    add_quad({0.3f, 0.2f, 1.2f}, 0.6f, blend, false);
    clr::Material unlit;
    unlit.base_color = {0.2f, 0.9f, 0.4f, 1.0f};
    unlit.unlit = true;
    add_quad({-0.8f, -0.6f, 1.1f}, 0.3f, unlit, false);
    clr::Material back;
    back.base_color = {0.8f, 0.8f, 0.9f, 1.0f};
    back.double_sided = true;
    back.base_color_texture = 0;
    back.roughness = 0.3f;
    add_quad({0.0f, 0.0f, -1.3f}, 1.6f, back, true);
    clr::Material discarded;
    discarded.alpha_mode = clr::AlphaMode::Mask;
    discarded.base_color.a = 0.2f;
    add_quad({0.7f, -0.7f, 1.3f}, 0.2f, discarded, false);
    // The sphere drawn a second time, mirrored and shifted.
    scene.draws.push_back(clr::Draw{0, glm::translate(glm::mat4(1.0f), glm::vec3(1.6f, 0.5f, -0.5f)) *
                                           glm::scale(glm::mat4(1.0f), glm::vec3(-0.5f, 0.5f, 0.5f))});
    return scene;
}

std::vector<clr::Light> several_lights() {
    std::vector<clr::Light> lights;
    lights.push_back(point_light({1.5f, 1.0f, 2.0f}, {1.0f, 0.8f, 0.6f}, 6.0f, 6.0f));
    clr::Light sun;
    sun.color = {0.4f, 0.4f, 0.5f};
    sun.direction = glm::normalize(glm::vec3(-1.0f, -2.0f, -1.0f));
    lights.push_back(sun);
    clr::Light spot;
    spot.type = clr::Light::Type::Spot;
    spot.position = {0.0f, 3.0f, 1.0f};
    spot.direction = glm::normalize(glm::vec3(0.0f, -3.0f, -1.0f));
    spot.intensity = 5.0f;
    spot.inner_cone = 0.2f;
    spot.outer_cone = 0.6f;
    lights.push_back(spot);
    return lights;
}

struct KernelComparison {
    bool same_rgba8 = false, same_visibility = false;
    int differing_pixels = 0, covered = 0;
};

KernelComparison compare_kernels(const clr::Scene& scene, const clr::View& view, int w, int h,
                                 clr::RenderSettings settings) {
    settings.general_kernels = false;
    Rendered specialised = render(scene, view, w, h, settings);
    settings.general_kernels = true;
    Rendered general = render(scene, view, w, h, settings);
    KernelComparison c;
    c.same_rgba8 = specialised.rgba8 == general.rgba8;
    c.same_visibility = specialised.visibility == general.visibility;
    for (size_t i = 0; i < specialised.visibility.size(); ++i) {
        c.covered += triangle_of(specialised.visibility[i]) != CLR_NO_TRIANGLE;
        c.differing_pixels += std::memcmp(&specialised.rgba8[4 * i], &general.rgba8[4 * i], 4) != 0;
    }
    return c;
}

}  // namespace

TEST_CASE("specialised and general kernels render identical images", "[shading][specialization]") {
    const int w = 80, h = 64;
    struct Config {
        clr::LightMode light;
        bool scene_lights;
        clr::ShadingMode shading;
        bool specular;
        clr::FilterChoice filter;
    };
    std::vector<Config> configs;
    for (clr::ShadingMode shading :
         {clr::ShadingMode::Phong, clr::ShadingMode::Gouraud, clr::ShadingMode::Flat}) {
        configs.push_back({clr::LightMode::Headlight, false, shading, true, clr::FilterChoice::Sampler});
        configs.push_back({clr::LightMode::Scene, false, shading, true, clr::FilterChoice::Sampler});
        configs.push_back({clr::LightMode::Scene, true, shading, true, clr::FilterChoice::Sampler});
    }
    configs.push_back(
        {clr::LightMode::Scene, true, clr::ShadingMode::Phong, false, clr::FilterChoice::Nearest});
    configs.push_back(
        {clr::LightMode::Scene, true, clr::ShadingMode::Gouraud, true, clr::FilterChoice::Bilinear});
    configs.push_back(
        {clr::LightMode::Headlight, false, clr::ShadingMode::Phong, false, clr::FilterChoice::Trilinear});

    struct Named {
        std::string name;
        clr::Scene scene;
    };
    std::vector<Named> scenes;
    scenes.push_back({"sphere:200", clr::make_synthetic_scene("sphere:200", w, h)});
    scenes.push_back({"quads:3:tex", clr::make_synthetic_scene("quads:3:tex", w, h)});
    scenes.push_back({"feature scene", feature_scene()});
    for (const Named& s : scenes)
        for (const Config& c : configs) {
            clr::Scene scene = s.scene;
            if (c.scene_lights) scene.lights = several_lights();
            clr::RenderSettings settings;
            settings.light = c.light;
            settings.shading = c.shading;
            settings.specular = c.specular;
            settings.filter = c.filter;
            INFO(s.name << ": " << mode_name(c.shading)
                        << (c.light == clr::LightMode::Headlight ? " headlight" : " scene")
                        << (c.scene_lights ? " + lights" : "") << " specular " << c.specular << " filter "
                        << int(c.filter));
            KernelComparison k =
                compare_kernels(scene, clr::make_view(scene, clr::kAutoCamera, w, h), w, h, settings);
            INFO(k.differing_pixels << " of " << k.covered << " covered pixels differ");
            CHECK(k.same_visibility);
            CHECK(k.same_rgba8);
            CHECK(k.covered > 300);
        }
}

TEST_CASE("specialised and general kernels render identical images of the shared scenes",
          "[shading][specialization][shared]") {
    const char* files[] = {"AlphaBlendModeTest/AlphaBlendModeTest.gltf",
                           "TextureSettingsTest/TextureSettingsTest.gltf",
                           "BoxVertexColors/BoxVertexColors.gltf",
                           "VertexColorTest/VertexColorTest.gltf",
                           "UnlitTest/UnlitTest.gltf",
                           "MultiUVTest/MultiUVTest.gltf",
                           "TextureTransformTest/TextureTransformTest.gltf",
                           "TextureLinearInterpolationTest/TextureLinearInterpolationTest.gltf"};
    const int w = 96, h = 72;
    for (const char* file : files) {
        if (!have_shared_scene(file)) continue;
        const clr::Scene scene = clr::load_gltf(shared_scene_path(file));
        const clr::View view = clr::make_view(scene, clr::kAutoCamera, w, h);
        // Two settings per scene (each comparison loads the scene twice): the scene's own
        // lighting and samplers with Phong, and the headlight with Gouraud.
        const std::pair<clr::LightMode, clr::ShadingMode> variants[] = {
            {clr::LightMode::Scene, clr::ShadingMode::Phong},
            {clr::LightMode::Headlight, clr::ShadingMode::Gouraud}};
        for (const auto& [light, shading] : variants) {
            clr::RenderSettings settings;
            settings.light = light;
            settings.shading = shading;
            INFO(file << (light == clr::LightMode::Headlight ? " headlight " : " scene ")
                      << mode_name(shading));
            KernelComparison k = compare_kernels(scene, view, w, h, settings);
            INFO(k.differing_pixels << " of " << k.covered << " covered pixels differ");
            CHECK(k.same_visibility);
            CHECK(k.same_rgba8);
            CHECK(k.covered > 100);
        }
    }
}
