// scene_packing.cpp: meshes to vertex streams and material records, node instances to draw
// records, KHR_lights_punctual lights to light records.
#include "pipeline/scene_packing.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "pipeline/renderer.h"
#include "pipeline/specialization.h"

namespace clr {

namespace {

// The three texture slots a material record has, and the UV set each reads.
constexpr int kSlots = 3;  // base colour, emissive, metallic-roughness

struct MeshUvSets {
    const std::vector<glm::vec2>* slot[kSlots];
};

// The headlight reads the base colour without KHR_texture_transform (CONVENTIONS.md).
MeshUvSets uv_sets(const Mesh& mesh, bool scene_lighting) {
    return {{scene_lighting || mesh.untransformed_texcoords.empty() ? &mesh.texcoords
                                                                    : &mesh.untransformed_texcoords,
             &mesh.emissive_texcoords, &mesh.roughness_texcoords}};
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
    }
}

// The record for `material` with only the slots in `slot_mask` textured; texture_record gives
// the index of a (texture, sRGB) pair in the texture table.
template <typename TextureRecordIndex>
MaterialRecord material_record(const Material& material, const int slot_texture[kSlots], int slot_mask,
                               TextureRecordIndex&& texture_record) {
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
    TextureSlot* slots[kSlots] = {&r.base_color_texture, &r.emissive_texture, &r.metallic_roughness_texture};
    for (int slot = 0; slot < kSlots; ++slot) {
        // Metallic-roughness is linear data; the colour slots are sRGB.
        slots[slot]->texture = (slot_mask >> slot & 1) ? texture_record(slot_texture[slot], slot != 2) : -1;
        slots[slot]->channel = uint32_t(slot);
    }
    return r;
}

struct MeshLayout {
    uint32_t vertex_offset = 0, index_offset = 0, material = 0;
};

// Vertex streams, indices and one material record per (material, textured slots) in use.
std::vector<MeshLayout> pack_meshes(const Scene& scene, const RenderSettings& settings,
                                    const SceneFeatures& features, PackedScene& out) {
    const bool scene_lighting = settings.light == LightMode::Scene;
    auto texture_record = [&](int texture, bool srgb) -> int {
        auto use = std::make_pair(texture, srgb);
        auto found = std::find(out.texture_uses.begin(), out.texture_uses.end(), use);
        if (found != out.texture_uses.end()) return int(found - out.texture_uses.begin());
        out.texture_uses.push_back(use);
        return int(out.texture_uses.size() - 1);
    };
    std::vector<MeshLayout> layout(scene.meshes.size());
    std::vector<std::pair<std::pair<int, int>, uint32_t>>
        material_variants;  // (material, slot mask) -> record
    for (size_t m = 0; m < scene.meshes.size(); ++m) {
        const Mesh& mesh = scene.meshes[m];
        layout[m].vertex_offset = uint32_t(out.positions.size() / 3);
        layout[m].index_offset = uint32_t(out.indices.size());
        const MeshUvSets uv = uv_sets(mesh, scene_lighting);
        append_vertices(mesh, uv, features, out);
        out.indices.insert(out.indices.end(), mesh.indices.begin(), mesh.indices.end());

        // Its material with only the slots it has UVs for (the glTF default material for
        // primitives without one).
        const Material material = mesh.material >= 0 ? scene.materials[size_t(mesh.material)] : Material{};
        const int slot_texture[kSlots] = {material.base_color_texture,
                                          scene_lighting ? material.emissive_texture : -1,
                                          scene_lighting ? material.metallic_roughness_texture : -1};
        int mask = 0;
        for (int slot = 0; slot < kSlots; ++slot)
            if (slot_texture[slot] >= 0 && !uv.slot[slot]->empty() && features.textures) mask |= 1 << slot;
        const auto key = std::make_pair(mesh.material, mask);
        auto found = std::find_if(material_variants.begin(), material_variants.end(),
                                  [&](const auto& entry) { return entry.first == key; });
        if (found != material_variants.end()) {
            layout[m].material = found->second;
            continue;
        }
        layout[m].material = uint32_t(out.materials.size());
        material_variants.push_back({key, layout[m].material});
        out.materials.push_back(material_record(material, slot_texture, mask, texture_record));
    }
    return layout;
}

// One draw record per node instance of a mesh with primitives, the BLEND draws' ranges, and the
// line and point draws' table. Every topology shares the primitive numbering, in draw order.
void pack_draws(const Scene& scene, const std::vector<MeshLayout>& layout, const SceneFeatures& features,
                PackedScene& out) {
    for (const Draw& d : scene.draws) {
        const Mesh& mesh = scene.meshes[size_t(d.mesh)];
        if (mesh.indices.empty()) continue;
        DrawRecord r{};
        copy_matrix(d.world, r.world);
        const glm::mat3 linear(d.world);
        const glm::mat3 normal_matrix = glm::transpose(glm::inverse(linear));
        for (int c = 0; c < 3; ++c) store3(&r.normal_matrix[4 * c], normal_matrix[c]);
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
        r.flags = glm::determinant(linear) < 0.0f ? CLR_DRAW_MIRRORED : 0u;
        if (mesh.topology != Topology::Triangles) {
            // Lines and points are opaque whatever their material's alpha mode (README).
            r.flags |= mesh.topology == Topology::Lines ? CLR_DRAW_LINES : CLR_DRAW_POINTS;
            out.line_draws.push_back({uint32_t(out.draws.size()), out.line_total, 0u, 0u});
            out.line_total += r.triangle_count;
        } else if (features.blend && out.materials[r.material].alpha_mode == CLR_ALPHA_BLEND) {
            glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
            for (const glm::vec3& v : mesh.positions) {
                lo = glm::min(lo, v);
                hi = glm::max(hi, v);
            }
            out.blend_draws.push_back({out.triangle_total, r.triangle_count,
                                       glm::vec3(d.world * glm::vec4((lo + hi) * 0.5f, 1.0f))});
        }
        out.vertex_total += r.vertex_count;
        out.triangle_total += r.triangle_count;
        out.draws.push_back(r);
    }
}

void pack_lights(const Scene& scene, const RenderSettings& settings, PackedScene& out) {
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
        out.lights.push_back(r);
    }
}

}  // namespace

float specular_from_roughness(float roughness) {
    return 0.04f * (1.0f - std::clamp(roughness, 0.0f, 1.0f));
}

float shininess_from_roughness(float roughness) {
    double r = std::clamp(double(roughness), 0.0, 1.0);
    return float(std::clamp(2.0 / std::max(r * r * r * r, 1e-8) - 2.0, 1.0, 10000.0));
}

PackedScene pack_scene(const Scene& scene, const RenderSettings& settings, const SceneFeatures& features) {
    PackedScene out;
    const std::vector<MeshLayout> layout = pack_meshes(scene, settings, features, out);
    pack_draws(scene, layout, features, out);
    pack_lights(scene, settings, out);
    return out;
}

}  // namespace clr
