// scene_packing.h: a scene laid out as the kernels' input buffers want it (clraster_types.h's
// records and flat vertex streams), before anything touches a device. Renderer::load packs, then
// uploads; the packing is plain host code, so it can be read and tested without OpenCL.
#pragma once

#include <cstdint>
#include <cstring>
#include <glm/glm.hpp>
#include <utility>
#include <vector>

#include "clraster_types.h"
#include "scene/scene.h"

namespace clr {

struct RenderSettings;
struct SceneFeatures;

// An alpha-BLEND draw: its triangle range and world-space centre, sorted back to front per frame.
struct BlendDraw {
    uint32_t first_triangle, triangle_count;
    glm::vec3 centre;
};

struct PackedScene {
    // Mesh vertex data laid end to end; draws refer to it by offsets. colors only when the
    // features have vertex colours, texcoords (3 slots per vertex) only when they have textures.
    // tangents (4 per vertex) only when the features have normal maps.
    std::vector<float> positions, normals, colors, texcoords, tangents;
    std::vector<uint32_t> indices;
    // Skinned meshes' joint numbers and weights (DrawRecord::skin_influences per vertex) and
    // morphed meshes' displacements (6 floats per target and vertex), laid end to end.
    std::vector<uint32_t> skin_joints;
    std::vector<float> skin_weights, morph_deltas;
    // The pose: joint matrices (16 floats each) and morph weights of every draw, per frame.
    std::vector<float> joint_matrices, morph_weights;
    std::vector<MaterialRecord> materials;  // one per (material, texture slots with UVs) in use
    std::vector<DrawRecord> draws;          // drawn node instances with primitives, in draw order
    // The draws of segments and points (CLR_DRAW_LINES / CLR_DRAW_POINTS), numbering their
    // segments and points 0 .. line_total - 1 for setup_lines.
    std::vector<LineDraw> line_draws;
    std::vector<LightRecord> lights;  // world-space scene lights (empty: the headlight)
    std::vector<BlendDraw> blend_draws;
    // The (texture, sRGB) pairs the material records' slots index, in record order.
    std::vector<std::pair<int, bool>> texture_uses;
    // Transformed vertices and primitives (triangles, segments and points: the primitive ids) of
    // all draws; line_total of those primitives are segments or points.
    uint32_t vertex_total = 0, triangle_total = 0, line_total = 0;
};

// Into the float arrays of clraster_types.h's records: a column-major 4x4 matrix, a vec3.
inline void copy_matrix(const glm::mat4& m, float* out) {
    std::memcpy(out, &m[0][0], 16 * sizeof(float));
}
inline void store3(float* out, glm::vec3 v) {
    out[0] = v.x;
    out[1] = v.y;
    out[2] = v.z;
}

// A mesh whose material's normal map applies (with scene lighting): UVs and tangents for it.
bool has_normal_map(const Mesh& mesh, const Material& material);

PackedScene pack_scene(const Scene& scene, const RenderSettings& settings, const SceneFeatures& features);
// What changes when the same scene is posed again (animation.h): draw records, lights and BLEND
// draws, and the material records they refer to; no vertex streams or indices.
PackedScene pack_pose(const Scene& scene, const RenderSettings& settings, const SceneFeatures& features);

// The parts of the draw records that follow the pose (world, normal matrix, mirroring) and the
// pose buffers, for `scene` posed again (same meshes and draws as when packed, joint counts
// included). Throws clr::Error naming the draw when the pose does not fit what was packed, or
// when a skinned vertex weights a joint its draw's skin lacks.
void pose_draw_records(const Scene& scene, std::vector<DrawRecord>& draws, std::vector<float>& joint_matrices,
                       std::vector<float>& morph_weights);

// The glTF metallic-roughness -> Blinn-Phong mapping of CONVENTIONS.md.
float specular_from_roughness(float roughness);
float shininess_from_roughness(float roughness);

}  // namespace clr
