// The public API (include/clraster/) as a program linked to libclraster sees it: single stages
// on given inputs against the double-precision oracle, stage buffers of a rendered frame against
// the stages run alone, caller buffers against images, and the settings table's messages.
// The oracle (host/oracle/) is linked from the static pipeline library for the expected values.
#define CATCH_CONFIG_RUNNER
#include <clraster/clraster.h>
#include <clraster/stages.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <glm/gtc/matrix_transform.hpp>
#include <random>

#include "oracle/reference_coverage.h"
#include "oracle/reference_setup_triangles.h"
#include "oracle/reference_vertex_transform.h"
#include "settings/render_settings.h"

namespace {

std::string test_device() {
    const char* d = std::getenv("CLRASTER_TEST_DEVICE");
    return d ? d : "";
}

std::string source_dir() {
    return CLRASTER_SOURCE_DIR;
}

DrawRecord oracle_draw(const glm::mat4& world, uint32_t first_vertex, uint32_t vertices) {
    DrawRecord r{};
    std::memcpy(r.world, &world[0][0], sizeof r.world);
    const glm::mat3 nm = glm::transpose(glm::inverse(glm::mat3(world)));
    for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 3; ++k) r.normal_matrix[4 * c + k] = nm[c][k];
    r.src_vertex_offset = first_vertex;
    r.vertex_count = vertices;
    return r;
}

std::array<float, 16> array_of(const glm::mat4& m) {
    std::array<float, 16> a;
    std::memcpy(a.data(), &m[0][0], sizeof(float) * 16);
    return a;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

std::vector<TriSetup> internal_setups(const std::vector<clraster::TriangleSetup>& setups) {
    std::vector<TriSetup> out(setups.size());
    std::memcpy(out.data(), setups.data(), setups.size() * sizeof(TriSetup));
    return out;
}

}  // namespace

TEST_CASE("stages: vertex transform on given positions and matrices equals the oracle bit for bit", "[api]") {
    std::mt19937 rng(4471);
    std::uniform_real_distribution<float> coord(-20.0f, 20.0f), unit(-1.0f, 1.0f);
    const uint32_t per_draw = 500;
    std::vector<float> positions, normals;
    for (uint32_t v = 0; v < 2 * per_draw; ++v)
        for (int c = 0; c < 3; ++c) {
            positions.push_back(coord(rng));
            normals.push_back(unit(rng));
        }
    const glm::mat4 worlds[2] = {glm::translate(glm::mat4(1.0f), glm::vec3(3, -2, 5)) *
                                     glm::rotate(glm::mat4(1.0f), 0.7f, glm::vec3(0, 1, 0)),
                                 glm::scale(glm::mat4(1.0f), glm::vec3(1.5f, -2.0f, 0.5f))};
    const glm::mat4 view_proj = glm::perspective(0.8f, 1.25f, 0.1f, 200.0f) *
                                glm::lookAt(glm::vec3(10, 30, 60), glm::vec3(0), glm::vec3(0, 1, 0));

    std::vector<clraster::TransformDraw> draws(2);
    std::vector<DrawRecord> records;
    for (uint32_t d = 0; d < 2; ++d) {
        draws[d].world = array_of(worlds[d]);
        draws[d].first_vertex = d * per_draw;
        draws[d].vertex_count = per_draw;
        records.push_back(oracle_draw(worlds[d], d * per_draw, per_draw));
        records.back().dst_vertex_offset = d * per_draw;
    }
    clraster::StageRunner stages(test_device());
    clraster::TransformedVertices got =
        stages.vertex_transform(positions, normals, draws, array_of(view_proj));
    const clr::ReferenceVertices want =
        clr::reference_vertex_transform(positions, normals, records, &view_proj[0][0]);
    REQUIRE(got.clip.size() == 4 * 2 * per_draw);
    CHECK(same_bits(got.clip, want.clip));
    CHECK(same_bits(got.world, want.world));
    CHECK(same_bits(got.normal, want.normal));

    draws[1].vertex_count = per_draw + 1;  // one beyond the positions
    CHECK_THROWS_WITH(stages.vertex_transform(positions, normals, draws, array_of(view_proj)),
                      "vertex_transform: draw 1: vertices 500..1001 beyond the 1000 positions");
}

TEST_CASE("stages: triangle setup and coverage on given inputs equal the oracle", "[api]") {
    const int w = 96, h = 72;
    std::mt19937 rng(90210);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    // Triangles inside the frustum (no clipping, so every field is exact): both windings, at random
    // depth and perspective, some thinner than a pixel.
    std::vector<float> clip;
    const uint32_t triangles = 1200;
    for (uint32_t t = 0; t < triangles; ++t) {
        const float cx = unit(rng) * 1.6f - 0.8f, cy = unit(rng) * 1.6f - 0.8f;
        const float spread = t % 5 == 0 ? 0.01f : 0.25f;
        for (int i = 0; i < 3; ++i) {
            const float wv = 0.5f + 3.0f * unit(rng);
            const float x = std::max(-0.99f, std::min(0.99f, cx + spread * (unit(rng) * 2 - 1)));
            const float y = std::max(-0.99f, std::min(0.99f, cy + spread * (unit(rng) * 2 - 1)));
            clip.insert(clip.end(), {x * wv, y * wv, (unit(rng) * 1.8f - 0.9f) * wv, wv});
        }
    }
    const uint32_t half = triangles / 2;
    std::vector<uint32_t> indices(3 * triangles);  // relative to each draw's first vertex
    for (uint32_t i = 0; i < indices.size(); ++i) indices[i] = i < 3 * half ? i : i - 3 * half;
    std::vector<clraster::SetupDraw> draws(2);
    draws[0] = {0, 3 * half, 0, 0, half, false, false};
    draws[1] = {3 * half, 3 * (triangles - half), 3 * half, half, triangles - half, true, true};

    clraster::StageRunner stages(test_device());
    const std::vector<clraster::TriangleSetup> got = stages.setup_triangles(clip, indices, draws, w, h);
    REQUIRE(got.size() == triangles);

    std::vector<DrawRecord> records(2);
    for (int d = 0; d < 2; ++d) {
        records[d] = oracle_draw(glm::mat4(1.0f), draws[d].first_vertex, draws[d].vertex_count);
        records[d].dst_vertex_offset = draws[d].first_vertex;
        records[d].src_index_offset = draws[d].first_index;
        records[d].dst_triangle_offset = draws[d].first_triangle;
        records[d].triangle_count = draws[d].triangle_count;
        records[d].material = uint32_t(d);
    }
    records[1].flags = CLR_DRAW_MIRRORED;
    std::vector<clr::ReferenceSetupMaterial> materials(2);
    materials[1].double_sided = true;
    const std::vector<clr::ReferenceTriangle> want =
        clr::reference_setup_triangles(indices, records, materials, clip, w, h);
    size_t drawn = 0, culled = 0, back_faces = 0, differing = 0;
    for (uint32_t t = 0; t < triangles; ++t) {
        const clr::ReferenceTriangle& r = want[t];
        const clraster::TriangleSetup& s = got[t];
        REQUIRE(!r.clipped());
        differing += s.flags != r.flags || s.draw != r.draw;
        if (!r.visible()) {
            ++culled;
            continue;
        }
        ++drawn;
        back_faces += (s.flags & clraster::kTriangleBackFace) != 0;
        differing += s.min_x != r.min_x || s.min_y != r.min_y || s.max_x != r.max_x || s.max_y != r.max_y;
        for (size_t e = 0; e < r.edges.size(); ++e) {
            const clr::ReferenceEdge& g = r.edges[e];
            const int64_t c = g.dx * (128 - g.y0) - g.dy * (128 - g.x0) - (g.top_left ? 0 : 1);
            differing += s.edge_a[e] != -g.dy || s.edge_b[e] != g.dx || s.edge_c[e] != c;
        }
    }
    CHECK(differing == 0);
    CHECK(drawn > 300);
    CHECK(culled > 200);  // back faces of the single-sided draw
    CHECK(back_faces > 100);

    // Coverage of those records on every path: the oracle's visibility and counts, bit for bit.
    const std::vector<TriSetup> records_in = internal_setups(got);
    const std::vector<uint64_t> want_keys = clr::reference_rasterize_setups(records_in, w, h);
    const std::vector<uint32_t> want_counts = clr::reference_count_coverage(records_in, w, h);
    size_t covered = 0;
    for (uint64_t k : want_keys) covered += clraster::key_triangle(k) != clraster::kNoId;
    CHECK(covered > size_t(w * h / 3));
    for (clraster::CoveragePath path :
         {clraster::CoveragePath::Atomic, clraster::CoveragePath::Atomic32, clraster::CoveragePath::Binned}) {
        const clraster::CoverageBuffers frame = stages.coverage(got, w, h, path);
        CHECK(frame.visibility == want_keys);
        CHECK(frame.coverage == want_counts);
    }

    std::vector<clraster::TriangleSetup> outside = got;
    for (size_t t = 0; t < outside.size(); ++t)
        if (!(outside[t].flags & clraster::kTriangleCulled)) {
            outside[t].max_x = w;  // one past the viewport: the kernels would write out of bounds
            CHECK_THROWS_WITH(stages.coverage(outside, w, h),
                              Catch::Contains("coverage: setup " + std::to_string(t) + ": pixel box") &&
                                  Catch::Contains("outside the 96x72 viewport"));
            break;
        }
    indices[5] = 3 * half + 7;  // beyond draw 0's vertices
    CHECK_THROWS_WITH(stages.setup_triangles(clip, indices, draws, w, h),
                      "setup_triangles: draw 0: index 5 (1807) beyond its 1800 vertices");
}

TEST_CASE("renderer: a frame's stage buffers are what the stages compute from them", "[api]") {
    clraster::Scene scene = clraster::Scene::load(source_dir() + "/scenes/Duck/Duck.gltf");
    clraster::Renderer renderer(test_device());
    clraster::RenderOptions options;
    options.settings.set("width", "128").set("height", "96");
    options.passes = {clraster::Pass::Triangle};
    const clraster::Image image = renderer.render(scene, options);
    const std::vector<uint64_t> keys = renderer.visibility();
    const std::vector<clraster::TriangleSetup> setups = renderer.triangle_setup();
    const std::vector<float> clip = renderer.clip_positions();
    REQUIRE(setups.size() == scene.triangle_count());
    REQUIRE(keys.size() == size_t(128 * 96));
    CHECK(clip.size() % 4 == 0);

    // The triangle pass is the visibility buffer's ids, flipped to image rows.
    size_t covered = 0, differing = 0;
    for (int y = 0; y < 96; ++y)
        for (int x = 0; x < 128; ++x) {
            const uint32_t id = clraster::key_triangle(keys[size_t(95 - y) * 128 + x]);
            differing += image.triangle[size_t(y) * 128 + x] != id;
            covered += id != clraster::kNoId;
        }
    CHECK(differing == 0);
    CHECK(covered > 128 * 96 / 10);

    // Coverage run alone on the frame's setup records gives the frame's visibility buffer.
    clraster::StageRunner stages(test_device());
    CHECK(stages.coverage(setups, 128, 96).visibility == keys);

    // Caller buffers hold what the image holds.
    std::vector<uint8_t> rgba(128 * 96 * 4);
    std::vector<uint32_t> triangle(128 * 96);
    clraster::OutputBuffers out;
    out.rgba8 = rgba.data();
    out.triangle = triangle.data();
    const clraster::FrameStats stats = renderer.render(scene, options, out);
    CHECK(rgba == image.rgba8);
    CHECK(triangle == image.triangle);
    CHECK(stats.upload_ms == 0.0);  // the same scene and settings: nothing uploaded again
    CHECK(stats.triangles == scene.triangle_count());
}

TEST_CASE("settings: the option table's names, defaults and messages", "[api]") {
    const std::vector<clraster::OptionInfo> options = clraster::Settings::options();
    REQUIRE(options.size() == clr::setting_options().size());
    const clr::RenderSettings defaults;
    for (size_t i = 0; i < options.size(); ++i) {
        CHECK(options[i].name == clr::setting_options()[i].name);
        CHECK(options[i].default_value == clr::setting_options()[i].format(defaults));
    }
    clraster::Settings settings;
    settings.set("shading", "flat").set("attenuation", "1,0,0.5");
    CHECK(settings.get("shading") == "flat");
    CHECK(settings.is_set("shading"));
    CHECK(!settings.is_set("width"));
    CHECK(settings.get("width") == std::to_string(defaults.width));
    CHECK_THROWS_WITH(settings.set("shading", "glossy"),
                      "--shading 'glossy': expected 'phong', 'gouraud' or 'flat'");
    CHECK_THROWS_WITH(settings.set("samples", "3"), Catch::StartsWith("--samples '3': expected 1, 4 or 16"));
    CHECK_THROWS_WITH(settings.set("glossiness", "1"),
                      Catch::StartsWith("'glossiness': unknown render option"));
    CHECK(settings.get("shading") == "flat");  // a rejected value changes nothing
    CHECK_THROWS_AS(clraster::Scene::load(source_dir() + "/scenes/none.gltf"), clraster::Error);
}

// Without any OpenCL device there is nothing to test: exit 77, which ctest reports as skipped.
int main(int argc, char** argv) {
    if (clraster::devices().empty()) {
        std::fprintf(stderr, "no OpenCL device: skipped\n");
        return 77;
    }
    return Catch::Session().run(argc, argv);
}
