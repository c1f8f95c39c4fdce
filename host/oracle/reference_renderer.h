// reference_renderer.h: the oracle. A plain host-side renderer that implements the pipeline's
// rules (kernels/*.cl, CONVENTIONS.md) independently, written for clarity rather than speed, so
// tests and the accuracy report can check clraster against it.
//
// What "the same rules" means, since the kernels compute in float32:
//   - The vertex transform and the viewport transform with snapping are DEFINED as float32
//     operations in a stated order (the build uses -ffp-contract=off), so the oracle performs the
//     same float operations: transformed vertices and the snapped vertices of unclipped
//     triangles match the kernels bit for bit.
//   - Everything after snapping is exact integer arithmetic (edge functions, the top-left rule,
//     areas, bounding boxes) or double precision (clipping, depth planes, perspective-correct
//     barycentrics, shading).
//   - Where float32 and double can legitimately disagree, the oracle says where and by how much:
//     depth values carry a derived error bound (pixels where two surfaces lie within it are
//     "uncertain"), and near-plane / guard-band clip vertices carry a derived position bound
//     (pixels that close to a clipped edge are "uncertain"). Every other pixel must match exactly.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <glm/glm.hpp>
#include <vector>

#include "scene/camera.h"
#include "clraster_types.h"
#include "settings/render_settings.h"
#include "scene/scene.h"

namespace clr {

// ---------------------------------------------------------------------------------------------
// Stage 1: vertex transform (float32 by definition; bit-exact).

struct ReferenceVertices {
    std::vector<float> clip;    // 4 per transformed vertex
    std::vector<float> world;   // 3 per transformed vertex
    std::vector<float> normal;  // 3 per transformed vertex (not normalised)
};

// positions, normals: 3 floats per source vertex; draws as uploaded; view_proj column-major.
ReferenceVertices reference_vertex_transform(const std::vector<float>& positions,
                                             const std::vector<float>& normals,
                                             const std::vector<DrawRecord>& draws, const float view_proj[16]);

// ---------------------------------------------------------------------------------------------
// Stage 2: triangle setup.

// One coverage edge, oriented counter-clockwise around the interior (window y up).
struct ReferenceEdge {
    int64_t x0 = 0, y0 = 0;  // start vertex, 1/256 pixel
    int64_t dx = 0, dy = 0;  // end minus start
    bool top_left = false;   // a pixel centre exactly on the edge is inside
    // Bounds, in 1/256 pixel, on how far the kernel's float clipping may have put each end from
    // the oracle's (0 for a vertex of the submitted triangle, which both snap identically).
    double error0 = 0.0, error1 = 0.0;
};

enum ReferencePolygonLabel { kLabelNear = 3, kLabelGuard = 4 };  // 0..2: the triangle's edges

struct ReferenceTriangle {
    uint32_t flags = CLR_TRI_CULLED;   // CLR_TRI_*, as the kernel reports them
    std::array<uint32_t, 3> vertex{};  // transformed-vertex indices
    uint32_t draw = 0;
    std::array<float, 12> clip_input{};  // the three clip-space vertices as given

    // The snapped polygon (1/256 pixel), in submission order, after clipping and after dropping
    // vertices that snap onto their predecessor; z is window depth.
    std::vector<int64_t> x, y;
    std::vector<double> z;
    std::vector<int> label;              // what edge i -> i+1 lies on (0..2, kLabelNear, kLabelGuard)
    std::vector<double> position_error;  // per vertex, 1/256 pixel (see ReferenceEdge)
    std::vector<double> line_error;      // ... off the edge it was cut from (a clip vertex slides along it)
    std::vector<int> along;              // label of the edge each clip vertex was cut from (-1: none)
    std::vector<double> depth_error;     // per vertex, window depth
    int64_t area2 = 0;                   // twice the signed area, 1/65536 pixel^2
    std::vector<ReferenceEdge> edges;    // the coverage edges (guard-band edges omitted)
    int min_x = 1, min_y = 1, max_x = 0, max_y = 0;  // pixel bounding box, clamped to the viewport

    // Depth plane z(X, Y) = plane_z0 + gx (X - plane_x0) + gy (Y - plane_y0), X and Y in 1/256
    // pixel, through the best-conditioned fan triangle (0, plane_j, plane_j + 1).
    int plane_j = 1;
    int64_t plane_x0 = 0, plane_y0 = 0;
    double plane_z0 = 0.0, gx = 0.0, gy = 0.0;
    // Magnitudes the kernel's float rounding of gx and gy scales with: (|dz1| |by| + |dz2| |ay|) / |det|.
    double gx_scale = 0.0, gy_scale = 0.0;
    // Clipped polygons only: how far the kernel's depth plane may lie from this one (window depth).
    double clip_depth_slack = 0.0;
    // The kernel's decision to draw this triangle at all may differ (a clip vertex's w within its
    // error of 0): every pixel is uncertain.
    bool uncertain_everywhere = false;

    bool visible() const { return !(flags & CLR_TRI_CULLED); }
    bool clipped() const { return (flags & CLR_TRI_CLIPPED) != 0; }
};

// What triangle setup needs of a draw's material.
struct ReferenceSetupMaterial {
    bool double_sided = false;
    bool discarded = false;    // alpha MASK that discards the whole primitive (nothing varies)
    uint32_t alpha_flags = 0;  // CLR_TRI_ALPHA_TEST (MASK tested per fragment) or CLR_TRI_BLEND
};

// Sets up one triangle from its three clip-space vertices (x, y, z, w each) for a width x height
// viewport. mirrored: the draw's det(mat3(world)) < 0.
ReferenceTriangle reference_setup_triangle(const std::array<glm::vec4, 3>& clip, int width, int height,
                                           bool mirrored, const ReferenceSetupMaterial& material);

// Every triangle of every draw, numbered as the pipeline numbers them, from the stage buffers;
// materials[i] describes MaterialRecord i.
std::vector<ReferenceTriangle> reference_setup_triangles(const std::vector<uint32_t>& indices,
                                                         const std::vector<DrawRecord>& draws,
                                                         const std::vector<ReferenceSetupMaterial>& materials,
                                                         const std::vector<float>& clip, int width,
                                                         int height);

// Exact coverage of pixel (px, py)'s centre under the top-left rule (bounding box included).
bool reference_covers(const ReferenceTriangle& t, int px, int py);
// Window depth of the plane at the pixel centre, in double, clamped to >= 0 as the kernel does.
double reference_depth(const ReferenceTriangle& t, int px, int py);
// Bound on |kernel depth - reference_depth| at that pixel (derivation in the .cpp).
double reference_depth_tolerance(const ReferenceTriangle& t, int px, int py);

// ---------------------------------------------------------------------------------------------
// Stage 3: coverage and visibility.

enum ReferenceUncertainty : uint8_t {
    kUncertainDepth = 1,  // two candidates (or one and the far plane) within their depth bounds
    kUncertainEdge = 2,   // within the position bound of a clipped edge: coverage itself may differ
    kUncertainAlpha = 4,  // an alpha-tested fragment within its error bound of the cutoff
};

struct ReferenceVisibility {
    int width = 0, height = 0;
    std::vector<uint32_t> triangle;  // window rows (row 0 = bottom); CLR_NO_TRIANGLE where empty
    std::vector<double> depth;       // window depth of the winner, 1 where empty
    std::vector<uint32_t> coverage;  // triangles passing the edge test, whatever their depth
    std::vector<uint8_t> uncertain;  // ReferenceUncertainty bits
};

// An alpha-tested (CLR_TRI_ALPHA_TEST) fragment's fate: kept, discarded, or uncertain (its alpha
// lies within its error bound of the cutoff).
enum class AlphaTest { Keep, Discard, Uncertain };
using AlphaTestFunction = std::function<AlphaTest(uint32_t triangle, int px, int py)>;

// The opaque pass: depth test GL_LESS against 1.0, ties to the lower triangle index, in double;
// BLEND triangles are left out (but counted in `coverage`), alpha-tested fragments asked of
// alpha_test (every one kept when it is empty).
ReferenceVisibility reference_coverage(const std::vector<ReferenceTriangle>& triangles, int width, int height,
                                       const AlphaTestFunction& alpha_test = {});

// The rasterizer stage on its own, given TriSetup records as its input buffer: the exact edge test
// at every pixel centre of each bounding box, and the record's float depth plane evaluated the way
// the stage defines it (z_ref + (dx z_dx + dy z_dy), float32, clamped at 0, kept when < 1), packed
// as (depth bits << 32 | index) and resolved by minimum; BLEND triangles left out (the count
// includes them). Bit-exact by definition. No alpha test: records must not ask for one.
std::vector<uint64_t> reference_rasterize_setups(const std::vector<TriSetup>& setups, int width, int height);
std::vector<uint32_t> reference_count_coverage(const std::vector<TriSetup>& setups, int width, int height);

// ---------------------------------------------------------------------------------------------
// Stage 4: shading, in double.

// A texture as the oracle samples it: its own mip chain (CONVENTIONS.md), CLR_WRAP_* and
// CLR_FILTER_* codes.
struct ReferenceTexture {
    struct Level {
        int width = 0, height = 0;
        std::vector<uint8_t> rgba;  // rows top first
    };
    std::vector<Level> levels;
    uint32_t wrap_s = CLR_WRAP_REPEAT, wrap_t = CLR_WRAP_REPEAT;
    uint32_t min_filter = CLR_FILTER_LINEAR_MIPMAP_LINEAR, mag_filter = CLR_FILTER_LINEAR;
    bool srgb = true;  // RGB bytes decoded from sRGB before filtering
};

// Builds the chain: level k+1 is max(1, w/2) x max(1, h/2), each texel the mean of four (sRGB RGB
// averaged in linear light and re-encoded, other channels as integers with rounding).
ReferenceTexture reference_texture(const Texture& texture, bool srgb);

// Samples at (u, v) with level of detail lod, as the filters say (CLR_FILTER_FROM_SAMPLER: the
// texture's own), in double.
glm::dvec4 reference_sample(const ReferenceTexture& texture, double u, double v, double lod,
                            uint32_t min_filter, uint32_t mag_filter);

struct ReferenceMaterial {
    glm::dvec4 base_color{1.0};
    glm::dvec3 emissive{0.0};
    double specular = 0.0, shininess = 1.0;  // ks and s of CONVENTIONS.md's mapping
    double roughness = 1.0, alpha_cutoff = 0.5;
    // Index into ReferenceShadingState::textures of each slot (UV channel 0, 1, 2), -1: none.
    int base_color_texture = -1, emissive_texture = -1, metallic_roughness_texture = -1;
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
    std::vector<float> colors;     // COLOR_0 per source vertex (4 each), with use_vertex_colors
    std::vector<float> texcoords;  // per source vertex: UVs of channels 0, 1, 2 (6 floats)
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

// Exact 8-bit sRGB code of a linear value (CONVENTIONS.md's curve, round to nearest).
uint8_t reference_srgb8(double linear);
// The linear background: sRGB byte 26.
double reference_background();

// ---------------------------------------------------------------------------------------------
// The whole frame.

struct ReferenceFrame {
    int width = 0, height = 0;
    std::vector<ReferenceTriangle> triangles;  // numbered as the pipeline numbers them
    ReferenceVisibility visibility;            // the opaque pass
    std::vector<glm::dvec3> color;             // linear, window rows (row 0 = bottom), background where empty
    std::vector<uint32_t> blend_list;          // BLEND triangles, back to front, composited over `color`
    ReferenceShadingState shading;             // what `color` was shaded from, transformed vertices included
};

// Renders `scene` as Renderer::load + render would with these settings: draws in order (meshes
// without indices skipped), triangles in index order, the same materials, texture slots, lights
// and camera.
ReferenceFrame reference_render(const Scene& scene, const View& view, const RenderSettings& settings);

}  // namespace clr
