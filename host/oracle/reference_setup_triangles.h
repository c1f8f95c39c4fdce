// reference_setup_triangles.h: the oracle's stage 2, kernels/setup_triangles.cl's rules: clipping
// in double, snapping as the kernel snaps, exact edges, and the depth plane with its error bound.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

#include "clraster_types.h"

namespace clr {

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

// How far the kernel may have put polygon vertex k off the edge labelled `label` that ends there
// (1/256 pixel): a vertex cut from that edge only by its line error, a vertex cut from another by
// its whole error (the edge is then the clip plane's, and the vertex slides across it).
double reference_edge_end_error(const ReferenceTriangle& t, size_t k, int label);

// Exact coverage of pixel (px, py)'s centre under the top-left rule (bounding box included).
bool reference_covers(const ReferenceTriangle& t, int px, int py);
// Window depth of the plane at the pixel centre, in double, clamped to >= 0 as the kernel does.
double reference_depth(const ReferenceTriangle& t, int px, int py);
// Bound on |kernel depth - reference_depth| at that pixel (derivation in the .cpp).
double reference_depth_tolerance(const ReferenceTriangle& t, int px, int py);

}  // namespace clr
