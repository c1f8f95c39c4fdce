// Render passes (host/output/aov.h) against values worked out here from the geometry: a scene of flat
// quads at known places, each pixel's expected surface found by casting the pixel centre's ray
// into every quad, never by asking the pipeline.
#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <glm/gtc/matrix_transform.hpp>
#include <limits>
#include <memory>
#include <optional>

#include "output/aov.h"
#include "test_support.h"

using namespace test_support;
namespace fs = std::filesystem;

namespace {

// A unit of the test scene: the rectangle [x0, x1] x [y0, y1] of its object's z = 0 plane.
struct Quad {
    glm::mat4 world;
    float x0, x1, y0, y1;
    bool clockwise;             // wound clockwise seen from object +Z (a back face to a camera on +Z)
    glm::vec3 normal;           // object-space vertex normal
    int material;               // -1: the glTF default material
    glm::vec3 expected_normal;  // what the normal pass must give, worked out by hand
};

// Eye (0, 0, 5) looking at the origin. In front of a wall at z = -2: a card turned 30 degrees
// about Y; a double-sided quad seen from behind (its normal must be negated); a quad with zero
// normals in a mirrored draw (the geometric normal, flipped back for the mirroring).
std::vector<Quad> test_quads() {
    const float c30 = std::cos(glm::radians(30.0f)), s30 = std::sin(glm::radians(30.0f));
    glm::mat4 card = glm::rotate(glm::translate(glm::mat4(1.0f), glm::vec3(-0.8f, 0.0f, 0.0f)),
                                 glm::radians(30.0f), glm::vec3(0.0f, 1.0f, 0.0f));
    glm::mat4 back = glm::translate(glm::mat4(1.0f), glm::vec3(0.9f, 0.0f, 0.5f));
    glm::mat4 mirrored =
        glm::scale(glm::translate(glm::mat4(1.0f), glm::vec3(0.0f, 0.8f, 1.0f)), glm::vec3(-1, 1, 1));
    return {
        {glm::translate(glm::mat4(1.0f), glm::vec3(0, 0, -2)),
         -2.0f,
         2.0f,
         -1.2f,
         1.2f,
         false,
         {0, 0, 1},
         1,
         {0, 0, 1}},
        {card, -0.5f, 0.5f, -0.5f, 0.5f, false, {0, 0, 1}, -1, {s30, 0.0f, c30}},
        {back, -0.3f, 0.3f, -0.4f, 0.4f, true, {0, 0, -1}, 2, {0, 0, 1}},
        {mirrored, -0.2f, 0.2f, -0.2f, 0.2f, false, {0, 0, 0}, 0, {0, 0, 1}},
    };
}

clr::Scene make_scene(const std::vector<Quad>& quads) {
    clr::Scene scene;
    scene.source = "aov test scene";
    for (int m = 0; m < 3; ++m) {
        clr::Material material;
        material.double_sided = m == 2;
        scene.materials.push_back(material);
    }
    // An empty mesh drawn first: the renderer uploads no draw for it, and the passes' triangle
    // and material tables must skip it the same way.
    scene.meshes.push_back(clr::Mesh{});
    scene.draws.push_back(clr::Draw{0, glm::mat4(1.0f)});
    for (const Quad& q : quads) {
        clr::Mesh mesh;
        mesh.positions = {{q.x0, q.y0, 0}, {q.x1, q.y0, 0}, {q.x1, q.y1, 0}, {q.x0, q.y1, 0}};
        mesh.normals.assign(4, q.normal);
        mesh.indices =
            q.clockwise ? std::vector<uint32_t>{0, 2, 1, 0, 3, 2} : std::vector<uint32_t>{0, 1, 2, 0, 2, 3};
        mesh.material = q.material;
        scene.draws.push_back(clr::Draw{int(scene.meshes.size()), q.world});
        scene.meshes.push_back(mesh);
    }
    return scene;
}

// Where the ray o + t d (world) meets the quad, as t; nothing when it misses.
std::optional<double> hit(const Quad& q, glm::dvec3 o, glm::dvec3 d) {
    glm::dmat4 to_object = glm::inverse(glm::dmat4(q.world));
    glm::dvec3 oo = glm::dvec3(to_object * glm::dvec4(o, 1.0)),
               dd = glm::dvec3(to_object * glm::dvec4(d, 0.0));
    if (dd.z == 0.0) return std::nullopt;
    double t = -oo.z / dd.z;
    glm::dvec3 p = oo + t * dd;
    if (!(t > 0.0) || p.x <= q.x0 || p.x >= q.x1 || p.y <= q.y0 || p.y >= q.y1) return std::nullopt;
    return t;
}

struct Expected {
    int visible = -1;  // quad index, -1: background
    double t = 0.0;
    int covering = 0;  // quads whose interior contains the point
};

Expected expect_at(const std::vector<Quad>& quads, const clr::View& view, int w, int h, double wx,
                   double wy) {
    glm::dvec3 o, d;
    ray_through(view, w, h, wx, wy, &o, &d);
    Expected e;
    for (size_t i = 0; i < quads.size(); ++i)
        if (std::optional<double> t = hit(quads[i], o, d)) {
            ++e.covering;
            if (e.visible < 0 || *t < e.t) {
                e.visible = int(i);
                e.t = *t;
            }
        }
    return e;
}

// One channel of an image file as 32-bit values (float bits or uint), image rows.
std::vector<uint32_t> read_channel(const std::string& path, const std::string& name, OIIO::TypeDesc type) {
    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    const OIIO::ImageSpec& spec = in->spec();
    int channel = -1;
    for (int c = 0; c < spec.nchannels; ++c)
        if (spec.channelnames[size_t(c)] == name) channel = c;
    INFO(path << " channel " << name);
    REQUIRE(channel >= 0);
    std::vector<uint32_t> values(size_t(spec.width) * size_t(spec.height));
    REQUIRE(in->read_image(0, 0, channel, channel + 1, type, values.data()));
    return values;
}

std::vector<uint16_t> read_u16(const std::string& path, int channels) {
    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    REQUIRE(in->spec().nchannels == channels);
    REQUIRE(in->spec().format == OIIO::TypeDesc::UINT16);
    std::vector<uint16_t> values(size_t(in->spec().width) * size_t(in->spec().height) * size_t(channels));
    REQUIRE(in->read_image(0, 0, 0, channels, OIIO::TypeDesc::UINT16, values.data()));
    return values;
}

float float_of(uint32_t bits) {
    float f;
    std::memcpy(&f, &bits, 4);
    return f;
}

}  // namespace

TEST_CASE("aov: pass lists parse into the fixed order", "[aov]") {
    using clr::AovPass;
    CHECK(clr::parse_aov_list("coverage,depth") == std::vector<AovPass>{AovPass::Depth, AovPass::Coverage});
    CHECK(clr::parse_aov_list("normal,normal") == std::vector<AovPass>{AovPass::Normal});
    CHECK(clr::parse_aov_list("all").size() == 5);
    CHECK(clr::parse_aov_list("material,all,triangle").size() == 5);
    CHECK_THROWS_WITH(clr::parse_aov_list("depth,albedo"),
                      "'albedo': expected depth, normal, triangle, material, coverage or all");
    CHECK_THROWS_WITH(clr::parse_aov_list("depth,"), Catch::Matchers::StartsWith("'': expected"));
    CHECK_THROWS(clr::parse_aov_list(""));
    // PNG files beside the colour; none beside an EXR, which holds the passes itself.
    CHECK(clr::frame_output_files("out/a.png", clr::parse_aov_list("depth,triangle")) ==
          std::vector<std::string>{"out/a.png", "out/a.depth.png", "out/a.depth-window.png",
                                   "out/a.triangle.png"});
    CHECK(clr::frame_output_files("out/a.exr", clr::parse_aov_list("all")) ==
          std::vector<std::string>{"out/a.exr"});
}

TEST_CASE("aov: linear depth inverts each projection's window depth", "[aov]") {
    // Perspective with a far plane: the GL projection of an eye-space depth, back again; exactly
    // from the formula, and to float precision through the view's (float) matrix.
    clr::View view =
        clr::make_look_at_view({0, 0, 5}, {0, 0, 0}, {0, 1, 0}, glm::radians(45.0f), 64, 48, 0.5f, 40.0f);
    const double n = 0.5, f = 40.0;
    for (double z_eye : {0.5, 0.75, 3.0, 7.0, 39.0}) {
        double z_ndc = (f + n) / (f - n) - 2.0 * f * n / ((f - n) * z_eye);
        CHECK(clr::linear_depth_from_window(z_ndc * 0.5 + 0.5, view) == Approx(z_eye).epsilon(1e-12));
        glm::dvec4 clip = glm::dmat4(view.proj) * glm::dvec4(0.0, 0.0, -z_eye, 1.0);
        CHECK(clr::linear_depth_from_window(clip.z / clip.w * 0.5 + 0.5, view) ==
              Approx(z_eye).epsilon(1e-5));
    }
    CHECK(clr::linear_depth_from_window(0.0, view) == Approx(0.5));
    CHECK(clr::linear_depth_from_window(1.0, view) == std::numeric_limits<double>::infinity());
    // An infinite far plane (glTF zfar absent): z_window = 1 - n / z_eye.
    clr::View infinite = view;
    infinite.zfar = 0.0f;
    CHECK(clr::linear_depth_from_window(1.0 - 0.5 / 12.0, infinite) == Approx(12.0).epsilon(1e-12));
    // Orthographic: linear in window z.
    clr::View ortho;
    ortho.orthographic = true;
    ortho.znear = 1.0f;
    ortho.zfar = 11.0f;
    CHECK(clr::linear_depth_from_window(0.25, ortho) == Approx(3.5));
    CHECK(clr::linear_depth_from_window(1.0, ortho) == Approx(11.0));
}

TEST_CASE("aov: the triangle and material tables follow the uploaded draws", "[aov]") {
    clr::Scene scene = make_scene(test_quads());
    clr::SceneAovTables tables(scene);
    REQUIRE(tables.draws().size() == 4);  // the empty mesh's draw is not uploaded
    CHECK(tables.draws()[1].first_triangle == 2);
    CHECK(tables.material_of_triangle(0) == 1);
    CHECK(tables.material_of_triangle(3) == clr::kAovDefaultMaterial);
    CHECK(tables.material_of_triangle(5) == 2);
    CHECK(tables.material_of_triangle(7) == 0);
    CHECK(tables.material_of_triangle(8) == clr::kAovNoId);
}

TEST_CASE("aov: every pass holds the value the geometry gives, pixel by pixel", "[aov]") {
    const int w = 96, h = 72;
    const std::vector<Quad> quads = test_quads();
    const clr::Scene scene = make_scene(quads);
    const clr::View view = clr::make_look_at_view({0, 0, 5}, {0, 0, 0}, {0, 1, 0}, glm::radians(45.0f), w, h);
    std::unique_ptr<clr::Renderer> frame = rendered_frame(scene, view, w, h);
    clr::Renderer& renderer = *frame;
    const clr::SceneAovTables tables(scene);
    const clr::AovImages aov = clr::read_aovs(renderer, view, tables, clr::parse_aov_list("all"));
    REQUIRE(aov.width == w);
    REQUIRE(aov.linear_depth.size() == size_t(w) * h);
    REQUIRE(aov.normal.size() == size_t(w) * h * 3);

    size_t checked = 0, seen[4] = {0, 0, 0, 0}, background = 0;
    for (int py = 0; py < h; ++py)
        for (int px = 0; px < w; ++px) {
            // Only pixels whose centre lies well inside (or well outside) every quad: near an edge
            // the exact fill rule, not this test, decides.
            const Expected e = expect_at(quads, view, w, h, px + 0.5, py + 0.5);
            bool certain = true;
            for (double dx : {-0.75, 0.75})
                for (double dy : {-0.75, 0.75}) {
                    Expected n = expect_at(quads, view, w, h, px + 0.5 + dx, py + 0.5 + dy);
                    certain &= n.visible == e.visible && n.covering == e.covering;
                }
            if (!certain) continue;
            ++checked;
            const size_t i = size_t(h - 1 - py) * size_t(w) + size_t(px);  // image rows, top first
            INFO("window pixel (" << px << ", " << py << "), expected quad " << e.visible);
            CHECK(aov.coverage[i] == uint32_t(e.covering));
            if (e.visible < 0) {
                ++background;
                CHECK(aov.linear_depth[i] == std::numeric_limits<float>::infinity());
                CHECK(aov.window_depth[i] == 1.0f);
                CHECK(aov.triangle[i] == clr::kAovNoId);
                CHECK(aov.material[i] == clr::kAovNoId);
                CHECK(aov.normal[i * 3] == 0.0f);
                CHECK(aov.normal[i * 3 + 2] == 0.0f);
                continue;
            }
            const Quad& q = quads[size_t(e.visible)];
            ++seen[e.visible];
            glm::dvec3 o, d;
            ray_through(view, w, h, px + 0.5, py + 0.5, &o, &d);
            const glm::dvec3 point = o + e.t * d;
            const double eye_depth = glm::dot(point - o, glm::dvec3(view.forward));
            CHECK(aov.linear_depth[i] == Approx(eye_depth).epsilon(1e-4));
            CHECK(aov.window_depth[i] == Approx(window_of(view, w, h, point).z * 0.5 + 0.5).margin(1e-6));
            // Quad k is draw k: triangles 2k and 2k + 1 (the empty mesh adds none).
            CHECK((aov.triangle[i] == uint32_t(2 * e.visible) ||
                   aov.triangle[i] == uint32_t(2 * e.visible + 1)));
            CHECK(aov.material[i] == (q.material < 0 ? clr::kAovDefaultMaterial : uint32_t(q.material)));
            for (int c = 0; c < 3; ++c)
                CHECK(aov.normal[i * 3 + size_t(c)] == Approx(q.expected_normal[c]).margin(1e-5));
        }
    // Every kind of pixel was actually tested.
    CHECK(checked > size_t(w) * h * 3 / 4);
    CHECK(background > 100);
    for (size_t k = 0; k < 4; ++k) CHECK(seen[k] > 20);
}

TEST_CASE("aov: EXR channels and PNG files hold the passes as documented", "[aov]") {
    const int w = 48, h = 36;
    const std::vector<Quad> quads = test_quads();
    const clr::Scene scene = make_scene(quads);
    const clr::View view = clr::make_look_at_view({0, 0, 5}, {0, 0, 0}, {0, 1, 0}, glm::radians(45.0f), w, h);
    std::unique_ptr<clr::Renderer> frame = rendered_frame(scene, view, w, h);
    clr::Renderer& renderer = *frame;
    const clr::SceneAovTables tables(scene);
    const std::vector<clr::AovPass> all = clr::parse_aov_list("all");
    const clr::AovImages aov = clr::read_aovs(renderer, view, tables, all);
    const size_t pixels = size_t(w) * h;
    TempDir dir;

    // EXR: one file, colour and every pass as channels, the values exactly as read back.
    const std::string exr = (dir.path / "frame.exr").string();
    clr::write_frame_outputs(renderer, view, tables, all, exr);
    CHECK(clr::frame_output_files(exr, all).size() == 1);
    const OIIO::TypeDesc f = OIIO::TypeDesc::FLOAT, u = OIIO::TypeDesc::UINT;
    std::vector<float> color = renderer.read_color_linear();
    std::vector<uint32_t> red = read_channel(exr, "R", f), alpha = read_channel(exr, "A", f);
    std::vector<uint32_t> z = read_channel(exr, "depth.Z", f), zw = read_channel(exr, "depth.window", f);
    std::vector<uint32_t> nx = read_channel(exr, "N.X", f), nz = read_channel(exr, "N.Z", f);
    std::vector<uint32_t> tri = read_channel(exr, "id.triangle", u),
                          mat = read_channel(exr, "id.material", u);
    std::vector<uint32_t> cov = read_channel(exr, "coverage", u);
    for (size_t i = 0; i < pixels; ++i) {
        INFO("pixel " << i);
        CHECK(float_of(red[i]) == color[i * 4]);
        CHECK(float_of(alpha[i]) == 1.0f);
        CHECK(float_of(z[i]) == aov.linear_depth[i]);  // +inf where empty
        CHECK(float_of(zw[i]) == aov.window_depth[i]);
        CHECK(float_of(nx[i]) == aov.normal[i * 3]);
        CHECK(float_of(nz[i]) == aov.normal[i * 3 + 2]);
        CHECK(tri[i] == aov.triangle[i]);  // 32-bit ids survive exactly, 0xFFFFFFFF included
        CHECK(mat[i] == aov.material[i]);
        CHECK(cov[i] == aov.coverage[i]);
    }
    {
        auto in = OIIO::ImageInput::open(exr);
        REQUIRE(in);
        CHECK(in->spec().nchannels == 12);
    }

    // PNG: one 16-bit file per pass with the documented normalisation.
    const std::string png = (dir.path / "frame.png").string();
    clr::write_frame_outputs(renderer, view, tables, all, png);
    for (const std::string& file : clr::frame_output_files(png, all)) CHECK(fs::exists(file));
    std::vector<uint16_t> depth = read_u16((dir.path / "frame.depth.png").string(), 1);
    std::vector<uint16_t> window = read_u16((dir.path / "frame.depth-window.png").string(), 1);
    std::vector<uint16_t> normal = read_u16((dir.path / "frame.normal.png").string(), 3);
    std::vector<uint16_t> triangle = read_u16((dir.path / "frame.triangle.png").string(), 1);
    std::vector<uint16_t> material = read_u16((dir.path / "frame.material.png").string(), 1);
    std::vector<uint16_t> coverage = read_u16((dir.path / "frame.coverage.png").string(), 1);
    const double far_plane = view.zfar;
    size_t covered = 0;
    for (size_t i = 0; i < pixels; ++i) {
        INFO("pixel " << i);
        const bool empty = aov.triangle[i] == clr::kAovNoId;
        covered += !empty;
        CHECK(depth[i] == (empty ? 0 : std::lround(65535.0 * aov.linear_depth[i] / far_plane)));
        CHECK(window[i] == std::lround(65535.0 * aov.window_depth[i]));
        for (int c = 0; c < 3; ++c)
            CHECK(normal[i * 3 + size_t(c)] ==
                  (empty ? 0 : std::lround(65535.0 * (aov.normal[i * 3 + size_t(c)] + 1.0) / 2.0)));
        CHECK(triangle[i] == uint16_t((aov.triangle[i] + 1) & 0xFFFF));
        CHECK(material[i] == uint16_t((aov.material[i] + 1) & 0xFFFF));
        CHECK(coverage[i] == aov.coverage[i]);
        if (empty) CHECK(triangle[i] == 0);
    }
    CHECK(covered > pixels / 8);
}
