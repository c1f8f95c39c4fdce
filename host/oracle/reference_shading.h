// reference_shading.h: the oracle's stage 4, the rules of kernels/shade_pixels.cl,
// surface.cl and lighting.cl: materials, lights, perspective-correct fragments and shading, in double.
#pragma once

#include <array>
#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

#include "clraster_types.h"
#include "oracle/reference_coverage.h"  // AlphaTest
#include "oracle/reference_texture_sampling.h"
#include "oracle/reference_vertex_transform.h"
#include "scene/scene.h"

namespace clr {

struct ReferenceMaterial {
    glm::dvec4 base_color{1.0};
    glm::dvec3 emissive{0.0};
    double specular = 0.0, shininess = 1.0;  // ks and s of CONVENTIONS.md's mapping
    double roughness = 1.0, alpha_cutoff = 0.5;
    // Index into ReferenceShadingState::textures of each slot (UV channel 0, 1, 2), -1: none.
    int base_color_texture = -1, emissive_texture = -1, metallic_roughness_texture = -1;
    // Normal map (UV channel 3) and occlusion map (channel 4), with scene lighting only.
    int normal_texture = -1, occlusion_texture = -1;
    double normal_scale = 1.0, occlusion_strength = 1.0;
    bool unlit = false;
};

struct ReferenceLight {
    uint32_t type = CLR_LIGHT_DIRECTIONAL;
    glm::dvec3 position{0.0};
    glm::dvec3 direction{0.0, 0.0, 1.0};  // towards the light (directional); the spot's axis (spot)
    glm::dvec3 radiance{1.0};
    double range = 0.0, cos_inner = 1.0, cos_outer = 0.0;
    glm::dvec3 attenuation{1.0, 0.0, 0.0};
};

double reference_specular(double roughness);              // ks = 0.04 (1 - r)
double reference_shininess(double roughness);             // s = clamp(2 / max(r^4, 1e-8) - 2, 1, 10000)
ReferenceMaterial reference_material(const Material& m);  // factors only; textures are set by the caller
ReferenceMaterial reference_material(const MaterialRecord& r);
ReferenceLight reference_light(const LightRecord& r);

// What shading reads, as the oracle holds it.
struct ReferenceShadingState {
    int width = 0, height = 0;
    ReferenceVertices vertices;
    std::vector<float> colors;          // COLOR_0 per source vertex (4 each), with use_vertex_colors
    std::vector<float> texcoords;       // per source vertex: UVs of channels 0 .. CLR_UV_SLOTS - 1
    std::vector<float> world_tangents;  // per transformed vertex (4 each), where normal maps apply
    std::vector<DrawRecord> draws;
    std::vector<ReferenceMaterial> materials;  // indexed by DrawRecord::material
    std::vector<ReferenceTexture> textures;
    std::vector<ReferenceLight> lights;
    glm::dvec3 eye{0.0}, view_dir{0.0, 0.0, 1.0};
    bool orthographic = false;
    double ambient = 0.1;
    uint32_t shading_mode = CLR_SHADING_PHONG;
    bool specular = true;  // false: Lambert only
    uint32_t filter_min = CLR_FILTER_FROM_SAMPLER, filter_mag = CLR_FILTER_FROM_SAMPLER;
    bool scene_lighting = false;  // unlit materials, emissive, metallicRoughness textures apply
    bool use_vertex_colors = false, use_emissive = false;
};

// One triangle at one pixel centre: perspective-correct barycentrics and their change per pixel.
struct ReferenceFragment {
    std::array<uint32_t, 3> vertex{};
    uint32_t draw = 0;
    bool backface = false;
    glm::dvec3 b{0.0}, db_dx{0.0}, db_dy{0.0};
    // Bound on |kernel b_i - b_i|: the float evaluation of the homogeneous determinants (.cpp).
    double b_error = 0.0;
};

ReferenceFragment reference_fragment(const ReferenceShadingState& state, int px, int py,
                                     const std::array<uint32_t, 3>& vertex, uint32_t draw, bool backface);

// baseColorFactor x base colour texture x COLOR_0, linear RGBA. With uv_offset the texture is
// sampled at its UV plus the offset (in UV units) and lod_offset levels away: the alpha test uses
// it to bound the kernel's sampling error.
glm::dvec4 reference_base_color(const ReferenceShadingState& state, const ReferenceFragment& f,
                                glm::dvec2 uv_offset = glm::dvec2(0.0), double lod_offset = 0.0);

// The alpha test of an alpha-tested fragment: base alpha >= cutoff, Uncertain where the answer
// changes within the kernel's possible UV error (b_error times the UV extent, plus roundings) or
// 1/64 of a mip level (the kernel's LOD comes from float derivatives and log2, good to ~2^-17 of
// a level for ordinary triangles; 1/64 leaves room for badly conditioned ones).
AlphaTest reference_alpha_test(const ReferenceShadingState& state, const ReferenceFragment& f);

// Linear colour of a fragment, clamped to [0, 3e38] (NaN to 0) as the pipeline stores it.
glm::dvec3 reference_shade(const ReferenceShadingState& state, const ReferenceFragment& f);

// Both in one call: the fragment of triangle `vertex` of draw `draw` at (px, py), shaded.
glm::dvec3 reference_shade_pixel(const ReferenceShadingState& state, int px, int py,
                                 const std::array<uint32_t, 3>& vertex, uint32_t draw, bool backface);

}  // namespace clr
