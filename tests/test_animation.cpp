// test_animation.cpp: animation sampling against hand-derived values, InterpolationTest posed at
// chosen times against key data read from its file here (not through the loader), instancing,
// posed rendering through `render --time` and batch animation jobs, and their errors.
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "batch/batch_job.h"
#include "common/error.h"
#include "scene/animation.h"
#include "scene/camera.h"
#include "scene/gltf_loader.h"
#include "test_support.h"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using clr::AnimationSampler;
using test_support::TempDir;

namespace {

AnimationSampler sampler(AnimationSampler::Interpolation interpolation, std::vector<float> times,
                         std::vector<float> values, int components) {
    AnimationSampler s;
    s.interpolation = interpolation;
    s.times = std::move(times);
    s.values = std::move(values);
    s.components = components;
    return s;
}

std::vector<float> sample(const AnimationSampler& s, float t, bool rotation = false) {
    std::vector<float> out(size_t(s.components), -999.0f);
    clr::sample_animation(s, t, rotation, out.data());
    return out;
}

// ---- the file's own key data, read with a JSON parser and the raw buffer ----------------------

struct FileKeys {
    std::string interpolation, path;
    int node = 0;
    std::vector<double> times;
    std::vector<std::vector<double>> values;  // per element (CUBICSPLINE: 3 per key)
};

// The first channel of every animation, read straight from the .gltf and its single .bin.
std::vector<FileKeys> read_file_keys(const std::string& gltf_path) {
    std::ifstream in(gltf_path);
    const nlohmann::json g = nlohmann::json::parse(in);
    const fs::path bin = fs::path(gltf_path).parent_path() / g["buffers"][0]["uri"].get<std::string>();
    const std::string data = test_support::read_file(bin);
    auto floats = [&](int accessor, int components) {
        const auto& a = g["accessors"][size_t(accessor)];
        const auto& view = g["bufferViews"][a["bufferView"].get<size_t>()];
        REQUIRE(a["componentType"].get<int>() == 5126);  // FLOAT: the file's keys are floats
        const size_t offset = view.value("byteOffset", size_t(0)) + a.value("byteOffset", size_t(0));
        const size_t stride = view.value("byteStride", size_t(components * 4));
        std::vector<std::vector<double>> out;
        for (size_t i = 0; i < a["count"].get<size_t>(); ++i) {
            std::vector<double> element;
            for (int c = 0; c < components; ++c) {
                float f;
                std::memcpy(&f, data.data() + offset + i * stride + size_t(c) * 4, 4);
                element.push_back(f);
            }
            out.push_back(element);
        }
        return out;
    };
    std::vector<FileKeys> result;
    for (const auto& animation : g["animations"]) {
        const auto& channel = animation["channels"][0];
        const auto& s = animation["samplers"][channel["sampler"].get<size_t>()];
        FileKeys k;
        k.interpolation = s.value("interpolation", std::string("LINEAR"));
        k.path = channel["target"]["path"].get<std::string>();
        k.node = channel["target"]["node"].get<int>();
        for (const auto& t : floats(s["input"].get<int>(), 1)) k.times.push_back(t[0]);
        k.values = floats(s["output"].get<int>(), k.path == "rotation" ? 4 : 3);
        result.push_back(k);
    }
    return result;
}

using dquat = glm::dquat;  // w, x, y, z

dquat quat_of(const std::vector<double>& xyzw) {
    return dquat(xyzw[3], xyzw[0], xyzw[1], xyzw[2]);
}

// Rotation from a to b by u as a * (a^-1 b)^u through the relative rotation's axis and angle (a
// different formula from the sin-weighted sum the evaluator uses).
dquat slerp_by_axis_angle(dquat a, dquat b, double u) {
    if (glm::dot(a, b) < 0.0) b = -b;
    const dquat relative = glm::conjugate(a) * b;
    const double half_angle = std::acos(std::clamp(relative.w, -1.0, 1.0));
    const double s = std::sin(half_angle);
    if (s < 1e-12) return glm::normalize(a);
    const glm::dvec3 axis = glm::dvec3(relative.x, relative.y, relative.z) / s;
    const double h = half_angle * u;
    return glm::normalize(a * dquat(std::cos(h), axis * std::sin(h)));
}

// The expected value at t from the keys: STEP holds; LINEAR lerps (slerp for rotations);
// CUBICSPLINE as a cubic Bezier curve with control points v0 + d b0 / 3 and v1 - d a1 / 3,
// evaluated by de Casteljau (the Hermite form of the glTF spec, written differently).
std::vector<double> expected_value(const FileKeys& k, double t) {
    const bool cubic = k.interpolation == "CUBICSPLINE";
    auto value = [&](size_t key) { return k.values[cubic ? 3 * key + 1 : key]; };
    const size_t n = k.times.size();
    std::vector<double> out;
    if (t <= k.times[0]) {
        out = value(0);
    } else if (t >= k.times[n - 1]) {
        out = value(n - 1);
    } else {
        size_t key = 0;
        while (!(t >= k.times[key] && t < k.times[key + 1])) ++key;
        const double d = k.times[key + 1] - k.times[key], u = (t - k.times[key]) / d;
        const std::vector<double> v0 = value(key), v1 = value(key + 1);
        if (k.interpolation == "STEP") {
            out = v0;
        } else if (!cubic && k.path == "rotation") {
            const dquat q = slerp_by_axis_angle(quat_of(v0), quat_of(v1), u);
            out = {q.x, q.y, q.z, q.w};
        } else if (!cubic) {
            for (size_t c = 0; c < v0.size(); ++c) out.push_back(v0[c] + (v1[c] - v0[c]) * u);
        } else {
            const std::vector<double> b0 = k.values[3 * key + 2], a1 = k.values[3 * (key + 1)];
            for (size_t c = 0; c < v0.size(); ++c) {
                const double p[4] = {v0[c], v0[c] + d * b0[c] / 3.0, v1[c] - d * a1[c] / 3.0, v1[c]};
                const double q0 = p[0] + (p[1] - p[0]) * u, q1 = p[1] + (p[2] - p[1]) * u,
                             q2 = p[2] + (p[3] - p[2]) * u;
                const double r0 = q0 + (q1 - q0) * u, r1 = q1 + (q2 - q1) * u;
                out.push_back(r0 + (r1 - r0) * u);
            }
        }
    }
    if (k.path == "rotation") {
        const dquat q = glm::normalize(quat_of(out));
        out = {q.x, q.y, q.z, q.w};
    }
    return out;
}

const clr::Draw& draw_of_node(const clr::Scene& scene, int node) {
    for (const clr::Draw& d : scene.draws)
        if (d.node == node) return d;
    FAIL("no draw of node " << node);
    return scene.draws.front();
}

// Linear RGBA8 of an 8-bit image file, rows top first.
std::vector<uint8_t> read_rgba8(const std::string& path, int* width, int* height) {
    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    const OIIO::ImageSpec& spec = in->spec();
    *width = spec.width;
    *height = spec.height;
    std::vector<uint8_t> pixels(size_t(spec.width) * size_t(spec.height) * size_t(spec.nchannels));
    REQUIRE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, pixels.data()));
    std::vector<uint8_t> rgba;
    for (size_t p = 0; p < size_t(spec.width) * size_t(spec.height); ++p)
        for (int c = 0; c < 4; ++c)
            rgba.push_back(c < spec.nchannels ? pixels[p * size_t(spec.nchannels) + size_t(c)] : 255);
    return rgba;
}

size_t differing_pixels(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
    REQUIRE(a.size() == b.size());
    size_t count = 0;
    for (size_t p = 0; p + 3 < a.size(); p += 4)
        if (std::memcmp(&a[p], &b[p], 4) != 0) ++count;
    return count;
}

std::string quoted(const std::string& s) {
    return "'" + s + "'";
}

}  // namespace

// ---- sampler evaluation, hand-derived ---------------------------------------------------------

TEST_CASE("STEP holds each key until the next one and clamps outside the keys", "[animation]") {
    const AnimationSampler s =
        sampler(AnimationSampler::Interpolation::Step, {1.0f, 2.0f, 4.0f}, {10, 0, 0, 20, 0, 0, 30, 0, 0}, 3);
    CHECK(sample(s, 0.0f)[0] == 10.0f);  // before the first key: the first value
    CHECK(sample(s, 1.0f)[0] == 10.0f);
    CHECK(sample(s, 1.999f)[0] == 10.0f);
    CHECK(sample(s, 2.0f)[0] == 20.0f);
    CHECK(sample(s, 3.5f)[0] == 20.0f);
    CHECK(sample(s, 4.0f)[0] == 30.0f);
    CHECK(sample(s, 100.0f)[0] == 30.0f);  // after the last key: the last value
}

TEST_CASE("LINEAR interpolates componentwise between the surrounding keys", "[animation]") {
    const AnimationSampler s =
        sampler(AnimationSampler::Interpolation::Linear, {0.0f, 2.0f}, {0, 10, -4, 4, 30, 4}, 3);
    // t = 0.5: a quarter of the way: 0 + 4/4, 10 + 20/4, -4 + 8/4.
    const std::vector<float> v = sample(s, 0.5f);
    CHECK(v[0] == Approx(1.0f));
    CHECK(v[1] == Approx(15.0f));
    CHECK(v[2] == Approx(-2.0f));
    CHECK(sample(s, -1.0f)[1] == 10.0f);
    CHECK(sample(s, 3.0f)[1] == 30.0f);
}

TEST_CASE("LINEAR rotations take the shortest arc, normalised", "[animation]") {
    // Identity to 90 degrees about Z; the second key written with the opposite sign (the same
    // rotation), so a naive interpolation would go the long way round.
    const float s45 = std::sqrt(0.5f);
    const AnimationSampler s =
        sampler(AnimationSampler::Interpolation::Linear, {0.0f, 1.0f}, {0, 0, 0, 1, 0, 0, -s45, -s45}, 4);
    const std::vector<float> q = sample(s, 0.5f, true);
    // Half way: 45 degrees about Z: (0, 0, sin 22.5, cos 22.5) up to sign.
    const double sign = q[3] < 0 ? -1.0 : 1.0;
    CHECK(sign * q[2] == Approx(std::sin(M_PI / 8)).margin(1e-6));
    CHECK(sign * q[3] == Approx(std::cos(M_PI / 8)).margin(1e-6));
    CHECK(q[0] == Approx(0.0).margin(1e-7));
    // A third of the way: 30 degrees, not the lerp's 30.9 (spherical, not linear).
    const std::vector<float> third = sample(s, 1.0f / 3.0f, true);
    const double angle = 2.0 * std::atan2(std::abs(third[2]), std::abs(third[3]));
    CHECK(angle == Approx(M_PI / 6).margin(1e-6));
    // Normalised even when the keys are not.
    const AnimationSampler unnormalised =
        sampler(AnimationSampler::Interpolation::Step, {0.0f}, {0, 0, 0, 2}, 4);
    CHECK(sample(unnormalised, 0.0f, true)[3] == Approx(1.0f));
}

TEST_CASE("CUBICSPLINE is the glTF Hermite spline with tangents scaled by the key interval", "[animation]") {
    // Keys at t = 1 and 3 (interval 2): v0 = 0, out-tangent b0 = 1; v1 = 10, in-tangent a1 = -2.
    // Each key stores (in-tangent, value, out-tangent).
    const AnimationSampler s =
        sampler(AnimationSampler::Interpolation::CubicSpline, {1.0f, 3.0f}, {7, 0, 1, -2, 10, 5}, 1);
    // At u = 1/2 (t = 2): h00 = 1/2, h10 = 1/8, h01 = 1/2, h11 = -1/8:
    // 0/2 + 2 * 1 / 8 + 10/2 - 2 * (-2) / 8 = 0.25 + 5 + 0.5 = 5.75.
    CHECK(sample(s, 2.0f)[0] == Approx(5.75f));
    // At u = 1/4 (t = 1.5): h00 = 27/32, h10 = 9/64, h01 = 5/32, h11 = -3/64:
    // 2 * 9/64 + 10 * 5/32 + 2 * 2 * 3/64 = 0.28125 + 1.5625 + 0.1875 = 2.03125.
    CHECK(sample(s, 1.5f)[0] == Approx(2.03125f));
    // Clamped to the values, not the tangents.
    CHECK(sample(s, 0.0f)[0] == 0.0f);
    CHECK(sample(s, 9.0f)[0] == 10.0f);
}

TEST_CASE("posing applies channels, parent transforms, and leaves the rest pose as written", "[animation]") {
    clr::Scene scene = test_support::triangles_scene({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {0, 1, 2});
    scene.nodes.resize(2);
    scene.nodes[0].children = {1};
    scene.nodes[0].translation = glm::vec3(10, 0, 0);
    scene.nodes[1].parent = 0;
    scene.nodes[1].mesh = 0;
    scene.nodes[1].translation = glm::vec3(0, 1, 0);
    scene.roots = {0};
    scene.draws[0].node = 1;
    clr::Animation animation;
    animation.samplers.push_back(
        sampler(AnimationSampler::Interpolation::Linear, {0.0f, 1.0f}, {0, 0, 0, 0, 0, 4}, 3));
    animation.channels.push_back({1, clr::AnimationChannel::Path::Translation, 0});
    animation.end = 1.0f;
    scene.animations.push_back(animation);

    // A camera and a light on the animated node follow it.
    clr::Camera camera;
    camera.node = 1;
    scene.cameras.push_back(camera);
    scene.nodes[1].camera = 0;
    clr::Light light;
    light.node = 1;
    scene.lights.push_back(light);
    scene.nodes[1].light = 0;

    clr::pose_scene(scene, clr::kRestPose, 0.0f);
    CHECK(glm::vec3(scene.draws[0].world[3]) == glm::vec3(10, 1, 0));
    CHECK(glm::vec3(scene.cameras[0].world[3]) == glm::vec3(10, 1, 0));
    clr::pose_scene(scene, 0, 0.25f);  // the child's translation replaced by (0, 0, 1)
    CHECK(glm::vec3(scene.draws[0].world[3]) == glm::vec3(10, 0, 1));
    CHECK(glm::vec3(scene.cameras[0].world[3]) == glm::vec3(10, 0, 1));
    CHECK(scene.lights[0].position == glm::vec3(10, 0, 1));
    CHECK(scene.lights[0].direction == glm::vec3(0, 0, -1));
    clr::pose_scene(scene, 0, 7.0f);  // clamped to the last key
    CHECK(glm::vec3(scene.draws[0].world[3]) == glm::vec3(10, 0, 4));
    clr::pose_scene(scene, clr::kRestPose, 0.0f);
    CHECK(glm::vec3(scene.draws[0].world[3]) == glm::vec3(10, 1, 0));
    CHECK_THROWS_WITH(clr::pose_scene(scene, 3, 0.0f), Contains("animation 3 does not exist"));
}

TEST_CASE("posing fills joint matrices and morph weights", "[animation]") {
    clr::Scene scene = test_support::triangles_scene({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {0, 1, 2});
    scene.meshes[0].morph_targets.resize(2);
    scene.meshes[0].default_weights = {0.25f, 0.5f};
    // Node 0 (the skinned mesh, moved away: its own transform must not matter), joint nodes 1 and
    // its child 2.
    scene.nodes.resize(3);
    scene.nodes[0].mesh = 0;
    scene.nodes[0].skin = 0;
    scene.nodes[0].translation = glm::vec3(100, 0, 0);
    scene.nodes[1].translation = glm::vec3(0, 2, 0);
    scene.nodes[1].children = {2};
    scene.nodes[2].parent = 1;
    scene.nodes[2].scale = glm::vec3(3, 3, 3);
    scene.roots = {0, 1};
    scene.draws[0].node = 0;
    clr::Skin skin;
    skin.joints = {1, 2};
    // Inverse bind matrices: translate by (0, -2, 0) and scale by 1/2.
    skin.inverse_bind = {glm::mat4(1.0f), glm::mat4(1.0f)};
    skin.inverse_bind[0][3] = glm::vec4(0, -2, 0, 1);
    skin.inverse_bind[1][0][0] = skin.inverse_bind[1][1][1] = skin.inverse_bind[1][2][2] = 0.5f;
    scene.skins.push_back(skin);
    clr::Animation animation;  // weights of node 0 from (1, 0) to (0, 1)
    animation.samplers.push_back(
        sampler(AnimationSampler::Interpolation::Linear, {0.0f, 1.0f}, {1, 0, 0, 1}, 2));
    animation.channels.push_back({0, clr::AnimationChannel::Path::Weights, 0});
    scene.animations.push_back(animation);

    clr::pose_scene(scene, clr::kRestPose, 0.0f);
    const clr::Draw& draw = scene.draws[0];
    REQUIRE(draw.joint_matrices.size() == 2);
    // Joint 0: world translate(0, 2, 0) x translate(0, -2, 0) = identity.
    CHECK(draw.joint_matrices[0] == glm::mat4(1.0f));
    // Joint 1: world translate(0, 2, 0) scale 3, times scale 1/2: scale 1.5 at (0, 2, 0).
    CHECK(draw.joint_matrices[1][0][0] == 1.5f);
    CHECK(glm::vec3(draw.joint_matrices[1][3]) == glm::vec3(0, 2, 0));
    CHECK(draw.morph_weights == std::vector<float>{0.25f, 0.5f});  // the mesh's defaults
    scene.nodes[0].weights = {0.75f, 0.0f};
    clr::pose_scene(scene, clr::kRestPose, 0.0f);
    CHECK(scene.draws[0].morph_weights == std::vector<float>{0.75f, 0.0f});  // the node's
    clr::pose_scene(scene, 0, 0.25f);
    REQUIRE(scene.draws[0].morph_weights.size() == 2);
    CHECK(scene.draws[0].morph_weights[0] == Approx(0.75f));  // animated
    CHECK(scene.draws[0].morph_weights[1] == Approx(0.25f));
}

// ---- the shared scenes ------------------------------------------------------------------------

TEST_CASE("InterpolationTest: each cube is where the file's keys put it at chosen times",
          "[animation][shared]") {
    REQUIRE_SHARED_SCENES();
    const std::string path = test_support::shared_scene_path("InterpolationTest/InterpolationTest.gltf");
    REQUIRE(fs::exists(path));
    clr::Scene scene = clr::load_gltf(path);
    const std::vector<FileKeys> keys = read_file_keys(path);
    REQUIRE(keys.size() == 9);
    REQUIRE(scene.animations.size() == 9);
    std::ifstream in(path);
    const nlohmann::json g = nlohmann::json::parse(in);
    // Key times, midpoints between keys, and times outside the range.
    for (const double t : {-0.5, 0.0, 0.3, 0.5, 0.77, 1.0, 1.25, 1.6, 3.0}) {
        for (size_t a = 0; a < keys.size(); ++a) {
            const FileKeys& k = keys[a];
            clr::pose_scene(scene, int(a), float(t));
            const std::vector<double> v = expected_value(k, t);
            // The node's other parts as the file writes them; these nodes are scene roots.
            const auto& node = g["nodes"][size_t(k.node)];
            glm::dvec3 translation(0.0), scale(1.0);
            dquat rotation(1.0, 0.0, 0.0, 0.0);
            if (node.contains("translation"))
                translation = {node["translation"][0], node["translation"][1], node["translation"][2]};
            if (node.contains("rotation"))
                rotation = glm::normalize(dquat(node["rotation"][3], node["rotation"][0], node["rotation"][1],
                                                node["rotation"][2]));
            if (node.contains("scale")) scale = {node["scale"][0], node["scale"][1], node["scale"][2]};
            if (k.path == "translation") translation = {v[0], v[1], v[2]};
            if (k.path == "scale") scale = {v[0], v[1], v[2]};
            if (k.path == "rotation") rotation = quat_of(v);
            const glm::dmat3 linear =
                glm::mat3_cast(rotation) *
                glm::dmat3(glm::dvec3(scale.x, 0, 0), glm::dvec3(0, scale.y, 0), glm::dvec3(0, 0, scale.z));
            const glm::mat4& world = draw_of_node(scene, k.node).world;
            INFO(g["animations"][a]["name"].get<std::string>() << " at t = " << t);
            for (int c = 0; c < 3; ++c) {
                CHECK(world[3][c] == Approx(translation[c]).margin(1e-5));
                for (int r = 0; r < 3; ++r) CHECK(world[c][r] == Approx(linear[c][r]).margin(1e-5));
            }
        }
    }
}

TEST_CASE("InterpolationTest renders each translated cube where its keys put it", "[animation][shared]") {
    REQUIRE_SHARED_SCENES();
    const std::string path = test_support::shared_scene_path("InterpolationTest/InterpolationTest.gltf");
    clr::Scene scene = clr::load_gltf(path);
    const std::vector<FileKeys> keys = read_file_keys(path);
    const int w = 320, h = 240;
    for (size_t a = 0; a < keys.size(); ++a) {
        if (keys[a].path != "translation") continue;
        for (const double t : {0.2, 0.9, 1.5}) {
            clr::pose_scene(scene, int(a), float(t));
            const clr::View view = clr::make_view(scene, clr::kAutoCamera, w, h);
            const test_support::Rendered r = test_support::render(scene, view, w, h);
            // The cube's centre (the key's translation) lands on one of that node's triangles.
            const std::vector<double> v = expected_value(keys[a], t);
            const glm::dvec3 centre_window =
                test_support::window_of(view, w, h, glm::dvec3(v[0], v[1], v[2]));
            const int px = int(centre_window.x), py = int(centre_window.y);
            REQUIRE(px >= 0);
            REQUIRE(px < w);
            REQUIRE(py >= 0);
            REQUIRE(py < h);
            const uint32_t triangle = test_support::triangle_of(test_support::visibility_at(r, w, px, py));
            uint32_t first = 0;
            int node = -1;
            for (const clr::Draw& d : scene.draws) {
                const uint32_t count = uint32_t(scene.meshes[size_t(d.mesh)].indices.size() / 3);
                if (triangle >= first && triangle < first + count) node = d.node;
                first += count;
            }
            INFO("animation " << a << " at t = " << t << ", pixel " << px << ", " << py);
            CHECK(node == keys[a].node);
        }
    }
}

TEST_CASE("SimpleInstancing draws one mesh per instance: 1,500 triangles", "[animation][shared]") {
    REQUIRE_SHARED_SCENES();
    const std::string path = test_support::shared_scene_path("SimpleInstancing/SimpleInstancing.gltf");
    const clr::Scene scene = clr::load_gltf(path);
    CHECK(scene.triangle_count() == 1500);
    for (const std::string& warning : scene.warnings)
        CHECK_THAT(warning, !Contains("EXT_mesh_gpu_instancing"));

    // Instance i at node world * its TRANSLATION, read from the file here.
    std::ifstream in(path);
    const nlohmann::json g = nlohmann::json::parse(in);
    int instanced_node = -1;
    for (size_t n = 0; n < g["nodes"].size(); ++n)
        if (g["nodes"][n].contains("extensions")) instanced_node = int(n);
    REQUIRE(instanced_node >= 0);
    const auto& attributes =
        g["nodes"][size_t(instanced_node)]["extensions"]["EXT_mesh_gpu_instancing"]["attributes"];
    REQUIRE(attributes.contains("TRANSLATION"));
    const auto& accessor = g["accessors"][attributes["TRANSLATION"].get<size_t>()];
    const auto& view = g["bufferViews"][accessor["bufferView"].get<size_t>()];
    const std::string data = test_support::read_file(
        fs::path(path).parent_path() / g["buffers"][view["buffer"].get<size_t>()]["uri"].get<std::string>());
    const size_t offset = view.value("byteOffset", size_t(0)) + accessor.value("byteOffset", size_t(0));
    const size_t stride = view.value("byteStride", size_t(12));
    const size_t count = accessor["count"].get<size_t>();
    CHECK(count == 125);
    std::vector<const clr::Draw*> draws;
    for (const clr::Draw& d : scene.draws)
        if (d.node == instanced_node) draws.push_back(&d);
    REQUIRE(draws.size() == count);  // one primitive per instance
    for (size_t i = 0; i < count; i += 17) {
        float t[3];
        std::memcpy(t, data.data() + offset + i * stride, 12);
        // The node has no transform of its own in this file, so world = instance TRS.
        INFO("instance " << i);
        CHECK(draws[i]->world[3][0] == Approx(t[0]).margin(1e-5));
        CHECK(draws[i]->world[3][1] == Approx(t[1]).margin(1e-5));
        CHECK(draws[i]->world[3][2] == Approx(t[2]).margin(1e-5));
    }

    // Rendered: many more pixels covered than one cube would (the 12-triangle render before).
    const int w = 160, h = 120;
    const clr::View v = clr::make_view(scene, clr::kAutoCamera, w, h);
    const test_support::Rendered r = test_support::render(scene, v, w, h);
    std::vector<char> seen_draw(scene.draws.size(), 0);
    for (uint64_t key : r.visibility) {
        const uint32_t triangle = test_support::triangle_of(key);
        if (triangle / 12 < seen_draw.size()) seen_draw[triangle / 12] = 1;
    }
    size_t visible_instances = 0;
    for (char s : seen_draw) visible_instances += size_t(s);
    CHECK(visible_instances >= 25);  // at least the front face of the 5 x 5 x 5 block
}

TEST_CASE("render --time poses the scene; a batch frame at that time is the same image",
          "[animation][shared]") {
    REQUIRE_SHARED_SCENES();
    TempDir dir;
    const std::string scene = test_support::shared_scene_path("BoxAnimated/BoxAnimated.gltf");
    REQUIRE(fs::exists(scene));
    const std::string size = " --width 96 --height 72";
    // Frames at 4 fps from 0.5 s: frame 2 is t = 1.000.
    test_support::write_file(
        dir / "job.json", "{\"renders\": [{\"scene\": " + nlohmann::json(scene).dump() +
                              ", \"width\": 96, \"height\": 72, \"output\": \"f_{frame:02}_{time}.png\","
                              " \"animation\": {\"index\": 0, \"fps\": 4, \"start\": 0.5, \"frames\": 3}}]}");
    const test_support::CliRun batch = test_support::run_cli(
        "batch " + quoted(dir.file("job.json")) + " --quiet --report " + quoted(dir.file("r.json")));
    INFO(batch.err);
    REQUIRE(batch.status == 0);
    REQUIRE(fs::exists(dir / "f_02_1.000.png"));
    REQUIRE(fs::exists(dir / "f_00_0.500.png"));
    const nlohmann::json report = nlohmann::json::parse(test_support::read_file(dir / "r.json"));
    REQUIRE(report["frames"].size() == 3);
    CHECK(report["frames"][1]["time"].get<double>() == Approx(0.75));

    const test_support::CliRun at_time = test_support::run_cli(
        "render " + quoted(scene) + " -o " + quoted(dir.file("t1.png")) + size + " --time 1");
    INFO(at_time.err);
    REQUIRE(at_time.status == 0);
    const test_support::CliRun rest =
        test_support::run_cli("render " + quoted(scene) + " -o " + quoted(dir.file("rest.png")) + size);
    REQUIRE(rest.status == 0);
    int w = 0, h = 0;
    const std::vector<uint8_t> frame = read_rgba8(dir.file("f_02_1.000.png"), &w, &h);
    const std::vector<uint8_t> rendered = read_rgba8(dir.file("t1.png"), &w, &h);
    const std::vector<uint8_t> at_rest = read_rgba8(dir.file("rest.png"), &w, &h);
    const std::vector<uint8_t> other_frame = read_rgba8(dir.file("f_00_0.500.png"), &w, &h);
    CHECK(differing_pixels(frame, rendered) == 0);
    // Controls: the pose changes the image (at rest, and half a second earlier).
    CHECK(differing_pixels(frame, at_rest) > 50);
    CHECK(differing_pixels(frame, other_frame) > 50);
}

TEST_CASE("animation options and jobs: one clear line per problem", "[animation][shared][errors]") {
    REQUIRE_SHARED_SCENES();
    TempDir dir;
    const std::string interpolation =
        test_support::shared_scene_path("InterpolationTest/InterpolationTest.gltf");
    const std::string box = std::string(CLRASTER_SOURCE_DIR) + "/scenes/Box/Box.gltf";
    const std::string out = " -o " + quoted(dir.file("x.png")) + " --width 32 --height 24";
    struct Case {
        std::string args, message;
    };
    const Case cases[] = {
        {"render " + quoted(interpolation) + out + " --animation Nope", "no such animation"},
        {"render " + quoted(interpolation) + out + " --animation 9", "no such animation"},
        {"render " + quoted(interpolation) + out + " --time 1",
         "has 9 animations; choose one with --animation"},
        {"render " + quoted(box) + out + " --time 1", "has no animations"},
        {"render " + quoted(interpolation) + out + " --animation 0 --time soon",
         "--time 'soon': expected a number"},
        {"render " + quoted(box) + out + " --camera lookat:0,0,5,0,0", "5 numbers"},
        {"render " + quoted(box) + out + " --camera lookat:0,0,5,0,0,5", "eye and target must be distinct"},
        {"render " + quoted(box) + out + " --camera lookat:0,0,5,0,0,0,0,0,1", "up must not be parallel"},
        {"render " + quoted(box) + out + " --fov 30", "--fov '30': only for a look-at camera"},
        {"render " + quoted(box) + out + " --camera lookat:0,0,5,0,0,0 --fov 200", "--fov '200'"},
        {"render " + quoted(box) + out + " --camera lookat:0,0,5,0,0,0 --near 2 --far 1", "far plane"},
    };
    for (const Case& c : cases) {
        const test_support::CliRun r = test_support::run_cli(c.args);
        INFO(c.args << "\n" << r.err);
        CHECK(r.status == 1);
        CHECK_THAT(r.err, Contains(c.message));
        CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
        CHECK_FALSE(fs::exists(dir / "x.png"));
    }
    const std::string job_cases[][2] = {
        {"{\"scene\": " + nlohmann::json(interpolation).dump() + ", \"animation\": {\"fps\": 24}}",
         "has 9 animations: choose one"},
        {"{\"scene\": " + nlohmann::json(interpolation).dump() +
             ", \"animation\": {\"name\": \"Nope\", \"fps\": 24}}",
         "no animation named 'Nope'"},
        {"{\"scene\": " + nlohmann::json(box).dump() + ", \"animation\": {\"fps\": 24}}",
         "has no animations"},
        {"{\"scene\": " + nlohmann::json(interpolation).dump() + ", \"animation\": {\"index\": 0}}",
         "missing \"fps\""},
        {"{\"scene\": " + nlohmann::json(interpolation).dump() +
             ", \"animation\": {\"index\": 0, \"fps\": 24, \"end\": 1, \"frames\": 3}}",
         "either \"end\" or \"frames\""},
        {"{\"scene\": " + nlohmann::json(box).dump() + "}", "'{time}' needs an \"animation\""},
    };
    for (const auto& c : job_cases) {
        test_support::write_file(
            dir / "bad.json",
            "{\"defaults\": {\"output\": \"o_{frame}_{time}.png\"}, \"renders\": [" + c[0] + "]}");
        const test_support::CliRun r = test_support::run_cli("batch " + quoted(dir.file("bad.json")));
        INFO(c[0] << "\n" << r.err);
        CHECK(r.status == 1);
        CHECK_THAT(r.err, Contains(c[1]));
    }
}

TEST_CASE("render --camera lookat: is batch's look-at camera", "[animation][cli]") {
    TempDir dir;
    const std::string box = std::string(CLRASTER_SOURCE_DIR) + "/scenes/Box/Box.gltf";
    test_support::write_file(
        dir / "job.json",
        "{\"renders\": [{\"scene\": " + nlohmann::json(box).dump() +
            ", \"width\": 64, \"height\": 48, \"output\": \"b.png\", \"camera\": {\"eye\": [2, "
            "1.5, 3], \"target\": [0, 0, 0], \"up\": [0, 1, 0], \"fov_degrees\": 35, \"near\": "
            "0.5, \"far\": 20}}]}");
    REQUIRE(test_support::run_cli("batch " + quoted(dir.file("job.json")) + " --quiet").status == 0);
    const test_support::CliRun r =
        test_support::run_cli("render " + quoted(box) + " -o " + quoted(dir.file("r.png")) +
                              " --width 64 --height 48 --camera lookat:2,1.5,3,0,0,0,0,1,0 "
                              "--fov 35 --near 0.5 --far 20");
    INFO(r.err);
    REQUIRE(r.status == 0);
    REQUIRE(test_support::run_cli("render " + quoted(box) + " -o " + quoted(dir.file("auto.png")) +
                                  " --width 64 --height 48")
                .status == 0);
    int w = 0, h = 0;
    const std::vector<uint8_t> batch = read_rgba8(dir.file("b.png"), &w, &h);
    CHECK(differing_pixels(batch, read_rgba8(dir.file("r.png"), &w, &h)) == 0);
    CHECK(differing_pixels(batch, read_rgba8(dir.file("auto.png"), &w, &h)) > 100);  // control
}

TEST_CASE("{time} has three decimals; info lists animations", "[animation][cli]") {
    CHECK(clr::batch::format_time(1.0) == "1.000");
    CHECK(clr::batch::format_time(0.0416666) == "0.042");
    CHECK(clr::batch::expand_output_pattern("a_{time}.png", "s", "c", 0, 0, "0.250") == "a_0.250.png");
    CHECK_THROWS_WITH(clr::batch::expand_output_pattern("a_{time}.png", "s", "c", 0, 0), Contains("{time}"));
    REQUIRE_SHARED_SCENES();
    const test_support::CliRun r = test_support::run_cli(
        "info " + quoted(test_support::shared_scene_path("InterpolationTest/InterpolationTest.gltf")));
    REQUIRE(r.status == 0);
    CHECK_THAT(r.out, Contains("animations  9"));
    // From the file: "Step Scale" keys from 0.041667 to 1.666667 s on node 'Cube'.
    CHECK_THAT(r.out, Contains("Step Scale 0.042 .. 1.667 s (1.625 s), 1 channel: Cube scale"));
}

namespace {

// A one-triangle glTF (node 0 draws it) with one animation on node 0 whose sampler reads
// `times` and `values` (floats of `type`), written with its .bin into `dir`.
std::string write_animated_triangle(const TempDir& dir, const std::vector<float>& times,
                                    const std::vector<float>& values, const std::string& type,
                                    const std::string& path, const std::string& interpolation,
                                    int target_node = 0) {
    std::vector<float> data = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    const size_t times_offset = data.size() * 4;
    data.insert(data.end(), times.begin(), times.end());
    const size_t values_offset = data.size() * 4;
    data.insert(data.end(), values.begin(), values.end());
    const size_t components = type == "VEC4" ? 4 : type == "VEC3" ? 3 : 1;
    std::string bytes(data.size() * 4, '\0');
    std::memcpy(&bytes[0], data.data(), bytes.size());
    test_support::write_file(dir / "a.bin", bytes);
    nlohmann::json g = {
        {"asset", {{"version", "2.0"}}},
        {"scenes", {{{"nodes", {0}}}}},
        {"nodes", {{{"mesh", 0}}}},
        {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}}}}}}},
        {"buffers", {{{"uri", "a.bin"}, {"byteLength", bytes.size()}}}},
        {"bufferViews",
         {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 36}},
          {{"buffer", 0}, {"byteOffset", times_offset}, {"byteLength", times.size() * 4}},
          {{"buffer", 0},
           {"byteOffset", values_offset},
           {"byteLength", std::max<size_t>(values.size() * 4, 4)}}}},
        {"accessors",
         {{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}},
          {{"bufferView", 1}, {"componentType", 5126}, {"count", times.size()}, {"type", "SCALAR"}},
          {{"bufferView", 2},
           {"componentType", 5126},
           {"count", values.size() / components},
           {"type", type}}}},
        {"animations",
         {{{"name", "move"},
           {"samplers", {{{"input", 1}, {"output", 2}, {"interpolation", interpolation}}}},
           {"channels", {{{"sampler", 0}, {"target", {{"node", target_node}, {"path", path}}}}}}}}}};
    const std::string file = dir.file("a.gltf");
    test_support::write_file(file, g.dump());
    return file;
}

}  // namespace

TEST_CASE("animation data is validated: one clear error per problem", "[animation][errors]") {
    TempDir dir;
    struct Case {
        std::vector<float> times, values;
        std::string type, path, interpolation, message;
        int node = 0;
    };
    const Case cases[] = {
        {{0, 1, 1},
         {0, 0, 0, 1, 1, 1, 2, 2, 2},
         "VEC3",
         "translation",
         "LINEAR",
         "sampler 0: input times are not strictly increasing (key 2: 1 after 1)"},
        {{0, NAN}, {0, 0, 0, 1, 1, 1}, "VEC3", "translation", "LINEAR", "input time 1 is not finite"},
        {{0, 1},
         {0, 0, 0, 1, 1, 1, 2, 2, 2},
         "VEC3",
         "translation",
         "LINEAR",
         "output has 3 elements where its 2 keys need 2"},
        {{0, 1},
         {0, 0, 0, 1, 1, 1},
         "VEC3",
         "translation",
         "CUBICSPLINE",
         "output has 2 elements where its 2 keys need 6 (CUBICSPLINE"},
        {{0, 1}, {0, 0, 0, 1, 1, 1}, "VEC3", "rotation", "LINEAR", "type VEC3 where VEC4 is expected"},
        {{0, 1}, {0, 0, 0, 1, 1, 1}, "VEC3", "translation", "LINEAR", "target node 5 does not exist", 5},
        {{0, 1}, {0, 1}, "SCALAR", "weights", "LINEAR", "whose mesh has no morph targets"},
        {{0, 1}, {0, 0, 0, 1, 1, 1}, "VEC3", "translation", "SMOOTH", "unknown interpolation 'SMOOTH'"},
    };
    for (const Case& c : cases) {
        const std::string file =
            write_animated_triangle(dir, c.times, c.values, c.type, c.path, c.interpolation, c.node);
        INFO(c.message);
        try {
            clr::load_gltf(file);
            FAIL("loaded");
        } catch (const clr::Error& e) {
            const std::string what = e.what();
            CHECK_THAT(what, Contains(file));
            CHECK_THAT(what, Contains("animation 'move'"));
            CHECK_THAT(what, Contains(c.message));
            CHECK(what.find('\n') == std::string::npos);
        }
    }
    // A valid one loads, and its key range is the animation's.
    const std::string good =
        write_animated_triangle(dir, {0.5f, 2.0f}, {0, 0, 0, 3, 0, 0}, "VEC3", "translation", "LINEAR");
    clr::Scene scene = clr::load_gltf(good);
    REQUIRE(scene.animations.size() == 1);
    CHECK(scene.animations[0].start == 0.5f);
    CHECK(scene.animations[0].end == 2.0f);
    clr::pose_scene(scene, 0, 1.25f);  // half way
    CHECK(scene.draws[0].world[3][0] == Approx(1.5f));
}
