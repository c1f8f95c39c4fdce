// reference_coverage.cpp: the oracle's coverage and visibility (see reference_coverage.h).
#include "oracle/reference_coverage.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace clr {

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
                                       const AlphaTestFunction& alpha_test,
                                       const std::vector<ReferenceLine>& lines) {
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
    // Segments and points after them: at equal depth the lower primitive id stays.
    std::vector<const ReferenceLine*> line_of(triangles.size(), nullptr);
    for (const ReferenceLine& l : lines) {
        if (l.primitive < line_of.size()) line_of[l.primitive] = &l;
        for (const std::array<int, 2>& at : reference_line_pixels(l, width, height)) {
            size_t p = size_t(at[1]) * size_t(width) + size_t(at[0]);
            double z = reference_line_depth(l, at[0], at[1]);
            if (!(z < 1.0) || !(z < v.depth[p] || (z == v.depth[p] && l.primitive < v.triangle[p]))) continue;
            v.depth[p] = z;
            v.triangle[p] = l.primitive;
        }
    }
    auto winner_tolerance = [&](uint32_t id, int px, int py) {
        const ReferenceLine* l = id < line_of.size() ? line_of[id] : nullptr;
        return l ? reference_line_depth_tolerance(*l, px, py)
                 : reference_depth_tolerance(triangles[id], px, py);
    };

    // Pass 2: could float32 depths (or alpha) have chosen differently? Yes where the winner lies
    // within its bound of the far plane, or another candidate (not a bit-identical twin) lies
    // within the two bounds of the winner, or nothing won but a candidate lies within its bound
    // of 1; or where such a candidate, or the winner, has an uncertain alpha test.
    std::vector<double> winner_bound(pixels, 0.0);
    for (size_t p = 0; p < pixels; ++p) {
        if (v.triangle[p] == CLR_NO_TRIANGLE) continue;
        int px = int(p % size_t(width)), py = int(p / size_t(width));
        winner_bound[p] = winner_tolerance(v.triangle[p], px, py);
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

    for (const ReferenceLine& l : lines)
        for (const std::array<int, 2>& at : reference_line_pixels(l, width, height)) {
            size_t p = size_t(at[1]) * size_t(width) + size_t(at[0]);
            double z = reference_line_depth(l, at[0], at[1]),
                   bound = reference_line_depth_tolerance(l, at[0], at[1]);
            if (z - bound >= 1.0 || v.triangle[p] == l.primitive) continue;
            if (v.triangle[p] == CLR_NO_TRIANGLE || z - bound <= v.depth[p] + winner_bound[p])
                v.uncertain[p] |= kUncertainDepth;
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
            e.error0 = reference_edge_end_error(tri, i, tri.label[i]);
            e.error1 = reference_edge_end_error(tri, j, tri.label[i]);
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

}  // namespace clr
