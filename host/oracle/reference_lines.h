// reference_lines.h: the oracle's segments and points, kernels/rasterize_lines.cl's rules.
//
// What "the same rules" means here: the clipping of a segment against the near and far planes and
// the guard band, and the snapping of its ends, are DEFINED as float32 operations in the kernel's
// order (like the vertex stage), so the oracle performs them in float and gets the kernel's ends
// bit for bit. Everything after snapping is exact: coverage by the diamond-exit rule in integers,
// evaluated per pixel from the rule's statement (not by the kernel's walk along the major axis);
// depth and the attribute weights along the segment in double, depth with an error bound.
#pragma once

#include <array>
#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

#include "clraster_types.h"

namespace clr {

struct ReferenceLine {
    uint32_t primitive = 0;  // its primitive id (the visibility key's low 32 bits)
    uint32_t draw = 0;
    std::array<uint32_t, 2> vertex{};  // transformed vertices of its start and end (a point: twice)
    bool point = false;
    bool drawn = false;  // false: culled, clipped away, zero length after snapping, non-finite
    int64_t x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // snapped ends after clipping, 1/256 pixel
    double z0 = 0.0, z1 = 0.0;               // their window depths (the kernel's floats)
    double s0 = 0.0, s1 = 1.0;               // the clipped ends' parameters along the submitted segment
    double w0 = 1.0, w1 = 1.0;               // their clip-space w
};

// One segment from clip-space a to b (or a point at a) for a width x height viewport.
ReferenceLine reference_setup_line(const glm::vec4& a, const glm::vec4& b, bool point, int width, int height);

// Every segment and point of every CLR_DRAW_LINES / CLR_DRAW_POINTS draw, in primitive order.
// mask_discards[m]: material record m is alpha MASK with a factor below its cutoff.
std::vector<ReferenceLine> reference_setup_lines(const std::vector<uint32_t>& indices,
                                                 const std::vector<DrawRecord>& draws,
                                                 const std::vector<char>& mask_discards,
                                                 const std::vector<float>& clip, int width, int height);

// The diamond-exit rule for the segment from (x0, y0) to (x1, y1) (1/256 pixel) at pixel (px, py):
// the segment, both ends moved by (-e, -e^2), meets the fragment's open diamond and does not end
// in it. Exact.
bool diamond_exit_covers(int64_t x0, int64_t y0, int64_t x1, int64_t y1, int64_t px, int64_t py);
// The point rule: the pixel whose square [px, px + 1) x [py, py + 1) holds (x, y).
bool point_covers(int64_t x, int64_t y, int64_t px, int64_t py);

// Whether line (segment or point) l produces a fragment at pixel (px, py).
bool reference_line_covers(const ReferenceLine& l, int px, int py);
// Its fragments inside the viewport, rows then columns ascending.
std::vector<std::array<int, 2>> reference_line_pixels(const ReferenceLine& l, int width, int height);
// Window depth at the pixel centre projected onto the segment (GL: linear in window space),
// clamped at 0; and the bound on the kernel's float evaluation of it.
double reference_line_depth(const ReferenceLine& l, int px, int py);
double reference_line_depth_tolerance(const ReferenceLine& l, int px, int py);
// Perspective-correct weights of the two vertices at the pixel, summing to 1, and their change
// per pixel in x and y.
glm::dvec2 reference_line_weights(const ReferenceLine& l, int px, int py, glm::dvec2* d_dx, glm::dvec2* d_dy);

// The stage on its own, given LineSetup records as its input buffer: each record's fragments by
// the diamond-exit (or point) rule and its float depth plane evaluated as the stage defines it,
// merged into `keys` by minimum. Bit-exact by definition.
void reference_rasterize_line_setups(const std::vector<LineSetup>& setups, int width, int height,
                                     std::vector<uint64_t>& keys);

}  // namespace clr
