// reference_setup_triangles.cpp: the oracle's triangle setup (see reference_setup_triangles.h):
// homogeneous clipping in double with the kernel's float error tracked, then exact integer edges.
#include "oracle/reference_setup_triangles.h"

#include <algorithm>
#include <cmath>

#include "oracle/reference_float.h"

namespace clr {

namespace {

// The kernels' guard band (clraster_types.h), in pixels.
constexpr double kGuardBandPixels = CLR_GUARD_BAND_PIXELS;
constexpr double kGuardBandClip = CLR_GUARD_BAND_CLIP;

int64_t floor_div(int64_t a, int64_t b) {
    int64_t q = a / b;
    return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
}

int64_t ceil_div(int64_t a, int64_t b) {
    return -floor_div(-a, b);
}

// ---------------------------------------------------------------------------------------------
// Clipping in homogeneous space, in double.

// A polygon vertex during clipping, with bounds, per component in clip-space units, on how far
// the kernel's float32 version of it may lie from this double one: 0 for the submitted vertices
// (both hold the same floats), grown by each float intersection the kernel computes. A clip
// vertex slides along the edge it was cut from (an error in t) far more than it leaves that
// edge's line (rounding only); `line_error` bounds the latter, `error` the whole displacement.
struct ClipVertex {
    glm::dvec4 c{0.0};
    glm::dvec4 error{0.0}, line_error{0.0};
    bool generated = false;  // made by clipping, not submitted
    int along = -1;          // label of the edge it was cut from
    int label = 0;           // what the polygon edge from this vertex to the next lies on
};

// The kernel's five clip planes as coefficient vectors: distance = dot(k, c), >= 0 inside.
// 0: near (z >= -w); 1..4: the guard band x_window >= -G, <= G, y_window >= -G, <= G.
glm::dvec4 clip_plane(int plane, double hw, double hh) {
    const double g = kGuardBandClip;
    switch (plane) {
        case 0:
            return {0.0, 0.0, 1.0, 1.0};
        case 1:
            return {hw, 0.0, 0.0, hw + g};
        case 2:
            return {-hw, 0.0, 0.0, g - hw};
        case 3:
            return {0.0, hh, 0.0, hh + g};
        default:
            return {0.0, -hh, 0.0, g - hh};
    }
}

double abs_dot(const glm::dvec4& a, const glm::dvec4& b) {
    return std::abs(a.x * b.x) + std::abs(a.y * b.y) + std::abs(a.z * b.z) + std::abs(a.w * b.w);
}

bool lexicographically_less(const glm::dvec4& a, const glm::dvec4& b) {
    if (a.x != b.x) return a.x < b.x;
    if (a.y != b.y) return a.y < b.y;
    if (a.z != b.z) return a.z < b.z;
    return a.w < b.w;
}

// The point where segment a-b (polygon edge label `label`) crosses the plane, computed from the
// lexicographically smaller end (so the two triangles sharing an edge get the same point), with
// its error bounds.
//
// Derivation (first order in u = 2^-24). The kernel evaluates a distance as at most two products
// and one sum: |float d - d| <= 2u sum_i |k_i c_i|, plus sum_i |k_i| E_i for an input vertex
// already off by E. t = da / (da - db) then has |dt| <= 2 (|dda| + |ddb|) / |da - db| + 2u
// (subtraction and division), and each component of a + t (b - a) is off by at most
// max(Ea, Eb) + |b - a| |dt| + 3u (|a| + |b|) (three roundings). Off the line a-b, only the
// ends' own distance from that line and the three roundings count.
ClipVertex clip_intersection(ClipVertex a, double da, ClipVertex b, double db, const glm::dvec4& k,
                             int label) {
    if (lexicographically_less(b.c, a.c)) {
        std::swap(a, b);
        std::swap(da, db);
    }
    double t = da / (da - db);
    ClipVertex p;
    p.c = a.c + t * (b.c - a.c);
    p.generated = true;
    p.along = label;
    const glm::dvec4 abs_k = glm::abs(k);
    double dda = 2.0 * kFloatRoundoff * abs_dot(k, a.c) + glm::dot(abs_k, a.error);
    double ddb = 2.0 * kFloatRoundoff * abs_dot(k, b.c) + glm::dot(abs_k, b.error);
    double dt = 2.0 * (dda + ddb) / std::abs(da - db) + 2.0 * kFloatRoundoff;
    glm::dvec4 rounding = 3.0 * kFloatRoundoff * (glm::abs(a.c) + glm::abs(b.c));
    p.error = glm::max(a.error, b.error) + glm::abs(b.c - a.c) * dt + rounding;
    // How far each end may lie off the line of edge `label`: a submitted vertex not at all, a
    // vertex cut from this same edge by its line error, any other by its whole error.
    auto off_line = [label](const ClipVertex& v) {
        return !v.generated ? glm::dvec4(0.0) : v.along == label ? v.line_error : v.error;
    };
    p.line_error = glm::max(off_line(a), off_line(b)) + rounding;
    return p;
}

// Sutherland-Hodgman against one plane, keeping vertices at distance >= 0.
std::vector<ClipVertex> clip_polygon(const std::vector<ClipVertex>& in, int plane, double hw, double hh) {
    const glm::dvec4 k = clip_plane(plane, hw, hh);
    const int plane_label = plane == 0 ? kLabelNear : kLabelGuard;
    std::vector<ClipVertex> out;
    const size_t n = in.size();
    for (size_t i = 0; i < n; ++i) {
        const ClipVertex& a = in[i];
        const ClipVertex& b = in[(i + 1) % n];
        double da = glm::dot(k, a.c), db = glm::dot(k, b.c);
        if (da >= 0.0) out.push_back(a);
        if ((da >= 0.0) != (db >= 0.0)) {
            ClipVertex p = clip_intersection(a, da, b, db, k, a.label);
            // Entering the inside: the new vertex starts the kept part of edge a-b; leaving it:
            // the polygon runs along the plane from here.
            p.label = da >= 0.0 ? plane_label : a.label;
            out.push_back(p);
        }
    }
    return out;
}

// A polygon vertex in window space, snapped.
struct WindowVertex {
    int64_t x = 0, y = 0;
    double z = 0.0;
    int label = 0, along = -1;
    double position_error = 0.0, line_error = 0.0, depth_error = 0.0;
};

}  // namespace

ReferenceTriangle reference_setup_triangle(const std::array<glm::vec4, 3>& clip, int width, int height,
                                           bool mirrored, const ReferenceSetupMaterial& material) {
    ReferenceTriangle t;
    for (int i = 0; i < 3; ++i)
        for (int c = 0; c < 4; ++c) t.clip_input[size_t(4 * i + c)] = clip[size_t(i)][c];
    const uint32_t culled = CLR_TRI_CULLED;

    for (const glm::vec4& c : clip)
        if (!std::isfinite(c.x) || !std::isfinite(c.y) || !std::isfinite(c.z) || !std::isfinite(c.w)) {
            t.flags = culled | CLR_TRI_NONFINITE;
            return t;
        }
    // Trivial reject: all three outside one frustum plane (comparisons of floats: exact).
    for (int axis = 0; axis < 3; ++axis) {
        bool all_below = true, all_above = true;
        for (const glm::vec4& c : clip) {
            all_below = all_below && c[axis] < -c.w;
            all_above = all_above && c[axis] > c.w;
        }
        if (all_below || all_above) {
            t.flags = culled;
            return t;
        }
    }

    const double hw = 0.5 * width, hh = 0.5 * height;
    std::vector<ClipVertex> polygon(3);
    for (int i = 0; i < 3; ++i) {
        polygon[size_t(i)].c = glm::dvec4(clip[size_t(i)]);
        polygon[size_t(i)].label = i;
    }
    bool clipped = false;
    for (int plane = 0; plane < 5; ++plane) {
        const glm::dvec4 k = clip_plane(plane, hw, hh);
        bool crosses = false;
        for (const ClipVertex& v : polygon) crosses = crosses || glm::dot(k, v.c) < 0.0;
        if (crosses) {
            polygon = clip_polygon(polygon, plane, hw, hh);
            clipped = true;
        }
    }
    if (clipped) t.flags |= CLR_TRI_CLIPPED;
    auto cull = [&t, culled]() {
        t.flags |= culled;
        return t;
    };
    t.flags |= culled;  // until it survives every test below

    // Viewport transform and snapping. The submitted vertices are transformed exactly as the
    // kernel defines it, in float32; vertices made by clipping in double, with error bounds.
    const float hwf = 0.5f * float(width), hhf = 0.5f * float(height);
    std::vector<WindowVertex> window;
    for (const ClipVertex& v : polygon) {
        WindowVertex out;
        out.label = v.label;
        if (!v.generated) {
            const float cx = float(v.c.x), cy = float(v.c.y), cz = float(v.c.z), cw = float(v.c.w);
            if (!(cw > 0.0f)) return cull();
            float xw = (cx / cw + 1.0f) * hwf;
            float yw = (cy / cw + 1.0f) * hhf;
            float zw = (cz / cw) * 0.5f + 0.5f;
            if (!(std::abs(xw) <= CLR_GUARD_BAND_PIXELS) || !(std::abs(yw) <= CLR_GUARD_BAND_PIXELS) ||
                !std::isfinite(zw))
                return cull();
            out.x = int64_t(std::rint(xw * 256.0f));
            out.y = int64_t(std::rint(yw * 256.0f));
            out.z = zw;
        } else {
            const glm::dvec4& c = v.c;
            const glm::dvec4& e = v.error;
            const double w = c.w;
            // The first-order bounds below need the kernel's w to share this one's sign and size;
            // the kernel's own !(w > 0) test can go either way otherwise.
            if (!(e.w < 0.5 * std::abs(w))) t.uncertain_everywhere = true;
            if (!(w > 0.0)) return cull();
            double qx = c.x / w, qy = c.y / w, qz = c.z / w;
            double xw = (qx + 1.0) * hw, yw = (qy + 1.0) * hh, zw = qz * 0.5 + 0.5;
            if (!(std::abs(xw) <= kGuardBandPixels) || !(std::abs(yw) <= kGuardBandPixels) ||
                !std::isfinite(zw))
                return cull();
            // Kernel error of q = c / w: (E_c + |q| E_w) / |w| from the inputs plus u |q| rounding; of
            // (q + 1) * h: h (dq + u |q + 1|) + u |xw|; then xw * 256 and rint: the two snapped
            // values differ by at most 256 (dxw + u |xw|) + 1. Twice the first-order bound, for
            // the terms it neglects.
            auto window_error = [&](double ec, double ew, double q, double half, double value) {
                double dq = (ec + std::abs(q) * ew) / w + kFloatRoundoff * std::abs(q);
                double dv =
                    half * (dq + kFloatRoundoff * std::abs(q + 1.0)) + kFloatRoundoff * std::abs(value);
                return 2.0 * 256.0 * (dv + kFloatRoundoff * std::abs(value)) + 1.0;
            };
            const glm::dvec4& le = v.line_error;
            out.position_error =
                std::max(window_error(e.x, e.w, qx, hw, xw), window_error(e.y, e.w, qy, hh, yw));
            out.line_error =
                std::max(window_error(le.x, le.w, qx, hw, xw), window_error(le.y, le.w, qy, hh, yw));
            out.along = v.along;
            double dqz = (e.z + std::abs(qz) * e.w) / w + kFloatRoundoff * std::abs(qz);
            out.depth_error = 2.0 * (0.5 * dqz + 2.0 * kFloatRoundoff * (std::abs(0.5 * qz) + std::abs(zw)));
            // Clip vertices lie 1024 pixels inside the guard band: the kernel's guard-band check
            // can drop one only if it were that far off.
            if (!(out.position_error < 1024.0 * 256.0)) t.uncertain_everywhere = true;
            out.x = int64_t(std::rint(xw * 256.0));
            out.y = int64_t(std::rint(yw * 256.0));
            out.z = zw;
        }
        // A vertex that snaps onto its predecessor ends a zero-length edge: drop that edge.
        if (!window.empty() && out.x == window.back().x && out.y == window.back().y) {
            WindowVertex& kept = window.back();
            kept.label = out.label;
            kept.position_error = std::max(kept.position_error, out.position_error);
            kept.line_error = kept.position_error;  // merged: no longer on one known edge
            kept.depth_error = std::max(kept.depth_error, out.depth_error);
            continue;
        }
        window.push_back(out);
    }
    if (window.size() > 1 && window.back().x == window.front().x && window.back().y == window.front().y) {
        WindowVertex dropped = window.back();
        window.pop_back();
        window.front().position_error = std::max(window.front().position_error, dropped.position_error);
        window.front().line_error = window.front().position_error;
        window.front().depth_error = std::max(window.front().depth_error, dropped.depth_error);
    }
    for (const WindowVertex& v : window) {
        t.x.push_back(v.x);
        t.y.push_back(v.y);
        t.z.push_back(v.z);
        t.label.push_back(v.label);
        t.position_error.push_back(v.position_error);
        t.line_error.push_back(v.line_error);
        t.along.push_back(v.along);
        t.depth_error.push_back(v.depth_error);
    }
    const size_t m = window.size();
    if (m < 3) return cull();

    // Shoelace area; |x|, |y| <= 2^29 after the guard-band check keep every sum below 2^63.
    int64_t area2 = 0;
    for (size_t i = 0; i < m; ++i) {
        size_t j = (i + 1) % m;
        area2 += t.x[i] * t.y[j] - t.x[j] * t.y[i];
    }
    t.area2 = area2;
    if (area2 == 0) return cull();
    const bool front = (area2 > 0) != mirrored;  // counter-clockwise is front, unless mirrored
    if (!front && !material.double_sided) return cull();
    if (material.discarded) return cull();

    // Coverage edges, oriented so the interior is on the left (counter-clockwise, y up).
    for (size_t i = 0; i < m; ++i) {
        if (t.label[i] == kLabelGuard) continue;  // guard-band edges lie outside every viewport
        size_t j = (i + 1) % m;
        size_t from = area2 > 0 ? i : j, to = area2 > 0 ? j : i;
        ReferenceEdge e;
        e.x0 = t.x[from];
        e.y0 = t.y[from];
        e.dx = t.x[to] - t.x[from];
        e.dy = t.y[to] - t.y[from];
        // The interior's side of the edge is (-dy, dx). Left edge: the interior lies towards +x
        // (dy < 0). Top edge: horizontal with the interior below it in window y (dx < 0).
        e.top_left = e.dy < 0 || (e.dy == 0 && e.dx < 0);
        e.error0 = reference_edge_end_error(t, from, t.label[i]);
        e.error1 = reference_edge_end_error(t, to, t.label[i]);
        t.edges.push_back(e);
    }
    if (t.edges.size() > 4) return cull();  // the kernel keeps four edges (impossible when convex)

    // Pixels whose centres (256 px + 128) lie inside the snapped bounding box.
    int64_t lo_x = *std::min_element(t.x.begin(), t.x.end()),
            hi_x = *std::max_element(t.x.begin(), t.x.end());
    int64_t lo_y = *std::min_element(t.y.begin(), t.y.end()),
            hi_y = *std::max_element(t.y.begin(), t.y.end());
    int64_t px0 = std::max<int64_t>(ceil_div(lo_x - 128, 256), 0);
    int64_t px1 = std::min<int64_t>(floor_div(hi_x - 128, 256), width - 1);
    int64_t py0 = std::max<int64_t>(ceil_div(lo_y - 128, 256), 0);
    int64_t py1 = std::min<int64_t>(floor_div(hi_y - 128, 256), height - 1);
    if (px0 > px1 || py0 > py1) return cull();
    t.min_x = int(px0);
    t.max_x = int(px1);
    t.min_y = int(py0);
    t.max_y = int(py1);

    // Depth plane through the fan triangle (0, j, j + 1) of largest area (the first of equals).
    int64_t best = 0;
    for (size_t i = 1; i + 1 < m; ++i) {
        int64_t a = (t.x[i] - t.x[0]) * (t.y[i + 1] - t.y[0]) - (t.x[i + 1] - t.x[0]) * (t.y[i] - t.y[0]);
        if (std::abs(a) > best) {
            best = std::abs(a);
            t.plane_j = int(i);
        }
    }
    const size_t j = size_t(t.plane_j);
    const double ax = double(t.x[j] - t.x[0]), ay = double(t.y[j] - t.y[0]);
    const double bx = double(t.x[j + 1] - t.x[0]), by = double(t.y[j + 1] - t.y[0]);
    const double det = ax * by - bx * ay;
    const double dz1 = t.z[j] - t.z[0], dz2 = t.z[j + 1] - t.z[0];
    t.plane_x0 = t.x[0];
    t.plane_y0 = t.y[0];
    t.plane_z0 = t.z[0];
    t.gx = (dz1 * by - dz2 * ay) / det;
    t.gy = (dz2 * ax - dz1 * bx) / det;
    t.gx_scale = (std::abs(dz1) * std::abs(by) + std::abs(dz2) * std::abs(ay)) / std::abs(det);
    t.gy_scale = (std::abs(dz2) * std::abs(ax) + std::abs(dz1) * std::abs(bx)) / std::abs(det);

    if (clipped) {
        // The kernel's plane passes through its own three fan vertices, each within e_k of this
        // plane: e_k = its depth error + |grad z| x its position error (x sqrt 2, both axes) +
        // this polygon's own departure from planarity at vertex k (snapping). At a point P of the
        // polygon the kernel plane is then off by at most sum |lambda_i(P)| max e_k, where lambda
        // are P's barycentrics in the kernel's fan triangle. That triangle is the largest of the
        // m - 2 fan triangles, so its area is >= A / (m - 2) for polygon area A, and each
        // |lambda_i| <= (diam^2 / 2) / its area: sum |lambda| <= 1.5 diam^2 (m - 2) / A.
        double grad = std::sqrt(t.gx * t.gx + t.gy * t.gy);
        double e_max = 0.0;
        for (size_t k = 0; k < m; ++k) {
            double on_plane =
                t.plane_z0 + t.gx * double(t.x[k] - t.plane_x0) + t.gy * double(t.y[k] - t.plane_y0);
            e_max = std::max(e_max, t.depth_error[k] + grad * std::sqrt(2.0) * t.position_error[k] +
                                        std::abs(t.z[k] - on_plane));
        }
        double dx = double(hi_x - lo_x), dy = double(hi_y - lo_y);
        double lambda = 1.5 * (dx * dx + dy * dy) * double(m - 2) / (0.5 * std::abs(double(area2)));
        t.clip_depth_slack = lambda * e_max;
    }
    t.flags = (clipped ? CLR_TRI_CLIPPED : 0u) | (front ? 0u : CLR_TRI_BACKFACE) | material.alpha_flags;
    return t;
}

std::vector<ReferenceTriangle> reference_setup_triangles(const std::vector<uint32_t>& indices,
                                                         const std::vector<DrawRecord>& draws,
                                                         const std::vector<ReferenceSetupMaterial>& materials,
                                                         const std::vector<float>& clip, int width,
                                                         int height) {
    std::vector<ReferenceTriangle> out;
    for (uint32_t d = 0; d < draws.size(); ++d) {
        const DrawRecord& draw = draws[d];
        const bool mirrored = (draw.flags & CLR_DRAW_MIRRORED) != 0;
        if (draw.flags & (CLR_DRAW_LINES | CLR_DRAW_POINTS)) {
            // Segments and points hold primitive ids here too (reference_lines.cpp sets them up):
            // culled as triangles.
            ReferenceTriangle t;
            t.draw = d;
            t.vertex.fill(draw.dst_vertex_offset);
            out.insert(out.end(), draw.triangle_count, t);
            continue;
        }
        for (uint32_t i = 0; i < draw.triangle_count; ++i) {
            std::array<uint32_t, 3> local{};
            std::array<glm::vec4, 3> c{};
            bool in_range = true;
            for (int k = 0; k < 3; ++k) {
                local[size_t(k)] = indices[size_t(draw.src_index_offset) + 3 * size_t(i) + size_t(k)];
                in_range = in_range && local[size_t(k)] < draw.vertex_count;
            }
            ReferenceTriangle t;
            if (in_range) {
                for (int k = 0; k < 3; ++k) {
                    size_t v = size_t(draw.dst_vertex_offset) + local[size_t(k)];
                    c[size_t(k)] = glm::vec4(clip[4 * v], clip[4 * v + 1], clip[4 * v + 2], clip[4 * v + 3]);
                }
                t = reference_setup_triangle(c, width, height, mirrored, materials[draw.material]);
            }
            for (int k = 0; k < 3; ++k)
                t.vertex[size_t(k)] =
                    draw.dst_vertex_offset + std::min(local[size_t(k)], draw.vertex_count - 1);
            t.draw = d;
            out.push_back(std::move(t));
        }
    }
    return out;
}

double reference_edge_end_error(const ReferenceTriangle& t, size_t k, int label) {
    return t.along[k] == label ? t.line_error[k] : t.position_error[k];
}

bool reference_covers(const ReferenceTriangle& t, int px, int py) {
    if (!t.visible() || px < t.min_x || px > t.max_x || py < t.min_y || py > t.max_y) return false;
    const int64_t cx = int64_t(px) * 256 + 128, cy = int64_t(py) * 256 + 128;
    for (const ReferenceEdge& e : t.edges) {
        // Cross product of the edge with (centre - start): > 0 on the interior's side. Snapped
        // coordinates within 2^29 and centres within the viewport keep it below 2^62.
        int64_t side = e.dx * (cy - e.y0) - e.dy * (cx - e.x0);
        if (side < 0 || (side == 0 && !e.top_left)) return false;
    }
    return true;
}

static double plane_depth(const ReferenceTriangle& t, int px, int py) {
    return t.plane_z0 + t.gx * double(int64_t(px) * 256 + 128 - t.plane_x0) +
           t.gy * double(int64_t(py) * 256 + 128 - t.plane_y0);
}

double reference_depth(const ReferenceTriangle& t, int px, int py) {
    double z = plane_depth(t, px, py);
    return z > 0.0 ? z : 0.0;
}

// The kernel evaluates, in float32 (u = 2^-24 per operation):
//   gx = (dz1 by - dz2 ay) / det       dz = Z_k - Z_0, det and a, b converted from int64
//   z_ref = Z_0 + (gx ox + gy oy)      ox = 256 min_x + 128 - X_0, converted from int64
//   z = z_ref + ((px - min_x) 256 gx + (py - min_y) 256 gy)
// Counting roundings: gx is off by <= 6u gx_scale (two conversions and a difference inside the
// products, two products, a subtraction, a division); each product of gx with an offset adds 2u
// of it, each sum u of its result. In total |error| <= 10u (|Z_0| + |z| + gx_scale (|ox| + 256 |dpx|)
// + gy_scale (|oy| + 256 |dpy|)); the bound is 16u of that, for the second-order terms. The oracle's
// own double error is ~2^-53 of the same terms and needs no room. Clipped polygons add the
// slack of reference_setup_triangle for their plane itself.
double reference_depth_tolerance(const ReferenceTriangle& t, int px, int py) {
    const double ox =
        std::abs(double(int64_t(t.min_x) * 256 + 128 - t.plane_x0)) + 256.0 * double(px - t.min_x);
    const double oy =
        std::abs(double(int64_t(t.min_y) * 256 + 128 - t.plane_y0)) + 256.0 * double(py - t.min_y);
    return 16.0 * kFloatRoundoff *
               (std::abs(t.plane_z0) + std::abs(plane_depth(t, px, py)) + t.gx_scale * ox + t.gy_scale * oy) +
           t.clip_depth_slack;
}

}  // namespace clr
