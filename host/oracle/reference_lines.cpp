// reference_lines.cpp: the oracle's segments and points (see reference_lines.h for what it promises).
#include "oracle/reference_lines.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <glm/gtc/type_ptr.hpp>

#include "oracle/reference_float.h"

namespace clr {

namespace {

using Wide = __int128;

int64_t floor_div(int64_t a, int64_t b) {  // b > 0
    int64_t q = a / b;
    return (a % b != 0 && a < 0) ? q - 1 : q;
}

Wide magnitude(Wide v) {
    return v < 0 ? -v : v;
}

int sign_of(Wide v) {
    return (v > 0) - (v < 0);
}

// The kernel's clip planes in its float expressions: 0 near, 1 far, 2..5 the guard band.
float clip_distance(const glm::vec4& c, int plane, float hw, float hh) {
    const float g = CLR_GUARD_BAND_CLIP;
    switch (plane) {
        case 0:
            return c.z + c.w;
        case 1:
            return c.w - c.z;
        case 2:
            return c.x * hw + c.w * (hw + g);
        case 3:
            return c.w * (g - hw) - c.x * hw;
        case 4:
            return c.y * hh + c.w * (hh + g);
        default:
            return c.w * (g - hh) - c.y * hh;
    }
}

// The kernels' viewport transform and snap (setup_triangles.cl, snap_to_window), in float.
bool snap(const glm::vec4& c, float hw, float hh, int64_t* x, int64_t* y, double* z) {
    if (!(c.w > 0.0f)) return false;
    float xw = (c.x / c.w + 1.0f) * hw;
    float yw = (c.y / c.w + 1.0f) * hh;
    float zw = (c.z / c.w) * 0.5f + 0.5f;
    if (!std::isfinite(xw) || !std::isfinite(yw) || !std::isfinite(zw)) return false;
    xw = std::clamp(xw, -CLR_GUARD_BAND_PIXELS, CLR_GUARD_BAND_PIXELS);
    yw = std::clamp(yw, -CLR_GUARD_BAND_PIXELS, CLR_GUARD_BAND_PIXELS);
    *x = int64_t(std::rint(xw * 256.0f));
    *y = int64_t(std::rint(yw * 256.0f));
    *z = zw;
    return true;
}

// Does the end (x, y), moved by (-e, -e^2), lie in the open diamond of the fragment centred at
// (xf, yf)? On the boundary |X| + |Y| = 1/2 the move changes |X| by -e when X > 0 and by +e
// otherwise (|Y| only by e^2): inside exactly when X > 0.
bool end_in_diamond(Wide x, Wide y, Wide xf, Wide yf) {
    Wide ex = x - xf, ey = y - yf, d = magnitude(ex) + magnitude(ey);
    return d < 128 || (d == 128 && ex > 0);
}

// The parameter t of the pixel centre projected onto the segment, 0 at the start.
double line_parameter(const ReferenceLine& l, int px, int py) {
    const double dx = double(l.x1 - l.x0), dy = double(l.y1 - l.y0);
    const double ox = double(int64_t(px) * 256 + 128 - l.x0), oy = double(int64_t(py) * 256 + 128 - l.y0);
    return (ox * dx + oy * dy) / (dx * dx + dy * dy);
}

}  // namespace

bool diamond_exit_covers(int64_t x0, int64_t y0, int64_t x1, int64_t y1, int64_t px, int64_t py) {
    const Wide xf = Wide(px) * 256 + 128, yf = Wide(py) * 256 + 128;
    const Wide dx = Wide(x1) - x0, dy = Wide(y1) - y0;
    if (dx == 0 && dy == 0) return false;  // the end's diamond is the start's
    if (end_in_diamond(x1, y1, xf, yf)) return false;
    if (end_in_diamond(x0, y0, xf, yf)) return true;
    // The moved segment meets the open diamond iff it crosses the diamond's open diagonal across
    // its major axis (a line of slope <= 1 in magnitude is nearest to the centre, in the L1 sense,
    // where it crosses that diagonal). The diamond moved by (+e, +e^2) instead of the segment:
    if (magnitude(dx) >= magnitude(dy)) {
        // x-major: the vertical diagonal x = xf + e, |y - yf - e^2| < 1/2.
        if (!(std::min(x0, x1) <= xf && xf < std::max(x0, x1))) return false;
        // dx (y(xf + e) - yf - e^2) = t0 + e dy - e^2 dx.
        const Wide t0 = (Wide(y0) - yf) * dx + (xf - x0) * dy, bound = 128 * magnitude(dx);
        if (magnitude(t0) != bound) return magnitude(t0) < bound;
        const int sigma = sign_of(t0);
        return sigma * sign_of(dy) < 0 || (dy == 0 && sigma * sign_of(dx) > 0);
    }
    // y-major: the horizontal diagonal y = yf + e^2, |x - xf - e| < 1/2.
    if (!(std::min(y0, y1) <= yf && yf < std::max(y0, y1))) return false;
    // dy (x(yf + e^2) - xf - e) = s0 - e dy + e^2 dx.
    const Wide s0 = (Wide(x0) - xf) * dy + (yf - y0) * dx, bound = 128 * magnitude(dy);
    if (magnitude(s0) != bound) return magnitude(s0) < bound;
    return sign_of(s0) * sign_of(dy) > 0;
}

bool point_covers(int64_t x, int64_t y, int64_t px, int64_t py) {
    return floor_div(x, 256) == px && floor_div(y, 256) == py;
}

ReferenceLine reference_setup_line(const glm::vec4& a_in, const glm::vec4& b_in, bool point, int width,
                                   int height) {
    ReferenceLine l;
    l.point = point;
    glm::vec4 a = point ? a_in : a_in, b = point ? a_in : b_in;
    for (const glm::vec4& c : {a, b})
        if (!std::isfinite(c.x) || !std::isfinite(c.y) || !std::isfinite(c.z) || !std::isfinite(c.w))
            return l;
    // Both ends beyond one frustum plane: nothing (float comparisons, exact).
    for (int axis = 0; axis < 3; ++axis)
        if ((a[axis] < -a.w && b[axis] < -b.w) || (a[axis] > a.w && b[axis] > b.w)) return l;
    const float hw = 0.5f * float(width), hh = 0.5f * float(height);
    if (point) {
        // Outside the near or far plane (frustum test above) or the guard band: not drawn.
        for (int plane = 2; plane < 6; ++plane)
            if (clip_distance(a, plane, hw, hh) < 0.0f) return l;
        if (!snap(a, hw, hh, &l.x0, &l.y0, &l.z0)) return l;
        l.x1 = l.x0;
        l.y1 = l.y0;
        l.z1 = l.z0;
        l.w0 = l.w1 = a.w;
        l.drawn = true;
        return l;
    }
    // Clipping as the kernel defines it: plane by plane, each cut from the current ends.
    float sa = 0.0f, sb = 1.0f;
    for (int plane = 0; plane < 6; ++plane) {
        const float da = clip_distance(a, plane, hw, hh), db = clip_distance(b, plane, hw, hh);
        if (da < 0.0f && db < 0.0f) return l;
        if (da < 0.0f) {
            const float t = da / (da - db);
            for (int k = 0; k < 4; ++k) a[k] = a[k] + t * (b[k] - a[k]);
            sa = sa + t * (sb - sa);
        } else if (db < 0.0f) {
            const float t = db / (db - da);
            for (int k = 0; k < 4; ++k) b[k] = b[k] + t * (a[k] - b[k]);
            sb = sb + t * (sa - sb);
        }
    }
    if (!snap(a, hw, hh, &l.x0, &l.y0, &l.z0) || !snap(b, hw, hh, &l.x1, &l.y1, &l.z1)) return l;
    if (l.x0 == l.x1 && l.y0 == l.y1) return l;
    l.s0 = sa;
    l.s1 = sb;
    l.w0 = a.w;
    l.w1 = b.w;
    l.drawn = true;
    return l;
}

std::vector<ReferenceLine> reference_setup_lines(const std::vector<uint32_t>& indices,
                                                 const std::vector<DrawRecord>& draws,
                                                 const std::vector<char>& mask_discards,
                                                 const std::vector<float>& clip, int width, int height) {
    std::vector<ReferenceLine> out;
    for (uint32_t d = 0; d < draws.size(); ++d) {
        const DrawRecord& draw = draws[d];
        if (!(draw.flags & (CLR_DRAW_LINES | CLR_DRAW_POINTS))) continue;
        const bool point = (draw.flags & CLR_DRAW_POINTS) != 0;
        const size_t per = point ? 1 : 2;
        for (uint32_t i = 0; i < draw.triangle_count; ++i) {
            const uint32_t a = indices[draw.src_index_offset + per * i];
            const uint32_t b = indices[draw.src_index_offset + per * i + per - 1];
            const size_t va = draw.dst_vertex_offset + std::min(a, draw.vertex_count - 1);
            const size_t vb = draw.dst_vertex_offset + std::min(b, draw.vertex_count - 1);
            ReferenceLine l;
            if (a < draw.vertex_count && b < draw.vertex_count && !mask_discards[draw.material])
                l = reference_setup_line(glm::make_vec4(&clip[4 * va]), glm::make_vec4(&clip[4 * vb]), point,
                                         width, height);
            l.primitive = draw.dst_triangle_offset + i;
            l.draw = d;
            l.vertex = {uint32_t(va), uint32_t(vb)};
            out.push_back(l);
        }
    }
    return out;
}

bool reference_line_covers(const ReferenceLine& l, int px, int py) {
    if (!l.drawn) return false;
    return l.point ? point_covers(l.x0, l.y0, px, py) : diamond_exit_covers(l.x0, l.y0, l.x1, l.y1, px, py);
}

std::vector<std::array<int, 2>> reference_line_pixels(const ReferenceLine& l, int width, int height) {
    std::vector<std::array<int, 2>> pixels;
    if (!l.drawn) return pixels;
    // Every fragment's centre lies within one pixel of the segment's box.
    const int64_t x_lo = std::max<int64_t>(0, floor_div(std::min(l.x0, l.x1), 256) - 1);
    const int64_t x_hi = std::min<int64_t>(width - 1, floor_div(std::max(l.x0, l.x1), 256) + 1);
    const int64_t y_lo = std::max<int64_t>(0, floor_div(std::min(l.y0, l.y1), 256) - 1);
    const int64_t y_hi = std::min<int64_t>(height - 1, floor_div(std::max(l.y0, l.y1), 256) + 1);
    for (int64_t py = y_lo; py <= y_hi; ++py)
        for (int64_t px = x_lo; px <= x_hi; ++px)
            if (reference_line_covers(l, int(px), int(py))) pixels.push_back({int(px), int(py)});
    return pixels;
}

double reference_line_depth(const ReferenceLine& l, int px, int py) {
    const double z = l.point ? l.z0 : l.z0 + line_parameter(l, px, py) * (l.z1 - l.z0);
    return z > 0.0 ? z : 0.0;
}

double reference_line_depth_tolerance(const ReferenceLine& l, int px, int py) {
    if (l.point) return 0.0;
    // The kernel: z_ref = za + dz t_o, z_dx = dz t_dx, z_dy = dz t_dy, each t a few roundings off
    // (products and sums of the exact integer offsets converted to float, one division), then
    // z_ref + ((px - ox) z_dx + (py - oy) z_dy). Every term within 8 u of its size, z itself u:
    // 8 u (|za| + |dz| (|t_o| + |px - ox| |t_dx| + |py - oy| |t_dy|)) + u |z|, doubled.
    const double dx = double(l.x1 - l.x0), dy = double(l.y1 - l.y0), len2 = dx * dx + dy * dy;
    const int64_t ox = floor_div(l.x0, 256), oy = floor_div(l.y0, 256);
    const double t_o =
        std::abs((double(ox * 256 + 128 - l.x0) * dx + double(oy * 256 + 128 - l.y0) * dy) / len2);
    const double t_x = std::abs(double(px - ox)) * std::abs(256.0 * dx / len2);
    const double t_y = std::abs(double(py - oy)) * std::abs(256.0 * dy / len2);
    const double dz = std::abs(l.z1 - l.z0);
    return 2.0 * kFloatRoundoff *
           (8.0 * (std::abs(l.z0) + dz * (t_o + t_x + t_y)) + std::abs(reference_line_depth(l, px, py)));
}

glm::dvec2 reference_line_weights(const ReferenceLine& l, int px, int py, glm::dvec2* d_dx,
                                  glm::dvec2* d_dy) {
    if (l.point) {
        *d_dx = *d_dy = glm::dvec2(0.0);
        return glm::dvec2(1.0, 0.0);
    }
    // GL: t along the clipped segment in window space, then perspective-correct with the clipped
    // ends' w; each clipped end carries the submitted vertices' weights (1 - s, s).
    const glm::dvec2 at_a = glm::dvec2(1.0 - l.s0, l.s0) / l.w0, at_b = glm::dvec2(1.0 - l.s1, l.s1) / l.w1;
    const double t = line_parameter(l, px, py);
    const double dx = double(l.x1 - l.x0), dy = double(l.y1 - l.y0), len2 = dx * dx + dy * dy;
    const glm::dvec2 w = at_a + t * (at_b - at_a);
    const glm::dvec2 wx = (256.0 * dx / len2) * (at_b - at_a), wy = (256.0 * dy / len2) * (at_b - at_a);
    const double sum = w.x + w.y;
    const glm::dvec2 b = w / sum;
    *d_dx = (wx - b * (wx.x + wx.y)) / sum;
    *d_dy = (wy - b * (wy.x + wy.y)) / sum;
    return b;
}

void reference_rasterize_line_setups(const std::vector<LineSetup>& setups, int width, int height,
                                     std::vector<uint64_t>& keys) {
    for (const LineSetup& s : setups) {
        if (s.flags & CLR_LINE_CULLED) continue;
        ReferenceLine l;
        l.drawn = true;
        l.point = (s.flags & CLR_LINE_POINT) != 0;
        l.x0 = s.x0;
        l.y0 = s.y0;
        l.x1 = l.point ? s.x0 : s.x1;
        l.y1 = l.point ? s.y0 : s.y1;
        for (const std::array<int, 2>& p : reference_line_pixels(l, width, height)) {
            float z = s.z_ref + (float(p[0] - s.origin_x) * s.z_dx + float(p[1] - s.origin_y) * s.z_dy);
            z = z > 0.0f ? z : 0.0f;
            if (!(z < 1.0f)) continue;
            uint32_t bits;
            std::memcpy(&bits, &z, 4);
            uint64_t& slot = keys[size_t(p[1]) * size_t(width) + size_t(p[0])];
            slot = std::min(slot, (uint64_t(bits) << 32) | s.primitive);
        }
    }
}

}  // namespace clr
