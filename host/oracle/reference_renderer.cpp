// reference_renderer.cpp: the oracle (see reference_renderer.h for what it promises). Plain loops
// over triangles and pixels; nothing here is shared with the kernels.
#include "oracle/reference_renderer.h"
#include "common/srgb.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace clr {

namespace {

// Unit roundoff of float32 (round to nearest): every correctly rounded float operation returns
// x (1 + e) with |e| <= 2^-24.
constexpr double kFloatRoundoff = 0x1p-24;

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

// Linear colour as the pipeline stores it: clamped to [0, 3e38], NaN to 0.
double clamp_linear(double c) {
    return c > 0.0 ? std::min(c, 3.0e38) : 0.0;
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

// How far the kernel may have put polygon vertex k off the edge labelled `label` that ends there:
// a vertex cut from that edge only by its line error, a vertex cut from another by its whole
// error (the edge is then the clip plane's, and the vertex slides across it).
double edge_end_error(const ReferenceTriangle& t, size_t k, int label) {
    return t.along[k] == label ? t.line_error[k] : t.position_error[k];
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Stage 1.

ReferenceVertices reference_vertex_transform(const std::vector<float>& positions,
                                             const std::vector<float>& normals,
                                             const std::vector<DrawRecord>& draws,
                                             const float view_proj[16]) {
    size_t total = 0;
    for (const DrawRecord& d : draws)
        total = std::max<size_t>(total, size_t(d.dst_vertex_offset) + d.vertex_count);
    ReferenceVertices out;
    out.clip.assign(4 * total, 0.0f);
    out.world.assign(3 * total, 0.0f);
    out.normal.assign(3 * total, 0.0f);
    const float* vp = view_proj;
    for (const DrawRecord& d : draws) {
        const float* m = d.world;
        const float* nm = d.normal_matrix;
        for (uint32_t i = 0; i < d.vertex_count; ++i) {
            const size_t src = size_t(d.src_vertex_offset) + i, dst = size_t(d.dst_vertex_offset) + i;
            const float px = positions[3 * src], py = positions[3 * src + 1], pz = positions[3 * src + 2];
            // Column-major m * (p, 1), each row summed left to right: the order the stage defines.
            float wx = m[0] * px + m[4] * py + m[8] * pz + m[12];
            float wy = m[1] * px + m[5] * py + m[9] * pz + m[13];
            float wz = m[2] * px + m[6] * py + m[10] * pz + m[14];
            out.world[3 * dst] = wx;
            out.world[3 * dst + 1] = wy;
            out.world[3 * dst + 2] = wz;
            for (int r = 0; r < 4; ++r)
                out.clip[4 * dst + r] = vp[r] * wx + vp[4 + r] * wy + vp[8 + r] * wz + vp[12 + r];
            const float nx = normals[3 * src], ny = normals[3 * src + 1], nz = normals[3 * src + 2];
            for (int r = 0; r < 3; ++r)
                out.normal[3 * dst + r] = nm[r] * nx + nm[4 + r] * ny + nm[8 + r] * nz;
        }
    }
    return out;
}

// ---------------------------------------------------------------------------------------------
// Stage 2.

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
        e.error0 = edge_end_error(t, from, t.label[i]);
        e.error1 = edge_end_error(t, to, t.label[i]);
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

// ---------------------------------------------------------------------------------------------
// Stage 3.

namespace {

// Two triangles from bit-identical clip-space vertices in the same order: the kernel computes
// bit-identical depths for them, so their tie always goes to the lower index, as here.
bool depth_twins(const ReferenceTriangle& a, const ReferenceTriangle& b) {
    return std::memcmp(a.clip_input.data(), b.clip_input.data(), sizeof(float) * 12) == 0;
}

// Squared distance from point (px, py) to segment (x0, y0) + s (dx, dy), s in [0, 1], and s.
double segment_distance(double px, double py, double x0, double y0, double dx, double dy, double* s_out) {
    double len2 = dx * dx + dy * dy;
    double s = len2 > 0.0 ? std::clamp(((px - x0) * dx + (py - y0) * dy) / len2, 0.0, 1.0) : 0.0;
    double ex = x0 + s * dx - px, ey = y0 + s * dy - py;
    *s_out = s;
    return std::sqrt(ex * ex + ey * ey);
}

// Marks pixels whose centre lies within the kernel's possible displacement of a clipped edge.
// Each end of the kernel's edge lies within error0 (error1) of this edge's end in x and y, so a
// point at parameter s is within sqrt(2) ((1 - s) error0 + s error1) of this one.
void mark_clipped_edge(const ReferenceEdge& e, int width, int height, std::vector<uint8_t>& uncertain) {
    if (e.error0 <= 0.0 && e.error1 <= 0.0) return;
    const double reach = std::sqrt(2.0) * std::max(e.error0, e.error1);
    const double x0 = double(e.x0), y0 = double(e.y0), x1 = double(e.x0 + e.dx), y1 = double(e.y0 + e.dy);
    auto pixel_range = [](double lo, double hi, int size, int64_t* first, int64_t* last) {
        *first = std::max<int64_t>(0, int64_t(std::floor((lo - 128.0) / 256.0)));
        *last = std::min<int64_t>(size - 1, int64_t(std::ceil((hi - 128.0) / 256.0)));
    };
    int64_t first_x, last_x, first_y, last_y;
    pixel_range(std::min(x0, x1) - reach, std::max(x0, x1) + reach, width, &first_x, &last_x);
    pixel_range(std::min(y0, y1) - reach, std::max(y0, y1) + reach, height, &first_y, &last_y);
    for (int64_t py = first_y; py <= last_y; ++py)
        for (int64_t px = first_x; px <= last_x; ++px) {
            double s = 0.0;
            double d = segment_distance(double(px * 256 + 128), double(py * 256 + 128), x0, y0, double(e.dx),
                                        double(e.dy), &s);
            if (d <= std::sqrt(2.0) * ((1.0 - s) * e.error0 + s * e.error1))
                uncertain[size_t(py) * size_t(width) + size_t(px)] |= kUncertainEdge;
        }
}

}  // namespace

ReferenceVisibility reference_coverage(const std::vector<ReferenceTriangle>& triangles, int width, int height,
                                       const AlphaTestFunction& alpha_test) {
    ReferenceVisibility v;
    v.width = width;
    v.height = height;
    const size_t pixels = size_t(width) * size_t(height);
    v.triangle.assign(pixels, CLR_NO_TRIANGLE);
    v.depth.assign(pixels, 1.0);
    v.coverage.assign(pixels, 0);
    v.uncertain.assign(pixels, 0);

    auto opaque = [](const ReferenceTriangle& tri) { return tri.visible() && !(tri.flags & CLR_TRI_BLEND); };
    auto alpha = [&](uint32_t t, const ReferenceTriangle& tri, int px, int py) {
        return (tri.flags & CLR_TRI_ALPHA_TEST) && alpha_test ? alpha_test(t, px, py) : AlphaTest::Keep;
    };

    // Pass 1: the nearest kept fragment with depth < 1; triangles in index order, so at equal
    // depth the first (lowest index) stays. Coverage counts every drawn triangle. A fragment whose
    // alpha test is uncertain counts as kept here; pass 2 marks the pixel.
    for (uint32_t t = 0; t < triangles.size(); ++t) {
        const ReferenceTriangle& tri = triangles[t];
        if (!tri.visible()) continue;
        for (int py = tri.min_y; py <= tri.max_y; ++py)
            for (int px = tri.min_x; px <= tri.max_x; ++px) {
                if (!reference_covers(tri, px, py)) continue;
                size_t p = size_t(py) * size_t(width) + size_t(px);
                ++v.coverage[p];
                if (!opaque(tri)) continue;
                double z = reference_depth(tri, px, py);
                if (!(z < 1.0 && z < v.depth[p]) || alpha(t, tri, px, py) == AlphaTest::Discard) continue;
                v.depth[p] = z;
                v.triangle[p] = t;
            }
    }

    // Pass 2: could float32 depths (or alpha) have chosen differently? Yes where the winner lies
    // within its bound of the far plane, or another candidate (not a bit-identical twin) lies
    // within the two bounds of the winner, or nothing won but a candidate lies within its bound
    // of 1; or where such a candidate, or the winner, has an uncertain alpha test.
    std::vector<double> winner_bound(pixels, 0.0);
    for (size_t p = 0; p < pixels; ++p) {
        if (v.triangle[p] == CLR_NO_TRIANGLE) continue;
        int px = int(p % size_t(width)), py = int(p / size_t(width));
        winner_bound[p] = reference_depth_tolerance(triangles[v.triangle[p]], px, py);
        if (v.depth[p] + winner_bound[p] >= 1.0) v.uncertain[p] |= kUncertainDepth;
    }
    for (uint32_t t = 0; t < triangles.size(); ++t) {
        const ReferenceTriangle& tri = triangles[t];
        if (!opaque(tri)) continue;
        for (int py = tri.min_y; py <= tri.max_y; ++py)
            for (int px = tri.min_x; px <= tri.max_x; ++px) {
                size_t p = size_t(py) * size_t(width) + size_t(px);
                if (!reference_covers(tri, px, py)) continue;
                AlphaTest a = alpha(t, tri, px, py);
                if (a == AlphaTest::Discard) continue;
                double z = reference_depth(tri, px, py), bound = reference_depth_tolerance(tri, px, py);
                if (z - bound >= 1.0) continue;  // discarded by the far plane either way
                if (v.triangle[p] == t) {
                    if (a == AlphaTest::Uncertain) v.uncertain[p] |= kUncertainAlpha;
                    continue;
                }
                bool competes = v.triangle[p] == CLR_NO_TRIANGLE || z - bound <= v.depth[p] + winner_bound[p];
                if (!competes) continue;
                if (a == AlphaTest::Uncertain) v.uncertain[p] |= kUncertainAlpha;
                if (v.triangle[p] == CLR_NO_TRIANGLE || !depth_twins(tri, triangles[v.triangle[p]]))
                    v.uncertain[p] |= kUncertainDepth;
            }
    }

    // Pass 3: clipped triangles, drawn or not (a float vertex can make a culled sliver visible),
    // make coverage itself uncertain next to their clipped edges; one whose very drawing is in
    // doubt makes every pixel uncertain.
    for (const ReferenceTriangle& tri : triangles) {
        if (!tri.clipped()) continue;
        if (tri.uncertain_everywhere) {
            for (uint8_t& u : v.uncertain) u |= kUncertainEdge | kUncertainDepth;
            continue;
        }
        const size_t m = tri.x.size();
        for (size_t i = 0; i < m; ++i) {
            size_t j = (i + 1) % m;
            if (tri.label[i] == kLabelGuard) continue;
            ReferenceEdge e;
            e.x0 = tri.x[i];
            e.y0 = tri.y[i];
            e.dx = tri.x[j] - tri.x[i];
            e.dy = tri.y[j] - tri.y[i];
            e.error0 = edge_end_error(tri, i, tri.label[i]);
            e.error1 = edge_end_error(tri, j, tri.label[i]);
            mark_clipped_edge(e, width, height, v.uncertain);
        }
    }
    return v;
}

std::vector<uint64_t> reference_rasterize_setups(const std::vector<TriSetup>& setups, int width, int height) {
    std::vector<uint64_t> keys(size_t(width) * size_t(height), CLR_EMPTY_KEY);
    for (uint32_t t = 0; t < setups.size(); ++t) {
        const TriSetup& s = setups[t];
        if (s.flags & (CLR_TRI_CULLED | CLR_TRI_BLEND)) continue;  // BLEND: composited later
        for (int py = std::max(s.min_y, 0); py <= std::min(s.max_y, height - 1); ++py)
            for (int px = std::max(s.min_x, 0); px <= std::min(s.max_x, width - 1); ++px) {
                bool inside = true;
                for (int e = 0; e < 4 && inside; ++e) {
                    __int128 value = __int128(s.edge_c[e]) + __int128(256) * (__int128(s.edge_a[e]) * px +
                                                                              __int128(s.edge_b[e]) * py);
                    inside = value >= 0;
                }
                if (!inside) continue;
                float z = s.z_ref + (float(px - s.min_x) * s.z_dx + float(py - s.min_y) * s.z_dy);
                z = z > 0.0f ? z : 0.0f;
                if (!(z < 1.0f)) continue;
                uint32_t bits;
                std::memcpy(&bits, &z, 4);
                uint64_t key = (uint64_t(bits) << 32) | t;
                uint64_t& slot = keys[size_t(py) * size_t(width) + size_t(px)];
                slot = std::min(slot, key);
            }
    }
    return keys;
}

std::vector<uint32_t> reference_count_coverage(const std::vector<TriSetup>& setups, int width, int height) {
    std::vector<uint32_t> counts(size_t(width) * size_t(height), 0);
    for (const TriSetup& s : setups) {
        if (s.flags & CLR_TRI_CULLED) continue;
        for (int py = std::max(s.min_y, 0); py <= std::min(s.max_y, height - 1); ++py)
            for (int px = std::max(s.min_x, 0); px <= std::min(s.max_x, width - 1); ++px) {
                bool inside = true;
                for (int e = 0; e < 4 && inside; ++e)
                    inside = __int128(s.edge_c[e]) +
                                 __int128(256) * (__int128(s.edge_a[e]) * px + __int128(s.edge_b[e]) * py) >=
                             0;
                if (inside) ++counts[size_t(py) * size_t(width) + size_t(px)];
            }
    }
    return counts;
}

// ---------------------------------------------------------------------------------------------
// Stage 4.

namespace {


int wrap_texel(int i, int n, uint32_t mode) {
    if (mode == CLR_WRAP_CLAMP) return std::clamp(i, 0, n - 1);
    if (mode == CLR_WRAP_REPEAT) return ((i % n) + n) % n;
    int period = 2 * n, r = ((i % period) + period) % period;  // mirrored repeat
    return r < n ? r : period - 1 - r;
}

// One period of the wrap mode (clamp: anything beyond [-1, 2] clamps the same).
double reduce_coordinate(double u, uint32_t mode) {
    if (mode == CLR_WRAP_REPEAT) return u - std::floor(u);
    if (mode == CLR_WRAP_MIRROR) return u - 2.0 * std::floor(0.5 * u);
    return std::clamp(u, -1.0, 2.0);
}

glm::dvec4 fetch(const ReferenceTexture& tex, const ReferenceTexture::Level& level, int x, int y) {
    const uint8_t* t = &level.rgba[(size_t(y) * size_t(level.width) + size_t(x)) * 4];
    if (tex.srgb)
        return {srgb_decode(t[0] / 255.0), srgb_decode(t[1] / 255.0), srgb_decode(t[2] / 255.0),
                t[3] / 255.0};
    return glm::dvec4(t[0], t[1], t[2], t[3]) / 255.0;
}

glm::dvec4 sample_level(const ReferenceTexture& tex, size_t level_index, double u, double v, bool bilinear) {
    const ReferenceTexture::Level& level = tex.levels[level_index];
    const int w = level.width, h = level.height;
    if (!bilinear)
        return fetch(tex, level, wrap_texel(int(std::floor(u * w)), w, tex.wrap_s),
                     wrap_texel(int(std::floor(v * h)), h, tex.wrap_t));
    // Texel centres at (i + 0.5) / w: weights from the position relative to the four around.
    double x = u * w - 0.5, y = v * h - 0.5;
    double x0 = std::floor(x), y0 = std::floor(y), fx = x - x0, fy = y - y0;
    int ix0 = wrap_texel(int(x0), w, tex.wrap_s), ix1 = wrap_texel(int(x0) + 1, w, tex.wrap_s);
    int iy0 = wrap_texel(int(y0), h, tex.wrap_t), iy1 = wrap_texel(int(y0) + 1, h, tex.wrap_t);
    return (fetch(tex, level, ix0, iy0) * (1.0 - fx) + fetch(tex, level, ix1, iy0) * fx) * (1.0 - fy) +
           (fetch(tex, level, ix0, iy1) * (1.0 - fx) + fetch(tex, level, ix1, iy1) * fx) * fy;
}

glm::dvec3 load3(const std::vector<float>& a, size_t i) {
    return glm::dvec3(a[3 * i], a[3 * i + 1], a[3 * i + 2]);
}

// The direction towards `light` from p and its attenuation (KHR_lights_punctual's range window
// and cone; attenuation 1 / (kc + kl c + kq c^2), floored so a light at the surface stays finite).
double light_direction(const ReferenceLight& light, const glm::dvec3& p, const glm::dvec3& n, glm::dvec3* l) {
    if (light.type == CLR_LIGHT_DIRECTIONAL) {
        *l = light.direction;
        return 1.0;
    }
    glm::dvec3 to_light = light.position - p;
    double c = glm::length(to_light);
    *l = c > 0.0 ? to_light / c : n;  // a light exactly at the surface lights it head-on
    const glm::dvec3& k = light.attenuation;
    double attenuation = 1.0 / std::max(k.x + k.y * c + k.z * c * c, 1e-6);
    if (light.range > 0.0) {
        double r = c / light.range;
        attenuation *= std::clamp(1.0 - r * r * r * r, 0.0, 1.0);  // KHR_lights_punctual's window
    }
    if (light.type == CLR_LIGHT_SPOT) {
        double cd = glm::dot(light.direction, -*l);
        double cone =
            std::clamp((cd - light.cos_outer) / std::max(light.cos_inner - light.cos_outer, 1e-4), 0.0, 1.0);
        attenuation *= cone * cone;
    }
    return attenuation;
}

// Sum over the lights of radiance x attenuation x max(n.l, 0) (diffuse) and of radiance x
// attenuation x max(n.h, 0)^s where n.l > 0 (specular): CONVENTIONS.md's Blinn-Phong terms.
void accumulate_lights(const ReferenceShadingState& s, const glm::dvec3& n, const glm::dvec3& p,
                       const glm::dvec3& view, double shininess, glm::dvec3* diffuse, glm::dvec3* specular) {
    *diffuse = *specular = glm::dvec3(0.0);
    for (const ReferenceLight& light : s.lights) {
        glm::dvec3 l;
        glm::dvec3 radiance = light.radiance * light_direction(light, p, n, &l);
        double ndl = glm::dot(n, l);
        *diffuse += radiance * std::max(ndl, 0.0);
        if (s.specular && ndl > 0.0) {
            glm::dvec3 h = l + view;
            double hl = glm::length(h);
            h = hl > 0.0 ? h / hl : n;
            *specular += radiance * std::pow(std::max(glm::dot(n, h), 0.0), shininess);
        }
    }
}

glm::dvec3 view_direction(const ReferenceShadingState& s, const glm::dvec3& p, const glm::dvec3& n) {
    if (s.orthographic) return s.view_dir;
    glm::dvec3 v = s.eye - p;
    double vl = glm::length(v);
    return vl > 0.0 ? v / vl : n;
}

// UV of channel `channel` at the fragment and its change per pixel.
void fragment_uv(const ReferenceShadingState& s, const ReferenceFragment& f, int channel, glm::dvec2* uv,
                 glm::dvec2* d_dx, glm::dvec2* d_dy, double* error) {
    const DrawRecord& draw = s.draws[f.draw];
    *uv = *d_dx = *d_dy = glm::dvec2(0.0);
    std::array<glm::dvec2, 3> t;
    for (size_t i = 0; i < 3; ++i) {
        size_t src = size_t(f.vertex[i]) - draw.dst_vertex_offset + draw.src_vertex_offset;
        t[i] = glm::dvec2(s.texcoords[6 * src + 2 * size_t(channel)],
                          s.texcoords[6 * src + 2 * size_t(channel) + 1]);
        *uv += f.b[int(i)] * t[i];
        *d_dx += f.db_dx[int(i)] * t[i];
        *d_dy += f.db_dy[int(i)] * t[i];
    }
    // The kernel's UV error: b_error times each vertex's UV (after its shift by an even integer
    // taken from the first vertex, which leaves them within the triangle's UV extent + 2), plus
    // about four roundings of the interpolation and of reducing and scaling the coordinate.
    glm::dvec2 shift = 2.0 * glm::floor(0.5 * t[0]);
    double extent = 0.0;
    for (const glm::dvec2& ti : t) extent += std::max(std::abs(ti.x - shift.x), std::abs(ti.y - shift.y));
    *error = f.b_error * extent + 8.0 * kFloatRoundoff * (extent + 1.0);
}

glm::dvec4 sample_slot(const ReferenceShadingState& s, const ReferenceFragment& f, int texture, int channel,
                       glm::dvec2 uv_offset = glm::dvec2(0.0), double lod_offset = 0.0) {
    glm::dvec2 uv, d_dx, d_dy;
    double error;
    fragment_uv(s, f, channel, &uv, &d_dx, &d_dy, &error);
    const ReferenceTexture& tex = s.textures[size_t(texture)];
    glm::dvec2 size(tex.levels[0].width, tex.levels[0].height);
    double rho = std::max(glm::length(d_dx * size), glm::length(d_dy * size));
    uv += uv_offset;
    return reference_sample(tex, uv.x, uv.y, std::log2(rho) + lod_offset, s.filter_min, s.filter_mag);
}

}  // namespace

ReferenceTexture reference_texture(const Texture& texture, bool srgb) {
    ReferenceTexture r;
    r.srgb = srgb;
    r.wrap_s = texture.wrap_s == WrapMode::ClampToEdge      ? CLR_WRAP_CLAMP
               : texture.wrap_s == WrapMode::MirroredRepeat ? CLR_WRAP_MIRROR
                                                            : CLR_WRAP_REPEAT;
    r.wrap_t = texture.wrap_t == WrapMode::ClampToEdge      ? CLR_WRAP_CLAMP
               : texture.wrap_t == WrapMode::MirroredRepeat ? CLR_WRAP_MIRROR
                                                            : CLR_WRAP_REPEAT;
    switch (texture.min_filter) {
        case Filter::Nearest:
            r.min_filter = CLR_FILTER_NEAREST;
            break;
        case Filter::Linear:
            r.min_filter = CLR_FILTER_LINEAR;
            break;
        case Filter::NearestMipmapNearest:
            r.min_filter = CLR_FILTER_NEAREST_MIPMAP_NEAREST;
            break;
        case Filter::LinearMipmapNearest:
            r.min_filter = CLR_FILTER_LINEAR_MIPMAP_NEAREST;
            break;
        case Filter::NearestMipmapLinear:
            r.min_filter = CLR_FILTER_NEAREST_MIPMAP_LINEAR;
            break;
        default:
            r.min_filter = CLR_FILTER_LINEAR_MIPMAP_LINEAR;
    }
    r.mag_filter = texture.mag_filter == Filter::Nearest ? CLR_FILTER_NEAREST : CLR_FILTER_LINEAR;
    r.levels.push_back({texture.width, texture.height, texture.rgba});
    while (r.levels.back().width > 1 || r.levels.back().height > 1) {
        const ReferenceTexture::Level& src = r.levels.back();
        ReferenceTexture::Level dst;
        dst.width = std::max(1, src.width / 2);
        dst.height = std::max(1, src.height / 2);
        dst.rgba.resize(size_t(dst.width) * size_t(dst.height) * 4);
        for (int y = 0; y < dst.height; ++y)
            for (int x = 0; x < dst.width; ++x)
                for (int c = 0; c < 4; ++c) {
                    int bytes[4];
                    for (int k = 0; k < 4; ++k) {
                        int sx = std::min(2 * x + (k & 1), src.width - 1),
                            sy = std::min(2 * y + (k >> 1), src.height - 1);
                        bytes[k] = src.rgba[(size_t(sy) * size_t(src.width) + size_t(sx)) * 4 + size_t(c)];
                    }
                    uint8_t out;
                    if (srgb && c < 3) {
                        double mean = 0.0;
                        for (int b : bytes) mean += srgb_decode(b / 255.0) / 4.0;
                        out = uint8_t(std::floor(srgb_encode(mean) * 255.0 + 0.5));
                    } else {
                        out = uint8_t((bytes[0] + bytes[1] + bytes[2] + bytes[3] + 2) / 4);
                    }
                    dst.rgba[(size_t(y) * size_t(dst.width) + size_t(x)) * 4 + size_t(c)] = out;
                }
        r.levels.push_back(std::move(dst));
    }
    return r;
}

glm::dvec4 reference_sample(const ReferenceTexture& tex, double u, double v, double lod, uint32_t min_filter,
                            uint32_t mag_filter) {
    if (min_filter == CLR_FILTER_FROM_SAMPLER) {
        min_filter = tex.min_filter;
        mag_filter = tex.mag_filter;
    }
    double ur = reduce_coordinate(u, tex.wrap_s), vr = reduce_coordinate(v, tex.wrap_t);
    if (!(lod > 0.0)) return sample_level(tex, 0, ur, vr, mag_filter == CLR_FILTER_LINEAR);  // magnification
    if (min_filter == CLR_FILTER_NEAREST || min_filter == CLR_FILTER_LINEAR)
        return sample_level(tex, 0, ur, vr, min_filter == CLR_FILTER_LINEAR);
    const double max_level = double(tex.levels.size() - 1);
    lod = std::min(lod, max_level);
    bool bilinear =
        min_filter == CLR_FILTER_LINEAR_MIPMAP_NEAREST || min_filter == CLR_FILTER_LINEAR_MIPMAP_LINEAR;
    if (min_filter == CLR_FILTER_NEAREST_MIPMAP_NEAREST || min_filter == CLR_FILTER_LINEAR_MIPMAP_NEAREST)
        return sample_level(tex, lod <= 0.5 ? 0 : size_t(std::ceil(lod + 0.5)) - 1, ur, vr, bilinear);
    size_t level0 = size_t(std::floor(lod)), level1 = std::min(level0 + 1, tex.levels.size() - 1);
    double f = lod - double(level0);
    glm::dvec4 a = sample_level(tex, level0, ur, vr, bilinear);
    if (level1 == level0 || f == 0.0) return a;
    return a * (1.0 - f) + sample_level(tex, level1, ur, vr, bilinear) * f;
}

double reference_specular(double roughness) {
    return 0.04 * (1.0 - std::clamp(roughness, 0.0, 1.0));
}

double reference_shininess(double roughness) {
    double r = std::clamp(roughness, 0.0, 1.0);
    return std::clamp(2.0 / std::max(r * r * r * r, 1e-8) - 2.0, 1.0, 10000.0);
}

ReferenceMaterial reference_material(const Material& m) {
    ReferenceMaterial r;
    r.base_color = glm::dvec4(m.base_color);
    r.emissive = glm::dvec3(m.emissive);
    r.roughness = m.roughness;
    r.specular = reference_specular(m.roughness);
    r.shininess = reference_shininess(m.roughness);
    r.alpha_cutoff = m.alpha_cutoff;
    r.unlit = m.unlit;
    return r;
}

ReferenceMaterial reference_material(const MaterialRecord& m) {
    ReferenceMaterial r;
    r.base_color = glm::dvec4(m.base_color[0], m.base_color[1], m.base_color[2], m.base_color[3]);
    r.emissive = glm::dvec3(m.emissive[0], m.emissive[1], m.emissive[2]);
    r.specular = m.specular;
    r.shininess = m.shininess;
    r.roughness = m.roughness;
    r.alpha_cutoff = m.alpha_cutoff;
    r.unlit = (m.flags & CLR_MATERIAL_UNLIT) != 0;
    return r;
}

ReferenceLight reference_light(const LightRecord& l) {
    ReferenceLight r;
    r.type = l.type;
    r.position = glm::dvec3(l.position[0], l.position[1], l.position[2]);
    r.direction = glm::dvec3(l.direction[0], l.direction[1], l.direction[2]);
    r.radiance = glm::dvec3(l.radiance[0], l.radiance[1], l.radiance[2]);
    r.range = l.range;
    r.cos_inner = l.cos_inner;
    r.cos_outer = l.cos_outer;
    r.attenuation = glm::dvec3(l.attenuation[0], l.attenuation[1], l.attenuation[2]);
    return r;
}

ReferenceFragment reference_fragment(const ReferenceShadingState& s, int px, int py,
                                     const std::array<uint32_t, 3>& vertex, uint32_t draw, bool backface) {
    ReferenceFragment f;
    f.vertex = vertex;
    f.draw = draw;
    f.backface = backface;
    // Perspective-correct barycentrics in 2D homogeneous coordinates: vertex i's weight is
    // f_i = (x_ndc, y_ndc, 1) . (r_j x r_k) with r = (x, y, w) in clip space, over their sum; the
    // derivatives per pixel follow analytically, d(f_i / S) = (df_i - b_i dS) / S.
    const double sx = 2.0 / s.width, sy = 2.0 / s.height;
    const glm::dvec3 p((px + 0.5) * sx - 1.0, (py + 0.5) * sy - 1.0, 1.0);
    std::array<glm::dvec3, 3> r;
    for (size_t i = 0; i < 3; ++i) {
        const float* c = &s.vertices.clip[4 * size_t(vertex[i])];
        r[i] = glm::dvec3(c[0], c[1], c[3]);
    }
    const glm::dvec3 k[3] = {glm::cross(r[1], r[2]), glm::cross(r[2], r[0]), glm::cross(r[0], r[1])};
    glm::dvec3 w(glm::dot(p, k[0]), glm::dot(p, k[1]), glm::dot(p, k[2]));
    double sum = w.x + w.y + w.z;
    f.b = w / sum;
    glm::dvec3 dx(k[0].x, k[1].x, k[2].x), dy(k[0].y, k[1].y, k[2].y);
    f.db_dx = (dx - f.b * (dx.x + dx.y + dx.z)) / sum * sx;
    f.db_dy = (dy - f.b * (dy.x + dy.y + dy.z)) / sum * sy;

    // Error bound of the kernel's float b. Each f_i is a dot product of the pixel (itself a few
    // roundings off) with a cross product: |float f_i - f_i| <= 8u F_i, where F_i sums the
    // magnitudes of every product in it. The sum S adds those and 2u sum |f|, and the division
    // one rounding: |db_i| <= (8u F_i + |b_i| (8u sum F + 2u sum |f|)) / |S| + u |b_i|. Twice
    // that, for second-order terms.
    double F[3], total = 0.0, max_b = 0.0, max_F = 0.0;
    for (int i = 0; i < 3; ++i) {
        const glm::dvec3& a = r[size_t((i + 1) % 3)];
        const glm::dvec3& c = r[size_t((i + 2) % 3)];
        glm::dvec3 mag(std::abs(a.y * c.z) + std::abs(a.z * c.y), std::abs(a.z * c.x) + std::abs(a.x * c.z),
                       std::abs(a.x * c.y) + std::abs(a.y * c.x));
        F[i] = std::abs(p.x) * mag.x + std::abs(p.y) * mag.y + mag.z;
        total += F[i];
        max_F = std::max(max_F, F[i]);
        max_b = std::max(max_b, std::abs(f.b[i]));
    }
    double fsum = std::abs(w.x) + std::abs(w.y) + std::abs(w.z);
    f.b_error = 2.0 * ((8.0 * kFloatRoundoff * max_F +
                        max_b * (8.0 * kFloatRoundoff * total + 2.0 * kFloatRoundoff * fsum)) /
                           std::abs(sum) +
                       kFloatRoundoff * max_b);
    return f;
}

glm::dvec4 reference_base_color(const ReferenceShadingState& s, const ReferenceFragment& f,
                                glm::dvec2 uv_offset, double lod_offset) {
    const DrawRecord& draw = s.draws[f.draw];
    const ReferenceMaterial& material = s.materials[draw.material];
    glm::dvec4 base = material.base_color;
    if (material.base_color_texture >= 0)
        base *= sample_slot(s, f, material.base_color_texture, 0, uv_offset, lod_offset);
    if (s.use_vertex_colors) {
        glm::dvec4 vc(0.0);
        for (size_t i = 0; i < 3; ++i) {
            size_t src = size_t(f.vertex[i]) - draw.dst_vertex_offset + draw.src_vertex_offset;
            vc += f.b[int(i)] * glm::dvec4(s.colors[4 * src], s.colors[4 * src + 1], s.colors[4 * src + 2],
                                           s.colors[4 * src + 3]);
        }
        base *= vc;
    }
    return base;
}

AlphaTest reference_alpha_test(const ReferenceShadingState& s, const ReferenceFragment& f) {
    const DrawRecord& draw = s.draws[f.draw];
    const ReferenceMaterial& material = s.materials[draw.material];
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    double uv_error = 0.0;
    if (material.base_color_texture >= 0) {
        glm::dvec2 uv, d_dx, d_dy;
        fragment_uv(s, f, 0, &uv, &d_dx, &d_dy, &uv_error);
    }
    // The alpha over every corner of the kernel's possible UV error box, at the LOD and 1/64 of
    // a level either side.
    for (double du : {-uv_error, 0.0, uv_error})
        for (double dv : {-uv_error, 0.0, uv_error})
            for (double dl : {-1.0 / 64.0, 0.0, 1.0 / 64.0}) {
                double a = reference_base_color(s, f, glm::dvec2(du, dv), dl).w;
                lo = std::min(lo, a);
                hi = std::max(hi, a);
                if (material.base_color_texture < 0) break;
            }
    // Plus the float products and the interpolated vertex-colour alpha (b_error per vertex).
    double slack = 4.0 * kFloatRoundoff * std::abs(hi) + (s.use_vertex_colors ? 3.0 * f.b_error : 0.0);
    if (lo - slack >= material.alpha_cutoff) return AlphaTest::Keep;
    if (hi + slack < material.alpha_cutoff) return AlphaTest::Discard;
    return AlphaTest::Uncertain;
}

glm::dvec3 reference_shade(const ReferenceShadingState& s, const ReferenceFragment& f) {
    const ReferenceVertices& verts = s.vertices;
    const DrawRecord& draw = s.draws[f.draw];
    const ReferenceMaterial& material = s.materials[draw.material];
    glm::dvec4 base = reference_base_color(s, f);
    if (s.scene_lighting && material.unlit) return glm::dvec3(base);  // KHR_materials_unlit

    double ks = material.specular;
    glm::dvec3 color;
    if (s.shading_mode == CLR_SHADING_PHONG) {
        glm::dvec3 pos(0.0), n(0.0);
        for (size_t i = 0; i < 3; ++i) {
            pos += f.b[int(i)] * load3(verts.world, f.vertex[i]);
            n += f.b[int(i)] * load3(verts.normal, f.vertex[i]);
        }
        double nl = glm::length(n);
        if (!(nl > 1e-20) || !std::isfinite(nl)) {
            // Zero or broken normals: the geometric normal of the front face.
            glm::dvec3 p0 = load3(verts.world, f.vertex[0]);
            n = glm::cross(load3(verts.world, f.vertex[1]) - p0, load3(verts.world, f.vertex[2]) - p0);
            nl = glm::length(n);
            if (draw.flags & CLR_DRAW_MIRRORED) n = -n;
        }
        n = nl > 0.0 ? n / nl : glm::dvec3(0.0, 0.0, 1.0);
        if (f.backface) n = -n;
        double shininess = material.shininess;
        if (s.scene_lighting && material.metallic_roughness_texture >= 0) {
            // roughness = factor x G of the metallicRoughness texture, then the same mapping
            double r = material.roughness * sample_slot(s, f, material.metallic_roughness_texture, 2).y;
            ks = reference_specular(r);
            shininess = reference_shininess(r);
        }
        glm::dvec3 diffuse, specular;
        accumulate_lights(s, n, pos, view_direction(s, pos, n), shininess, &diffuse, &specular);
        color = glm::dvec3(base) * (s.ambient + diffuse) + ks * specular;
    } else {
        // Per-vertex lighting, (ambient + diffuse, specular) of the vertex normal (back faces: its
        // negation): flat takes the provoking (first) vertex's, Gouraud interpolates.
        auto vertex_light = [&](uint32_t v, glm::dvec3* diffuse, glm::dvec3* specular) {
            glm::dvec3 wn = load3(verts.normal, v), world = load3(verts.world, v);
            double nl = glm::length(wn);
            glm::dvec3 n = nl > 0.0 && std::isfinite(nl) ? wn / nl : glm::dvec3(0.0);
            glm::dvec3 view = view_direction(s, world, n);
            if (f.backface) n = -n;
            accumulate_lights(s, n, world, view, material.shininess, diffuse, specular);
            *diffuse += s.ambient;
        };
        glm::dvec3 diffuse(0.0), specular(0.0);
        if (s.shading_mode == CLR_SHADING_FLAT) {
            vertex_light(f.vertex[0], &diffuse, &specular);
        } else {
            for (size_t i = 0; i < 3; ++i) {
                glm::dvec3 d, sp;
                vertex_light(f.vertex[i], &d, &sp);
                diffuse += f.b[int(i)] * d;
                specular += f.b[int(i)] * sp;
            }
        }
        color = glm::dvec3(base) * diffuse + ks * specular;
    }
    if (s.use_emissive && s.scene_lighting) {
        glm::dvec3 emissive = material.emissive;
        if (material.emissive_texture >= 0)
            emissive *= glm::dvec3(sample_slot(s, f, material.emissive_texture, 1));
        color += emissive;
    }
    return glm::dvec3(clamp_linear(color.x), clamp_linear(color.y), clamp_linear(color.z));
}

glm::dvec3 reference_shade_pixel(const ReferenceShadingState& s, int px, int py,
                                 const std::array<uint32_t, 3>& vertex, uint32_t draw, bool backface) {
    return reference_shade(s, reference_fragment(s, px, py, vertex, draw, backface));
}

uint8_t reference_srgb8(double linear) {
    return uint8_t(std::floor(srgb_encode(linear) * 255.0 + 0.5));
}

double reference_background() {
    return srgb_decode(26.0 / 255.0);
}

// ---------------------------------------------------------------------------------------------
// The whole frame.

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
    bool any_colors = false, any_emissive = false;
    for (const Draw& d : scene.draws) {
        const Mesh& mesh = scene.meshes[size_t(d.mesh)];
        if (mesh.indices.empty()) continue;
        Material m = material_of(mesh);
        any_colors = any_colors || (scene_lighting && !mesh.colors.empty());
        any_emissive = any_emissive || (scene_lighting &&
                                        (m.emissive.x > 0.0f || m.emissive.y > 0.0f || m.emissive.z > 0.0f));
    }

    // Scene data laid end to end, each mesh once; one material per mesh with the texture slots it
    // has UVs for (emissive and metallicRoughness only with scene lighting).
    std::vector<float> positions, normals;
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
    for (const Mesh& mesh : scene.meshes) {
        mesh_vertex_offset.push_back(uint32_t(positions.size() / 3));
        mesh_index_offset.push_back(uint32_t(indices.size()));
        // The headlight reproduces CONVENTIONS.md, which ignores KHR_texture_transform.
        const bool untransformed = settings.light == LightMode::Headlight && !mesh.untransformed_texcoords.empty();
        const std::vector<glm::vec2>* uv[3] = {untransformed ? &mesh.untransformed_texcoords : &mesh.texcoords,
                                               &mesh.emissive_texcoords, &mesh.roughness_texcoords};
        for (size_t v = 0; v < mesh.positions.size(); ++v) {
            for (int c = 0; c < 3; ++c) {
                positions.push_back(mesh.positions[v][c]);
                normals.push_back(mesh.normals[v][c]);
            }
            glm::vec4 color = mesh.colors.empty() ? glm::vec4(1.0f) : mesh.colors[v];
            for (int c = 0; c < 4; ++c) shading.colors.push_back(color[c]);
            for (int slot = 0; slot < 3; ++slot) {
                glm::vec2 t = uv[slot]->empty() ? glm::vec2(0.0f) : (*uv[slot])[v];
                shading.texcoords.push_back(t.x);
                shading.texcoords.push_back(t.y);
            }
        }
        indices.insert(indices.end(), mesh.indices.begin(), mesh.indices.end());

        const Material material = material_of(mesh);
        ReferenceMaterial r = reference_material(material);
        int slot_texture[3] = {material.base_color_texture, scene_lighting ? material.emissive_texture : -1,
                               scene_lighting ? material.metallic_roughness_texture : -1};
        int* slot_index[3] = {&r.base_color_texture, &r.emissive_texture, &r.metallic_roughness_texture};
        for (int slot = 0; slot < 3; ++slot)
            if (slot_texture[slot] >= 0 && !uv[slot]->empty())
                *slot_index[slot] = texture_slot(slot_texture[slot], slot != 2);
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
        r.triangle_count = uint32_t(mesh.indices.size() / 3);
        r.material = uint32_t(d.mesh);
        r.flags = glm::determinant(linear) < 0.0 ? CLR_DRAW_MIRRORED : 0u;
        if (setup_materials[size_t(d.mesh)].alpha_flags & CLR_TRI_BLEND) {
            // Back to front by the distance of the draw's bounding-box centre from the eye.
            glm::dvec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
            for (const glm::vec3& v : mesh.positions) {
                lo = glm::min(lo, glm::dvec3(v));
                hi = glm::max(hi, glm::dvec3(v));
            }
            glm::dvec3 centre(glm::dmat4(d.world) * glm::dvec4((lo + hi) * 0.5, 1.0));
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
    shading.vertices = reference_vertex_transform(positions, normals, shading.draws, &view_proj[0][0]);
    frame.triangles = reference_setup_triangles(indices, shading.draws, setup_materials,
                                                shading.vertices.clip, width, height);

    shading.ambient = settings.ambient;
    shading.eye = glm::dvec3(view.eye);
    shading.orthographic = view.orthographic;
    shading.view_dir = -glm::dvec3(view.forward);
    shading.shading_mode = settings.shading == ShadingMode::Flat      ? CLR_SHADING_FLAT
                           : settings.shading == ShadingMode::Gouraud ? CLR_SHADING_GOURAUD
                                                                      : CLR_SHADING_PHONG;
    shading.specular = settings.specular;
    FilterChoice filter = settings.filter;
    if (filter == FilterChoice::Sampler && !scene_lighting)
        filter = FilterChoice::Trilinear;  // CONVENTIONS.md
    switch (filter) {
        case FilterChoice::Nearest:
            shading.filter_min = shading.filter_mag = CLR_FILTER_NEAREST;
            break;
        case FilterChoice::Bilinear:
            shading.filter_min = shading.filter_mag = CLR_FILTER_LINEAR;
            break;
        case FilterChoice::Trilinear:
            shading.filter_min = CLR_FILTER_LINEAR_MIPMAP_LINEAR;
            shading.filter_mag = CLR_FILTER_LINEAR;
            break;
        default:
            shading.filter_min = shading.filter_mag = CLR_FILTER_FROM_SAMPLER;
    }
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
    frame.visibility = reference_coverage(frame.triangles, width, height, alpha_test);

    const double background = reference_background();
    frame.color.assign(size_t(width) * size_t(height), glm::dvec3(background));
    for (int py = 0; py < height; ++py)
        for (int px = 0; px < width; ++px) {
            size_t p = size_t(py) * size_t(width) + size_t(px);
            uint32_t t = frame.visibility.triangle[p];
            if (t != CLR_NO_TRIANGLE) {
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
