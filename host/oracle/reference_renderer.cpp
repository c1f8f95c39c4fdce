// reference_renderer.cpp: the oracle's driver (see reference_renderer.h for what it promises): the
// scene laid out as Renderer::load lays it out, then each stage of host/oracle/ in turn. Plain loops over
// triangles and pixels; nothing here is shared with the kernels.
#include "oracle/reference_renderer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "scene/posed_geometry.h"

namespace clr {

ReferenceFrame reference_render(const Scene& scene, const View& view, const RenderSettings& settings) {
    const int width = settings.width, height = settings.height;
    const bool scene_lighting = settings.light == LightMode::Scene;
    ReferenceFrame frame;
    frame.width = width;
    frame.height = height;
    ReferenceShadingState& shading = frame.shading;
    shading.width = width;
    shading.height = height;

    // What the scene uses, as drawn: meshes without indices are not drawn.
    auto material_of = [&](const Mesh& mesh) {
        return mesh.material >= 0 ? scene.materials[size_t(mesh.material)] : Material{};
    };
    bool any_colors = false, any_emissive = false, any_normal_maps = false;
    // A normal map applies with scene lighting where the mesh has its UVs and tangents (the
    // loader's, TANGENT or generated: the same tangents the renderer uploads).
    auto normal_map_applies = [&](const Mesh& mesh, const Material& m) {
        return scene_lighting && m.normal_texture >= 0 && !mesh.normal_texcoords.empty() &&
               mesh.tangents.size() == mesh.positions.size();
    };
    for (const Draw& d : scene.draws) {
        const Mesh& mesh = scene.meshes[size_t(d.mesh)];
        if (mesh.indices.empty()) continue;
        Material m = material_of(mesh);
        any_colors = any_colors || (scene_lighting && !mesh.colors.empty());
        any_normal_maps = any_normal_maps || normal_map_applies(mesh, m);
        any_emissive = any_emissive || (scene_lighting &&
                                        (m.emissive.x > 0.0f || m.emissive.y > 0.0f || m.emissive.z > 0.0f));
    }

    // Scene data laid end to end, each mesh once; one material per mesh with the texture slots it
    // has UVs for (emissive and metallicRoughness only with scene lighting).
    std::vector<float> positions, normals, tangents;
    std::vector<uint32_t> indices, mesh_vertex_offset, mesh_index_offset;
    std::vector<std::pair<int, bool>> texture_uses;  // (scene texture, sRGB) -> shading.textures
    auto texture_slot = [&](int texture, bool srgb) {
        for (size_t i = 0; i < texture_uses.size(); ++i)
            if (texture_uses[i] == std::make_pair(texture, srgb)) return int(i);
        texture_uses.emplace_back(texture, srgb);
        shading.textures.push_back(reference_texture(scene.textures[size_t(texture)], srgb));
        return int(texture_uses.size() - 1);
    };
    std::vector<ReferenceSetupMaterial> setup_materials;
    // Skin and morph streams in the device's layout (clraster_types.h).
    ReferenceDeformation deformation;
    std::vector<uint32_t> mesh_skin_offset, mesh_morph_offset;
    std::vector<char> line_mask_discards;  // per material record: MASK with a factor below the cutoff
    for (const Mesh& mesh : scene.meshes) {
        mesh_vertex_offset.push_back(uint32_t(positions.size() / 3));
        mesh_index_offset.push_back(uint32_t(indices.size()));
        mesh_skin_offset.push_back(uint32_t(deformation.skin_joints.size()));
        const uint32_t influences = skin_influences(mesh);
        for (size_t v = 0; v < mesh.positions.size() && influences > 0; ++v)
            for (uint32_t k = 0; k < influences; ++k) {
                deformation.skin_joints.push_back(mesh.joints[k / 4][v][int(k % 4)]);
                deformation.skin_weights.push_back(mesh.weights[k / 4][v][int(k % 4)]);
            }
        mesh_morph_offset.push_back(uint32_t(deformation.morph_deltas.size() / 6));
        for (const MorphTarget& target : mesh.morph_targets)
            for (size_t v = 0; v < mesh.positions.size(); ++v)
                for (const std::vector<glm::vec3>* deltas : {&target.positions, &target.normals})
                    for (int c = 0; c < 3; ++c)
                        deformation.morph_deltas.push_back(deltas->empty() ? 0.0f : (*deltas)[v][c]);
        // The headlight reproduces CONVENTIONS.md, which ignores KHR_texture_transform.
        const bool untransformed =
            settings.light == LightMode::Headlight && !mesh.untransformed_texcoords.empty();
        const std::vector<glm::vec2>* uv[CLR_UV_SLOTS] = {
            untransformed ? &mesh.untransformed_texcoords : &mesh.texcoords, &mesh.emissive_texcoords,
            &mesh.roughness_texcoords, &mesh.normal_texcoords, &mesh.occlusion_texcoords};
        for (size_t v = 0; v < mesh.positions.size(); ++v) {
            for (int c = 0; c < 3; ++c) {
                positions.push_back(mesh.positions[v][c]);
                normals.push_back(mesh.normals[v][c]);
            }
            glm::vec4 color = mesh.colors.empty() ? glm::vec4(1.0f) : mesh.colors[v];
            for (int c = 0; c < 4; ++c) shading.colors.push_back(color[c]);
            glm::vec4 tangent = mesh.tangents.empty() ? glm::vec4(1.0f, 0.0f, 0.0f, 1.0f) : mesh.tangents[v];
            for (int c = 0; c < 4; ++c) tangents.push_back(tangent[c]);
            for (int slot = 0; slot < CLR_UV_SLOTS; ++slot) {
                glm::vec2 t = uv[slot]->empty() ? glm::vec2(0.0f) : (*uv[slot])[v];
                shading.texcoords.push_back(t.x);
                shading.texcoords.push_back(t.y);
            }
        }
        indices.insert(indices.end(), mesh.indices.begin(), mesh.indices.end());

        const Material material = material_of(mesh);
        ReferenceMaterial r = reference_material(material);
        int slot_texture[CLR_UV_SLOTS] = {material.base_color_texture,
                                          scene_lighting ? material.emissive_texture : -1,
                                          scene_lighting ? material.metallic_roughness_texture : -1,
                                          normal_map_applies(mesh, material) ? material.normal_texture : -1,
                                          scene_lighting ? material.occlusion_texture : -1};
        int* slot_index[CLR_UV_SLOTS] = {&r.base_color_texture, &r.emissive_texture,
                                         &r.metallic_roughness_texture, &r.normal_texture,
                                         &r.occlusion_texture};
        for (int slot = 0; slot < CLR_UV_SLOTS; ++slot)
            if (slot_texture[slot] >= 0 && !uv[slot]->empty())
                *slot_index[slot] = texture_slot(slot_texture[slot], slot < 2);  // colours are sRGB
        shading.materials.push_back(r);

        // MASK: tested per fragment where the alpha can vary (a texture or vertex colours), else
        // for the whole primitive. BLEND: composited after the opaque pass, with scene lighting.
        ReferenceSetupMaterial sm;
        sm.double_sided = material.double_sided;
        if (material.alpha_mode == AlphaMode::Mask) {
            bool varies = r.base_color_texture >= 0 || any_colors;
            if (varies)
                sm.alpha_flags = CLR_TRI_ALPHA_TEST;
            else
                sm.discarded = material.base_color.a < material.alpha_cutoff;
        } else if (material.alpha_mode == AlphaMode::Blend && scene_lighting) {
            sm.alpha_flags = CLR_TRI_BLEND;
        }
        setup_materials.push_back(sm);
        line_mask_discards.push_back(material.alpha_mode == AlphaMode::Mask &&
                                     material.base_color.a < material.alpha_cutoff);
    }

    struct BlendDraw {
        uint32_t first, count;
        double distance;
    };
    std::vector<BlendDraw> blend_draws;
    uint32_t vertex_total = 0, triangle_total = 0;
    for (const Draw& d : scene.draws) {
        const Mesh& mesh = scene.meshes[size_t(d.mesh)];
        if (mesh.indices.empty()) continue;
        DrawRecord r{};
        std::memcpy(r.world, &d.world[0][0], sizeof r.world);
        glm::dmat3 linear(glm::mat3(d.world));
        glm::dmat3 normal_matrix = glm::transpose(glm::inverse(linear));
        for (int c = 0; c < 3; ++c)
            for (int k = 0; k < 3; ++k) r.normal_matrix[4 * c + k] = float(normal_matrix[c][k]);
        r.src_vertex_offset = mesh_vertex_offset[size_t(d.mesh)];
        r.dst_vertex_offset = vertex_total;
        r.vertex_count = uint32_t(mesh.positions.size());
        r.src_index_offset = mesh_index_offset[size_t(d.mesh)];
        r.dst_triangle_offset = triangle_total;
        const bool lines = mesh.topology == Topology::Lines, points = mesh.topology == Topology::Points;
        r.triangle_count = uint32_t(mesh.indices.size() / (lines ? 2 : points ? 1 : 3));
        r.material = uint32_t(d.mesh);
        r.flags = (glm::determinant(linear) < 0.0 ? CLR_DRAW_MIRRORED : 0u) | (lines ? CLR_DRAW_LINES : 0u) |
                  (points ? CLR_DRAW_POINTS : 0u);
        if (mesh.flat_normals) r.flags |= CLR_DRAW_FLAT_NORMALS;
        if (draw_is_skinned(mesh, d)) {
            r.skin_influences = skin_influences(mesh);
            r.skin_offset = mesh_skin_offset[size_t(d.mesh)];
            r.joint_offset = uint32_t(deformation.joint_matrices.size() / 16);
            for (const glm::mat4& joint : d.joint_matrices)
                deformation.joint_matrices.insert(deformation.joint_matrices.end(), &joint[0][0],
                                                  &joint[0][0] + 16);
        }
        if (!mesh.morph_targets.empty()) {
            r.morph_targets = uint32_t(mesh.morph_targets.size());
            r.morph_offset = mesh_morph_offset[size_t(d.mesh)];
            r.morph_weight_offset = uint32_t(deformation.morph_weights.size());
            for (size_t t = 0; t < mesh.morph_targets.size(); ++t)
                deformation.morph_weights.push_back(morph_weight(mesh, d, t));
        }
        if (!lines && !points && (setup_materials[size_t(d.mesh)].alpha_flags & CLR_TRI_BLEND)) {
            // Back to front by the distance of the draw's bounding-box centre from the eye.
            glm::dvec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
            for (const glm::vec3& v : mesh.positions) {
                lo = glm::min(lo, glm::dvec3(v));
                hi = glm::max(hi, glm::dvec3(v));
            }
            glm::dvec3 centre(glm::dmat4(d.world) * glm::dvec4((lo + hi) * 0.5, 1.0));
            if (r.skin_influences > 0) {  // the posed box's centre, as the renderer sorts skinned draws
                glm::vec3 posed_lo(std::numeric_limits<float>::max()), posed_hi(-posed_lo);
                for (uint32_t v = 0; v < r.vertex_count; ++v) {
                    posed_lo = glm::min(posed_lo, posed_position(mesh, d, v));
                    posed_hi = glm::max(posed_hi, posed_position(mesh, d, v));
                }
                centre = glm::dvec3((posed_lo + posed_hi) * 0.5f);
            }
            blend_draws.push_back(
                {triangle_total, r.triangle_count, glm::distance(centre, glm::dvec3(view.eye))});
        }
        vertex_total += r.vertex_count;
        triangle_total += r.triangle_count;
        shading.draws.push_back(r);
    }
    std::stable_sort(blend_draws.begin(), blend_draws.end(),
                     [](const BlendDraw& a, const BlendDraw& b) { return a.distance > b.distance; });
    for (const BlendDraw& d : blend_draws)
        for (uint32_t t = 0; t < d.count; ++t) frame.blend_list.push_back(d.first + t);

    // The frame's world -> clip matrix is, by definition, glm's float product proj * view.
    glm::mat4 view_proj = view.proj * view.view;
    shading.vertices =
        reference_vertex_transform(positions, normals, shading.draws, &view_proj[0][0], deformation);
    if (any_normal_maps) shading.world_tangents = reference_transform_tangents(tangents, shading.draws);
    frame.triangles = reference_setup_triangles(indices, shading.draws, setup_materials,
                                                shading.vertices.clip, width, height);
    frame.lines = reference_setup_lines(indices, shading.draws, line_mask_discards, shading.vertices.clip,
                                        width, height);
    std::vector<const ReferenceLine*> line_of(frame.triangles.size(), nullptr);
    for (const ReferenceLine& l : frame.lines) {
        ReferenceTriangle& slot = frame.triangles[l.primitive];
        slot.vertex = {l.vertex[0], l.vertex[1], l.vertex[1]};
        slot.flags = CLR_TRI_CULLED | CLR_TRI_LINE;
        line_of[l.primitive] = &l;
    }

    shading.ambient = settings.ambient;
    shading.eye = glm::dvec3(view.eye);
    shading.orthographic = view.orthographic;
    shading.view_dir = -glm::dvec3(view.forward);
    shading.shading_mode = shading_code(settings.shading);
    shading.specular = settings.specular;
    filter_codes(settings, &shading.filter_min, &shading.filter_mag);
    shading.scene_lighting = scene_lighting;
    shading.use_vertex_colors = any_colors;
    shading.use_emissive = any_emissive;
    if (scene_lighting) {
        for (const Light& l : scene.lights) {
            ReferenceLight r;
            r.type = l.type == Light::Type::Directional ? CLR_LIGHT_DIRECTIONAL
                     : l.type == Light::Type::Point     ? CLR_LIGHT_POINT
                                                        : CLR_LIGHT_SPOT;
            r.position = glm::dvec3(l.position);
            glm::dvec3 travel = glm::normalize(glm::dvec3(l.direction));
            r.direction = l.type == Light::Type::Directional ? -travel : travel;
            r.radiance = glm::dvec3(l.color) * double(l.intensity);
            r.range = l.range;
            r.cos_inner = std::cos(double(l.inner_cone));
            r.cos_outer = std::cos(double(l.outer_cone));
            r.attenuation = l.type == Light::Type::Directional ? glm::dvec3(1.0, 0.0, 0.0)
                                                               : glm::dvec3(settings.attenuation);
            shading.lights.push_back(r);
        }
    }
    if (shading.lights.empty()) {
        ReferenceLight headlight;  // white, directional, from the camera (CONVENTIONS.md)
        headlight.direction = -glm::dvec3(view.forward);
        shading.lights.push_back(headlight);
    }

    auto alpha_test = [&](uint32_t t, int px, int py) {
        const ReferenceTriangle& tri = frame.triangles[t];
        return reference_alpha_test(shading, reference_fragment(shading, px, py, tri.vertex, tri.draw,
                                                                (tri.flags & CLR_TRI_BACKFACE) != 0));
    };
    frame.visibility = reference_coverage(frame.triangles, width, height, alpha_test, frame.lines);

    const double background = reference_background();
    frame.color.assign(size_t(width) * size_t(height), glm::dvec3(background));
    for (int py = 0; py < height; ++py)
        for (int px = 0; px < width; ++px) {
            size_t p = size_t(py) * size_t(width) + size_t(px);
            uint32_t t = frame.visibility.triangle[p];
            if (t != CLR_NO_TRIANGLE && line_of[t]) {
                // Unlit: the base colour with the two vertices' perspective-correct weights.
                const ReferenceLine& l = *line_of[t];
                ReferenceFragment f;
                f.vertex = frame.triangles[t].vertex;
                f.draw = l.draw;
                glm::dvec2 d_dx, d_dy;
                const glm::dvec2 b = reference_line_weights(l, px, py, &d_dx, &d_dy);
                f.b = glm::dvec3(b, 0.0);
                f.db_dx = glm::dvec3(d_dx, 0.0);
                f.db_dy = glm::dvec3(d_dy, 0.0);
                frame.color[p] = glm::dvec3(reference_base_color(shading, f));
            } else if (t != CLR_NO_TRIANGLE) {
                const ReferenceTriangle& tri = frame.triangles[t];
                frame.color[p] = reference_shade_pixel(shading, px, py, tri.vertex, tri.draw,
                                                       (tri.flags & CLR_TRI_BACKFACE) != 0);
            }
            // Alpha BLEND, back to front, "over", in front of the opaque surface only.
            for (uint32_t b : frame.blend_list) {
                const ReferenceTriangle& tri = frame.triangles[b];
                if (!reference_covers(tri, px, py)) continue;
                double z = reference_depth(tri, px, py);
                if (!(z < 1.0) || !(z < frame.visibility.depth[p])) continue;
                ReferenceFragment f = reference_fragment(shading, px, py, tri.vertex, tri.draw,
                                                         (tri.flags & CLR_TRI_BACKFACE) != 0);
                double a = std::clamp(reference_base_color(shading, f).w, 0.0, 1.0);
                frame.color[p] = reference_shade(shading, f) * a + frame.color[p] * (1.0 - a);
            }
        }
    return frame;
}

}  // namespace clr
