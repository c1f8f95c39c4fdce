// test_binned_coverage.cpp: the binned coverage path (kernels/rasterize_binned.cl) against the
// atomic paths: the same visibility buffer, bit for bit, on every scene and on hard triangles;
// bins in ascending triangle order listing every triangle that covers a pixel of the tile; and
// bins that outgrow their first buffer growing instead of dropping triangles.
#include <catch2/catch.hpp>
#include <random>
#include <set>

#include "scene/gltf_loader.h"
#include "scene/synthetic_scenes.h"
#include "test_support.h"

using namespace test_support;

namespace {

std::vector<uint64_t> visibility_with(const clr::Scene& scene, const clr::View& view, int w, int h,
                                      clr::CoverageChoice coverage,
                                      clr::LightMode light = clr::LightMode::Scene) {
    clr::RenderSettings settings;
    settings.coverage = coverage;
    settings.light = light;
    return rendered_frame(scene, view, w, h, settings)->read_visibility();
}

// Visibility of the binned path and of the atomic path (64-bit where the device has it) and the
// 32-bit fallback; reports how many pixels differ from the binned result.
void check_paths_agree(const clr::Scene& scene, const clr::View& view, int w, int h,
                       clr::LightMode light = clr::LightMode::Scene) {
    std::vector<uint64_t> binned = visibility_with(scene, view, w, h, clr::CoverageChoice::Binned, light);
    size_t covered = 0;
    for (uint64_t key : binned) covered += triangle_of(key) != CLR_NO_TRIANGLE;
    for (clr::CoverageChoice other : {clr::CoverageChoice::Atomic, clr::CoverageChoice::Atomic32}) {
        std::vector<uint64_t> atomic = visibility_with(scene, view, w, h, other, light);
        REQUIRE(atomic.size() == binned.size());
        size_t differ = 0;
        for (size_t i = 0; i < atomic.size(); ++i) differ += atomic[i] != binned[i];
        INFO(scene.source << (other == clr::CoverageChoice::Atomic ? ": atomic" : ": atomic32") << ", "
                          << covered << " pixels covered");
        CHECK(differ == 0);  // tolerance: none, depth bits and ids alike
    }
}

}  // namespace

TEST_CASE("binned coverage: the visibility buffer of the atomic paths on synthetic scenes",
          "[binned][pipeline]") {
    // Sizes that are not multiples of the 8-pixel tile, so partial tiles at the right and top.
    const int w = running_on_simulator() ? 61 : 203, h = running_on_simulator() ? 45 : 117;
    for (const char* spec : {"sphere:20000", "quads:16", "quads:4:tex"}) {
        clr::Scene scene = clr::make_synthetic_scene(spec, w, h);
        clr::View view = clr::make_view(scene, clr::kAutoCamera, w, h);
        check_paths_agree(scene, view, w, h, clr::LightMode::Headlight);
    }
}

TEST_CASE("binned coverage: the visibility buffer of the atomic paths on every scene", "[binned][oracle]") {
    // Both light modes: with the scene's lights alpha BLEND leaves the opaque pass, and MASK
    // triangles with textures are alpha-tested per fragment inside the tile loop.
    const int w = running_on_simulator() ? 40 : 157, h = running_on_simulator() ? 30 : 99;
    std::vector<std::string> files = scene_files();
    REQUIRE(files.size() >= 4);
    for (const std::string& file : files) {
        clr::Scene scene = clr::load_gltf(file);
        clr::View view = clr::make_view(scene, clr::kAutoCamera, w, h);
        check_paths_agree(scene, view, w, h, clr::LightMode::Scene);
        check_paths_agree(scene, view, w, h, clr::LightMode::Headlight);
    }
}

TEST_CASE("binned coverage: hard triangles give the atomic paths' visibility", "[binned][oracle]") {
    // Random triangles in NDC around a 96x72 viewport: slivers, sub-pixel ones, huge ones far
    // outside (clipped against the guard band), ones crossing the near plane, equal depths (ties
    // between ids), shared edges of a fan, both windings (single-sided: back faces culled).
    const int w = 96, h = 72;
    std::mt19937 rng(20261213);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
    std::vector<glm::vec3> pos;
    auto add = [&](glm::vec3 a, glm::vec3 b, glm::vec3 c) { pos.insert(pos.end(), {a, b, c}); };
    const int count = running_on_simulator() ? 150 : 1500;
    for (int i = 0; i < count; ++i) {
        float z = i % 7 == 0 ? 0.25f : unit(rng) * 0.9f;  // every seventh at one depth: id ties
        glm::vec3 a(unit(rng), unit(rng), z), b, c;
        switch (i % 5) {
            case 0:  // sub-pixel
                b = a + glm::vec3(unit(rng) * 0.02f, unit(rng) * 0.02f, 0.0f);
                c = a + glm::vec3(unit(rng) * 0.02f, unit(rng) * 0.02f, 0.0f);
                break;
            case 1:  // sliver
                b = a + glm::vec3(unit(rng) * 2.0f, unit(rng) * 2.0f, unit(rng) * 0.1f);
                c = b + glm::vec3(unit(rng) * 0.003f, unit(rng) * 0.003f, 0.0f);
                break;
            case 2:  // huge, mostly off screen
                b = glm::vec3(unit(rng) * 3e4f, unit(rng) * 3e4f, unit(rng) * 0.9f);
                c = glm::vec3(unit(rng) * 3e4f, unit(rng) * 3e4f, unit(rng) * 0.9f);
                break;
            case 3:  // crossing the near and far planes
                b = glm::vec3(unit(rng), unit(rng), -1.5f);
                c = glm::vec3(unit(rng), unit(rng), 1.5f);
                break;
            default:  // ordinary
                b = glm::vec3(unit(rng), unit(rng), unit(rng) * 0.9f);
                c = glm::vec3(unit(rng), unit(rng), unit(rng) * 0.9f);
        }
        add(a, b, c);
    }
    // A fan around the viewport centre: every pixel it covers, exactly once.
    for (int k = 0; k < 24; ++k) {
        float a0 = float(k) / 24 * 6.2831853f, a1 = float(k + 1) / 24 * 6.2831853f;
        add(glm::vec3(0.013f, -0.021f, -0.95f), glm::vec3(std::cos(a0), std::sin(a0), -0.95f),
            glm::vec3(std::cos(a1), std::sin(a1), -0.95f));
    }
    std::vector<uint32_t> indices(pos.size());
    for (size_t i = 0; i < indices.size(); ++i) indices[i] = uint32_t(i);
    for (bool double_sided : {true, false}) {
        clr::Scene scene = triangles_scene(pos, indices, double_sided);
        check_paths_agree(scene, identity_view(), w, h);
    }
}

namespace {

struct BinCheck {
    size_t listed = 0, small_triangles = 0, missing = 0, unordered = 0, outside_box = 0, outside_grid = 0;
    BinGrid grid{};
    bool whole_frame = true;
};

// Renders `spec` binned and compares every tile's bin with the triangles that cover a pixel of
// the tile, found by the edge functions pixel by pixel on the host.
BinCheck check_bins(const char* spec, int w, int h) {
    clr::Scene scene = clr::make_synthetic_scene(spec, w, h);
    clr::View view = clr::make_view(scene, clr::kAutoCamera, w, h);
    clr::RenderSettings settings;
    settings.coverage = clr::CoverageChoice::Binned;
    std::unique_ptr<clr::Renderer> r = rendered_frame(scene, view, w, h, settings);
    clr::Pipeline& p = r->pipeline();
    BinCheck c;
    const BinGrid g = c.grid = p.bin_grid_params;
    c.whole_frame = p.shade_whole_frame;
    // The grid: every tile of the frame, or those of the shaded rectangle.
    if (p.shade_whole_frame) {
        CHECK(g.origin_x == 0);
        CHECK(g.origin_y == 0);
        CHECK(g.tiles_x == uint32_t((w + 7) / 8));
        CHECK(g.tiles_y == uint32_t((h + 7) / 8));
    } else {
        CHECK(g.origin_x == uint32_t(p.shaded.x0 / 8));
        CHECK(g.origin_y == uint32_t(p.shaded.y0 / 8));
        CHECK(g.tiles_x == uint32_t(p.shaded.x1 / 8 + 1) - g.origin_x);
        CHECK(g.tiles_y == uint32_t(p.shaded.y1 / 8 + 1) - g.origin_y);
    }
    const size_t tiles = size_t(g.tiles_x) * g.tiles_y;
    std::vector<uint32_t> offsets(tiles + 1);
    p.queue.enqueueReadBuffer(p.tile_offsets, CL_TRUE, 0, offsets.size() * 4, offsets.data());
    REQUIRE(offsets[tiles] <= g.capacity);
    CHECK(offsets[tiles] == p.bin_entries);
    std::vector<uint32_t> bins(std::max<uint32_t>(offsets[tiles], 1));
    p.queue.enqueueReadBuffer(p.bins, CL_TRUE, 0, offsets[tiles] * 4, bins.data());

    // Which triangles cover a pixel of each tile, from the coverage-count-free reference test.
    std::vector<TriSetup> setups = r->read_tri_setup();
    std::vector<std::set<uint32_t>> must(tiles);
    const int ox = int(g.origin_x), oy = int(g.origin_y);
    for (uint32_t t = 0; t < setups.size(); ++t) {
        const TriSetup& s = setups[t];
        if (s.flags & (CLR_TRI_CULLED | CLR_TRI_BLEND)) continue;
        // With 64-bit atomics, triangles of at most CLR_SMALL_TRIANGLE^2 pixels skip the bins.
        const bool small = s.max_x - s.min_x < CLR_SMALL_TRIANGLE && s.max_y - s.min_y < CLR_SMALL_TRIANGLE;
        if (small && p.device.int64_atomics) {
            ++c.small_triangles;
            continue;
        }
        for (int py = s.min_y; py <= s.max_y; ++py)
            for (int px = s.min_x; px <= s.max_x; ++px) {
                bool inside = true;
                for (int e = 0; e < 4; ++e)
                    inside &=
                        s.edge_c[e] + 256 * (int64_t(s.edge_a[e]) * px + int64_t(s.edge_b[e]) * py) >= 0;
                if (!inside) continue;
                const int tx = px / 8 - ox, ty = py / 8 - oy;
                if (tx < 0 || ty < 0 || tx >= int(g.tiles_x) || ty >= int(g.tiles_y)) {
                    ++c.outside_grid;
                    continue;
                }
                must[size_t(ty) * g.tiles_x + size_t(tx)].insert(t);
            }
    }
    for (size_t tile = 0; tile < tiles; ++tile) {
        std::set<uint32_t> have;
        for (uint32_t i = offsets[tile]; i < offsets[tile + 1]; ++i) {
            uint32_t t = bins[i];
            if (i > offsets[tile] && bins[i - 1] >= t) ++c.unordered;
            have.insert(t);
            const TriSetup& s = setups[t];
            int tx = ox + int(tile % g.tiles_x), ty = oy + int(tile / g.tiles_x);
            c.outside_box +=
                s.max_x < tx * 8 || s.min_x > tx * 8 + 7 || s.max_y < ty * 8 || s.min_y > ty * 8 + 7;
        }
        for (uint32_t t : must[tile]) c.missing += !have.count(t);
        c.listed += must[tile].size();
    }
    return c;
}

}  // namespace

TEST_CASE("binned coverage: bins list, in ascending order, every triangle covering a pixel of the tile",
          "[binned][pipeline]") {
    const int w = 317, h = 213;
    {
        // A dense sphere: most triangles in one tile or small; the grid is the sphere's rectangle.
        BinCheck c = check_bins("sphere:3000", w, h);
        INFO(c.listed << " (triangle, tile) pairs listed, " << c.small_triangles << " small triangles");
        CHECK_FALSE(c.whole_frame);
        CHECK(c.grid.tiles_x < uint32_t((w + 7) / 8));
        CHECK(c.listed > 500);
        if (test_device().int64_atomics) CHECK(c.small_triangles > 100);  // the other kind is exercised too
        CHECK(c.missing == 0);
        CHECK(c.unordered == 0);
        CHECK(c.outside_box == 0);
        CHECK(c.outside_grid == 0);
    }
    {
        // 32 triangles over every tile: each chunk's rows split into bands, each row's tiles found
        // in closed form.
        BinCheck c = check_bins("quads:16", w, h);
        INFO(c.listed << " (triangle, tile) pairs listed");
        CHECK(c.grid.bands > 1);
        CHECK(c.listed > 32 * 500);
        CHECK(c.missing == 0);
        CHECK(c.unordered == 0);
        CHECK(c.outside_box == 0);
        CHECK(c.outside_grid == 0);
    }
}

TEST_CASE("binned coverage: bins that outgrow their first buffer grow, and nothing is dropped",
          "[binned][pipeline]") {
    // quads:16: 32 triangles over every tile, more bin entries than the first guess (two per
    // triangle plus four per tile): the first frame overflows, the bins grow, the frame reruns.
    const int w = 120, h = 96;
    clr::Scene scene = clr::make_synthetic_scene("quads:16", w, h);
    clr::View view = clr::make_view(scene, clr::kAutoCamera, w, h);
    clr::RenderSettings settings;
    settings.coverage = clr::CoverageChoice::Binned;
    settings.light = clr::LightMode::Headlight;
    std::unique_ptr<clr::Renderer> r = rendered_frame(scene, view, w, h, settings);
    const clr::Pipeline& p = r->pipeline();
    const size_t tiles = size_t(p.bin_grid_params.tiles_x) * p.bin_grid_params.tiles_y;
    CHECK(p.bin_entries > 2 * 32 + 4 * tiles);  // beyond the first guess
    CHECK(p.bin_grid_params.bands > 1);         // big triangles: bands of tile rows
    CHECK(p.bin_grid_params.capacity >= p.bin_entries);
    CHECK(p.bins_allocated >= p.bin_entries);
    std::vector<uint64_t> binned = r->read_visibility(),
                          atomic = visibility_with(scene, view, w, h, clr::CoverageChoice::Atomic,
                                                   clr::LightMode::Headlight);
    size_t differ = 0;
    for (size_t i = 0; i < binned.size(); ++i) differ += binned[i] != atomic[i];
    CHECK(differ == 0);
    // A second frame fits: no growth.
    const uint32_t allocated = p.bins_allocated;
    r->render(view);
    CHECK(p.bins_allocated == allocated);
}

TEST_CASE("coverage paths: binned on CPUs, atomic elsewhere, unless --coverage says otherwise",
          "[binned][pipeline]") {
    clr::DeviceInfo cpu, gpu, gpu32;
    cpu.type = CL_DEVICE_TYPE_CPU;
    cpu.int64_atomics = true;
    gpu.type = CL_DEVICE_TYPE_GPU;
    gpu.int64_atomics = true;
    gpu32.type = CL_DEVICE_TYPE_GPU;
    using clr::CoverageChoice;
    using clr::CoveragePath;
    CHECK(clr::coverage_path_for(CoverageChoice::Auto, cpu) == CoveragePath::Binned);
    CHECK(clr::coverage_path_for(CoverageChoice::Auto, gpu) == CoveragePath::Atomic64);
    CHECK(clr::coverage_path_for(CoverageChoice::Auto, gpu32) == CoveragePath::Atomic32);
    CHECK(clr::coverage_path_for(CoverageChoice::Atomic, cpu) == CoveragePath::Atomic64);
    CHECK(clr::coverage_path_for(CoverageChoice::Atomic, gpu32) == CoveragePath::Atomic32);
    CHECK(clr::coverage_path_for(CoverageChoice::Atomic32, gpu) == CoveragePath::Atomic32);
    CHECK(clr::coverage_path_for(CoverageChoice::Binned, gpu) == CoveragePath::Binned);
}

TEST_CASE("render --coverage: the same image on every path, and a one-line error for an unknown one",
          "[binned][cli]") {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "clraster-coverage-cli";
    std::filesystem::create_directories(dir);
    std::string first;
    for (const char* path : {"binned", "atomic", "atomic32", "auto"}) {
        const std::string out = (dir / (std::string(path) + ".png")).string();
        CliRun r = run_cli(std::string("render --synthetic sphere:5000 --width 90 --height 70 --coverage ") +
                           path + " -o '" + out + "'");
        INFO(path << ": " << r.err);
        REQUIRE(r.status == 0);
        std::ifstream in(out, std::ios::binary);
        std::string image((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        CHECK(image.size() > 100);
        if (first.empty()) first = image;
        CHECK(image == first);
    }
    const std::string bad_out = (dir / "bad.png").string();
    CliRun bad = run_cli("render --synthetic sphere:50 --coverage tiles -o '" + bad_out + "'");
    CHECK(bad.status == 1);
    CHECK(bad.err.find("--coverage") != std::string::npos);
    CHECK(std::count(bad.err.begin(), bad.err.end(), '\n') == 1);
    CHECK(!std::filesystem::exists(bad_out));
}
