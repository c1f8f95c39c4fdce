// The vertex transform and triangle setup at SIMD width (vertex_transform_groups in
// kernels/vertex_transform.cl, project_vertex_groups and setup_triangle_groups in
// kernels/setup_triangles.cl) against one vertex and one triangle per work-item: at every setup
// width the transformed vertices (world and clip positions, normals, tangents), the window vertices (outcodes
// included: w < 0 puts a vertex beyond both planes of a pair), the TriSetup records, the binned path's
// triangle bounds, the drawn triangles' barycentric planes (written by setup_triangle_groups itself, by
// setup_attributes after the scalar kernel) and the visibility buffer must be bit-identical. The scalar path
// is the one the oracle tests check; here the hard cases (near-plane and guard-band clipping, w <= 0, NaN and
// Inf, zero area, back faces, mirrored draws, alpha MASK and BLEND, groups spanning draws, counts that are no
// multiple of the width) and every scene are set up at each width.
#include <catch2/catch.hpp>
#include <cstddef>
#include <cstring>
#include <glm/gtc/matrix_transform.hpp>
#include <memory>
#include <random>

#include "scene/gltf_loader.h"
#include "scene/synthetic_scenes.h"
#include "test_support.h"

using namespace test_support;

namespace {

constexpr int kSetupWidths[] = {1, 8, 16};

struct SetupResult {
    std::vector<float> clip, world, normals, tangents;
    std::vector<WindowVertex> window;
    std::vector<TriSetup> setup;
    std::vector<int32_t> bounds;
    std::vector<uint64_t> visibility;
    std::vector<TriAttributes> attributes;
};

SetupResult set_up_at_width(const clr::Scene& scene, const clr::View& view, clr::RenderSettings settings,
                            int setup_width) {
    settings.setup_width = setup_width;
    clr::Renderer renderer(test_device());
    renderer.load(scene, settings);
    renderer.render(view);
    REQUIRE(renderer.pipeline().setup_lanes == setup_width);
    return {renderer.read_clip_positions(), renderer.read_world_positions(), renderer.read_world_normals(),
            renderer.read_world_tangents(), renderer.read_window_vertices(), renderer.read_tri_setup(),
            renderer.read_tri_bounds(),     renderer.read_visibility(),      renderer.read_tri_attributes()};
}

template <typename T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// The first triangle whose record differs, for the log.
std::string first_difference(const std::vector<TriSetup>& a, const std::vector<TriSetup>& b) {
    for (size_t t = 0; t < std::min(a.size(), b.size()); ++t)
        if (std::memcmp(&a[t], &b[t], sizeof(TriSetup)) != 0)
            return "triangle " + std::to_string(t) + ": flags " + std::to_string(a[t].flags) + " / " +
                   std::to_string(b[t].flags) + ", box x " + std::to_string(a[t].min_x) + ".." +
                   std::to_string(a[t].max_x) + " / " + std::to_string(b[t].min_x) + ".." +
                   std::to_string(b[t].max_x) + ", edge_c[0] " + std::to_string(a[t].edge_c[0]) + " / " +
                   std::to_string(b[t].edge_c[0]) + ", z_ref " + std::to_string(a[t].z_ref) + " / " +
                   std::to_string(b[t].z_ref);
    return a.size() == b.size() ? "none" : "sizes differ";
}

// How many triangles with barycentric planes (drawn ones: setup writes no others) have planes
// that differ in any written word (the padding is never written).
size_t attribute_differences(const std::vector<TriSetup>& setup, const std::vector<TriAttributes>& a,
                             const std::vector<TriAttributes>& b) {
    size_t differ = 0;
    for (size_t t = 0; t < setup.size(); ++t)
        if (!(setup[t].flags & CLR_TRI_CULLED) || (setup[t].flags & CLR_TRI_LINE))
            differ += std::memcmp(&a[t], &b[t], offsetof(TriAttributes, pad0)) != 0;
    return differ;
}

// Sets the scene up at every width and compares with width 1; returns width 1's records.
std::vector<TriSetup> check_setup_widths(const clr::Scene& scene, const clr::View& view,
                                         const clr::RenderSettings& settings, const std::string& what) {
    SetupResult scalar = set_up_at_width(scene, view, settings, 1);
    REQUIRE(scalar.setup.size() == scene.primitive_count());
    // Every box that binning reads lies inside the viewport.
    size_t outside = 0;
    for (size_t t = 0; t + 3 < scalar.bounds.size(); t += 4) {
        const int32_t* b = &scalar.bounds[t];
        if (b[0] > b[2]) continue;  // empty: culled or blended
        outside += b[0] < 0 || b[1] < 0 || b[2] >= settings.width || b[3] >= settings.height || b[1] > b[3];
    }
    CHECK(outside == 0);
    for (int width : kSetupWidths) {
        if (width == 1) continue;
        SetupResult wide = set_up_at_width(scene, view, settings, width);
        INFO(what << ", setup width " << width
                  << ", first difference: " << first_difference(scalar.setup, wide.setup));
        CHECK(same_bytes(wide.clip, scalar.clip));
        CHECK(same_bytes(wide.world, scalar.world));
        CHECK(same_bytes(wide.normals, scalar.normals));
        CHECK(same_bytes(wide.tangents, scalar.tangents));
        CHECK(same_bytes(wide.window, scalar.window));
        CHECK(same_bytes(wide.setup, scalar.setup));
        CHECK(same_bytes(wide.bounds, scalar.bounds));
        CHECK(wide.visibility == scalar.visibility);
        CHECK(attribute_differences(scalar.setup, scalar.attributes, wide.attributes) == 0);
    }
    return scalar.setup;
}

// Flag counts of a frame's records, so a test can require that its cases occur.
struct FlagCounts {
    size_t drawn = 0, culled = 0, clipped = 0, nonfinite = 0, backface = 0, alpha_test = 0, blend = 0;
};

FlagCounts count_flags(const std::vector<TriSetup>& setup) {
    FlagCounts c;
    for (const TriSetup& s : setup) {
        c.culled += (s.flags & CLR_TRI_CULLED) != 0;
        c.drawn += (s.flags & CLR_TRI_CULLED) == 0;
        c.clipped += (s.flags & CLR_TRI_CLIPPED) != 0;
        c.nonfinite += (s.flags & CLR_TRI_NONFINITE) != 0;
        c.backface += (s.flags & CLR_TRI_BACKFACE) != 0;
        c.alpha_test += (s.flags & CLR_TRI_ALPHA_TEST) != 0;
        c.blend += (s.flags & CLR_TRI_BLEND) != 0;
    }
    return c;
}

// Random triangles in front of, around and behind a perspective camera at the origin looking down
// -z: ordinary on-screen triangles, slivers, triangles reaching beyond the guard band, crossing
// the near plane or with a vertex behind the eye, zero-area ones (repeated and collinear
// vertices), NaN and Inf positions, in random winding.
clr::Mesh hard_mesh(std::mt19937& rng, size_t triangles) {
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f), depth(-30.0f, -0.5f);
    clr::Mesh mesh;
    auto on_screen = [&] {
        float z = depth(rng);
        return glm::vec3(unit(rng) * -z * 0.6f, unit(rng) * -z * 0.45f, z);
    };
    const float nan = std::nanf(""), inf = std::numeric_limits<float>::infinity();
    for (size_t t = 0; t < triangles; ++t) {
        glm::vec3 a = on_screen(), b, c;
        switch (rng() % 10) {
            case 0:  // beyond the guard band: a vertex ~10^5 pixels out at w = 1
                b = a + glm::vec3(3e4f * unit(rng), 3e4f * unit(rng), 0.0f);
                c = a + glm::vec3(0.5f * unit(rng), 0.5f * unit(rng), 0.0f);
                break;
            case 1:  // crossing the near plane, or a vertex behind the eye
                b = glm::vec3(unit(rng), unit(rng), unit(rng) > 0.0f ? 3.0f * unit(rng) : -0.01f);
                c = a + glm::vec3(unit(rng), unit(rng), 0.0f);
                break;
            case 2:  // zero area: a repeated vertex, or three collinear ones
                b = rng() & 1 ? a : 2.0f * a;
                c = rng() & 1 ? a + glm::vec3(unit(rng), 0.0f, 0.0f) : 3.0f * a;
                break;
            case 3:  // non-finite
                b = a + glm::vec3(1.0f, 0.0f, 0.0f);
                c = glm::vec3(rng() & 1 ? nan : inf, a.y, a.z);
                break;
            case 4:  // a sliver
                b = a + glm::vec3(2.0f * unit(rng), 2.0f * unit(rng), 0.1f * unit(rng));
                c = a + (b - a) * 0.5f + glm::vec3(1e-4f * unit(rng), 1e-4f, 0.0f);
                break;
            default:  // ordinary, of random size and winding
                float size = std::pow(10.0f, 1.5f * unit(rng)) * 0.3f;
                b = a + size * glm::vec3(unit(rng), unit(rng), 0.2f * unit(rng));
                c = a + size * glm::vec3(unit(rng), unit(rng), 0.2f * unit(rng));
                break;
        }
        uint32_t first = uint32_t(mesh.positions.size());
        mesh.positions.insert(mesh.positions.end(), {a, b, c});
        mesh.indices.insert(mesh.indices.end(), {first, first + 1, first + 2});
    }
    // Some triangles share vertices with earlier ones, as meshes do.
    for (size_t t = 0; t < triangles / 8; ++t) {
        std::uniform_int_distribution<uint32_t> any(0, uint32_t(mesh.positions.size() - 1));
        mesh.indices.insert(mesh.indices.end(), {any(rng), any(rng), any(rng)});
    }
    mesh.normals.assign(mesh.positions.size(), glm::vec3(0.0f, 0.0f, 1.0f));
    return mesh;
}

}  // namespace

// Tagged [pipeline], so it runs on every device, the Oclgrind simulator included (smaller there).
TEST_CASE(
    "setup widths: hard cases give bit-identical window vertices, records, bounds, planes and visibility",
    "[setup-width][hard][pipeline]") {
    const bool simulator = running_on_simulator();
    const int w = simulator ? 61 : 203, h = simulator ? 43 : 117;  // no multiple of 8 or 16
    std::mt19937 rng(9001);
    clr::Scene scene;
    scene.source = "setup width test scene";
    // Materials: single-sided, double-sided, alpha MASK below its cut-off (every triangle
    // discarded), alpha BLEND (drawn by blending with scene lights).
    clr::Material single, double_sided, masked, blended;
    double_sided.double_sided = true;
    masked.alpha_mode = clr::AlphaMode::Mask;
    masked.base_color.a = 0.25f;
    blended.alpha_mode = clr::AlphaMode::Blend;
    blended.base_color.a = 0.5f;
    scene.materials = {single, double_sided, masked, blended};
    // Mesh sizes that put group boundaries inside draws and draws inside groups.
    const size_t sizes[] = {simulator ? 300u : 3000u, 37, 1, 5, simulator ? 70u : 700u, 16, 9};
    for (size_t m = 0; m < std::size(sizes); ++m) {
        clr::Mesh mesh = hard_mesh(rng, sizes[m]);
        mesh.material = int(m % scene.materials.size());
        scene.meshes.push_back(mesh);
    }
    // Every mesh drawn plainly; the first two also mirrored (front faces clockwise) and moved.
    for (int m = 0; m < int(scene.meshes.size()); ++m) scene.draws.push_back(clr::Draw{m, glm::mat4(1.0f)});
    for (int m = 0; m < 2; ++m)
        scene.draws.push_back(clr::Draw{m, glm::translate(glm::mat4(1.0f), glm::vec3(0.3f, -0.2f, 0.0f)) *
                                               glm::scale(glm::mat4(1.0f), glm::vec3(-1.0f, 1.0f, 1.0f))});
    clr::View view = clr::make_look_at_view(glm::vec3(0.0f), glm::vec3(0.0f, 0.0f, -1.0f),
                                            glm::vec3(0.0f, 1.0f, 0.0f), 1.2f, w, h, 0.05f, 100.0f);
    for (clr::LightMode light : {clr::LightMode::Headlight, clr::LightMode::Scene}) {
        clr::RenderSettings settings;
        settings.width = w;
        settings.height = h;
        settings.light = light;
        const bool scene_lights = light == clr::LightMode::Scene;
        std::vector<TriSetup> setup =
            check_setup_widths(scene, view, settings, scene_lights ? "scene lights" : "headlight");
        // The cases occur: the comparison is not between empty records.
        FlagCounts c = count_flags(setup);
        INFO("drawn " << c.drawn << ", culled " << c.culled << ", clipped " << c.clipped << ", non-finite "
                      << c.nonfinite << ", back faces " << c.backface << ", blend " << c.blend);
        CHECK(c.drawn > setup.size() / 10);
        CHECK(c.culled > setup.size() / 10);
        CHECK(c.clipped > setup.size() / 50);
        CHECK(c.nonfinite > setup.size() / 50);
        CHECK(c.backface > 0);
        CHECK((c.blend > 0) == scene_lights);
    }
}

TEST_CASE("setup widths: every scene and a large sphere, both light modes, bit-identical setup",
          "[setup-width][scenes]") {
    const bool simulator = running_on_simulator();
    const int w = simulator ? 45 : 157, h = simulator ? 33 : 93;
    std::vector<std::string> files = scene_files();
    REQUIRE(files.size() >= 4);
    for (const std::string& file : files) {
        clr::Scene scene = clr::load_gltf(file);
        for (clr::LightMode light : {clr::LightMode::Headlight, clr::LightMode::Scene}) {
            clr::RenderSettings settings;
            settings.width = w;
            settings.height = h;
            settings.light = light;
            clr::View view = clr::make_view(scene, clr::kAutoCamera, w, h);
            check_setup_widths(scene, view, settings, file);
        }
    }
    const std::string sphere = simulator ? "sphere:300" : "sphere:60000";
    clr::Scene scene = clr::make_synthetic_scene(sphere, w, h);
    clr::RenderSettings settings;
    settings.width = w;
    settings.height = h;
    std::vector<TriSetup> setup =
        check_setup_widths(scene, clr::make_view(scene, clr::kAutoCamera, w, h), settings, sphere);
    // Both outcomes in bulk: the back half is culled, and at this size many front triangles snap
    // to zero area, so a tenth of them drawn is already thousands of triangles.
    FlagCounts c = count_flags(setup);
    CHECK(c.drawn > setup.size() / 10);
    CHECK(c.culled > setup.size() / 4);
}

TEST_CASE("setup widths: auto takes SIMD groups on CPU devices and one per work-item elsewhere",
          "[setup-width]") {
    const clr::DeviceInfo device = test_device();
    const int lanes = clr::setup_lanes_for(0, device);
    if (device.type & CL_DEVICE_TYPE_CPU)
        CHECK((lanes == 8 || lanes == 16));
    else
        CHECK(lanes == 1);
    for (int forced : kSetupWidths) CHECK(clr::setup_lanes_for(forced, device) == forced);
    clr::RenderSettings bad;
    bad.setup_width = 4;
    clr::Renderer renderer(device);
    CHECK_THROWS_WITH(renderer.load(clr::make_synthetic_scene("sphere:64", 32, 32), bad),
                      Catch::Contains("setup width 4"));
}

// setup_triangle_groups writes no record for a triangle it culls, so after a frame in which a
// triangle was drawn its slot still holds that frame's record when a later frame culls it. A
// second frame whose camera has turned away from most of the sphere (its triangles drawn in the
// first frame now outside the view) must give, on every coverage path, the visibility and coverage
// counts of a renderer that saw only that frame, and read back the records width 1 writes.
namespace {

// The stale-record tests' image size and sphere (smaller on the Oclgrind simulator).
struct StaleRecordCase {
    int w, h;
    clr::Scene scene;
};
StaleRecordCase stale_record_case(int triangles) {
    const bool simulator = running_on_simulator();
    const int w = simulator ? 48 : 160, h = simulator ? 40 : 96;
    return {w, h, clr::make_synthetic_scene("sphere:" + std::to_string(simulator ? 400 : triangles), w, h)};
}

// A renderer that has rendered `first` and then `second`.
std::unique_ptr<clr::Renderer> rendered_twice(const clr::Scene& scene, const clr::RenderSettings& settings,
                                              const clr::View& first, const clr::View& second) {
    auto renderer = std::make_unique<clr::Renderer>(test_device());
    renderer->load(scene, settings);
    renderer->render(first);
    renderer->render(second);
    return renderer;
}

}  // namespace

TEST_CASE("setup widths: culled triangles' stale records are never read, and read back complete",
          "[setup-width][coverage][pipeline]") {
    auto [w, h, scene] = stale_record_case(20000);
    const clr::View first = clr::make_view(scene, clr::kAutoCamera, w, h);
    // The camera moved sideways in its own plane until the sphere's centre lies beyond the edge
    // of the view (a view-space x of 1.3 half-widths at its depth): a slice of it stays inside.
    glm::vec3 lo, hi;
    REQUIRE(scene.bounds(lo, hi));
    const float depth = glm::dot(0.5f * (lo + hi) - first.eye, first.forward);
    clr::View second = first;
    second.view =
        glm::translate(glm::mat4(1.0f), glm::vec3(1.3f * depth / first.proj[0][0], 0.0f, 0.0f)) * first.view;
    second.eye = glm::vec3(glm::inverse(second.view) * glm::vec4(0.0f, 0.0f, 0.0f, 1.0f));
    std::vector<clr::CoverageChoice> paths = {clr::CoverageChoice::Binned, clr::CoverageChoice::Atomic32};
    if (test_device().int64_atomics) paths.push_back(clr::CoverageChoice::Atomic);
    for (clr::CoverageChoice path : paths) {
        clr::RenderSettings settings;
        settings.width = w;
        settings.height = h;
        settings.light = clr::LightMode::Headlight;
        settings.coverage = path;
        settings.setup_width = 1;
        clr::Renderer fresh(test_device());
        fresh.load(scene, settings);
        fresh.render(second);
        const std::vector<TriSetup> want_setup = fresh.read_tri_setup();
        const std::vector<uint64_t> want_keys = fresh.read_visibility();
        const std::vector<uint32_t> want_counts = fresh.read_coverage_counts();
        // The case occurs: some triangles drawn in the second view, fewer than in the first.
        clr::Renderer whole(test_device());
        whole.load(scene, settings);
        whole.render(first);
        const FlagCounts in_first = count_flags(whole.read_tri_setup()), in_second = count_flags(want_setup);
        INFO("coverage path " << int(path) << ", drawn in the first view " << in_first.drawn
                              << ", in the second " << in_second.drawn);
        REQUIRE(in_second.drawn > 0);
        REQUIRE(in_second.drawn * 2 < in_first.drawn);
        for (int width : kSetupWidths) {
            if (width == 1) continue;
            INFO("setup width " << width);
            settings.setup_width = width;
            std::unique_ptr<clr::Renderer> renderer = rendered_twice(scene, settings, first, second);
            clr::Renderer& twice = *renderer;
            REQUIRE(twice.pipeline().setup_lanes == width);
            CHECK(twice.read_visibility() == want_keys);
            const std::vector<TriSetup> setup = twice.read_tri_setup();
            INFO("first difference: " << first_difference(want_setup, setup));
            CHECK(same_bytes(setup, want_setup));
            CHECK(twice.read_coverage_counts() == want_counts);
        }
    }
}

TEST_CASE("setup widths: a blended draw's culled triangles read by blending are complete records",
          "[setup-width][pipeline]") {
    // blend_pixels reads the record of every triangle of a blended draw. A frame whose view culls
    // triangles that the frame before drew must not blend those triangles' stale records.
    auto [w, h, scene] = stale_record_case(4000);
    REQUIRE(!scene.materials.empty());
    for (clr::Material& m : scene.materials) {
        m.alpha_mode = clr::AlphaMode::Blend;
        m.base_color.a = 0.5f;
    }
    const clr::View first = clr::make_view(scene, clr::kAutoCamera, w, h);
    // The same distance from the other side: the first view's front half is culled in the second.
    glm::vec3 lo, hi;
    REQUIRE(scene.bounds(lo, hi));
    const glm::vec3 centre = 0.5f * (lo + hi);
    const clr::View second = clr::make_look_at_view(2.0f * centre - first.eye, centre,
                                                    glm::vec3(0.0f, 1.0f, 0.0f), 0.8f, w, h, 0.01f, 100.0f);
    clr::RenderSettings settings;
    settings.width = w;
    settings.height = h;
    settings.light = clr::LightMode::Scene;  // blending follows the scene's materials
    settings.setup_width = 1;
    clr::Renderer fresh(test_device());
    fresh.load(scene, settings);
    fresh.render(second);
    const std::vector<uint8_t> want = fresh.read_rgba8();
    // The case occurs: the blended sphere shows (pixels other than the background).
    size_t shown = 0;
    for (size_t i = 0; i + 3 < want.size(); i += 4) shown += want[i] != 26 || want[i + 1] != 26;
    CHECK(shown > want.size() / 40);
    for (int width : kSetupWidths) {
        INFO("setup width " << width);
        settings.setup_width = width;
        CHECK(rendered_twice(scene, settings, first, second)->read_rgba8() == want);
    }
}

TEST_CASE("setup widths: the vertex transform's groups with tangents, skins, Gouraud and flat shading",
          "[setup-width][hard][pipeline]") {
    const bool simulator = running_on_simulator();
    const int w = simulator ? 61 : 203, h = simulator ? 43 : 117;
    std::mt19937 rng(4242);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
    // A normal-mapped material (so the transform writes tangents) on meshes with random normals,
    // tangents and handedness, one of them mirrored; mesh sizes put group boundaries inside draws.
    clr::Scene scene;
    scene.source = "vertex transform width test scene";
    clr::Texture bumps;
    bumps.name = "bumps";
    bumps.width = bumps.height = 2;
    bumps.rgba = {128, 128, 255, 255, 160, 100, 230, 255, 90, 140, 240, 255, 128, 200, 220, 255};
    scene.textures.push_back(bumps);
    clr::Material mapped;
    mapped.normal_texture = 0;
    mapped.double_sided = true;
    scene.materials = {mapped};
    for (size_t size : {simulator ? 200u : 2000u, 13u, 3u, simulator ? 40u : 400u}) {
        clr::Mesh mesh = hard_mesh(rng, size);
        mesh.material = 0;
        for (glm::vec3& n : mesh.normals) n = glm::vec3(unit(rng), unit(rng), unit(rng));
        for (size_t v = 0; v < mesh.positions.size(); ++v) {
            mesh.tangents.push_back(glm::vec4(unit(rng), unit(rng), unit(rng), rng() & 1 ? 1.0f : -1.0f));
            mesh.normal_texcoords.push_back(glm::vec2(unit(rng), unit(rng)));
        }
        scene.meshes.push_back(mesh);
    }
    for (int m = 0; m < int(scene.meshes.size()); ++m)
        scene.draws.push_back(
            clr::Draw{m, glm::rotate(glm::mat4(1.0f), 0.3f * float(m + 1), glm::vec3(0.2f, 1.0f, 0.1f))});
    scene.draws.push_back(clr::Draw{0, glm::scale(glm::mat4(1.0f), glm::vec3(-1.0f, 1.0f, 1.0f))});
    clr::View view = clr::make_look_at_view(glm::vec3(0.0f), glm::vec3(0.0f, 0.0f, -1.0f),
                                            glm::vec3(0.0f, 1.0f, 0.0f), 1.2f, w, h, 0.05f, 100.0f);
    clr::RenderSettings settings;
    settings.width = w;
    settings.height = h;
    settings.light = clr::LightMode::Scene;  // the headlight ignores normal maps
    for (clr::ShadingMode shading :
         {clr::ShadingMode::Phong, clr::ShadingMode::Gouraud, clr::ShadingMode::Flat}) {
        settings.shading = shading;
        SetupResult scalar = set_up_at_width(scene, view, settings, 1);
        if (shading == clr::ShadingMode::Phong) {
            // Tangents are written, and transformed: not the mesh's own values in every lane.
            REQUIRE(scalar.tangents.size() == 4 * scalar.window.size());
            CHECK(scalar.tangents[4] != scene.meshes[0].tangents[1].x);
        }
        check_setup_widths(scene, view, settings,
                           "normal-mapped meshes, shading " + std::to_string(int(shading)));
    }
    // Skinned draws take the scalar transform inside the groups.
    const std::string skinned = simulator ? "skinned:200" : "skinned:5000";
    clr::Scene skin = clr::make_synthetic_scene(skinned, w, h);
    settings.shading = clr::ShadingMode::Phong;
    check_setup_widths(skin, clr::make_view(skin, clr::kAutoCamera, w, h), settings, skinned);
}
