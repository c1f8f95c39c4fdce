// test_skinning.cpp: skins and morph targets. The vertex stage alone on given inputs against the
// oracle (bit for bit) and against values computed here in double precision; a control with
// wrong joint matrices that must differ; the loader's JOINTS/WEIGHTS/targets against the glTF
// files' own accessors; bad input; the posed bounds; the skinned synthetic scene; the skinned
// and morphed Khronos scenes against the oracle; the world tangents of skinned and morphed draws
// (TANGENT displacements, the blended joint matrix); and mirroring that follows the pose.
#include <tiny_gltf.h>

#include <catch2/catch.hpp>
#include <cstring>
#include <filesystem>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <random>
#include <sstream>

#include "common/error.h"
#include "oracle/reference_renderer.h"
#include "oracle/reference_vertex_transform.h"
#include "output/aov.h"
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
    std::vector<float> positions, normals, tangents;  // tangents: 4 per vertex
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
// 3 morphed (a zero weight), 4 morphed and skinned, 5 skinned with flat normals; the morphed
// ones with TANGENT displacements too when `tangent_deltas`.
StageInputs random_stage_inputs(uint32_t per_draw, bool tangent_deltas = false) {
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
            for (int c = 0; c < 4; ++c) {
                if (c < 3) in.positions.push_back(unit(rng) * 2.0f);
                if (c < 3) in.normals.push_back(unit(rng));
                in.tangents.push_back(c < 3 ? unit(rng) : (rng() % 2 ? 1.0f : -1.0f));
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
            r.morph_offset = uint32_t(in.deformation.morph_deltas.size());
            r.morph_weight_offset = uint32_t(in.deformation.morph_weights.size());
            if (tangent_deltas) r.flags |= CLR_DRAW_MORPH_TANGENTS;
            for (uint32_t t = 0; t < kTargets; ++t) {
                in.deformation.morph_weights.push_back(t == 1 ? 0.0f : unit(rng));
                for (uint32_t v = 0; v < (tangent_deltas ? 9 : 6) * per_draw; ++v)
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
    std::vector<float> clip, world, normal, tangent;
};

StageOutputs run_vertex_stage(const StageInputs& in, const glm::mat4& view_proj, const std::string& options,
                              bool tangents = false) {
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
    if (tangents) {
        p.tangents = run.input(in.tangents);
        clr::allocate_tangent_buffer(p, in.vertices);
    }
    p.lights = run.input(std::vector<LightRecord>(1));
    p.params = FrameParams{};
    p.params.width = p.params.height = 8;
    p.params.vertex_count = in.vertices;
    p.params.draw_count = uint32_t(in.draws.size());
    p.params.light_count = 1;
    p.params.shading_mode = CLR_SHADING_PHONG;
    p.params.normal_maps = tangents ? 1u : 0u;
    std::memcpy(p.params.view_proj, &view_proj[0][0], sizeof p.params.view_proj);
    clr::write_frame_params(p);
    clr::enqueue_vertex_transform(p);
    return {run.read<float>(p.clip_pos, 4 * size_t(in.vertices)),
            run.read<float>(p.world_pos, 3 * size_t(in.vertices)),
            run.read<float>(p.world_nrm, 3 * size_t(in.vertices)),
            tangents ? run.read<float>(p.world_tan, 4 * size_t(in.vertices)) : std::vector<float>{}};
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

TEST_CASE(
    "vertex stage: skinned and morphed tangents (TANGENT displacements too) match the oracle bit for bit",
    "[skinning][normal-maps][oracle][stages]") {
    const uint32_t per_draw = running_on_simulator() ? 24 : 600;
    const StageInputs in = random_stage_inputs(per_draw, true);
    const glm::mat4 view_proj = glm::perspective(0.9f, 1.3f, 0.05f, 400.0f) *
                                glm::lookAt(glm::vec3(3, 4, 12), glm::vec3(0, 0, 0), glm::vec3(0, 1, 0));
    const clr::ReferenceVertices ref =
        clr::reference_vertex_transform(in.positions, in.normals, in.draws, &view_proj[0][0], in.deformation);
    const std::vector<float> ref_tangents =
        clr::reference_transform_tangents(in.tangents, in.draws, in.deformation);
    // Tangents are written with normal maps: compiled in, or read from FrameParams when general.
    for (const std::string options :
         {"-DCLR_SKINNING -DCLR_MORPHING -DCLR_NORMAL_MAPS", "-DCLR_GENERAL -DCLR_SKINNING -DCLR_MORPHING"}) {
        INFO("options " << options);
        const StageOutputs out = run_vertex_stage(in, view_proj, options, true);
        CHECK(differing_bits(out.world, ref.world) == 0);
        CHECK(differing_bits(out.normal, ref.normal) == 0);
        CHECK(differing_bits(out.tangent, ref_tangents) == 0);
    }
    // The mirroring joint flips the handedness of the vertices it dominates: some skinned w are
    // the negated source w, and the oracle's tangents without the displacements differ.
    StageInputs no_deltas = in;
    for (DrawRecord& d : no_deltas.draws) d.flags &= ~CLR_DRAW_MORPH_TANGENTS;
    CHECK(differing_bits(clr::reference_transform_tangents(in.tangents, no_deltas.draws, in.deformation),
                         ref_tangents) > 0);
    // The handedness against the blend's determinant in double precision (clear signs only).
    size_t flipped = 0, wrong_hand = 0;
    const DrawRecord& mirroring = in.draws[2];
    for (uint32_t i = 0; i < mirroring.vertex_count; ++i) {
        glm::dmat4 m(0.0);
        for (uint32_t k = 0; k < mirroring.skin_influences; ++k) {
            const size_t e = mirroring.skin_offset + size_t(i) * mirroring.skin_influences + k;
            m += double(in.deformation.skin_weights[e]) *
                 joint_matrix(in.deformation, mirroring.joint_offset + in.deformation.skin_joints[e]);
        }
        const double det = glm::determinant(glm::dmat3(m));
        if (std::abs(det) < 1e-3) continue;
        const float source_w = in.tangents[4 * (mirroring.src_vertex_offset + i) + 3];
        const float got_w = ref_tangents[4 * (mirroring.dst_vertex_offset + i) + 3];
        flipped += det < 0.0;
        wrong_hand += got_w != (det < 0.0 ? -source_w : source_w);
    }
    CHECK(wrong_hand == 0);
    if (!running_on_simulator()) CHECK(flipped > 0);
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
                const float* delta = &def.morph_deltas[d.morph_offset + 6 * (size_t(t) * d.vertex_count + i)];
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

// One triangle over one buffer: [0, 36) positions, [36, 72) normals (0, 0, 1), [72, 78) indices
// 0 1 2 (padded), [80, ...) `extra` bytes. Accessors 0 positions (min and max from them), 1
// normals, 2 indices, then `accessors`. Without NORMAL the loader generates flat normals
// (de-indexed vertices).
struct TriangleGltf {
    std::vector<float> positions{0, 0, 0, 1, 0, 0, 0, 1, 0};
    bool with_normals = true;
    std::string attributes;  // the primitive's other attributes: ",\"JOINTS_0\":3" ...
    std::string targets;     // its morph targets, the members of "targets"
    std::string accessors;   // accessors 3 on: ",{...}" each
    std::vector<uint8_t> extra;
    std::string mesh_members;  // ",\"weights\":[...]" ...
    std::string material;      // the one material, the primitive's; none when empty
    std::string animations;    // the members of "animations"
    std::string file_name = "triangle.gltf";
};

// A JSON array of the three coordinates' minimum (or maximum) over `positions`.
std::string position_bound(const std::vector<float>& positions, bool maximum) {
    std::ostringstream out;
    out << '[';
    for (size_t c = 0; c < 3; ++c) {
        float bound = positions[c];
        for (size_t i = c; i < positions.size(); i += 3)
            bound = maximum ? std::max(bound, positions[i]) : std::min(bound, positions[i]);
        out << (c ? "," : "") << bound;
    }
    out << ']';
    return out.str();
}

clr::Scene load_triangle(const TriangleGltf& gltf) {
    std::vector<uint8_t> bin(36);
    std::memcpy(bin.data(), gltf.positions.data(), 36);
    append<float>(bin, {0, 0, 1, 0, 0, 1, 0, 0, 1});
    append<uint16_t>(bin, {0, 1, 2, 0});
    bin.insert(bin.end(), gltf.extra.begin(), gltf.extra.end());
    const std::string json =
        "{\"asset\":{\"version\":\"2.0\"},\"buffers\":[{\"byteLength\":" + std::to_string(bin.size()) +
        ",\"uri\":\"data:application/octet-stream;base64," + base64(bin) +
        "\"}],\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":" + std::to_string(bin.size()) +
        "}],\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\","
        "\"min\":" +
        position_bound(gltf.positions, false) + ",\"max\":" + position_bound(gltf.positions, true) +
        "},{\"bufferView\":0,\"byteOffset\":36,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
        "{\"bufferView\":0,\"byteOffset\":72,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"}" +
        gltf.accessors + "]" + (gltf.material.empty() ? "" : ",\"materials\":[" + gltf.material + "]") +
        ",\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0" +
        (gltf.with_normals ? ",\"NORMAL\":1" : "") + gltf.attributes + "}" +
        (gltf.targets.empty() ? "" : ",\"targets\":[" + gltf.targets + "]") + ",\"indices\":2" +
        (gltf.material.empty() ? "" : ",\"material\":0") + "}]" + gltf.mesh_members +
        "}],\"nodes\":[{\"mesh\":0}]" +
        (gltf.animations.empty() ? "" : ",\"animations\":[" + gltf.animations + "]") +
        ",\"scenes\":[{\"nodes\":[0]}],\"scene\":0}";
    return clr::load_gltf_from_memory(std::vector<unsigned char>(json.begin(), json.end()), gltf.file_name,
                                      ".");
}

std::string load_error(const TriangleGltf& gltf) {
    try {
        load_triangle(gltf);
    } catch (const clr::Error& e) {
        return e.what();
    }
    return "";
}

// The skin and morph attributes' test triangle: `attributes` and `targets` with `accessors` over
// `extra`.
TriangleGltf skin_triangle(const std::string& attributes, const std::string& targets,
                           const std::string& accessors, const std::vector<uint8_t>& extra,
                           const std::string& mesh_members = "") {
    TriangleGltf gltf;
    gltf.attributes = attributes;
    gltf.targets = targets;
    gltf.accessors = accessors;
    gltf.extra = extra;
    gltf.mesh_members = mesh_members;
    return gltf;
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
        TriangleGltf gltf = skin_triangle(",\"JOINTS_0\":3,\"WEIGHTS_0\":4", "{\"POSITION\":5,\"NORMAL\":1}",
                                          accessors, extra, ",\"weights\":[0.75]");
        gltf.with_normals = with_normals;
        const clr::Scene scene = load_triangle(gltf);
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
    CHECK(load_error(skin_triangle(",\"JOINTS_0\":3,\"WEIGHTS_0\":3", "", vec4_float, extra))
              .find("joint indices must be unsigned byte or unsigned short") != std::string::npos);
    CHECK(load_error(skin_triangle(",\"WEIGHTS_0\":3", "", vec4_float, extra))
              .find("WEIGHTS_0 without JOINTS_0") != std::string::npos);
    CHECK(load_error(skin_triangle(",\"JOINTS_0\":3,\"WEIGHTS_0\":4", "", vec4_ubyte + vec4_float, extra))
              .find("is negative or not finite") != std::string::npos);
    CHECK(load_error(skin_triangle(",\"JOINTS_0\":3,\"WEIGHTS_0\":3", "", vec4_ubyte, extra))
              .find("weights must be float or normalized") != std::string::npos);
    CHECK(load_error(skin_triangle("", "{\"POSITION\":3}", vec3_two, extra))
              .find("has 2 elements but POSITION has 3") != std::string::npos);
    CHECK(load_error(skin_triangle("", "{\"POSITION\":1}", "", extra, ",\"weights\":[0.5,0.5]"))
              .find("gives 2 morph weights for 1 morph targets") != std::string::npos);
    const std::string message = load_error(skin_triangle(",\"WEIGHTS_0\":3", "", vec4_float, extra));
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

// ---- tangents of skinned and morphed draws ---------------------------------------------------------

namespace {

// A flat normal map (every texel +Z) or, with `bumps`, one whose normals tilt by column and row.
clr::Texture tangent_test_texture(bool bumps) {
    clr::Texture t;
    t.name = bumps ? "bumps" : "flat";
    t.width = t.height = 8;
    t.min_filter = t.mag_filter = clr::Filter::Nearest;
    t.rgba.resize(8 * 8 * 4);
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
            uint8_t* c = &t.rgba[size_t(y * 8 + x) * 4];
            c[0] = uint8_t(bumps ? 64 + 16 * x : 128);
            c[1] = uint8_t(bumps ? 192 - 16 * y : 128);
            c[2] = c[3] = 255;
        }
    return t;
}

// A strip of 4 quads along X (columns x = -2 .. 2, rows y = -0.5, 0.5) with TANGENT along +X,
// normal-mapped. Draw 0 skins it: columns 0 and 1 on joint 0 (identity), column 2 half and half,
// columns 3 and 4 on joint 1, a 90-degree turn about Z around the origin, so the skin turns
// the tangent where the node matrix (a turn about Y, and ignored for a skinned draw) would not.
// Its two morph targets: TANGENT (and POSITION) displacements, and POSITION only. Draw 1 is the
// strip morphed alone (TANGENT displacements) under a mirroring node matrix; draw 2 a mesh with
// POSITION displacements only, which pays no tangent floats.
clr::Scene skinned_tangent_scene(bool bumps) {
    clr::Scene scene;
    scene.source = "skinned tangent strip";
    clr::Material material;
    material.normal_texture = 0;
    material.double_sided = true;
    material.roughness = 0.6f;
    scene.materials.push_back(material);
    scene.textures.push_back(tangent_test_texture(bumps));
    clr::Mesh strip;
    for (int col = 0; col < 5; ++col)
        for (int row = 0; row < 2; ++row) {
            strip.positions.push_back({float(col) - 2.0f, float(row) - 0.5f, 0.0f});
            strip.normals.push_back({0.0f, 0.0f, 1.0f});
            strip.tangents.push_back(glm::vec4(1.0f, 0.125f * float(row), 0.0f, 1.0f));
            strip.normal_texcoords.push_back({float(col) / 4.0f, float(row)});
        }
    for (uint32_t col = 0; col < 4; ++col) {
        const uint32_t a = 2 * col, b = a + 2;
        strip.indices.insert(strip.indices.end(), {a, b, b + 1, a, b + 1, a + 1});
    }
    strip.material = 0;
    clr::MorphTarget with_tangents, positions_only;
    for (size_t v = 0; v < strip.positions.size(); ++v) {
        const float col = float(v / 2);
        with_tangents.positions.push_back({0.0f, 0.0f, 0.1f * col});
        with_tangents.normals.push_back({0.0f, 0.0f, 0.0f});
        with_tangents.tangents.push_back({0.0f, 0.25f + 0.125f * col, -0.375f});
        positions_only.positions.push_back({0.0f, 0.05f * col, 0.0f});
    }
    strip.morph_targets = {with_tangents, positions_only};
    strip.default_weights = {0.75f, 0.5f};
    clr::Mesh skinned = strip;
    for (size_t v = 0; v < skinned.positions.size(); ++v) {
        const size_t col = v / 2;
        const float on_joint1 = col < 2 ? 0.0f : col == 2 ? 0.5f : 1.0f;
        skinned.joints[0].push_back(glm::uvec4(0u, 1u, 0u, 0u));
        skinned.weights[0].push_back(glm::vec4(1.0f - on_joint1, on_joint1, 0.0f, 0.0f));
    }
    clr::Mesh plain = strip;
    plain.morph_targets = {positions_only};
    plain.default_weights = {1.0f};
    scene.meshes = {skinned, strip, plain};
    clr::Draw skin_draw{0, glm::rotate(glm::mat4(1.0f), 0.5f, glm::vec3(0, 1, 0)) *
                               glm::scale(glm::mat4(1.0f), glm::vec3(1.5f))};
    skin_draw.joint_matrices = {glm::mat4(1.0f),
                                glm::rotate(glm::mat4(1.0f), glm::radians(90.0f), glm::vec3(0, 0, 1))};
    clr::Draw mirrored_draw{1, glm::translate(glm::mat4(1.0f), glm::vec3(0.0f, 2.0f, 0.0f)) *
                                   glm::scale(glm::mat4(1.0f), glm::vec3(-1.0f, 1.0f, 1.0f))};
    clr::Draw plain_draw{2, glm::translate(glm::mat4(1.0f), glm::vec3(0.0f, -2.0f, 0.0f))};
    scene.draws = {skin_draw, mirrored_draw, plain_draw};
    clr::Light light;
    light.direction = glm::normalize(glm::vec3(-0.3f, -0.4f, -1.0f));
    scene.lights.push_back(light);
    return scene;
}

std::vector<float> read_world_tangents(clr::Renderer& renderer) {
    clr::Pipeline& p = renderer.pipeline();
    std::vector<float> out(4 * size_t(renderer.vertex_count()));
    p.queue.enqueueReadBuffer(p.world_tan, CL_TRUE, 0, out.size() * sizeof(float), out.data());
    return out;
}

// The stage's world tangent in double precision: TANGENT plus the weighted displacements, by the
// blended joint matrix (skinned) or the node matrix (or, as a control, the node matrix always).
glm::dvec4 double_tangent(const clr::Mesh& mesh, const clr::Draw& draw, uint32_t v, bool node_matrix) {
    glm::dvec3 t(mesh.tangents[v]);
    for (size_t k = 0; k < mesh.morph_targets.size(); ++k)
        if (!mesh.morph_targets[k].tangents.empty())
            t += double(clr::morph_weight(mesh, draw, k)) * glm::dvec3(mesh.morph_targets[k].tangents[v]);
    glm::dmat4 m(0.0);
    if (!node_matrix && clr::draw_is_skinned(mesh, draw)) {
        for (int k = 0; k < 4; ++k)
            m += double(mesh.weights[0][v][k]) * glm::dmat4(draw.joint_matrices[mesh.joints[0][v][k]]);
    } else {
        m = glm::dmat4(draw.world);
    }
    const glm::dmat3 linear(m);
    return glm::dvec4(linear * t, glm::determinant(linear) < 0.0 ? -mesh.tangents[v].w : mesh.tangents[v].w);
}

// Whether a float tangent is the double one within the bound: direction within 1e-5 rad, length
// within 1e-5 relative, the same handedness.
constexpr double kTangentBound = 1e-5;
bool tangent_within_bound(const float* got, const glm::dvec4& want) {
    const glm::dvec3 g(got[0], got[1], got[2]), w(want);
    return glm::length(g - w) <= kTangentBound * glm::length(w) && double(got[3]) == want.w;
}

}  // namespace

TEST_CASE(
    "vertex stage: skinned and morphed tangents are posed_geometry's bit for bit, the double "
    "skin's within 1e-5, not the node matrix's (control)",
    "[skinning][normal-maps][stages]") {
    const clr::Scene scene = skinned_tangent_scene(false);
    clr::RenderSettings settings;
    settings.width = settings.height = 32;
    settings.light = clr::LightMode::Scene;
    const clr::View view = clr::make_view(scene, clr::kAutoCamera, 32, 32);
    clr::Renderer renderer(test_device());
    renderer.load(scene, settings);
    renderer.render(view);
    const std::vector<float> got = read_world_tangents(renderer);
    const std::vector<DrawRecord>& records = renderer.draw_records();
    REQUIRE(records.size() == 3);
    CHECK((records[0].flags & CLR_DRAW_MORPH_TANGENTS) != 0);
    CHECK((records[1].flags & CLR_DRAW_MORPH_TANGENTS) != 0);
    CHECK((records[2].flags & CLR_DRAW_MORPH_TANGENTS) == 0);
    CHECK((records[1].flags & CLR_DRAW_MIRRORED) != 0);

    const clr::ReferenceFrame ref = clr::reference_render(scene, view, settings);
    REQUIRE(ref.shading.world_tangents.size() == got.size());
    size_t differing_posed = 0, differing_oracle = 0, outside_bound = 0, node_matrix_within = 0, skinned = 0;
    for (size_t d = 0; d < scene.draws.size(); ++d) {
        const clr::Draw& draw = scene.draws[d];
        const clr::Mesh& mesh = scene.meshes[size_t(draw.mesh)];
        for (uint32_t v = 0; v < mesh.positions.size(); ++v) {
            const size_t dst = records[d].dst_vertex_offset + v;
            const glm::vec4 posed = clr::posed_tangent(mesh, draw, v);
            for (int c = 0; c < 4; ++c) {
                differing_posed += !same_bits(got[4 * dst + size_t(c)], posed[c]);
                differing_oracle +=
                    !same_bits(got[4 * dst + size_t(c)], ref.shading.world_tangents[4 * dst + size_t(c)]);
            }
            INFO("draw " << d << " vertex " << v);
            outside_bound += !tangent_within_bound(&got[4 * dst], double_tangent(mesh, draw, v, false));
            if (clr::draw_is_skinned(mesh, draw)) {
                ++skinned;
                node_matrix_within +=
                    tangent_within_bound(&got[4 * dst], double_tangent(mesh, draw, v, true));
            }
        }
    }
    CHECK(differing_posed == 0);
    CHECK(differing_oracle == 0);
    CHECK(outside_bound == 0);
    // The node matrix (what skinned tangents took before) puts no skinned tangent within the bound.
    CHECK(skinned == 10);
    CHECK(node_matrix_within == 0);

    // The mesh without TANGENT displacements pays 6 floats per target and vertex; the others 9.
    clr::SceneFeatures features;
    features.skinning = features.morphing = features.normal_maps = features.textures = true;
    CHECK(clr::pack_scene(scene, settings, features).morph_deltas.size() == (9 * 2 + 9 * 2 + 6 * 1) * 10);
    features.normal_maps = false;  // without normal maps nobody reads them: 6 floats throughout
    CHECK(clr::pack_scene(scene, settings, features).morph_deltas.size() == (6 * 2 + 6 * 2 + 6 * 1) * 10);
}

TEST_CASE(
    "vertex stage: a morph target's TANGENT displacements move the world tangent (control: "
    "without them it differs)",
    "[skinning][normal-maps][stages]") {
    clr::Scene scene = skinned_tangent_scene(false);
    clr::RenderSettings settings;
    settings.width = settings.height = 16;
    settings.light = clr::LightMode::Scene;
    const clr::View view = clr::make_view(scene, clr::kAutoCamera, 16, 16);
    clr::Renderer renderer(test_device());
    renderer.load(scene, settings);
    // Chosen weights, set through a pose: the tangent is TANGENT + w0 x displacement (target 1
    // has none), computed here from the mesh's own arrays, by the mirroring node matrix.
    const clr::Mesh& strip = scene.meshes[1];
    for (const std::vector<float>& weights :
         std::vector<std::vector<float>>{{0.25f, 1.0f}, {1.0f, 0.0f}, {-0.5f, 0.3f}}) {
        INFO("weights " << weights[0] << " " << weights[1]);
        scene.draws[1].morph_weights = weights;
        renderer.set_pose(scene);
        renderer.render(view);
        const std::vector<float> got = read_world_tangents(renderer);
        const size_t first = renderer.draw_records()[1].dst_vertex_offset;
        size_t outside = 0, control_within = 0;
        for (uint32_t v = 0; v < strip.positions.size(); ++v) {
            const glm::dvec3 t = glm::dvec3(strip.tangents[v]) +
                                 double(weights[0]) * glm::dvec3(strip.morph_targets[0].tangents[v]);
            const glm::dvec3 world(-t.x, t.y,
                                   t.z);  // the node's scale (-1, 1, 1); its translation moves no direction
            outside += !tangent_within_bound(&got[4 * (first + v)], glm::dvec4(world, -1.0));
            const glm::dvec3 unmorphed(-strip.tangents[v].x, strip.tangents[v].y, strip.tangents[v].z);
            control_within += tangent_within_bound(&got[4 * (first + v)], glm::dvec4(unmorphed, -1.0));
        }
        CHECK(outside == 0);
        CHECK(control_within == 0);
    }
}

TEST_CASE("a normal-mapped skinned and morphed mesh with --light scene matches the oracle",
          "[skinning][normal-maps][oracle]") {
    const clr::Scene scene = skinned_tangent_scene(true);
    clr::RenderSettings settings;
    settings.light = clr::LightMode::Scene;
    const int size = running_on_simulator() ? 24 : 96;
    const clr::View view = clr::make_view(scene, clr::kAutoCamera, size, size);
    const OracleComparison c = render_and_compare(scene, view, size, size, settings, kSceneColorTolerance);
    INFO(c.summary());
    CHECK(c.covered > size_t(size * size) / 10);
    CHECK(c.id_mismatches == 0);
    CHECK(c.nonfinite == 0);
    CHECK(c.color_mismatches == 0);
    CHECK(c.color_checked > size_t(size * size) / 10);
}

TEST_CASE(
    "AnimatedMorphCube's TANGENT displacements: the world tangent is TANGENT + sum w_i delta_i from "
    "the file",
    "[skinning][normal-maps]") {
    REQUIRE_SHARED_SCENES();
    const std::string file = scene_file("AnimatedMorphCube");
    REQUIRE(std::filesystem::exists(file));
    clr::Scene scene = clr::load_gltf(file);
    // The file read here: its accessors, and its node's rotation and scale.
    tinygltf::Model model;
    tinygltf::TinyGLTF parser;
    std::string err, warn;
    REQUIRE(parser.LoadASCIIFromFile(&model, &err, &warn, file));
    auto vectors = [&](int accessor_index, int components) {
        const tinygltf::Accessor& a = model.accessors[size_t(accessor_index)];
        const tinygltf::BufferView& view = model.bufferViews[size_t(a.bufferView)];
        REQUIRE(a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT);
        const size_t stride = view.byteStride ? view.byteStride : size_t(4 * components);
        std::vector<glm::dvec4> out(a.count);
        for (size_t i = 0; i < a.count; ++i)
            for (int c = 0; c < components; ++c) {
                float f;
                std::memcpy(&f,
                            &model.buffers[size_t(view.buffer)]
                                 .data[view.byteOffset + a.byteOffset + i * stride + size_t(4 * c)],
                            4);
                out[i][c] = f;
            }
        return out;
    };
    const tinygltf::Primitive& primitive = model.meshes[0].primitives[0];
    const std::vector<glm::dvec4> positions = vectors(primitive.attributes.at("POSITION"), 3),
                                  tangents = vectors(primitive.attributes.at("TANGENT"), 4);
    std::vector<std::vector<glm::dvec4>> deltas;
    for (const auto& target : primitive.targets) deltas.push_back(vectors(target.at("TANGENT"), 3));
    REQUIRE(deltas.size() == 2);
    const tinygltf::Node& node = model.nodes[0];
    REQUIRE(node.rotation.size() == 4);
    REQUIRE(node.scale.size() == 3);
    const glm::dmat3 world =
        glm::dmat3(glm::mat3_cast(
            glm::dquat(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]))) *
        glm::dmat3(glm::scale(glm::dmat4(1.0), glm::dvec3(node.scale[0], node.scale[1], node.scale[2])));
    // The loader keeps the file's vertex order here (NORMAL given: no de-indexing) and its target
    // TANGENTs; it drops TANGENT without a normal map, so the test gives the mesh one: the file's
    // TANGENT, UVs and a flat normal map.
    clr::Mesh& mesh = scene.meshes[0];
    REQUIRE(mesh.positions.size() == positions.size());
    for (size_t v = 0; v < positions.size(); ++v)
        REQUIRE(glm::dvec3(mesh.positions[v]) == glm::dvec3(positions[v]));
    for (size_t t = 0; t < 2; ++t) REQUIRE(mesh.morph_targets[t].tangents.size() == positions.size());
    mesh.tangents.clear();
    mesh.normal_texcoords.clear();
    for (size_t v = 0; v < positions.size(); ++v) {
        mesh.tangents.push_back(glm::vec4(glm::vec3(tangents[v]), tangents[v].w < 0.0 ? -1.0f : 1.0f));
        mesh.normal_texcoords.push_back(glm::vec2(float(v % 2), float(v / 2 % 2)));
    }
    scene.textures.push_back(tangent_test_texture(false));
    scene.materials[size_t(mesh.material)].normal_texture = int(scene.textures.size() - 1);

    clr::RenderSettings settings;
    settings.width = settings.height = 32;
    settings.light = clr::LightMode::Scene;
    const clr::View view = clr::make_view(scene, clr::kAutoCamera, 32, 32);
    clr::Renderer renderer(test_device());
    renderer.load(scene, settings);
    CHECK((renderer.draw_records()[0].flags & CLR_DRAW_MORPH_TANGENTS) != 0);
    // (The file's TANGENT displacements are all zero, so here they cannot move anything; the
    // synthetic strip's case above is the one that fails if they are not applied.)
    for (const std::vector<float>& weights :
         std::vector<std::vector<float>>{{0.0f, 0.0f}, {0.3f, 0.9f}, {1.0f, 0.5f}}) {
        INFO("weights " << weights[0] << " " << weights[1]);
        scene.draws[0].morph_weights = weights;
        renderer.set_pose(scene);
        renderer.render(view);
        const std::vector<float> got = read_world_tangents(renderer);
        size_t outside = 0, differing_posed = 0;
        for (uint32_t v = 0; v < positions.size(); ++v) {
            glm::dvec3 t(tangents[v]);
            for (size_t k = 0; k < 2; ++k) t += double(weights[k]) * glm::dvec3(deltas[k][v]);
            outside +=
                !tangent_within_bound(&got[4 * v], glm::dvec4(world * t, tangents[v].w < 0.0 ? -1.0 : 1.0));
            const glm::vec4 posed = clr::posed_tangent(mesh, scene.draws[0], v);
            for (int c = 0; c < 4; ++c) differing_posed += !same_bits(got[4 * v + size_t(c)], posed[c]);
        }
        CHECK(outside == 0);
        CHECK(differing_posed == 0);
    }
}

namespace {

// One counter-clockwise triangle about the origin, single-sided, whose node's scale steps from
// (1, 1, 1) at t = 0 to (-1, 1, 1) at t = 1 (a STEP animation): mirrored from t = 1 on.
clr::Scene mirroring_animation_scene() {
    TriangleGltf gltf;
    gltf.positions = {-0.5f, -0.5f, 0.0f, 0.5f, -0.5f, 0.0f, 0.0f, 0.5f, 0.0f};
    append<float>(gltf.extra, {0.0f, 1.0f});                           // key times, at 80
    append<float>(gltf.extra, {1.0f, 1.0f, 1.0f, -1.0f, 1.0f, 1.0f});  // scales, at 88
    gltf.accessors =
        ",{\"bufferView\":0,\"byteOffset\":80,\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\","
        "\"min\":[0],\"max\":[1]},{\"bufferView\":0,\"byteOffset\":88,\"componentType\":5126,\"count\":2,"
        "\"type\":\"VEC3\"}";
    gltf.material = "{\"pbrMetallicRoughness\":{\"roughnessFactor\":1.0}}";
    gltf.animations =
        "{\"samplers\":[{\"input\":3,\"output\":4,\"interpolation\":\"STEP\"}],\"channels\":[{\"sampler\":0,"
        "\"target\":{\"node\":0,\"path\":\"scale\"}}]}";
    gltf.file_name = "mirroring.gltf";
    clr::Scene scene = load_triangle(gltf);
    // Zero normals: shading and the normal pass take the posed triangle's geometric normal, which
    // the draw's mirroring flips back to the front face.
    scene.meshes[0].normals.assign(3, glm::vec3(0.0f));
    return scene;
}

}  // namespace

TEST_CASE("mirroring follows the pose: culling, shading and the normal pass at two times",
          "[skinning][animation][aov]") {
    clr::Scene scene = mirroring_animation_scene();
    REQUIRE(scene.animations.size() == 1);
    REQUIRE(!scene.materials[0].double_sided);
    const int size = 32;
    clr::RenderSettings settings;
    settings.width = settings.height = size;
    const clr::View view = identity_view();
    clr::pose_scene(scene, 0, 0.0f);
    clr::Renderer renderer(test_device());
    renderer.load(scene, settings);
    const clr::SceneAovTables tables(scene);  // once per load, as a batch keeps them
    // t = 0, t = 1 (mirrored), then t = 0 again: each re-posed on the one renderer.
    for (const float time : {0.0f, 1.0f, 0.0f}) {
        INFO("time " << time);
        clr::pose_scene(scene, 0, time);
        renderer.set_pose(scene);
        renderer.render(view);
        const bool mirrored = time == 1.0f;
        CHECK(((renderer.draw_records()[0].flags & CLR_DRAW_MIRRORED) != 0) == mirrored);
        CHECK((glm::determinant(glm::mat3(scene.draws[0].world)) < 0.0f) == mirrored);
        // The single-sided triangle stays front-facing: drawn at the centre.
        const std::vector<uint64_t> visibility = renderer.read_visibility();
        CHECK(triangle_of(visibility[size_t(size / 2) * size + size / 2]) == 0u);
        // Its posed corners wind clockwise when mirrored: the raw geometric normal points away.
        const std::vector<float> world = renderer.read_world_positions();
        const glm::vec3 p0(world[0], world[1], world[2]), p1(world[3], world[4], world[5]),
            p2(world[6], world[7], world[8]);
        CHECK(glm::cross(p1 - p0, p2 - p0).z * (mirrored ? -1.0f : 1.0f) > 0.0f);
        // The normal pass (tables from the load) faces the viewer, as the shading does.
        const clr::AovImages aovs = clr::read_aovs(renderer, view, tables, {clr::AovPass::Normal});
        const size_t centre = size_t(size / 2) * size + size / 2;
        CHECK(aovs.normal[3 * centre + 2] == Approx(1.0f));
        // Shading against the oracle of the pose at that time.
        const clr::ReferenceFrame ref = clr::reference_render(scene, view, settings);
        const OracleComparison c = compare_with_oracle(renderer, ref, kSceneColorTolerance);
        INFO(c.summary());
        CHECK(c.covered > 0);
        CHECK(c.id_mismatches == 0);
        CHECK(c.color_mismatches == 0);
    }
}
