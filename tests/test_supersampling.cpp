// Supersampling (RenderSettings::samples, --samples): k x k samples per pixel on an ordered grid,
// shaded at every sample and box-filtered in linear light by resolve_samples. Checked against
// what it is defined to be: the k-times-larger render averaged on the host (bit for bit in the
// kernel's summation order, and within the derived float bound of the exact mean), the exact
// covered fraction at edges, the exact 8-bit encode of the resolved colour, and the oracle's own
// box filter (reference-render --samples); plus one-line errors for counts and sizes it refuses.
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "batch/batch_job.h"
#include "common/json_reader.h"
#include "scene/gltf_loader.h"
#include "test_support.h"

using namespace test_support;
namespace fs = std::filesystem;

namespace {

const std::string kDuck = std::string(CLRASTER_SOURCE_DIR) + "/scenes/Duck/Duck.gltf";
const std::string kBox = std::string(CLRASTER_SOURCE_DIR) + "/scenes/Box/Box.gltf";

// The pipeline's 8-bit code of a linear value: the largest k whose threshold is <= c (the
// kernels' srgb8_from_linear is exact by construction; NaN and negatives give 0).
uint8_t encode_srgb8(float c) {
    static const std::vector<float> thresholds = clr::srgb8_thresholds();
    int code = 0;
    while (code < 255 && thresholds[size_t(code + 1)] <= c) ++code;
    return uint8_t(code);
}

// An opaque double-sided quad over most of the viewport and, in front of it, an alpha-BLEND
// triangle with slanted edges (alpha 0.5): scene lighting composites it in blend_pixels.
clr::Scene blend_scene(int width, int height) {
    std::vector<glm::vec3> quad = {ndc(2, 2, 0.0, width, height), ndc(width - 2, 2, 0.0, width, height),
                                   ndc(width - 2, height - 2, 0.0, width, height),
                                   ndc(2, height - 2, 0.0, width, height)};
    clr::Scene scene = triangles_scene(quad, {0, 1, 2, 0, 2, 3});
    scene.materials[0].base_color = glm::vec4(0.2f, 0.6f, 0.3f, 1.0f);
    clr::Mesh glass;
    glass.positions = {ndc(5.3, 3.1, -0.5, width, height), ndc(width - 7.7, 9.45, -0.5, width, height),
                       ndc(11.2, height - 4.6, -0.5, width, height)};
    glass.normals.assign(3, glm::vec3(0.0f, 0.0f, 1.0f));
    glass.indices = {0, 1, 2};
    glass.material = 1;
    clr::Material m;
    m.base_color = glm::vec4(0.9f, 0.1f, 0.1f, 0.5f);
    m.alpha_mode = clr::AlphaMode::Blend;
    m.double_sided = true;
    scene.materials.push_back(m);
    scene.meshes.push_back(glass);
    scene.draws.push_back(clr::Draw{1, glm::mat4(1.0f)});
    return scene;
}

size_t line_count(const std::string& s) {
    size_t n = 0;
    for (char c : s) n += c == '\n';
    return n;
}

fs::path scratch_dir() {
    fs::path dir = fs::temp_directory_path() / ("clraster_ss_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    return dir;
}

struct Image {
    int width = 0, height = 0, channels = 0;
    std::vector<float> pixels;  // image rows
};

Image read_image(const std::string& path) {
    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    Image image;
    image.width = in->spec().width;
    image.height = in->spec().height;
    image.channels = in->spec().nchannels;
    image.pixels.resize(size_t(image.width) * size_t(image.height) * size_t(image.channels));
    REQUIRE(in->read_image(0, 0, 0, image.channels, OIIO::TypeDesc::FLOAT, image.pixels.data()));
    return image;
}

}  // namespace

TEST_CASE("supersampling: 4 and 16 samples are the box filter of the render at 2x and 4x the size",
          "[supersampling]") {
    const int w = running_on_simulator() ? 12 : 48, h = running_on_simulator() ? 8 : 32;
    clr::Scene duck = clr::load_gltf(kDuck);
    struct Case {
        const char* name;
        clr::Scene scene;
        clr::View view;
        clr::RenderSettings settings;
    };
    clr::RenderSettings headlight, gouraud, blend;
    headlight.light = clr::LightMode::Headlight;  // textured, trilinear: the LOD is the sample grid's
    gouraud.shading = clr::ShadingMode::Gouraud;
    blend.light = clr::LightMode::Scene;
    std::vector<Case> cases = {
        {"Duck headlight phong", duck, clr::make_view(duck, clr::kAutoCamera, w, h), headlight},
        {"Duck scene gouraud", duck, clr::make_view(duck, clr::kAutoCamera, w, h), gouraud},
        {"alpha blend", blend_scene(w, h), identity_view(), blend},
    };
    const double u = std::ldexp(1.0, -24);  // unit roundoff of float
    for (const Case& c : cases)
        for (int k : {2, 4}) {
            INFO(c.name << ", " << k * k << " samples");
            clr::RenderSettings s = c.settings;
            Rendered big = render(c.scene, c.view, w * k, h * k, s);  // samples 1, image rows
            s.samples = k * k;
            std::unique_ptr<clr::Renderer> r = rendered_frame(c.scene, c.view, w, h, s);
            std::vector<float> linear = r->read_color_linear();
            std::vector<uint8_t> rgba8 = r->read_rgba8();
            REQUIRE(linear.size() == size_t(w) * h * 4);
            REQUIRE(rgba8.size() == size_t(w) * h * 4);
            REQUIRE(r->read_visibility().size() == size_t(w) * h * k * k);  // the sample grid
            const float scale = 1.0f / float(k * k);
            // |float sum of n terms - exact sum| <= gamma(n - 1) * sum |terms| (each term x / n is
            // exact: n is a power of two), gamma(m) = m u / (1 - m u).
            const double gamma = (k * k - 1) * u / (1.0 - (k * k - 1) * u);
            size_t order_mismatches = 0, bound_violations = 0, encode_mismatches = 0, alpha_wrong = 0;
            double mixed = 0;  // pixels whose samples differ: edges are really filtered
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x) {
                    const size_t o = (size_t(y) * w + x) * 4;
                    bool differ = false;
                    for (int ch = 0; ch < 3; ++ch) {
                        // The kernel's order: sample rows bottom to top of the pixel (window rows
                        // k py + j; image row k y + k - 1 - j), each left to right.
                        float sum = 0.0f;
                        double exact = 0.0, magnitude = 0.0;
                        for (int j = 0; j < k; ++j)
                            for (int i = 0; i < k; ++i) {
                                float v = big.color[(size_t(k * y + k - 1 - j) * size_t(w * k) +
                                                     size_t(k * x + i)) *
                                                        4 +
                                                    size_t(ch)];
                                sum += v * scale;
                                exact += double(v) / (k * k);
                                magnitude += std::abs(double(v)) / (k * k);
                                differ |= v != big.color[(size_t(k * y) * size_t(w * k) + size_t(k * x)) * 4 +
                                                         size_t(ch)];
                            }
                        order_mismatches += linear[o + ch] != sum;
                        bound_violations += !(std::abs(double(linear[o + ch]) - exact) <= gamma * magnitude);
                        encode_mismatches += rgba8[o + ch] != encode_srgb8(linear[o + ch]);
                    }
                    alpha_wrong += linear[o + 3] != 1.0f || rgba8[o + 3] != 255;
                    mixed += differ;
                }
            CHECK(order_mismatches == 0);
            CHECK(bound_violations == 0);
            CHECK(encode_mismatches == 0);
            CHECK(alpha_wrong == 0);
            CHECK(mixed > 0.02 * w * h);  // silhouettes and shading gradients are averaged
        }
}

TEST_CASE("supersampling: an edge pixel gets the fraction of its sub-pixel centres the edge covers",
          "[supersampling]") {
    const int w = 32, h = 32;
    // A flat-lit triangle (Lambert, headlight straight on: one colour everywhere) with a vertical
    // edge at x = 10.5, a horizontal edge at y = 4.3125 and a slanted edge; vertices on multiples
    // of 1/64 pixel, so snapping (1/256 of a sample) keeps them exactly.
    const double ax = 10.5, ay = 4.3125, bx = 30.0, by = 4.3125, cx = 10.5, cy = 29.765625;
    clr::Scene scene =
        triangles_scene({ndc(ax, ay, 0.0, w, h), ndc(bx, by, 0.0, w, h), ndc(cx, cy, 0.0, w, h)}, {0, 1, 2});
    clr::RenderSettings settings;
    settings.specular = false;
    Rendered one = render(scene, identity_view(), w, h, settings);
    const float* inside = linear_at(one, w, h, 15, 10);
    const float* outside = linear_at(one, w, h, 2, 2);
    REQUIRE(triangle_of(visibility_at(one, w, 15, 10)) == 0);
    REQUIRE(inside[1] > outside[1] + 0.1f);
    for (int k : {2, 4}) {
        INFO(k * k << " samples");
        settings.samples = k * k;
        Rendered r = render(scene, identity_view(), w, h, settings);
        // The float mean of k^2 terms (each exact: x / k^2) is within gamma(k^2 - 1) x the
        // largest value of the exact mean; `want` below is exact up to double rounding.
        const double n1 = k * k - 1, u = std::ldexp(1.0, -24);
        const double tolerance =
            n1 * u / (1.0 - n1 * u) *
                std::max({inside[0], inside[1], inside[2], outside[0], outside[1], outside[2]}) +
            1e-12;
        size_t checked = 0, wrong = 0, partial = 0;
        for (int py = 0; py < h; ++py)
            for (int px = 0; px < w; ++px) {
                // Exact coverage of each sub-pixel centre, in units of 1/(2k) pixel (integers).
                int covered = 0;
                for (int j = 0; j < k; ++j)
                    for (int i = 0; i < k; ++i) {
                        double sx = px + (i + 0.5) / k, sy = py + (j + 0.5) / k;
                        double e1 = (bx - ax) * (sy - ay) - (by - ay) * (sx - ax);  // bottom edge
                        double e2 = (cx - bx) * (sy - by) - (cy - by) * (sx - bx);  // slanted edge
                        double e3 = (ax - cx) * (sy - cy) - (ay - cy) * (sx - cx);  // left edge
                        REQUIRE(e1 != 0.0);  // no centre on an edge: the fill rule plays no part
                        REQUIRE(e2 != 0.0);
                        REQUIRE(e3 != 0.0);
                        covered += e1 > 0 && e2 > 0 && e3 > 0;
                    }
                partial += covered > 0 && covered < k * k;
                const double f = double(covered) / (k * k);
                const float* got = linear_at(r, w, h, px, py);
                for (int ch = 0; ch < 3; ++ch) {
                    double want = f * inside[ch] + (1.0 - f) * outside[ch];
                    ++checked;
                    if (!(std::abs(got[ch] - want) <= tolerance)) {
                        if (wrong++ == 0)
                            UNSCOPED_INFO("pixel (" << px << ", " << py << ") channel " << ch << ": "
                                                    << got[ch] << ", expected " << want << " (" << covered
                                                    << " of " << k * k << " covered)");
                    }
                }
            }
        CHECK(wrong == 0);
        CHECK(checked == size_t(w) * h * 3);
        // The edge pixels of x = 10.5 are exactly half covered; the slanted edge gives others.
        CHECK(partial > size_t(h) / 2);
        const float* half = linear_at(r, w, h, 10, 12);
        CHECK(std::abs(half[1] - 0.5 * (inside[1] + outside[1])) <= tolerance);
    }
}

TEST_CASE("supersampling: 1 sample is the unfiltered pipeline, and sample counts switch on one renderer",
          "[supersampling]") {
    const int w = running_on_simulator() ? 16 : 64, h = running_on_simulator() ? 12 : 48;
    clr::Scene duck = clr::load_gltf(kDuck);
    clr::View view = clr::make_view(duck, clr::kAutoCamera, w, h);
    clr::RenderSettings settings;
    settings.light = clr::LightMode::Headlight;
    settings.width = w;
    settings.height = h;

    clr::Renderer renderer(test_device());
    renderer.load(duck, settings);
    clr::FrameTimes t1 = renderer.render(view);
    std::vector<uint8_t> before = renderer.read_rgba8();
    std::vector<float> before_linear = renderer.read_color_linear();
    // Samples 1: no resolve stage, the fused 8-bit shading, the same codes as the linear colour.
    std::vector<std::string> names;
    for (const clr::StageTime& s : t1.stages) names.push_back(s.stage);
    CHECK(names ==
          std::vector<std::string>{"vertex_transform", "setup_triangles", "rasterize", "shade_pixels"});
    REQUIRE(before.size() == size_t(w) * h * 4);
    for (size_t i = 0; i < before.size(); ++i)
        if (i % 4 != 3) REQUIRE(before[i] == encode_srgb8(before_linear[i]));

    // 16 samples on the same renderer: buffers for the sample grid, allocated once per size.
    settings.samples = 16;
    renderer.load(duck, settings);
    const cl_mem visibility = renderer.pipeline().visibility(), resolved = renderer.pipeline().resolved(),
                 rgba8 = renderer.pipeline().rgba8();
    REQUIRE(resolved != nullptr);
    clr::FrameTimes t16 = renderer.render(view);
    const cl_mem color = renderer.pipeline().color();  // allocated by the first frame that shades linear
    REQUIRE(color != nullptr);
    names.clear();
    for (const clr::StageTime& s : t16.stages) names.push_back(s.stage);
    CHECK(names == std::vector<std::string>{"vertex_transform", "setup_triangles", "rasterize",
                                            "shade_pixels", "resolve_samples"});
    std::vector<uint8_t> sixteen = renderer.read_rgba8();
    renderer.render(view);
    renderer.read_color_linear();
    renderer.load(duck, settings);  // the same size again: nothing reallocated
    renderer.render(view);
    CHECK(renderer.pipeline().visibility() == visibility);
    CHECK(renderer.pipeline().color() == color);
    CHECK(renderer.pipeline().resolved() == resolved);
    CHECK(renderer.pipeline().rgba8() == rgba8);
    CHECK(renderer.read_rgba8() == sixteen);
    size_t differ = 0;
    for (size_t i = 0; i < before.size(); ++i) differ += sixteen[i] != before[i];
    CHECK(differ > 0);  // the edges are filtered

    // Back to 1 sample: bit-identical to the first frame and to a fresh renderer.
    settings.samples = 1;
    renderer.load(duck, settings);
    renderer.render(view);
    CHECK(renderer.read_rgba8() == before);
    CHECK(renderer.read_color_linear() == before_linear);
    Rendered fresh = render(duck, view, w, h, settings);
    CHECK(fresh.rgba8 == before);
    CHECK(fresh.color == before_linear);
}

TEST_CASE("supersampling: the renderer refuses other counts and sample grids beyond the viewport",
          "[supersampling][errors]") {
    clr::Scene box = clr::load_gltf(kBox);
    CHECK(clr::samples_per_axis(1) == 1);
    CHECK(clr::samples_per_axis(4) == 2);
    CHECK(clr::samples_per_axis(16) == 4);
    CHECK(clr::samples_per_axis(64) == 0);
    CHECK(clr::samples_per_axis(64, true) == 8);
    CHECK(clr::samples_per_axis(2) == 0);
    CHECK(clr::samples_problem(16, 4096, 4096).empty());
    CHECK_THAT(clr::samples_problem(16, 4097, 16), Catch::Matchers::Contains("16388x64"));
    CHECK_THAT(clr::samples_problem(8, 16, 16), Catch::Matchers::Contains("expected 1, 4 or 16"));
    for (auto [samples, width] : std::vector<std::pair<int, int>>{{3, 16}, {0, 16}, {64, 16}, {4, 8193}}) {
        clr::RenderSettings s;
        s.samples = samples;
        s.width = width;
        s.height = 16;
        clr::Renderer renderer(test_device());
        INFO("samples " << samples << " width " << width);
        CHECK_THROWS_WITH(renderer.load(box, s),
                          Catch::Matchers::StartsWith("samples " + std::to_string(samples)));
    }
}

TEST_CASE(
    "supersampling CLI: --samples writes the output size, and bad values are one-line errors and no file",
    "[supersampling][cli][errors]") {
    fs::path dir = scratch_dir();
    fs::path out = dir / "never.png";
    fs::remove(out);
    struct Case {
        std::string args, must_mention;
    };
    const std::string o = " -o '" + out.string() + "'";
    const std::string box = "'" + kBox + "'";
    std::vector<Case> cases = {
        {"render " + box + o + " --samples 3", "--samples '3': expected 1, 4 or 16"},
        {"render " + box + o + " --samples 0", "--samples '0'"},
        {"render " + box + o + " --samples 64", "--samples '64': expected 1, 4 or 16"},
        {"render " + box + o + " --samples four", "--samples 'four'"},
        {"render " + box + o + " --samples 16 --width 8192 --height 100", "--samples '16': the sample grid"},
        {"render " + box + o + " --samples 4 --height 8193", "16384"},
        {"render " + box + o + " --samples 4 --aov depth", "--aov"},
        {"reference-render " + box + o + " --samples 128", "--samples '128': expected 1, 4, 16 or 64"},
        {"reference-render " + box + o + " --samples 64 --width 2049", "--samples '64': the sample grid"},
        {"reference-render " + box + o + " --samples 4 --ids '" + (dir / "ids.bin").string() + "'", "--ids"},
    };
    for (const Case& c : cases) {
        CliRun r = run_cli(c.args);
        INFO("clraster " << c.args << "\nstderr: " << r.err);
        CHECK(r.status == 1);
        CHECK(line_count(r.err) == 1);
        CHECK(r.err.find(c.must_mention) != std::string::npos);
        CHECK(!fs::exists(out));
    }

    // A supersampled render: the image is the output size and the stats name the resolve stage.
    fs::path png = dir / "box16.png";
    CliRun r = run_cli("render " + box + " -o '" + png.string() +
                       "' --width 40 --height 30 --samples 16 --frames 2 --stats json");
    REQUIRE(r.status == 0);
    CHECK(r.out.find("\"resolve_samples\"") != std::string::npos);
    const clr::json::Json stats = clr::json::Json::parse(r.out);
    CHECK(stats.at("width").get<int>() == 40);
    CHECK(stats.at("height").get<int>() == 30);
    CHECK(stats.at("samples").get<int>() == 16);
    Image image = read_image(png.string());
    CHECK(image.width == 40);
    CHECK(image.height == 30);
}

TEST_CASE("supersampling oracle: reference-render --samples N is the box filter of the N-times render",
          "[supersampling][oracle-cli]") {
    fs::path dir = scratch_dir();
    const std::string duck = "'" + kDuck + "' --light headlight";
    for (int k : {2, 8}) {
        const int w = 10, h = 8;
        INFO(k * k << " samples");
        fs::path filtered = dir / ("ref_" + std::to_string(k) + ".exr"),
                 big = dir / ("big_" + std::to_string(k) + ".exr");
        REQUIRE(run_cli("reference-render " + duck + " --width " + std::to_string(w) + " --height " +
                        std::to_string(h) + " --samples " + std::to_string(k * k) + " -o '" +
                        filtered.string() + "'")
                    .status == 0);
        REQUIRE(run_cli("reference-render " + duck + " --width " + std::to_string(w * k) + " --height " +
                        std::to_string(h * k) + " -o '" + big.string() + "'")
                    .status == 0);
        Image a = read_image(filtered.string()), b = read_image(big.string());
        REQUIRE(a.width == w);
        REQUIRE(a.height == h);
        REQUIRE(b.width == w * k);
        REQUIRE(a.channels == 4);
        // Both are floats of double values: the mean of b's floats lies within u max|x| of the
        // double mean, and a within u |mean| of it.
        size_t wrong = 0, mixed = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                for (int ch = 0; ch < 3; ++ch) {
                    double sum = 0.0, largest = 0.0;
                    float first = b.pixels[(size_t(k * y) * (w * k) + size_t(k * x)) * 4 + ch];
                    bool differ = false;
                    for (int j = 0; j < k; ++j)
                        for (int i = 0; i < k; ++i) {
                            float v = b.pixels[(size_t(k * y + j) * (w * k) + size_t(k * x + i)) * 4 + ch];
                            sum += v;
                            largest = std::max(largest, double(std::abs(v)));
                            differ |= v != first;
                        }
                    mixed += differ;
                    double got = a.pixels[(size_t(y) * w + x) * 4 + ch];
                    wrong += !(std::abs(got - sum / (k * k)) <= 2.01 * std::ldexp(1.0, -24) * largest);
                }
        CHECK(wrong == 0);
        CHECK(mixed > 0);
    }
}

TEST_CASE("supersampling batch: \"samples\" renders like --samples, and bad values are refused",
          "[supersampling][batch]") {
    fs::path dir = scratch_dir() / "batch";
    fs::remove_all(dir);
    fs::create_directories(dir);
    auto write = [&](const std::string& name, const std::string& text) {
        std::ofstream(dir / name) << text;
        return (dir / name).string();
    };
    const std::string bad =
        write("bad.json",
              "{\"defaults\": {\"width\": 32, \"height\": 24, \"output\": \"{render}.png\"},\n"
              " \"renders\": [{\"scene\": \"" +
                  kBox +
                  "\", \"samples\": 3},\n"
                  "              {\"scene\": \"" +
                  kBox +
                  "\", \"samples\": 4, \"aov\": \"depth\"},\n"
                  "              {\"scene\": \"" +
                  kBox + "\", \"samples\": 16, \"width\": 4097}]}\n");
    try {
        clr::batch::load_job(bad);
        FAIL("the job was accepted");
    } catch (const clr::batch::JobError& e) {
        INFO(e.what());
        REQUIRE(e.problems.size() == 3);
        CHECK_THAT(e.problems[0],
                   Catch::Matchers::Contains("renders[0].samples: expected 1, 4 or 16, found 3"));
        CHECK_THAT(e.problems[1], Catch::Matchers::Contains("renders[1].aov"));
        CHECK_THAT(e.problems[2],
                   Catch::Matchers::Contains("renders[2].samples: the sample grid of 16388x96"));
    }
    const std::string good = write("good.json",
                                   "{\"defaults\": {\"width\": 32, \"height\": 24, \"samples\": 4},\n"
                                   " \"renders\": [{\"scene\": \"" +
                                       kBox +
                                       "\", \"output\": \"s4.png\"},\n"
                                       "              {\"scene\": \"" +
                                       kBox + "\", \"samples\": 1, \"output\": \"s1.png\"}]}\n");
    REQUIRE(run_cli("batch '" + good + "' --quiet").status == 0);
    const fs::path cli4 = dir / "cli4.png", cli1 = dir / "cli1.png";
    REQUIRE(run_cli("render '" + kBox + "' --width 32 --height 24 --samples 4 -o '" + cli4.string() + "'")
                .status == 0);
    REQUIRE(run_cli("render '" + kBox + "' --width 32 --height 24 -o '" + cli1.string() + "'").status == 0);
    Image b4 = read_image((dir / "s4.png").string()), b1 = read_image((dir / "s1.png").string());
    CHECK(b4.pixels == read_image(cli4.string()).pixels);
    CHECK(b1.pixels == read_image(cli1.string()).pixels);
    CHECK(b4.pixels != b1.pixels);
}
