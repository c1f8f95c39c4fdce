// Normal maps and occlusion with --light scene: MikkTSpace tangent generation (host/scene/tangents),
// TANGENT and material loading, the relief a normal map encodes (checked pixel by pixel against
// values decoded from the texture itself, with flat-normal controls that fail the same check),
// occlusion on the ambient term, and the kernels against the oracle at every shading width.
#include <catch2/catch.hpp>
#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "scene/gltf_loader.h"
#include "scene/tangents.h"
#include "test_support.h"

using namespace test_support;

namespace {

constexpr double kSceneColorTolerance = 1.5e-2;  // test_hard_cases.cpp's whole-scene bound
constexpr int kWidths[] = {1, 8, 16};

// A quad in the z = 0 plane, corners (-1, -1) .. (1, 1), normal +Z, two counter-clockwise
// triangles; uv = (x, 1 - y) / 2 + 1/2 (v down the image, as glTF), or u mirrored.
clr::Mesh unit_quad(bool mirror_u) {
    clr::Mesh mesh;
    mesh.positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
    mesh.normals.assign(4, glm::vec3(0, 0, 1));
    for (const glm::vec3& p : mesh.positions) {
        float u = (p.x + 1) / 2, v = 1 - (p.y + 1) / 2;
        mesh.normal_texcoords.push_back({mirror_u ? 1 - u : u, v});
    }
    mesh.indices = {0, 1, 2, 0, 2, 3};
    return mesh;
}

void check_tangent(const glm::vec4& t, glm::vec3 direction, float w) {
    INFO("tangent " << t.x << " " << t.y << " " << t.z << " " << t.w);
    CHECK(glm::length(glm::vec3(t) - direction) < 1e-6f);
    CHECK(t.w == w);
}

// The tangent-space normal a linear RGBA8 texel encodes, scaled in X and Y.
glm::dvec3 encoded_normal(const clr::Texture& tex, int x, int y, double scale) {
    const uint8_t* c = &tex.rgba[(size_t(y) * size_t(tex.width) + size_t(x)) * 4];
    return glm::dvec3((2.0 * c[0] / 255.0 - 1.0) * scale, (2.0 * c[1] / 255.0 - 1.0) * scale,
                      2.0 * c[2] / 255.0 - 1.0);
}

// A bump field as a normal map when the shared scenes are absent: the normals of the height
// h = sin(x / 5) cos(y / 7), encoded as glTF asks (+X right, +Y up the image).
clr::Texture synthetic_normal_texture(int size) {
    clr::Texture t;
    t.name = "synthetic bumps";
    t.width = t.height = size;
    t.rgba.resize(size_t(size) * size_t(size) * 4);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            // y grows down the image: up is -y.
            double dx = std::cos(x / 5.0) / 5.0 * std::cos(y / 7.0),
                   dy_up = std::sin(x / 5.0) * std::sin(y / 7.0) / 7.0;
            glm::dvec3 n = glm::normalize(glm::dvec3(-dx * 2.0, -dy_up * 2.0, 1.0));
            uint8_t* c = &t.rgba[(size_t(y) * size_t(size) + size_t(x)) * 4];
            for (int k = 0; k < 3; ++k) c[k] = uint8_t(std::lround((n[k] * 0.5 + 0.5) * 255.0));
            c[3] = 255;
        }
    return t;
}

// The normal texture of NormalTangentTest when the shared scenes are there, else the bumps.
clr::Texture relief_texture() {
    const std::string file = shared_scene_path("NormalTangentTest/NormalTangentTest.gltf");
    if (std::filesystem::exists(file)) {
        clr::Scene s = clr::load_gltf(file);
        return s.textures[size_t(s.materials[0].normal_texture)];
    }
    return synthetic_normal_texture(64);
}

// A square window of `tex` (size x size texels from (x0, y0)) on a quad that fills a size x size
// viewport under the identity view, so pixel (px, py)'s centre samples texel (x0 + px, y0 + size
// - 1 - py) (or, mirrored, column x0 + size - 1 - px). One directional scene light `towards`.
clr::Scene relief_scene(const clr::Texture& tex, int x0, int y0, int size, bool mirror_u, glm::vec3 towards,
                        bool with_map = true) {
    clr::Scene scene;
    scene.source = "normal-map quad";
    clr::Mesh mesh = unit_quad(mirror_u);
    for (glm::vec2& uv : mesh.normal_texcoords)
        uv = glm::vec2((x0 + uv.x * size) / tex.width, (y0 + uv.y * size) / tex.height);
    // Tangents as the frame is laid out: +X (mirrored: -X, left-handed), bitangent +Y up the image.
    mesh.tangents.assign(4, mirror_u ? glm::vec4(-1, 0, 0, -1) : glm::vec4(1, 0, 0, 1));
    mesh.material = 0;
    clr::Material material;
    material.roughness = 1.0f;  // no specular: the colour is base x (ambient + n.l)
    material.normal_texture = with_map ? 0 : -1;
    scene.materials.push_back(material);
    clr::Texture t = tex;
    t.min_filter = t.mag_filter = clr::Filter::Nearest;
    scene.textures.push_back(t);
    scene.meshes.push_back(mesh);
    scene.draws.push_back(clr::Draw{0, glm::mat4(1.0f)});
    clr::Light light;
    light.direction = -glm::normalize(towards);  // the way the light travels
    scene.lights.push_back(light);
    return scene;
}

// Pixels whose linear red equals 0.1 + max(n.l, 0) for n the texel's normal, as the quad's frame
// places it: the relief the map encodes, pixel by pixel. Counted over every pixel and over those
// whose texel tilts the normal visibly (where a flat normal gives a different value).
struct MapAgreement {
    size_t matching = 0, tilted = 0, tilted_matching = 0;
};
MapAgreement pixels_following_map(const Rendered& r, const clr::Texture& tex, int x0, int y0, int size,
                                  bool mirror_u, glm::vec3 towards) {
    const glm::dvec3 l = glm::normalize(glm::dvec3(towards));
    MapAgreement a;
    for (int py = 0; py < size; ++py)
        for (int px = 0; px < size; ++px) {
            int tx = x0 + (mirror_u ? size - 1 - px : px), ty = y0 + size - 1 - py;
            glm::dvec3 m = encoded_normal(tex, tx, ty, 1.0);
            glm::dvec3 world = glm::normalize(glm::dvec3(mirror_u ? -m.x : m.x, m.y, m.z));
            double want = 0.1 + std::max(glm::dot(world, l), 0.0);
            bool match = std::abs(linear_at(r, size, size, px, py)[0] - want) < 2e-3;
            bool tilted = std::abs(glm::dot(world, l) - l.z) > 0.02;  // l.z: n.l of the flat normal
            a.matching += match;
            a.tilted += tilted;
            a.tilted_matching += tilted && match;
        }
    return a;
}

// The size x size window of the texture with the most variation in its normals' X and Y.
void busiest_window(const clr::Texture& tex, int size, int* x0, int* y0) {
    double best = -1.0;
    for (int y = 0; y + size <= tex.height; y += size / 2)
        for (int x = 0; x + size <= tex.width; x += size / 2) {
            double spread = 0.0;
            for (int j = 0; j < size; j += 2)
                for (int i = 0; i < size; i += 2) {
                    glm::dvec3 m = encoded_normal(tex, x + i, y + j, 1.0);
                    spread += std::abs(m.x) + std::abs(m.y);
                }
            if (spread > best) {
                best = spread;
                *x0 = x;
                *y0 = y;
            }
        }
}

// One frame at shading width `lanes` against the oracle.
OracleComparison compare_at_width(const clr::Scene& scene, const clr::View& view,
                                  clr::RenderSettings settings, int lanes, const clr::ReferenceFrame& ref) {
    settings.shading_width = lanes;
    clr::Renderer renderer(test_device());
    renderer.load(scene, settings);
    renderer.render(view);
    return compare_with_oracle(renderer, ref, kSceneColorTolerance);
}

void check_against_oracle(const clr::Scene& scene, const clr::View& view, const clr::RenderSettings& settings,
                          const std::string& what) {
    const clr::ReferenceFrame ref = clr::reference_render(scene, view, settings);
    for (int lanes : kWidths) {
        OracleComparison c = compare_at_width(scene, view, settings, lanes, ref);
        INFO(what << ", shading width " << lanes << ": " << c.summary());
        CHECK(c.id_mismatches == 0);
        CHECK(c.nonfinite == 0);
        CHECK(c.color_mismatches == 0);
        CHECK(c.color_checked > 0);
    }
}

}  // namespace

TEST_CASE("MikkTSpace: a quad's tangent follows +u, the handedness its UV orientation", "[normal-maps]") {
    for (bool mirror : {false, true}) {
        clr::Mesh quad = unit_quad(mirror);
        std::vector<glm::vec4> corners = clr::mikktspace_corner_tangents(quad.positions, quad.normals,
                                                                         quad.normal_texcoords, quad.indices);
        REQUIRE(corners.size() == 6);
        // u grows along +x (mirrored: -x); the bitangent cross(n, t) w must point up the image,
        // which is +y here (v = 0 is the top row), so w = +1 for the plain quad and -1 mirrored.
        for (const glm::vec4& t : corners)
            check_tangent(t, glm::vec3(mirror ? -1 : 1, 0, 0), mirror ? -1.0f : 1.0f);
        clr::generate_tangents(quad);
        CHECK(quad.positions.size() == 4);  // one tangent space per vertex: nothing split
        for (const glm::vec4& t : quad.tangents)
            check_tangent(t, glm::vec3(mirror ? -1 : 1, 0, 0), mirror ? -1.0f : 1.0f);
    }
    // UVs rotated a quarter turn: u grows along +y, so the tangent is +y.
    clr::Mesh quad = unit_quad(false);
    for (size_t v = 0; v < 4; ++v)
        quad.normal_texcoords[v] = {(quad.positions[v].y + 1) / 2, (quad.positions[v].x + 1) / 2};
    clr::generate_tangents(quad);
    // v grows along +x, so up the image is -x = cross(+z, +y): w = +1.
    for (const glm::vec4& t : quad.tangents) check_tangent(t, glm::vec3(0, 1, 0), 1.0f);
}

TEST_CASE("MikkTSpace: a mirrored UV seam splits its vertices into two tangent spaces", "[normal-maps]") {
    // Two quads side by side sharing the edge x = 0; the right one's u runs back (mirrored UVs, as
    // NormalTangentMirrorTest lays out its texture).
    clr::Mesh mesh;
    mesh.positions = {{-1, -1, 0}, {0, -1, 0}, {0, 1, 0}, {-1, 1, 0}, {1, -1, 0}, {1, 1, 0}};
    mesh.normals.assign(6, glm::vec3(0, 0, 1));
    for (const glm::vec3& p : mesh.positions) mesh.normal_texcoords.push_back({std::abs(p.x), (1 - p.y) / 2});
    mesh.texcoords = mesh.normal_texcoords;
    mesh.indices = {0, 1, 2, 0, 2, 3, 1, 4, 5, 1, 5, 2};
    const clr::Mesh before = mesh;
    clr::generate_tangents(mesh);
    REQUIRE(mesh.positions.size() == 8);  // the two seam vertices, once per side
    REQUIRE(mesh.tangents.size() == 8);
    REQUIRE(mesh.texcoords.size() == 8);  // every attribute follows the split
    for (size_t c = 0; c < mesh.indices.size(); ++c) {
        // Left quad: u = -x grows to the left (mirrored); right quad: u = x.
        bool left = c < 6;
        const glm::vec4& t = mesh.tangents[mesh.indices[c]];
        check_tangent(t, glm::vec3(left ? -1 : 1, 0, 0), left ? -1.0f : 1.0f);
        CHECK(mesh.positions[mesh.indices[c]] == before.positions[before.indices[c]]);
        CHECK(mesh.texcoords[mesh.indices[c]] == before.texcoords[before.indices[c]]);
    }
}

TEST_CASE("MikkTSpace: triangles without a UV mapping borrow a neighbour's tangent or get a valid one",
          "[normal-maps]") {
    // Triangle 0 has a mapping; triangle 1 shares vertex 2 but all its UVs are equal (zero area);
    // triangle 2 stands alone, degenerate in UV, with a slanted normal.
    clr::Mesh mesh;
    mesh.positions = {{0, 0, 0},  {1, 0, 0}, {0, 1, 0}, {-1, 1, 0},
                      {-1, 2, 0}, {5, 5, 0}, {6, 5, 0}, {5, 6, 1}};
    mesh.normals.assign(8, glm::vec3(0, 0, 1));
    mesh.normals[5] = mesh.normals[6] = mesh.normals[7] = glm::normalize(glm::vec3(1, 1, 1));
    mesh.normal_texcoords = {{0, 1},       {1, 1},       {0, 0},       {0.5f, 0.5f},
                             {0.5f, 0.5f}, {0.2f, 0.2f}, {0.2f, 0.2f}, {0.2f, 0.2f}};
    mesh.indices = {0, 1, 2, 2, 3, 4, 5, 6, 7};
    std::vector<glm::vec4> t =
        clr::mikktspace_corner_tangents(mesh.positions, mesh.normals, mesh.normal_texcoords, mesh.indices);
    check_tangent(t[0], glm::vec3(1, 0, 0), 1.0f);
    check_tangent(t[3], glm::vec3(1, 0, 0), 1.0f);  // vertex 2 of the degenerate triangle: borrowed
    for (size_t c = 4; c < 9; ++c) {
        INFO("corner " << c);
        glm::vec3 n = mesh.normals[mesh.indices[c]];
        CHECK(std::abs(glm::length(glm::vec3(t[c])) - 1.0f) < 1e-5f);
        CHECK(std::abs(glm::dot(glm::vec3(t[c]), n)) < 1e-5f);
        CHECK(std::abs(t[c].w) == 1.0f);
    }
}

TEST_CASE("Generated tangents agree with the TANGENT the sample files supply", "[normal-maps][scenes]") {
    for (const char* file :
         {"NormalTangentMirrorTest/NormalTangentMirrorTest.gltf", "WaterBottle/WaterBottle.gltf"}) {
        if (!have_shared_scene(file)) continue;
        const clr::Scene scene = clr::load_gltf(shared_scene_path(file));
        size_t corners = 0, agree = 0, mirrored = 0, mirrored_agree = 0;
        for (const clr::Mesh& mesh : scene.meshes) {
            if (mesh.tangents.empty()) continue;
            std::vector<glm::vec4> generated = clr::mikktspace_corner_tangents(
                mesh.positions, mesh.normals, mesh.normal_texcoords, mesh.indices);
            for (size_t c = 0; c < mesh.indices.size(); ++c) {
                const glm::vec4 given = mesh.tangents[mesh.indices[c]];
                const bool same = given.w == generated[c].w &&
                                  glm::dot(glm::normalize(glm::vec3(given)), glm::vec3(generated[c])) > 0.9f;
                ++corners;
                agree += same;
                mirrored += given.w < 0.0f;
                mirrored_agree += given.w < 0.0f && same;
            }
        }
        INFO(file << ": " << agree << " of " << corners << " corners agree; " << mirrored_agree << " of "
                  << mirrored << " left-handed ones");
        REQUIRE(corners > 0);
        CHECK(double(agree) >= 0.95 * double(corners));
        CHECK(double(mirrored_agree) >= 0.95 * double(mirrored));
        if (std::string(file).find("Mirror") != std::string::npos) CHECK(mirrored > 0);
    }
}

TEST_CASE("Loader: normal and occlusion textures, their scale and strength, TANGENT and generated tangents",
          "[normal-maps][scenes]") {
    for (const char* file :
         {"NormalTangentMirrorTest/NormalTangentMirrorTest.gltf", "DamagedHelmet/DamagedHelmet.gltf",
          "NormalTangentTest/NormalTangentTest.gltf"}) {
        if (!have_shared_scene(file)) continue;
        const nlohmann::json json = nlohmann::json::parse(read_file(shared_scene_path(file)));
        const clr::Scene scene = clr::load_gltf(shared_scene_path(file));
        const nlohmann::json& m = json["materials"][0];
        REQUIRE(scene.materials.size() >= 1);
        const clr::Material& material = scene.materials[0];
        INFO(file);
        CHECK(material.normal_texture >= 0);
        CHECK(material.occlusion_texture >= 0);
        CHECK(material.normal_scale == float(m["normalTexture"].value("scale", 1.0)));
        CHECK(material.occlusion_strength == float(m["occlusionTexture"].value("strength", 1.0)));
        bool supplied = json["meshes"][0]["primitives"][0]["attributes"].contains("TANGENT");
        for (const clr::Mesh& mesh : scene.meshes) {
            REQUIRE(mesh.tangents.size() == mesh.positions.size());
            REQUIRE(mesh.normal_texcoords.size() == mesh.positions.size());
            REQUIRE(mesh.occlusion_texcoords.size() == mesh.positions.size());
            for (size_t v = 0; v < mesh.positions.size(); ++v) {
                const glm::vec4 t = mesh.tangents[v];
                REQUIRE(std::abs(t.w) == 1.0f);
                if (!supplied) {
                    // Generated: unit and perpendicular to the (unit) normal.
                    REQUIRE(std::abs(glm::length(glm::vec3(t)) - 1.0f) < 1e-4f);
                    REQUIRE(std::abs(glm::dot(glm::vec3(t), glm::normalize(mesh.normals[v]))) < 1e-4f);
                }
            }
        }
    }
}

TEST_CASE("A normal map shows the relief its texels encode, pixel by pixel; flat normals do not",
          "[normal-maps]") {
    const clr::Texture tex = relief_texture();
    const int size = running_on_simulator() ? 16 : 48;
    int x0 = 0, y0 = 0;
    busiest_window(tex, size, &x0, &y0);
    clr::RenderSettings settings;
    settings.width = settings.height = size;
    settings.light = clr::LightMode::Scene;
    // Light from the right (X of the map) and from above (Y): both tangent-frame axes matter.
    for (glm::vec3 towards : {glm::vec3(1, 0, 1), glm::vec3(0, 1, 1)})
        for (bool mirror : {false, true}) {
            INFO("light towards " << towards.x << " " << towards.y << " " << towards.z
                                  << (mirror ? ", mirrored UVs" : ""));
            const size_t all = size_t(size) * size_t(size);
            Rendered mapped = render(relief_scene(tex, x0, y0, size, mirror, towards), identity_view(), size,
                                     size, settings);
            const MapAgreement good = pixels_following_map(mapped, tex, x0, y0, size, mirror, towards);
            CHECK(good.matching == all);
            REQUIRE(good.tilted > all / 8);
            // Controls that must fail the same check: the map disabled, and the headlight (which
            // ignores normal maps).
            Rendered flat = render(relief_scene(tex, x0, y0, size, mirror, towards, false), identity_view(),
                                   size, size, settings);
            CHECK(pixels_following_map(flat, tex, x0, y0, size, mirror, towards).tilted_matching <
                  good.tilted / 2);
            clr::RenderSettings headlight = settings;
            headlight.light = clr::LightMode::Headlight;
            Rendered head = render(relief_scene(tex, x0, y0, size, mirror, towards), identity_view(), size,
                                   size, headlight);
            CHECK(pixels_following_map(head, tex, x0, y0, size, mirror, towards).tilted_matching <
                  good.tilted / 2);
            // Mirrored UVs with the wrong handedness flip the map's Y: lit from above, it fails too.
            if (mirror && towards.y != 0.0f) {
                clr::Scene wrong = relief_scene(tex, x0, y0, size, true, towards);
                for (glm::vec4& t : wrong.meshes[0].tangents) t.w = 1.0f;
                Rendered r = render(wrong, identity_view(), size, size, settings);
                CHECK(pixels_following_map(r, tex, x0, y0, size, true, towards).tilted_matching <
                      good.tilted / 2);
            }
        }
    // The kernels against the oracle at every width, this scene, both mirrorings.
    for (bool mirror : {false, true})
        check_against_oracle(relief_scene(tex, x0, y0, size, mirror, glm::vec3(1, 1, 1)), identity_view(),
                             settings, mirror ? "mirrored relief quad" : "relief quad");
}

TEST_CASE("The occlusion map scales the ambient term by 1 + strength (R - 1)", "[normal-maps]") {
    const int size = 16;
    clr::Scene scene = triangles_scene({{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}}, {0, 1, 2, 0, 2, 3});
    clr::Mesh& mesh = scene.meshes[0];
    for (const glm::vec3& p : mesh.positions)
        mesh.occlusion_texcoords.push_back({(p.x + 1) / 2, 1 - (p.y + 1) / 2});
    // Occlusion R = 16 x column (one texel per pixel), G and B say nothing.
    clr::Texture tex;
    tex.width = tex.height = size;
    tex.min_filter = tex.mag_filter = clr::Filter::Nearest;
    tex.rgba.resize(size * size * 4);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            uint8_t* c = &tex.rgba[size_t(y * size + x) * 4];
            c[0] = uint8_t(16 * x);
            c[1] = c[2] = 255;
            c[3] = 255;
        }
    scene.textures.push_back(tex);
    scene.materials[0].occlusion_texture = 0;
    scene.materials[0].occlusion_strength = 0.75f;
    scene.materials[0].roughness = 1.0f;
    clr::Light light;
    light.direction = glm::vec3(0, 0, 1);  // travels away from the viewer: the quad is unlit, ambient only
    scene.lights.push_back(light);
    clr::RenderSettings settings;
    settings.light = clr::LightMode::Scene;
    for (clr::ShadingMode mode :
         {clr::ShadingMode::Phong, clr::ShadingMode::Gouraud, clr::ShadingMode::Flat}) {
        settings.shading = mode;
        Rendered r = render(scene, identity_view(), size, size, settings);
        for (int py = 0; py < size; ++py)
            for (int px = 0; px < size; ++px) {
                double want = 0.1 * (1.0 + 0.75 * (16.0 * px / 255.0 - 1.0));
                INFO("pixel " << px << ", " << py);
                REQUIRE(std::abs(linear_at(r, size, size, px, py)[1] - want) < 1e-5);
            }
        clr::RenderSettings headlight = settings;
        headlight.light = clr::LightMode::Headlight;
        Rendered h = render(scene, identity_view(), size, size, headlight);
        CHECK(std::abs(linear_at(h, size, size, 0, 0)[1] - 0.1) > 0.01);  // headlight: lit, no occlusion
    }
    settings.shading = clr::ShadingMode::Phong;
    check_against_oracle(scene, identity_view(), settings, "occlusion quad");
}

// The per-device entries (Oclgrind among them) run [oracle]: one small normal-mapped, occluded,
// mirrored quad through every kernel of the path, against the oracle at every width.
TEST_CASE("Normal map and occlusion on the device: a small mirrored quad against the oracle",
          "[normal-maps][oracle]") {
    const int size = 8;
    clr::Scene scene = relief_scene(synthetic_normal_texture(size), 0, 0, size, true, glm::vec3(1, 1, 1));
    scene.meshes[0].occlusion_texcoords = scene.meshes[0].normal_texcoords;
    scene.materials[0].occlusion_texture = 0;
    scene.materials[0].occlusion_strength = 0.5f;
    clr::RenderSettings settings;
    settings.width = settings.height = size;
    settings.light = clr::LightMode::Scene;
    check_against_oracle(scene, identity_view(), settings, "small mirrored quad");
}

TEST_CASE("Normal-mapped scenes against the oracle at every shading width", "[normal-maps][scenes]") {
    const int w = running_on_simulator() ? 29 : 83, h = running_on_simulator() ? 21 : 61;
    for (const char* file :
         {"NormalTangentTest/NormalTangentTest.gltf", "NormalTangentMirrorTest/NormalTangentMirrorTest.gltf",
          "DamagedHelmet/DamagedHelmet.gltf", "WaterBottle/WaterBottle.gltf"}) {
        if (!have_shared_scene(file)) continue;
        const clr::Scene scene = clr::load_gltf(shared_scene_path(file));
        clr::RenderSettings settings;
        settings.width = w;
        settings.height = h;
        settings.light = clr::LightMode::Scene;
        const clr::View view = clr::make_view(scene, clr::kAutoCamera, w, h);
        check_against_oracle(scene, view, settings, file);
        // The map changes the image: disabling it must change many pixels.
        clr::Scene flat = scene;
        for (clr::Material& m : flat.materials) m.normal_texture = -1;
        Rendered mapped = render(scene, view, w, h, settings), plain = render(flat, view, w, h, settings);
        size_t changed = 0, covered = 0;
        for (size_t i = 0; i < mapped.visibility.size(); ++i) {
            if (triangle_of(mapped.visibility[i]) == CLR_NO_TRIANGLE) continue;
            ++covered;
            const float* a = &mapped.color[4 * i];
            const float* b = &plain.color[4 * i];
            changed += std::abs(a[0] - b[0]) + std::abs(a[1] - b[1]) + std::abs(a[2] - b[2]) > 1e-3f;
        }
        INFO(file << ": " << changed << " of " << covered << " covered pixels changed by the normal map");
        CHECK(changed > covered / 4);
        // The headlight ignores normal and occlusion maps (CONVENTIONS.md): the same bytes without them.
        clr::RenderSettings headlight = settings;
        headlight.light = clr::LightMode::Headlight;
        for (clr::Material& m : flat.materials) m.occlusion_texture = -1;
        CHECK(render(scene, view, w, h, headlight).rgba8 == render(flat, view, w, h, headlight).rgba8);
    }
}
