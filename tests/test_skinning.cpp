// test_skinning.cpp: skins and morph targets. The vertex stage alone on given inputs against the
// oracle (bit for bit) and against values computed here in double precision; a control with
// wrong joint matrices that must differ; the loader's JOINTS/WEIGHTS/targets against the glTF
// files' own accessors; bad input; the posed bounds; the skinned synthetic scene; and the
// skinned and morphed Khronos scenes against the oracle.
#include <tiny_gltf.h>

#include <catch2/catch.hpp>
#include <cstring>
#include <glm/gtc/matrix_transform.hpp>
#include <random>

#include "common/error.h"
#include "oracle/reference_vertex_transform.h"
#include "pipeline/scene_packing.h"
#include "pipeline/specialization.h"
#include "scene/animation.h"
#include "scene/gltf_loader.h"
#include "scene/posed_geometry.h"
#include "scene/synthetic_scenes.h"
#include "test_support.h"

using namespace test_support;

namespace {

// The whole-scene colour bound of test_hard_cases.cpp (linear, relative to max(1, |c|)).
constexpr double kSceneColorTolerance = 1.5e-2;

bool same_bits(float a, float b) {
    uint32_t x, y;
    std::memcpy(&x, &a, 4);
    std::memcpy(&y, &b, 4);
    return x == y;
}

size_t differing_bits(const std::vector<float>& a, const std::vector<float>& b) {
    size_t n = a.size() == b.size() ? 0 : std::max(a.size(), b.size());
    for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) n += !same_bits(a[i], b[i]);
    return n;
}

// Random vertex-stage inputs: draws of every kind the stage distinguishes.
struct StageInputs {
    std::vector<float> positions, normals;
    std::vector<DrawRecord> draws;
    clr::ReferenceDeformation deformation;
    uint32_t vertices = 0;
};

glm::mat4 random_affine(std::mt19937& rng, float scale_z = 1.0f) {
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
    return glm::translate(glm::mat4(1.0f), glm::vec3(unit(rng), unit(rng), unit(rng)) * 3.0f) *
           glm::rotate(glm::mat4(1.0f), 3.0f * unit(rng),
                       glm::normalize(glm::vec3(unit(rng), unit(rng), 1.0f))) *
           glm::scale(glm::mat4(1.0f), glm::vec3(1.0f + 0.5f * unit(rng), 0.7f, scale_z));
}

// kinds: 0 plain, 1 skinned x4, 2 skinned x8 (zero weights, a singular and a mirroring joint),
// 3 morphed (a zero weight), 4 morphed and skinned, 5 skinned with flat normals.
StageInputs random_stage_inputs(uint32_t per_draw) {
    std::mt19937 rng(7151);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f), positive(0.0f, 1.0f);
    StageInputs in;
    constexpr uint32_t kJoints = 6, kTargets = 3;
    for (uint32_t kind = 0; kind < 6; ++kind) {
        DrawRecord r{};
        glm::mat4 world = random_affine(rng);
        std::memcpy(r.world, &world[0][0], sizeof r.world);
        glm::mat3 nm = glm::transpose(glm::inverse(glm::mat3(world)));
        for (int c = 0; c < 3; ++c)
            for (int k = 0; k < 3; ++k) r.normal_matrix[4 * c + k] = nm[c][k];
        r.src_vertex_offset = r.dst_vertex_offset = in.vertices;
        r.vertex_count = per_draw;
        for (uint32_t v = 0; v < per_draw; ++v)
            for (int c = 0; c < 3; ++c) {
                in.positions.push_back(unit(rng) * 2.0f);
                in.normals.push_back(unit(rng));
            }
        if (kind == 1 || kind == 2 || kind == 4 || kind == 5) {
            r.skin_influences = kind == 2 ? 8 : 4;
            r.skin_offset = uint32_t(in.deformation.skin_joints.size());
            r.joint_offset = uint32_t(in.deformation.joint_matrices.size() / 16);
            for (uint32_t j = 0; j < kJoints; ++j) {
                glm::mat4 joint = random_affine(rng, kind == 2 && j == 1 ? -1.0f : 1.0f);
                if (kind == 2 && j == 2) joint = glm::scale(joint, glm::vec3(1.0f, 0.0f, 1.0f));  // singular
                in.deformation.joint_matrices.insert(in.deformation.joint_matrices.end(), &joint[0][0],
                                                     &joint[0][0] + 16);
            }
            for (uint32_t v = 0; v < per_draw; ++v) {
                float sum = 0.0f;
                std::vector<float> w(r.skin_influences);
                for (float& x : w) sum += x = (kind == 2 && v % 3 == 0) ? 0.0f : positive(rng);
                if (sum == 0.0f) w[0] = sum = 1.0f;
                for (uint32_t k = 0; k < r.skin_influences; ++k) {
                    in.deformation.skin_joints.push_back(uint32_t(rng() % kJoints));
                    in.deformation.skin_weights.push_back(w[k] / sum);
                }
            }
        }
        if (kind == 3 || kind == 4) {
            r.morph_targets = kTargets;
            r.morph_offset = uint32_t(in.deformation.morph_deltas.size() / 6);
            r.morph_weight_offset = uint32_t(in.deformation.morph_weights.size());
            for (uint32_t t = 0; t < kTargets; ++t) {
                in.deformation.morph_weights.push_back(t == 1 ? 0.0f : unit(rng));
                for (uint32_t v = 0; v < 6 * per_draw; ++v)
                    in.deformation.morph_deltas.push_back(0.3f * unit(rng));
            }
        }
        if (kind == 5) r.flags |= CLR_DRAW_FLAT_NORMALS;
        in.vertices += per_draw;
        in.draws.push_back(r);
    }
    return in;
}

struct StageOutputs {
    std::vector<float> clip, world, normal;
};

StageOutputs run_vertex_stage(const StageInputs& in, const glm::mat4& view_proj, const std::string& options) {
    StageRunner run(options);
    clr::Pipeline& p = run.p;
    p.positions = run.input(in.positions);
    p.normals = run.input(in.normals);
    p.skin_joints = run.input(in.deformation.skin_joints);
    p.skin_weights = run.input(in.deformation.skin_weights);
    p.morph_deltas = run.input(in.deformation.morph_deltas);
    p.joint_matrices = run.input(in.deformation.joint_matrices);
    p.morph_weights = run.input(in.deformation.morph_weights);
    p.draws = run.input(in.draws);
    MaterialRecord material{};
    material.shininess = 1.0f;
    p.materials = run.input(std::vector<MaterialRecord>{material});
    clr::allocate_frame_buffers(p, in.vertices, 1, 8, 8, 1, false);
    p.lights = run.input(std::vector<LightRecord>(1));
    p.params = FrameParams{};
    p.params.width = p.params.height = 8;
    p.params.vertex_count = in.vertices;
    p.params.draw_count = uint32_t(in.draws.size());
    p.params.light_count = 1;
    p.params.shading_mode = CLR_SHADING_PHONG;
    std::memcpy(p.params.view_proj, &view_proj[0][0], sizeof p.params.view_proj);
    clr::write_frame_params(p);
    clr::enqueue_vertex_transform(p);
    return {run.read<float>(p.clip_pos, 4 * size_t(in.vertices)),
            run.read<float>(p.world_pos, 3 * size_t(in.vertices)),
            run.read<float>(p.world_nrm, 3 * size_t(in.vertices))};
}

glm::dmat4 joint_matrix(const clr::ReferenceDeformation& d, size_t index) {
    glm::mat4 m;
    std::memcpy(&m[0][0], &d.joint_matrices[16 * index], 64);
    return glm::dmat4(m);
}

}  // namespace

TEST_CASE("vertex stage: skinned and morphed vertices match the oracle bit for bit",
          "[skinning][oracle][stages]") {
    const uint32_t per_draw = running_on_simulator() ? 24 : 600;
    const StageInputs in = random_stage_inputs(per_draw);
    const glm::mat4 view_proj = glm::perspective(0.9f, 1.3f, 0.05f, 400.0f) *
                                glm::lookAt(glm::vec3(3, 4, 12), glm::vec3(0, 0, 0), glm::vec3(0, 1, 0));
    const clr::ReferenceVertices ref =
        clr::reference_vertex_transform(in.positions, in.normals, in.draws, &view_proj[0][0], in.deformation);
    // The specialised program and the general one run the same sequence.
    for (const std::string options :
         {"-DCLR_SKINNING -DCLR_MORPHING", "-DCLR_GENERAL -DCLR_SKINNING -DCLR_MORPHING"}) {
        INFO("options " << options);
        const StageOutputs out = run_vertex_stage(in, view_proj, options);
        CHECK(differing_bits(out.clip, ref.clip) == 0);
        CHECK(differing_bits(out.world, ref.world) == 0);
        CHECK(differing_bits(out.normal, ref.normal) == 0);
    }
}

TEST_CASE("vertex stage: skinned positions and normals agree with a double-precision skin",
          "[skinning][oracle][stages]") {
    const uint32_t per_draw = running_on_simulator() ? 24 : 300;
    const StageInputs in = random_stage_inputs(per_draw);
    const glm::mat4 view_proj = glm::perspective(0.9f, 1.3f, 0.05f, 400.0f) *
                                glm::lookAt(glm::vec3(3, 4, 12), glm::vec3(0, 0, 0), glm::vec3(0, 1, 0));
    const StageOutputs out = run_vertex_stage(in, view_proj, "-DCLR_SKINNING -DCLR_MORPHING");
    const clr::ReferenceDeformation& def = in.deformation;
    size_t checked_positions = 0, checked_normals = 0, bad_positions = 0, bad_normals = 0;
    for (const DrawRecord& d : in.draws) {
        for (uint32_t i = 0; i < d.vertex_count; ++i) {
            const size_t src = d.src_vertex_offset + i, dst = d.dst_vertex_offset + i;
            glm::dvec3 p(in.positions[3 * src], in.positions[3 * src + 1], in.positions[3 * src + 2]);
            glm::dvec3 n(in.normals[3 * src], in.normals[3 * src + 1], in.normals[3 * src + 2]);
            for (uint32_t t = 0; t < d.morph_targets; ++t) {
                const double w = def.morph_weights[d.morph_weight_offset + t];
                const float* delta = &def.morph_deltas[6 * (d.morph_offset + size_t(t) * d.vertex_count + i)];
                p += w * glm::dvec3(delta[0], delta[1], delta[2]);
                n += w * glm::dvec3(delta[3], delta[4], delta[5]);
            }
            glm::dmat4 m(0.0);
            if (d.skin_influences > 0) {
                for (uint32_t k = 0; k < d.skin_influences; ++k) {
                    const size_t e = d.skin_offset + size_t(i) * d.skin_influences + k;
                    m += double(def.skin_weights[e]) * joint_matrix(def, d.joint_offset + def.skin_joints[e]);
                }
            } else {
                glm::mat4 world;
                std::memcpy(&world[0][0], d.world, 64);
                m = glm::dmat4(world);
            }
            const glm::dvec3 world = glm::dvec3(m * glm::dvec4(p, 1.0));
            const glm::dvec4 clip = glm::dmat4(view_proj) * glm::dvec4(world, 1.0);
            for (int c = 0; c < 4; ++c) {
                ++checked_positions;
                bad_positions += std::abs(out.clip[4 * dst + c] - clip[c]) > 1e-4 * (1.0 + std::abs(clip[c]));
            }
            if (d.flags & CLR_DRAW_FLAT_NORMALS) continue;
            const glm::dmat3 linear(m);
            if (std::abs(glm::determinant(linear)) < 1e-6) continue;  // the inverse does not exist
            const glm::dvec3 expected = glm::normalize(glm::transpose(glm::inverse(linear)) * n);
            const glm::dvec3 got(out.normal[3 * dst], out.normal[3 * dst + 1], out.normal[3 * dst + 2]);
            ++checked_normals;
            bad_normals += glm::length(glm::normalize(got) - expected) > 1e-4;
        }
    }
    CHECK(checked_positions == 4 * size_t(in.vertices));
    CHECK(checked_normals > size_t(in.vertices) / 2);
    CHECK(bad_positions == 0);
    CHECK(bad_normals == 0);
}

TEST_CASE("vertex stage: the oracle with wrong joint matrices or weights disagrees (control)",
          "[skinning][oracle][stages]") {
    const StageInputs in = random_stage_inputs(running_on_simulator() ? 24 : 201);
    const glm::mat4 view_proj = glm::perspective(0.9f, 1.3f, 0.05f, 400.0f) *
                                glm::lookAt(glm::vec3(3, 4, 12), glm::vec3(0, 0, 0), glm::vec3(0, 1, 0));
    const StageOutputs out = run_vertex_stage(in, view_proj, "-DCLR_SKINNING -DCLR_MORPHING");
    StageInputs wrong_joints = in;
    wrong_joints.deformation.joint_matrices[12] += 0.25f;  // joint 0 of the first skin moved
    CHECK(differing_bits(out.clip, clr::reference_vertex_transform(in.positions, in.normals, in.draws,
                                                                   &view_proj[0][0], wrong_joints.deformation)
                                       .clip) > 0);
    StageInputs wrong_weights = in;
    wrong_weights.deformation.morph_weights[0] *= 0.5f;
    CHECK(
        differing_bits(out.world, clr::reference_vertex_transform(in.positions, in.normals, in.draws,
                                                                  &view_proj[0][0], wrong_weights.deformation)
                                      .world) > 0);
    // Unskinned, the stage would put the skinned draws elsewhere.
    StageInputs unskinned = in;
    for (DrawRecord& d : unskinned.draws) d.skin_influences = 0;
    CHECK(differing_bits(out.world, clr::reference_vertex_transform(in.positions, in.normals, unskinned.draws,
                                                                    &view_proj[0][0], in.deformation)
                                        .world) > 0);
}

// ---- the scene model and the renderer --------------------------------------------------------------

namespace {

// Two triangles along +X, the right one weighted to joint 1, the left to joint 0.
clr::Scene two_joint_scene(const glm::mat4& joint1) {
    clr::Scene scene = triangles_scene({{-1, 0, 0}, {0, 0, 0}, {-1, 1, 0}, {1, 0, 0}, {2, 0, 0}, {1, 1, 0}},
                                       {0, 1, 2, 3, 4, 5});
    clr::Mesh& mesh = scene.meshes[0];
    for (int v = 0; v < 6; ++v) {
        mesh.joints[0].push_back(glm::uvec4(v < 3 ? 0u : 1u, 0u, 0u, 0u));
        mesh.weights[0].push_back(glm::vec4(1, 0, 0, 0));
    }
    scene.draws[0].joint_matrices = {glm::mat4(1.0f), joint1};
    scene.draws[0].world = glm::translate(glm::mat4(1.0f), glm::vec3(100.0f));  // ignored when skinned
    return scene;
}

}  // namespace

TEST_CASE("posed bounds follow the joints, not the skinned node's world", "[skinning]") {
    const clr::Scene scene = two_joint_scene(glm::translate(glm::mat4(1.0f), glm::vec3(0.0f, 5.0f, 0.0f)));
    glm::vec3 lo, hi;
    REQUIRE(scene.bounds(lo, hi));
    CHECK(lo == glm::vec3(-1.0f, 0.0f, 0.0f));
    CHECK(hi == glm::vec3(2.0f, 6.0f, 0.0f));
    // Morph weights move the bounds too: the mesh's defaults, overridden by the draw's.
    clr::Scene morphed = triangles_scene({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {0, 1, 2});
    morphed.meshes[0].morph_targets.resize(1);
    morphed.meshes[0].morph_targets[0].positions = {{0, 0, 0}, {4, 0, 0}, {0, 0, 0}};
    morphed.meshes[0].default_weights = {0.5f};
    REQUIRE(morphed.bounds(lo, hi));
    CHECK(hi.x == 3.0f);
    morphed.draws[0].morph_weights = {0.25f};
    REQUIRE(morphed.bounds(lo, hi));
    CHECK(hi.x == 2.0f);
}

TEST_CASE("a skinned draw renders where its joints put it, and set_pose moves it", "[skinning][pipeline]") {
    // Joint 1 lifts the right triangle by 0.5: in an identity view its pixels move up.
    const clr::Scene scene = two_joint_scene(glm::translate(glm::mat4(1.0f), glm::vec3(-1.0f, -0.5f, 0.0f)));
    const int w = 64, h = 64;
    clr::RenderSettings settings;
    settings.width = w;
    settings.height = h;
    clr::Renderer renderer(test_device());
    renderer.load(scene, settings);
    renderer.render(identity_view());
    // Right triangle after the joint: (0, -0.5), (1, -0.5), (0, 0.5) in NDC; window (32..64, 16..48).
    auto id_at = [&](const std::vector<uint64_t>& vis, int px, int py) {
        return triangle_of(vis[size_t(py) * w + size_t(px)]);
    };
    std::vector<uint64_t> vis = renderer.read_visibility();
    CHECK(id_at(vis, 36, 20) == 1u);
    CHECK(id_at(vis, 36, 52) == CLR_NO_TRIANGLE);
    clr::Scene posed = scene;
    posed.draws[0].joint_matrices[1] = glm::translate(glm::mat4(1.0f), glm::vec3(-1.0f, 0.0f, 0.0f));
    renderer.set_pose(posed);
    renderer.render(identity_view());
    vis = renderer.read_visibility();
    CHECK(id_at(vis, 36, 20) == CLR_NO_TRIANGLE);
    CHECK(id_at(vis, 36, 36) == 1u);
    // A pose with another number of joints is refused.
    posed.draws[0].joint_matrices.push_back(glm::mat4(1.0f));
    CHECK_THROWS_AS(renderer.set_pose(posed), clr::Error);
}

TEST_CASE("a joint index beyond the draw's skin is one clear error", "[skinning]") {
    clr::Scene scene = two_joint_scene(glm::mat4(1.0f));
    scene.meshes[0].joints[0][4] = glm::uvec4(7u, 0u, 0u, 0u);
    clr::RenderSettings settings;
    clr::SceneFeatures features;
    features.skinning = true;
    try {
        clr::pack_scene(scene, settings, features);
        FAIL("no error");
    } catch (const clr::Error& e) {
        const std::string message = e.what();
        CHECK(message.find("weights joint 7") != std::string::npos);
        CHECK(message.find("2 joints") != std::string::npos);
    }
    // A zero weight on that joint is harmless.
    scene.meshes[0].joints[0][4] = glm::uvec4(1u, 7u, 0u, 0u);
    CHECK_NOTHROW(clr::pack_scene(scene, settings, features));
}

TEST_CASE("skinned:N is a skinned, morphed tube of at least N triangles that matches the oracle",
          "[skinning][oracle]") {
    const clr::Scene big = clr::make_synthetic_scene("skinned:100000", 64, 64);
    CHECK(big.triangle_count() >= 100000);
    CHECK(big.triangle_count() < 101000);
    REQUIRE(big.draws.size() == 1);
    CHECK(big.draws[0].joint_matrices.size() == 16);
    CHECK(big.meshes[0].morph_targets.size() == 2);
    // The tip (the last ring) is bent: its centre is not on the Y axis any more.
    glm::vec3 lo, hi;
    REQUIRE(big.bounds(lo, hi));
    CHECK(lo.x < -1.0f);

    const clr::Scene scene =
        clr::make_synthetic_scene(running_on_simulator() ? "skinned:300" : "skinned:20000", 64, 64);
    const int size = running_on_simulator() ? 48 : 160;
    for (clr::ShadingMode mode : {clr::ShadingMode::Phong, clr::ShadingMode::Gouraud}) {
        clr::RenderSettings settings;
        settings.shading = mode;
        settings.width = settings.height = size;
        const clr::View view = clr::make_view(scene, clr::kAutoCamera, size, size);
        const OracleComparison c =
            render_and_compare(scene, view, size, size, settings, kSceneColorTolerance);
        INFO(c.summary());
        CHECK(c.covered > size_t(size * size) / 10);
        CHECK(c.id_mismatches == 0);
        CHECK(c.color_mismatches == 0);
    }
}

// ---- the loader ---------------------------------------------------------------------------------

namespace {

std::string base64(const std::vector<uint8_t>& bytes) {
    static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    for (size_t i = 0; i < bytes.size(); i += 3) {
        const size_t left = bytes.size() - i;
        uint32_t chunk = uint32_t(bytes[i]) << 16;
        if (left > 1) chunk |= uint32_t(bytes[i + 1]) << 8;
        if (left > 2) chunk |= bytes[i + 2];
        out += digits[chunk >> 18 & 63];
        out += digits[chunk >> 12 & 63];
        out += left > 1 ? digits[chunk >> 6 & 63] : '=';
        out += left > 2 ? digits[chunk & 63] : '=';
    }
    return out;
}

template <typename T>
void append(std::vector<uint8_t>& bin, std::initializer_list<T> values) {
    const size_t at = bin.size();
    bin.resize(at + values.size() * sizeof(T));
    std::memcpy(&bin[at], values.begin(), values.size() * sizeof(T));
}

// One triangle with NORMAL (no de-indexing) or without (flat, de-indexed), the attributes JSON
// given, over one buffer: [0, 36) positions, [36, 72) normals, [72, 78) indices 0 1 2 (padded),
// [80, ...) `extra` bytes. Accessors 0 positions, 1 normals, 2 indices, then `accessors`.
clr::Scene load_triangle(const std::string& attributes, const std::string& targets,
                         const std::string& accessors, const std::vector<uint8_t>& extra,
                         const std::string& mesh_members = "", bool with_normals = true) {
    std::vector<uint8_t> bin;
    append<float>(bin, {0, 0, 0, 1, 0, 0, 0, 1, 0});
    append<float>(bin, {0, 0, 1, 0, 0, 1, 0, 0, 1});
    append<uint16_t>(bin, {0, 1, 2, 0});
    bin.insert(bin.end(), extra.begin(), extra.end());
    const std::string json =
        "{\"asset\":{\"version\":\"2.0\"},\"buffers\":[{\"byteLength\":" + std::to_string(bin.size()) +
        ",\"uri\":\"data:application/octet-stream;base64," + base64(bin) +
        "\"}],\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":" + std::to_string(bin.size()) +
        "}],\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\","
        "\"min\":[0,0,0],\"max\":[1,1,0]},{\"bufferView\":0,\"byteOffset\":36,\"componentType\":5126,"
        "\"count\":3,\"type\":\"VEC3\"},{\"bufferView\":0,\"byteOffset\":72,\"componentType\":5123,"
        "\"count\":3,\"type\":\"SCALAR\"}" +
        accessors + "],\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0" +
        (with_normals ? ",\"NORMAL\":1" : "") + attributes + "}" +
        (targets.empty() ? "" : ",\"targets\":[" + targets + "]") + ",\"indices\":2}]" + mesh_members +
        "}],\"nodes\":[{\"mesh\":0}],\"scenes\":[{\"nodes\":[0]}],\"scene\":0}";
    return clr::load_gltf_from_memory(std::vector<unsigned char>(json.begin(), json.end()), "triangle.gltf",
                                      ".");
}

std::string load_error(const std::string& attributes, const std::string& targets,
                       const std::string& accessors, const std::vector<uint8_t>& extra,
                       const std::string& mesh_members = "") {
    try {
        load_triangle(attributes, targets, accessors, extra, mesh_members);
    } catch (const clr::Error& e) {
        return e.what();
    }
    return "";
}

}  // namespace

TEST_CASE("loader: JOINTS/WEIGHTS of every allowed type, morph targets dense and sparse, mesh weights",
          "[skinning]") {
    std::vector<uint8_t> extra;
    append<uint8_t>(extra, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11});  // 80: JOINTS_0 ubyte
    append<uint16_t>(extra,
                     {255, 0, 0, 0, 0, 65535, 0, 0, 0, 0, 0, 65535});  // 92: WEIGHTS_0 ushort normalized
    append<float>(extra, {0, 0, 0, 0, 0, 0, 0, 0, 0});                 // 116: unused
    append<uint16_t>(extra, {2, 0});                                   // 152: sparse index 2
    append<float>(extra, {0.5f, 0.25f, 0.0f});                         // 156: sparse value
    const std::string accessors =
        ",{\"bufferView\":0,\"byteOffset\":80,\"componentType\":5121,\"count\":3,\"type\":\"VEC4\"}"
        ",{\"bufferView\":0,\"byteOffset\":92,\"componentType\":5123,\"normalized\":true,\"count\":3,"
        "\"type\":\"VEC4\"}"
        ",{\"componentType\":5126,\"count\":3,\"type\":\"VEC3\",\"sparse\":{\"count\":1,\"indices\":"
        "{\"bufferView\":0,\"byteOffset\":152,\"componentType\":5123},\"values\":{\"bufferView\":0,"
        "\"byteOffset\":156}}}";
    for (bool with_normals : {true, false}) {
        INFO("with NORMAL " << with_normals);
        const clr::Scene scene =
            load_triangle(",\"JOINTS_0\":3,\"WEIGHTS_0\":4", "{\"POSITION\":5,\"NORMAL\":1}", accessors,
                          extra, ",\"weights\":[0.75]", with_normals);
        REQUIRE(scene.meshes.size() == 1);
        const clr::Mesh& mesh = scene.meshes[0];
        CHECK(mesh.flat_normals == !with_normals);
        REQUIRE(mesh.joints[0].size() == 3);
        CHECK(mesh.joints[0][1] == glm::uvec4(4, 5, 6, 7));
        CHECK(mesh.weights[0][0] == glm::vec4(255.0f / 65535.0f, 0, 0, 0));
        CHECK(mesh.weights[0][1] == glm::vec4(0, 1, 0, 0));
        CHECK(mesh.joints[1].empty());
        REQUIRE(mesh.morph_targets.size() == 1);
        CHECK(mesh.morph_targets[0].positions[2] == glm::vec3(0.5f, 0.25f, 0.0f));
        CHECK(mesh.morph_targets[0].positions[0] == glm::vec3(0.0f));
        CHECK(mesh.morph_targets[0].normals[1] == glm::vec3(0, 0, 1));
        CHECK(mesh.default_weights == std::vector<float>{0.75f});
    }
}

TEST_CASE("loader: bad skin and morph attributes are one clear error each", "[skinning]") {
    std::vector<uint8_t> extra;
    append<float>(extra, {0, 0, 0, 1, 0, 0, 0, 1, 0, -1, 0, 0});  // 80: four floats x 3
    const std::string vec4_float =
        ",{\"bufferView\":0,\"byteOffset\":80,\"componentType\":5126,\"count\":3,\"type\":\"VEC4\"}";
    const std::string vec4_ubyte =
        ",{\"bufferView\":0,\"byteOffset\":80,\"componentType\":5121,\"count\":3,\"type\":\"VEC4\"}";
    const std::string vec3_two =
        ",{\"bufferView\":0,\"byteOffset\":80,\"componentType\":5126,\"count\":2,\"type\":\"VEC3\"}";
    CHECK(load_error(",\"JOINTS_0\":3,\"WEIGHTS_0\":3", "", vec4_float, extra)
              .find("joint indices must be unsigned byte or unsigned short") != std::string::npos);
    CHECK(load_error(",\"WEIGHTS_0\":3", "", vec4_float, extra).find("WEIGHTS_0 without JOINTS_0") !=
          std::string::npos);
    CHECK(load_error(",\"JOINTS_0\":3,\"WEIGHTS_0\":4", "", vec4_ubyte + vec4_float, extra)
              .find("is negative or not finite") != std::string::npos);
    CHECK(load_error(",\"JOINTS_0\":3,\"WEIGHTS_0\":3", "", vec4_ubyte, extra)
              .find("weights must be float or normalized") != std::string::npos);
    CHECK(load_error("", "{\"POSITION\":3}", vec3_two, extra).find("has 2 elements but POSITION has 3") !=
          std::string::npos);
    CHECK(load_error("", "{\"POSITION\":1}", "", extra, ",\"weights\":[0.5,0.5]")
              .find("gives 2 morph weights for 1 morph targets") != std::string::npos);
    const std::string message = load_error(",\"WEIGHTS_0\":3", "", vec4_float, extra);
    CHECK(message.rfind("triangle.gltf: ", 0) == 0);
    CHECK(message.find('\n') == std::string::npos);
}

// ---- the Khronos scenes ----------------------------------------------------------------------------

namespace {

const char* const kSkinnedAndMorphedScenes[] = {
    "SimpleSkin",  "RiggedSimple",      "RiggedFigure",        "CesiumMan",
    "SimpleMorph", "AnimatedMorphCube", "MorphPrimitivesTest", "RecursiveSkeletons"};

std::string scene_file(const std::string& name) {
    return shared_scene_path(name + "/" + name + ".gltf");
}

// A pose of the test's own: every skinned draw's joints turned about Z by 0.2 rad per joint
// number around the rest bounds' centre (on top of the loaded joint matrices, if any), every
// morphed draw's weights 0.3, 0.8, 0.3, ...
clr::Scene posed_for_test(clr::Scene scene) {
    glm::vec3 lo, hi;
    scene.bounds(lo, hi);
    const glm::vec3 centre = (lo + hi) * 0.5f;
    for (clr::Draw& d : scene.draws) {
        const clr::Mesh& mesh = scene.meshes[size_t(d.mesh)];
        if (!mesh.joints[0].empty()) {
            uint32_t joints = uint32_t(d.joint_matrices.size());
            for (const auto& set : mesh.joints)
                for (const glm::uvec4& j : set)
                    joints = std::max({joints, j.x + 1, j.y + 1, j.z + 1, j.w + 1});
            d.joint_matrices.resize(joints, glm::mat4(1.0f));
            for (uint32_t j = 0; j < joints; ++j)
                d.joint_matrices[j] = glm::translate(glm::mat4(1.0f), centre) *
                                      glm::rotate(glm::mat4(1.0f), 0.2f * float(j), glm::vec3(0, 0, 1)) *
                                      glm::translate(glm::mat4(1.0f), -centre) * d.joint_matrices[j];
        }
        d.morph_weights.clear();
        for (size_t t = 0; t < mesh.morph_targets.size(); ++t) d.morph_weights.push_back(t % 2 ? 0.8f : 0.3f);
    }
    return scene;
}

}  // namespace

TEST_CASE("loader: the Khronos skins' JOINTS_0/WEIGHTS_0 and morph targets are the files' own",
          "[skinning]") {
    REQUIRE_SHARED_SCENES();
    for (const char* name : kSkinnedAndMorphedScenes) {
        INFO(name);
        const std::string file = scene_file(name);
        REQUIRE(std::filesystem::exists(file));
        const clr::Scene scene = clr::load_gltf(file);
        tinygltf::Model model;
        tinygltf::TinyGLTF parser;
        std::string err, warn;
        REQUIRE(parser.LoadASCIIFromFile(&model, &err, &warn, file));
        // The first primitive of the first mesh, read here from its accessors.
        const tinygltf::Primitive& primitive = model.meshes[0].primitives[0];
        auto element = [&](int accessor_index, size_t i, int c) -> double {
            const tinygltf::Accessor& a = model.accessors[size_t(accessor_index)];
            const tinygltf::BufferView& v = model.bufferViews[size_t(a.bufferView)];
            const int size = tinygltf::GetComponentSizeInBytes(uint32_t(a.componentType));
            const size_t stride = v.byteStride
                                      ? v.byteStride
                                      : size_t(size * tinygltf::GetNumComponentsInType(uint32_t(a.type)));
            const unsigned char* p = &model.buffers[size_t(v.buffer)]
                                          .data[v.byteOffset + a.byteOffset + i * stride + size_t(c * size)];
            if (a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT) {
                float f;
                std::memcpy(&f, p, 4);
                return f;
            }
            if (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) {
                uint16_t u;
                std::memcpy(&u, p, 2);
                return u;
            }
            return *p;
        };
        const clr::Mesh& mesh = scene.meshes[0];
        // Mesh vertex k comes from file vertex source(k): itself, or the k-th index when de-indexed.
        auto source = [&](size_t k) {
            return mesh.flat_normals ? size_t(element(primitive.indices, k, 0)) : k;
        };
        const auto joints = primitive.attributes.find("JOINTS_0");
        if (joints != primitive.attributes.end()) {
            const int weights = primitive.attributes.at("WEIGHTS_0");
            REQUIRE(mesh.joints[0].size() == mesh.positions.size());
            for (size_t k = 0; k < mesh.positions.size(); ++k)
                for (int c = 0; c < 4; ++c) {
                    REQUIRE(mesh.joints[0][k][c] == uint32_t(element(joints->second, source(k), c)));
                    REQUIRE(mesh.weights[0][k][c] == float(element(weights, source(k), c)));
                }
        } else {
            CHECK(mesh.joints[0].empty());
        }
        REQUIRE(mesh.morph_targets.size() == primitive.targets.size());
        for (size_t t = 0; t < primitive.targets.size(); ++t) {
            const int positions = primitive.targets[t].at("POSITION");
            for (size_t k = 0; k < mesh.positions.size(); ++k)
                for (int c = 0; c < 3; ++c)
                    REQUIRE(mesh.morph_targets[t].positions[k][c] == float(element(positions, source(k), c)));
            CHECK(mesh.default_weights[t] ==
                  float(model.meshes[0].weights.empty() ? 0.0 : model.meshes[0].weights[t]));
        }
    }
}

TEST_CASE("the skinned and morphed Khronos scenes match the oracle, at rest and posed",
          "[skinning][oracle]") {
    REQUIRE_SHARED_SCENES();
    // The simulator (device.oclgrind) runs the smallest skinned and morphed ones.
    const bool simulator = running_on_simulator();
    const int size = simulator ? 40 : 160;
    for (const char* name : kSkinnedAndMorphedScenes) {
        if (simulator && std::string(name) != "SimpleSkin" && std::string(name) != "SimpleMorph") continue;
        INFO(name);
        const std::string file = scene_file(name);
        REQUIRE(std::filesystem::exists(file));
        const clr::Scene rest = clr::load_gltf(file);
        const clr::Scene posed = posed_for_test(rest);
        clr::RenderSettings settings;
        settings.width = settings.height = size;
        std::vector<uint32_t> rest_ids;
        for (const clr::Scene* scene : {&rest, &posed}) {
            INFO((scene == &rest ? "at rest" : "posed by the test"));
            // One camera for both, fitted to the rest pose, so the pose shows as a change.
            const clr::View view = clr::make_view(rest, clr::kAutoCamera, size, size);
            clr::ReferenceFrame ref;
            const OracleComparison c =
                render_and_compare(*scene, view, size, size, settings, kSceneColorTolerance, &ref);
            INFO(c.summary());
            CHECK(c.covered > 0);
            CHECK(c.id_mismatches == 0);
            CHECK(c.color_mismatches == 0);
            if (scene == &rest)
                rest_ids = ref.visibility.triangle;
            else
                CHECK(ref.visibility.triangle != rest_ids);  // the pose moved something
        }
    }
}

TEST_CASE("the skinned and morphed Khronos scenes match the oracle at animation times", "[skinning]") {
    REQUIRE_SHARED_SCENES();
    const int size = 120;
    int animated = 0;
    for (const char* name : kSkinnedAndMorphedScenes) {
        INFO(name);
        const std::string file = scene_file(name);
        REQUIRE(std::filesystem::exists(file));
        const clr::Scene rest = clr::load_gltf(file);
        if (rest.animations.empty()) continue;
        ++animated;
        const clr::Animation& animation = rest.animations[0];
        clr::RenderSettings settings;
        settings.width = settings.height = size;
        const clr::View view = clr::make_view(rest, clr::kAutoCamera, size, size);
        clr::ReferenceFrame rest_ref;
        render_and_compare(rest, view, size, size, settings, kSceneColorTolerance, &rest_ref);
        bool moved = false;
        // A third and two thirds into the key range, and the last key.
        for (const float fraction : {1.0f / 3.0f, 2.0f / 3.0f, 1.0f}) {
            const float time = animation.start + fraction * (animation.end - animation.start);
            INFO("time " << time);
            clr::Scene posed = rest;
            clr::pose_scene(posed, 0, time);
            clr::ReferenceFrame ref;
            const OracleComparison c =
                render_and_compare(posed, view, size, size, settings, kSceneColorTolerance, &ref);
            INFO(c.summary());
            CHECK(c.covered > 0);
            CHECK(c.id_mismatches == 0);
            CHECK(c.color_mismatches == 0);
            moved |= ref.visibility.triangle != rest_ref.visibility.triangle;
        }
        CHECK(moved);  // the animation changes the image at some time
    }
    CHECK(animated >= 6);
}
