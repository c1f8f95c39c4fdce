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
#include "scene/textures.h"

namespace clr {

struct RenderSettings;
struct SceneFeatures;

// An alpha-BLEND draw: its triangle range and world-space centre, sorted back to front per frame;
// `draw` is its index in Scene::draws (pack_pose places the centre again from it).
struct BlendDraw {
    uint32_t first_triangle, triangle_count;
    glm::vec3 centre;
    uint32_t draw;
};

// A mesh's object-space box (lowest, highest corner).
using MeshBox = std::pair<glm::vec3, glm::vec3>;

struct PackedScene {
    // Mesh vertex data laid end to end; draws refer to it by offsets. colors only when the
    // features have vertex colours, texcoords (3 slots per vertex) only when they have textures.
    // tangents (4 per vertex) only when the features have normal maps.
    std::vector<float> positions, normals, colors, texcoords, tangents;
    std::vector<uint32_t> indices;
    // Skinned meshes' joint numbers and weights (DrawRecord::skin_influences per vertex) and
    // morphed meshes' displacements (6 floats per target and vertex, 9 with TANGENT's:
    // CLR_DRAW_MORPH_TANGENTS), laid end to end.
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
    // The textures the material records' slots index, as colour or data, in record order.
    std::vector<TextureUse> texture_uses;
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

// Sets each textured slot's TextureSlot::sample_group to 1 + the lowest slot of its material that
// samples the same texels with the same weights (the same UV channel, textures of the same size,
// levels, wraps and filters), itself if none; 0 for untextured slots. Shading places the samples
// of a group once.
void assign_sample_groups(std::vector<MaterialRecord>& materials, const std::vector<TextureRecord>& textures);

// The records a pose changes, as pack_scene made them (the renderer keeps them between poses).
struct PoseRecords {
    std::vector<DrawRecord>& draws;
    std::vector<float>& joint_matrices;
    std::vector<float>& morph_weights;
    std::vector<LightRecord>& lights;
    std::vector<BlendDraw>& blend_draws;
};

// `scene` posed again (animation.h; the same meshes and draws as when packed): the draws'
// world, normal matrix and mirroring, the joint matrices, morph weights and lights, and the BLEND
// draws' centres (mesh_boxes: each mesh's box, for unskinned ones). Nothing a pose cannot change
// is packed or checked again: no vertex stream, index, material or mesh. Throws clr::Error like
// pose_draw_records, and for a light the pose puts at a non-finite place.
void pack_pose(const Scene& scene, const RenderSettings& settings, const std::vector<MeshBox>& mesh_boxes,
               PoseRecords pose);

// The parts of the draw records that follow the pose (world, normal matrix, mirroring) and the
// pose buffers. Throws clr::Error naming the draw when the pose does not fit what was packed
// (draws, vertex or joint counts, morph weight count) or gives it a NaN or infinite world or
// joint matrix or morph weight. (Weighted joints beyond the skin are refused by pack_scene.)
void pose_draw_records(const Scene& scene, std::vector<DrawRecord>& draws, std::vector<float>& joint_matrices,
                       std::vector<float>& morph_weights);

// The glTF metallic-roughness -> Blinn-Phong mapping of CONVENTIONS.md.
float specular_from_roughness(float roughness);
float shininess_from_roughness(float roughness);

}  // namespace clr
