// scene_packing.cpp: meshes to vertex streams and material records, node instances to draw
// records, KHR_lights_punctual lights to light records.
#include "pipeline/scene_packing.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

#include "common/error.h"
#include "pipeline/renderer.h"
#include "pipeline/specialization.h"
#include "scene/posed_geometry.h"

namespace clr {

namespace {

// The texture slots a material record has, and the UV set each reads.
constexpr int kSlots = CLR_UV_SLOTS;  // base colour, emissive, metallic-roughness, normal, occlusion

struct MeshUvSets {
    const std::vector<glm::vec2>* slot[kSlots];
};

// The headlight reads the base colour without KHR_texture_transform (CONVENTIONS.md).
MeshUvSets uv_sets(const Mesh& mesh, bool scene_lighting) {
    return {{scene_lighting || mesh.untransformed_texcoords.empty() ? &mesh.texcoords
                                                                    : &mesh.untransformed_texcoords,
             &mesh.emissive_texcoords, &mesh.roughness_texcoords, &mesh.normal_texcoords,
             &mesh.occlusion_texcoords}};
}

void append_vertices(const Mesh& mesh, const MeshUvSets& uv, const SceneFeatures& features,
                     PackedScene& out) {
    for (size_t v = 0; v < mesh.positions.size(); ++v) {
        out.positions.insert(out.positions.end(),
                             {mesh.positions[v].x, mesh.positions[v].y, mesh.positions[v].z});
        out.normals.insert(out.normals.end(), {mesh.normals[v].x, mesh.normals[v].y, mesh.normals[v].z});
        if (features.vertex_colors) {
            glm::vec4 c = mesh.colors.empty() ? glm::vec4(1.0f) : mesh.colors[v];
            out.colors.insert(out.colors.end(), {c.r, c.g, c.b, c.a});
        }
        if (features.textures)
            for (int slot = 0; slot < kSlots; ++slot) {
                glm::vec2 t = uv.slot[slot]->empty() ? glm::vec2(0.0f) : (*uv.slot[slot])[v];
                out.texcoords.insert(out.texcoords.end(), {t.x, t.y});
            }
        if (features.normal_maps) {
            // Meshes without a normal map still get a frame: shading never reads it.
            glm::vec4 t = mesh.tangents.empty() ? glm::vec4(1.0f, 0.0f, 0.0f, 1.0f) : mesh.tangents[v];
            out.tangents.insert(out.tangents.end(), {t.x, t.y, t.z, t.w});
        }
    }
}

// The channels of its texture each slot's shading reads (kernels/surface.cl, shade_spans.cl):
// base colour RGBA, emissive RGB, roughness in G (metallic, B, is not read), the normal's RGB,
// occlusion in R. Data textures store only these (scene/textures.h).
constexpr uint32_t kSlotChannels[kSlots] = {kChannelR | kChannelG | kChannelB | kChannelA,
                                            kChannelR | kChannelG | kChannelB, kChannelG,
                                            kChannelR | kChannelG | kChannelB, kChannelR};

// A material record's texture slots in slot order (base colour, emissive, metallic-roughness,
// normal, occlusion: kSlotChannels' order).
std::array<TextureSlot*, kSlots> slots_of(MaterialRecord& r) {
    return {&r.base_color_texture, &r.emissive_texture, &r.metallic_roughness_texture, &r.normal_texture,
            &r.occlusion_texture};
}

// The record for `material` with only the slots in `slot_mask` textured; texture_record gives
// the index of a texture read as colour (sRGB) or as data, and the channels the slot reads, in the
// texture table.
template <typename TextureRecordIndex>
MaterialRecord material_record(const Material& material, const int slot_texture[kSlots], int slot_mask,
                               const uint32_t slot_channel[kSlots], TextureRecordIndex&& texture_record) {
    MaterialRecord r{};
    std::memcpy(r.base_color, &material.base_color[0], sizeof r.base_color);
    store3(r.emissive, material.emissive);
    r.specular = specular_from_roughness(material.roughness);
    r.shininess = shininess_from_roughness(material.roughness);
    r.roughness = material.roughness;
    r.alpha_cutoff = material.alpha_cutoff;
    r.alpha_mode = material.alpha_mode == AlphaMode::Mask    ? CLR_ALPHA_MASK
                   : material.alpha_mode == AlphaMode::Blend ? CLR_ALPHA_BLEND
                                                             : CLR_ALPHA_OPAQUE;
    r.flags =
        (material.double_sided ? CLR_MATERIAL_DOUBLE_SIDED : 0u) | (material.unlit ? CLR_MATERIAL_UNLIT : 0u);
    r.normal_scale = material.normal_scale;
    r.occlusion_strength = material.occlusion_strength;
    const std::array<TextureSlot*, kSlots> slots = slots_of(r);
    for (int slot = 0; slot < kSlots; ++slot) {
        // Base colour and emissive are sRGB colours; the other maps are linear data.
        slots[slot]->texture =
            (slot_mask >> slot & 1) ? texture_record(slot_texture[slot], slot < 2, kSlotChannels[slot]) : -1;
        slots[slot]->channel = slot_channel[slot];
    }
    return r;
}

// Two UV sets of the same length with the same bits (glm's == would call -0 and 0 equal).
bool same_floats(const std::vector<glm::vec2>& a, const std::vector<glm::vec2>& b) {
    return a.size() == b.size() &&
           (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof a[0]) == 0);
}

struct MeshLayout {
    uint32_t vertex_offset = 0, index_offset = 0, material = 0;
    uint32_t skin_offset = 0, morph_offset = 0;
    bool morph_tangents = false;  // its deltas carry TANGENT's: 9 floats per target and vertex
};

// Joint numbers and weights per vertex (JOINTS_0 then JOINTS_1), and each target's position and
// normal displacements (zeros where the target has none), target-major; the tangent's too where
// the mesh has TANGENT displacements and the scene normal maps (only those meshes pay for them).
void append_deformation(const Mesh& mesh, const SceneFeatures& features, MeshLayout& layout,
                        PackedScene& out) {
    const uint32_t influences = skin_influences(mesh);
    layout.skin_offset = uint32_t(out.skin_joints.size());
    for (size_t v = 0; v < mesh.positions.size() && influences > 0; ++v)
        for (uint32_t k = 0; k < influences; ++k) {
            out.skin_joints.push_back(mesh.joints[k / 4][v][int(k % 4)]);
            out.skin_weights.push_back(mesh.weights[k / 4][v][int(k % 4)]);
        }
    layout.morph_offset = uint32_t(out.morph_deltas.size());
    layout.morph_tangents = features.normal_maps && has_tangent_deltas(mesh);
    for (const MorphTarget& target : mesh.morph_targets)
        for (size_t v = 0; v < mesh.positions.size(); ++v) {
            const glm::vec3 dp = target.positions.empty() ? glm::vec3(0.0f) : target.positions[v];
            const glm::vec3 dn = target.normals.empty() ? glm::vec3(0.0f) : target.normals[v];
            out.morph_deltas.insert(out.morph_deltas.end(), {dp.x, dp.y, dp.z, dn.x, dn.y, dn.z});
            if (!layout.morph_tangents) continue;
            const glm::vec3 dt = target.tangents.empty() ? glm::vec3(0.0f) : target.tangents[v];
            out.morph_deltas.insert(out.morph_deltas.end(), {dt.x, dt.y, dt.z});
        }
}

// Vertex streams, deformation streams and indices (unless only the layout is wanted), and one
// material record per (material, textured slots) in use.
std::vector<MeshLayout> pack_meshes(const Scene& scene, const RenderSettings& settings,
                                    const SceneFeatures& features, bool with_vertices, PackedScene& out) {
    const bool scene_lighting = settings.light == LightMode::Scene;
    // One record per (texture, colour or data): a data record holds the channels of every slot
    // that reads it, whichever material's.
    auto texture_record = [&](int texture, bool srgb, uint32_t channels) -> int {
        auto found = std::find_if(out.texture_uses.begin(), out.texture_uses.end(), [&](const TextureUse& u) {
            return u.texture == texture && u.srgb == srgb;
        });
        if (found != out.texture_uses.end()) {
            found->channels |= channels;
            return int(found - out.texture_uses.begin());
        }
        out.texture_uses.push_back({texture, srgb, channels});
        return int(out.texture_uses.size() - 1);
    };
    std::vector<MeshLayout> layout(scene.meshes.size());
    std::vector<std::pair<std::pair<std::pair<int, int>, uint32_t>, uint32_t>>
        material_variants;  // (material, slot mask, slot channels) -> record
    uint32_t vertex_offset = 0, index_offset = 0;
    for (size_t m = 0; m < scene.meshes.size(); ++m) {
        const Mesh& mesh = scene.meshes[m];
        layout[m].vertex_offset = vertex_offset;
        layout[m].index_offset = index_offset;
        vertex_offset += uint32_t(mesh.positions.size());
        index_offset += uint32_t(mesh.indices.size());
        const MeshUvSets uv = uv_sets(mesh, scene_lighting);
        if (with_vertices) {
            append_vertices(mesh, uv, features, out);
            if (features.skinning || features.morphing) append_deformation(mesh, features, layout[m], out);
            out.indices.insert(out.indices.end(), mesh.indices.begin(), mesh.indices.end());
        }

        // Its material with only the slots it has UVs for (the glTF default material for
        // primitives without one).
        const Material material = mesh.material >= 0 ? scene.materials[size_t(mesh.material)] : Material{};
        // The headlight ignores every map but the base colour (CONVENTIONS.md).
        const int slot_texture[kSlots] = {
            material.base_color_texture, scene_lighting ? material.emissive_texture : -1,
            scene_lighting ? material.metallic_roughness_texture : -1,
            scene_lighting && features.normal_maps && has_normal_map(mesh, material) ? material.normal_texture
                                                                                     : -1,
            scene_lighting ? material.occlusion_texture : -1};
        int mask = 0;
        for (int slot = 0; slot < kSlots; ++slot)
            if (slot_texture[slot] >= 0 && !uv.slot[slot]->empty() && features.textures) mask |= 1 << slot;
        // Slots whose UVs are the same floats read one channel: shading then finds their samples
        // at the same places (assign_sample_groups).
        uint32_t channel[kSlots], channel_key = 0;
        for (int slot = 0; slot < kSlots; ++slot) {
            channel[slot] = uint32_t(slot);
            for (int other = 0; other < slot; ++other)
                if (same_floats(*uv.slot[other], *uv.slot[slot])) {
                    channel[slot] = uint32_t(other);
                    break;
                }
            channel_key |= channel[slot] << (3 * slot);
        }
        const auto key = std::make_pair(std::make_pair(mesh.material, mask), channel_key);
        auto found = std::find_if(material_variants.begin(), material_variants.end(),
                                  [&](const auto& entry) { return entry.first == key; });
        if (found != material_variants.end()) {
            layout[m].material = found->second;
            continue;
        }
        layout[m].material = uint32_t(out.materials.size());
        material_variants.push_back({key, layout[m].material});
        out.materials.push_back(material_record(material, slot_texture, mask, channel, texture_record));
    }
    return layout;
}

MeshBox mesh_box(const Mesh& mesh) {
    glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
    for (const glm::vec3& v : mesh.positions) {
        lo = glm::min(lo, v);
        hi = glm::max(hi, v);
    }
    return {lo, hi};
}

// Where a BLEND draw sorts: its mesh box's centre placed by the draw's world, or for a skinned
// draw, which its skin places, the centre of its posed vertices' box.
glm::vec3 blend_centre(const Mesh& mesh, const Draw& d, bool skinned, const MeshBox& box) {
    if (!skinned) return glm::vec3(d.world * glm::vec4((box.first + box.second) * 0.5f, 1.0f));
    glm::vec3 lo(std::numeric_limits<float>::max()), hi(-lo);
    for (uint32_t v = 0; v < uint32_t(mesh.positions.size()); ++v) {
        const glm::vec3 p = posed_position(mesh, d, v);
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    return (lo + hi) * 0.5f;
}

// One draw record per node instance of a mesh with primitives, the BLEND draws' ranges, and the
// line and point draws' table. Every topology shares the primitive numbering, in draw order.
void pack_draws(const Scene& scene, const std::vector<MeshLayout>& layout, const SceneFeatures& features,
                PackedScene& out) {
    for (const Draw& d : scene.draws) {
        const Mesh& mesh = scene.meshes[size_t(d.mesh)];
        if (mesh.indices.empty()) continue;
        DrawRecord r{};
        r.src_vertex_offset = layout[size_t(d.mesh)].vertex_offset;
        r.dst_vertex_offset = out.vertex_total;
        r.vertex_count = uint32_t(mesh.positions.size());
        r.src_index_offset = layout[size_t(d.mesh)].index_offset;
        r.dst_triangle_offset = out.triangle_total;
        const uint32_t per_primitive = mesh.topology == Topology::Triangles ? 3
                                       : mesh.topology == Topology::Lines   ? 2
                                                                            : 1;
        r.triangle_count = uint32_t(mesh.indices.size() / per_primitive);
        r.material = layout[size_t(d.mesh)].material;
        r.flags = mesh.flat_normals ? CLR_DRAW_FLAT_NORMALS : 0u;
        if (features.skinning && draw_is_skinned(mesh, d)) {
            r.skin_influences = skin_influences(mesh);
            r.skin_offset = layout[size_t(d.mesh)].skin_offset;
            r.joint_offset = uint32_t(out.joint_matrices.size() / 16);
            out.joint_matrices.resize(out.joint_matrices.size() + 16 * d.joint_matrices.size());
        }
        if (features.morphing && !mesh.morph_targets.empty()) {
            r.morph_targets = uint32_t(mesh.morph_targets.size());
            r.morph_offset = layout[size_t(d.mesh)].morph_offset;
            if (layout[size_t(d.mesh)].morph_tangents) r.flags |= CLR_DRAW_MORPH_TANGENTS;
            r.morph_weight_offset = uint32_t(out.morph_weights.size());
            out.morph_weights.resize(out.morph_weights.size() + mesh.morph_targets.size());
        }
        if (mesh.topology != Topology::Triangles) {
            // Lines and points are opaque whatever their material's alpha mode (README).
            r.flags |= mesh.topology == Topology::Lines ? CLR_DRAW_LINES : CLR_DRAW_POINTS;
            out.line_draws.push_back({uint32_t(out.draws.size()), out.line_total, 0u, 0u});
            out.line_total += r.triangle_count;
        } else if (features.blend && out.materials[r.material].alpha_mode == CLR_ALPHA_BLEND) {
            out.blend_draws.push_back({out.triangle_total, r.triangle_count,
                                       blend_centre(mesh, d, r.skin_influences > 0, mesh_box(mesh)),
                                       uint32_t(&d - scene.draws.data())});
        }
        out.vertex_total += r.vertex_count;
        out.triangle_total += r.triangle_count;
        out.draws.push_back(r);
    }
}

void pack_lights(const Scene& scene, const RenderSettings& settings, std::vector<LightRecord>& lights) {
    lights.clear();
    if (settings.light != LightMode::Scene) return;
    for (const Light& l : scene.lights) {
        LightRecord r{};
        r.type = l.type == Light::Type::Directional ? CLR_LIGHT_DIRECTIONAL
                 : l.type == Light::Type::Point     ? CLR_LIGHT_POINT
                                                    : CLR_LIGHT_SPOT;
        store3(r.position, l.position);
        // Directional lights store the direction towards the light; spots their axis.
        store3(r.direction, l.type == Light::Type::Directional ? -glm::normalize(l.direction)
                                                               : glm::normalize(l.direction));
        r.range = l.range;
        store3(r.radiance, l.color * l.intensity);
        r.cos_inner = std::cos(l.inner_cone);
        r.cos_outer = std::cos(l.outer_cone);
        store3(r.attenuation,
               l.type == Light::Type::Directional ? glm::vec3(1.0f, 0.0f, 0.0f) : settings.attenuation);
        lights.push_back(r);
    }
}

// Every skinned vertex's weighted joints lie in its draw's skin (checked once, at load: a pose
// changes neither the meshes nor, as pose_draw_records checks, the number of joints).
void check_skin_joints(const Scene& scene, const std::vector<DrawRecord>& draws) {
    size_t record = 0;
    for (size_t index = 0; index < scene.draws.size(); ++index) {
        const Draw& d = scene.draws[index];
        const Mesh& mesh = scene.meshes[size_t(d.mesh)];
        if (mesh.indices.empty()) continue;
        const DrawRecord& r = draws[record++];
        const size_t joints = d.joint_matrices.size();
        for (size_t v = 0; v < mesh.positions.size() && r.skin_influences > 0; ++v)
            for (uint32_t k = 0; k < r.skin_influences; ++k) {
                const uint32_t joint = mesh.joints[k / 4][v][int(k % 4)];
                if (mesh.weights[k / 4][v][int(k % 4)] != 0.0f && joint >= joints)
                    throw Error(scene.source + ": draw " + std::to_string(index) + " (mesh '" + mesh.name +
                                "'): vertex " + std::to_string(v) + " weights joint " +
                                std::to_string(joint) + " (JOINTS_" + std::to_string(k / 4) +
                                "), beyond its skin's " + std::to_string(joints) + " joints");
            }
    }
}

bool finite(const glm::mat4& m) {
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            if (!std::isfinite(m[c][r])) return false;
    return true;
}

bool finite(glm::vec3 v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

}  // namespace

bool has_normal_map(const Mesh& mesh, const Material& material) {
    return material.normal_texture >= 0 && !mesh.normal_texcoords.empty() &&
           mesh.tangents.size() == mesh.positions.size();
}

float specular_from_roughness(float roughness) {
    return 0.04f * (1.0f - std::clamp(roughness, 0.0f, 1.0f));
}

float shininess_from_roughness(float roughness) {
    double r = std::clamp(double(roughness), 0.0, 1.0);
    return float(std::clamp(2.0 / std::max(r * r * r * r, 1e-8) - 2.0, 1.0, 10000.0));
}

void assign_sample_groups(std::vector<MaterialRecord>& materials,
                          const std::vector<TextureRecord>& textures) {
    auto same_places = [&](const TextureSlot& a, const TextureSlot& b) {
        const TextureRecord &x = textures[size_t(a.texture)], &y = textures[size_t(b.texture)];
        return a.channel == b.channel && x.width == y.width && x.height == y.height && x.levels == y.levels &&
               x.wrap_s == y.wrap_s && x.wrap_t == y.wrap_t && x.min_filter == y.min_filter &&
               x.mag_filter == y.mag_filter;
    };
    for (MaterialRecord& m : materials) {
        const std::array<TextureSlot*, kSlots> slots = slots_of(m);
        for (int k = 0; k < kSlots; ++k) {
            slots[k]->sample_group = 0;
            if (slots[k]->texture < 0) continue;
            int lowest = 0;  // the first textured slot with the same places: k itself at the latest
            while (slots[lowest]->texture < 0 || !same_places(*slots[lowest], *slots[k])) ++lowest;
            slots[k]->sample_group = uint32_t(lowest + 1);
        }
    }
}

PackedScene pack_scene(const Scene& scene, const RenderSettings& settings, const SceneFeatures& features) {
    PackedScene out;
    const std::vector<MeshLayout> layout = pack_meshes(scene, settings, features, true, out);
    pack_draws(scene, layout, features, out);
    check_skin_joints(scene, out.draws);
    pose_draw_records(scene, out.draws, out.joint_matrices, out.morph_weights);
    pack_lights(scene, settings, out.lights);
    return out;
}

void pack_pose(const Scene& scene, const RenderSettings& settings, const std::vector<MeshBox>& mesh_boxes,
               PoseRecords pose) {
    // Every check before anything is written: a refused pose leaves the last one whole.
    for (size_t l = 0; l < scene.lights.size() && settings.light == LightMode::Scene; ++l)
        if (!finite(scene.lights[l].position) || !finite(scene.lights[l].direction))
            throw Error(scene.source + ": light " + std::to_string(l) +
                        ": the pose gives it a NaN or infinite position or direction");
    pose_draw_records(scene, pose.draws, pose.joint_matrices, pose.morph_weights);
    pack_lights(scene, settings, pose.lights);
    for (BlendDraw& b : pose.blend_draws) {
        const Draw& d = scene.draws[b.draw];
        const Mesh& mesh = scene.meshes[size_t(d.mesh)];
        b.centre = blend_centre(mesh, d, draw_is_skinned(mesh, d), mesh_boxes[size_t(d.mesh)]);
    }
}

void pose_draw_records(const Scene& scene, std::vector<DrawRecord>& draws, std::vector<float>& joint_matrices,
                       std::vector<float>& morph_weights) {
    // Two passes: the checks, then (nothing refused) the writes.
    for (const bool write : {false, true}) {
        size_t record = 0;
        for (size_t index = 0; index < scene.draws.size(); ++index) {
            const Draw& d = scene.draws[index];
            if (d.mesh < 0 || size_t(d.mesh) >= scene.meshes.size())
                throw Error(scene.source + ": draw " + std::to_string(index) + " refers to mesh " +
                            std::to_string(d.mesh) + " of " + std::to_string(scene.meshes.size()));
            const Mesh& mesh = scene.meshes[size_t(d.mesh)];
            if (mesh.indices.empty()) continue;
            auto what = [&] {
                return scene.source + ": draw " + std::to_string(index) + " (mesh '" + mesh.name + "')";
            };
            if (record >= draws.size() || draws[record].vertex_count != mesh.positions.size())
                throw Error(what() + ": the posed scene's draws differ from the scene loaded");
            DrawRecord& r = draws[record++];
            const size_t joints = d.joint_matrices.size();
            if (!write) {
                if (!finite(d.world))
                    throw Error(what() + ": the pose gives it a NaN or infinite world matrix");
                if (r.skin_influences > 0) {
                    // The matrices packed for it: up to the next skinned draw's, or the end.
                    size_t reserved_end = joint_matrices.size() / 16;
                    for (size_t next = record; next < draws.size(); ++next)
                        if (draws[next].skin_influences > 0) {
                            reserved_end = draws[next].joint_offset;
                            break;
                        }
                    if (size_t(r.joint_offset) + joints != reserved_end)
                        throw Error(what() + ": its skin has " + std::to_string(joints) +
                                    " joint matrices, not the " +
                                    std::to_string(reserved_end - r.joint_offset) + " of the scene loaded");
                    for (size_t j = 0; j < joints; ++j)
                        if (!finite(d.joint_matrices[j]))
                            throw Error(what() + ": the pose gives joint " + std::to_string(j) +
                                        " a NaN or infinite matrix");
                }
                if (r.morph_targets > 0 && !d.morph_weights.empty() &&
                    d.morph_weights.size() != r.morph_targets)
                    throw Error(what() + ": " + std::to_string(d.morph_weights.size()) +
                                " morph weights for " + std::to_string(r.morph_targets) + " morph targets");
                for (uint32_t t = 0; t < r.morph_targets; ++t)
                    if (!std::isfinite(morph_weight(mesh, d, t)))
                        throw Error(what() + ": morph weight " + std::to_string(t) + " is NaN or infinite");
                continue;
            }
            copy_matrix(d.world, r.world);
            const glm::mat3 linear(d.world);
            const glm::mat3 normal_matrix = glm::transpose(glm::inverse(linear));
            for (int c = 0; c < 3; ++c) store3(&r.normal_matrix[4 * c], normal_matrix[c]);
            r.flags =
                (r.flags & ~CLR_DRAW_MIRRORED) | (glm::determinant(linear) < 0.0f ? CLR_DRAW_MIRRORED : 0u);
            for (size_t j = 0; j < joints && r.skin_influences > 0; ++j)
                copy_matrix(d.joint_matrices[j], &joint_matrices[16 * (r.joint_offset + j)]);
            for (uint32_t t = 0; t < r.morph_targets; ++t)
                morph_weights[r.morph_weight_offset + t] = morph_weight(mesh, d, t);
        }
        if (record != draws.size())
            throw Error(scene.source + ": the posed scene has " + std::to_string(record) +
                        " draws where the loaded one has " + std::to_string(draws.size()));
    }
}

}  // namespace clr
