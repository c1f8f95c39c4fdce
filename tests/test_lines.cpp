// test_lines.cpp: segments and points. The oracle's diamond-exit rule against OpenGL's definition
// computed directly; the line stage (setup_lines, rasterize_lines) against the oracle bit for bit
// on every coverage path; depth ties with triangles resolved in draw order; whole frames with lines
// and points against the oracle, MeshPrimitiveModes among them.
#include <catch2/catch.hpp>
#include <cstdint>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "oracle/reference_lines.h"
#include "scene/gltf_loader.h"
#include "test_support.h"

using namespace test_support;

namespace {

using Wide = __int128;

Wide magnitude(Wide v) {
    return v < 0 ? -v : v;
}

// OpenGL's diamond-exit rule from its statement, with a concrete perturbation instead of the
// infinitesimal one: coordinates scaled by 2^40 and both ends moved by (-2^20, -1) in those units
// (e = 2^-20 of a 1/256 pixel, e^2 = 2^-40), small enough for coordinates below 2^16 units. The
// segment meets the open diamond when the L1 distance from its centre, a convex piecewise-linear
// function along the segment, is below 1/2 at an end or at a breakpoint (where x or y crosses the
// centre's). Independent of the oracle's per-axis derivation.
bool spec_diamond_exit(int64_t x0, int64_t y0, int64_t x1, int64_t y1, int64_t px, int64_t py) {
    const Wide scale = Wide(1) << 40, e = Wide(1) << 20;
    const Wide ax = Wide(x0) * scale - e, ay = Wide(y0) * scale - 1, bx = Wide(x1) * scale - e,
               by = Wide(y1) * scale - 1;
    const Wide cx = (Wide(px) * 256 + 128) * scale, cy = (Wide(py) * 256 + 128) * scale, h = 128 * scale;
    auto inside = [&](Wide x, Wide y) { return magnitude(x - cx) + magnitude(y - cy) < h; };
    if (x0 == x1 && y0 == y1) return false;
    if (inside(bx, by)) return false;
    if (inside(ax, ay)) return true;
    const Wide dx = bx - ax, dy = by - ay;
    // x(s) = cx at s = (cx - ax) / dx: there the distance is |y(s) - cy|, times |dx|.
    if (dx != 0) {
        const Wide n = (cx - ax) * (dx > 0 ? 1 : -1), d = magnitude(dx);
        if (n >= 0 && n <= d && magnitude((ay - cy) * dx + (cx - ax) * dy) < h * d) return true;
    }
    if (dy != 0) {
        const Wide n = (cy - ay) * (dy > 0 ? 1 : -1), d = magnitude(dy);
        if (n >= 0 && n <= d && magnitude((ax - cx) * dy + (cy - ay) * dx) < h * d) return true;
    }
    return false;
}

FrameParams line_frame(int width, int height, uint32_t vertices, uint32_t primitives) {
    return clr::stage_frame_params(width, height, vertices, primitives, 1);
}

DrawRecord line_draw_record(uint32_t vertices, uint32_t primitives, bool points) {
    DrawRecord d{};
    glm::mat4 identity(1.0f);
    std::memcpy(d.world, &identity[0][0], sizeof d.world);
    for (int c = 0; c < 3; ++c) d.normal_matrix[4 * c + c] = 1.0f;
    d.vertex_count = vertices;
    d.triangle_count = primitives;
    d.flags = points ? CLR_DRAW_POINTS : CLR_DRAW_LINES;
    return d;
}

MaterialRecord opaque_material() {
    MaterialRecord m{};
    for (int c = 0; c < 4; ++c) m.base_color[c] = 1.0f;
    m.alpha_cutoff = 0.5f;
    m.base_color_texture.texture = m.emissive_texture.texture = m.metallic_roughness_texture.texture = -1;
    return m;
}

// Clip coordinates (w = 1) of window point (wx, wy) at NDC depth z; exact for the power-of-two
// viewports below and coordinates on a 1/256 grid.
glm::vec4 window_clip(double wx, double wy, double z, int width, int height) {
    return glm::vec4(float(2.0 * wx / width - 1.0), float(2.0 * wy / height - 1.0), float(z), 1.0f);
}

// A segment list (two vertices each) or point list over `positions`, in order, material 0.
clr::Mesh line_mesh(const std::vector<glm::vec3>& positions, clr::Topology topology,
                    const std::vector<glm::vec4>& colors = {}) {
    clr::Mesh mesh;
    mesh.topology = topology;
    mesh.positions = positions;
    mesh.normals.assign(positions.size(), glm::vec3(0.0f, 0.0f, 1.0f));
    mesh.colors = colors;
    for (uint32_t i = 0; i < positions.size(); ++i) mesh.indices.push_back(i);
    mesh.material = 0;
    return mesh;
}

glm::vec3 ndc3(double wx, double wy, double z, int w, int h) {
    return glm::vec3(float(2.0 * wx / w - 1.0), float(2.0 * wy / h - 1.0), float(z));
}

}  // namespace

TEST_CASE("diamond exit: the oracle's rule is OpenGL's definition, and centre-to-centre lines are half-open",
          "[lines][oracle]") {
    std::mt19937 rng(1414);
    // Ends on grids from 1/2 to 1/256 pixel: boundary cases (ends on diamond edges and vertices,
    // heights exactly between two rows) are common on the coarse ones.
    const int grids[] = {128, 64, 32, 16, 1};
    size_t checked = 0, covered = 0;
    for (int trial = 0; trial < 3000; ++trial) {
        const int step = grids[trial % 5];
        std::uniform_int_distribution<int64_t> coord(0, 24 * 256 / step);
        const int64_t x0 = coord(rng) * step, y0 = coord(rng) * step;
        int64_t x1 = coord(rng) * step, y1 = coord(rng) * step;
        if (trial % 7 == 0) y1 = y0;               // horizontal
        if (trial % 11 == 0) x1 = x0;              // vertical
        if (trial % 13 == 0) y1 = y0 + (x1 - x0);  // diagonal
        for (int64_t py = -1; py <= 26; ++py)
            for (int64_t px = -1; px <= 26; ++px) {
                const bool want = spec_diamond_exit(x0, y0, x1, y1, px, py);
                if (clr::diamond_exit_covers(x0, y0, x1, y1, px, py) != want) {
                    INFO("segment (" << x0 << ", " << y0 << ") -> (" << x1 << ", " << y1 << ") pixel (" << px
                                     << ", " << py << ")");
                    REQUIRE(clr::diamond_exit_covers(x0, y0, x1, y1, px, py) == want);
                }
                ++checked;
                covered += want;
            }
    }
    CHECK(covered > checked / 100);
    // Ends on pixel centres: exactly one fragment per column (row) of the major axis, the first
    // one's drawn and the last one's left out.
    for (int trial = 0; trial < 500; ++trial) {
        std::uniform_int_distribution<int64_t> cell(0, 20);
        const int64_t ax = cell(rng), ay = cell(rng), bx = cell(rng), by = cell(rng);
        const int64_t major = std::max(std::abs(bx - ax), std::abs(by - ay));
        const int64_t x0 = ax * 256 + 128, y0 = ay * 256 + 128, x1 = bx * 256 + 128, y1 = by * 256 + 128;
        size_t fragments = 0;
        for (int64_t py = 0; py <= 20; ++py)
            for (int64_t px = 0; px <= 20; ++px)
                fragments += clr::diamond_exit_covers(x0, y0, x1, y1, px, py);
        INFO("(" << ax << ", " << ay << ") -> (" << bx << ", " << by << ")");
        CHECK(int64_t(fragments) == major);
        if (major > 0) {
            CHECK(clr::diamond_exit_covers(x0, y0, x1, y1, ax, ay));
            CHECK_FALSE(clr::diamond_exit_covers(x0, y0, x1, y1, bx, by));
        }
    }
    // Points: the pixel whose square holds them, a point on an edge belonging to the pixel right
    // of (above) it.
    CHECK(clr::point_covers(10 * 256, 20 * 256, 10, 20));
    CHECK_FALSE(clr::point_covers(10 * 256, 20 * 256, 9, 19));
    CHECK(clr::point_covers(10 * 256 - 1, 20 * 256 - 1, 9, 19));
    CHECK(clr::point_covers(-1, -1, -1, -1));
}

TEST_CASE("line stage: setup_lines and rasterize_lines match the oracle bit for bit",
          "[lines][oracle][stages]") {
    const int w = 128, h = 64;
    std::mt19937 rng(2718);
    // Segments (two clip-space vertices each), then points.
    std::vector<glm::vec4> seg;
    auto add = [&](double ax, double ay, double bx, double by, double az = 0.0, double bz = 0.0) {
        seg.push_back(window_clip(ax, ay, az, w, h));
        seg.push_back(window_clip(bx, by, bz, w, h));
    };
    add(10.5, 20.5, 40.5, 20.5);                // 0 horizontal, centre to centre
    add(40.7, 20.0, 10.3, 20.0, 0.2, -0.3);     // 1 horizontal on a row boundary, leftwards
    add(30.5, 5.5, 30.5, 50.5);                 // 2 vertical
    add(30.0, 50.8, 30.0, 5.2);                 // 3 vertical on a column boundary, downwards
    add(5.5, 5.5, 45.5, 45.5);                  // 4 diagonal through centres
    add(45.0, 45.0, 5.0, 5.0);                  // 5 diagonal through corners, reversed
    add(60.0, 2.0, 20.0, 42.0);                 // 6 anti-diagonal
    add(2.25, 3.75, 100.125, 20.5, -0.5, 0.5);  // 7 x-major, shallow
    add(7.0, 1.0, 19.5, 60.25, 0.5, -0.5);      // 8 y-major, steep
    add(20.75, 10.75, 35.5, 12.5);              // 9 start on a diamond edge, right of the centre
    add(20.25, 10.75, 35.5, 12.5);              // 10 ... left of the centre
    add(21.0, 10.5, 50.0, 11.0);                // 11 start on a diamond's right vertex
    add(50.0, 30.0, 21.0, 30.5);                // 12 end on a diamond's left vertex
    add(7.9, 7.9, 8.1, 40.0);                   // 13 along a tile edge
    add(-5000.0, 10.0, 6000.0, 50.0);           // 14 very long, inside the guard band
    add(-3.0e6, 3.0, 3.0e6, 60.0);              // 15 beyond the guard band: clipped against it
    add(64.0, 32.0, 64.0, 32.0);                // 16 zero length
    add(64.0, 32.0, 64.0 + 1.0 / 512, 32.0);    // 17 zero length once snapped
    add(100.5, 60.5, 140.0, 80.0);              // 18 leaves the viewport
    add(-20.0, -20.0, -2.0, -1.0);              // 19 outside it
    // 20: partly behind the eye (w < 0 at one end); 21: partly beyond the far plane; 22: wholly
    // behind the eye.
    seg.push_back(glm::vec4(0.2f, 0.1f, 0.5f, 1.0f));
    seg.push_back(glm::vec4(-0.3f, 0.4f, -3.0f, -2.0f));
    seg.push_back(glm::vec4(-0.7f, -0.4f, 0.25f, 1.0f));
    seg.push_back(glm::vec4(2.0f, 0.9f, 6.0f, 3.0f));
    seg.push_back(glm::vec4(0.1f, 0.1f, -2.0f, -1.0f));
    seg.push_back(glm::vec4(0.3f, -0.2f, -4.0f, -0.5f));
    // Random segments on a 1/8-pixel grid with depths that overlap: the minimum really decides.
    std::uniform_int_distribution<int> gx(-80, (w + 10) * 8), gy(-80, (h + 10) * 8);
    std::uniform_real_distribution<double> depth(-0.9, 0.9);
    for (int i = 0; i < 300; ++i)
        add(gx(rng) / 8.0, gy(rng) / 8.0, gx(rng) / 8.0, gy(rng) / 8.0, depth(rng), depth(rng));
    const uint32_t segments = uint32_t(seg.size() / 2);
    // Points: centres, pixel edges and corners, outside, behind the eye, beyond the far plane.
    std::vector<glm::vec4> pts = {
        window_clip(10.5, 20.5, 0.0, w, h),  window_clip(10.0, 20.0, -0.1, w, h),
        window_clip(11.0, 5.5, 0.3, w, h),   window_clip(127.999, 63.999, 0.0, w, h),
        window_clip(128.0, 10.0, 0.0, w, h), window_clip(-0.001, 10.0, 0.0, w, h),
        glm::vec4(0.0f, 0.0f, -2.0f, -1.0f), glm::vec4(0.1f, 0.1f, 2.0f, 1.0f)};
    for (int i = 0; i < 100; ++i) pts.push_back(window_clip(gx(rng) / 8.0, gy(rng) / 8.0, depth(rng), w, h));
    const uint32_t points = uint32_t(pts.size());

    std::vector<float> clip;
    for (const std::vector<glm::vec4>* list : {&seg, &pts})
        for (const glm::vec4& c : *list) clip.insert(clip.end(), {c.x, c.y, c.z, c.w});
    const uint32_t vertices = uint32_t(clip.size() / 4);
    std::vector<uint32_t> indices;
    for (uint32_t i = 0; i < 2 * segments; ++i) indices.push_back(i);
    for (uint32_t i = 0; i < points; ++i) indices.push_back(i);  // mesh-local: the points' draw starts later
    // Draw 0: the segments; draw 1: the points (vertices after the segments'); one id space.
    std::vector<DrawRecord> draws = {line_draw_record(2 * segments, segments, false),
                                     line_draw_record(points, points, true)};
    draws[1].src_vertex_offset = draws[1].dst_vertex_offset = 2 * segments;
    draws[1].src_index_offset = 2 * segments;
    draws[1].dst_triangle_offset = segments;
    const uint32_t primitives = segments + points;

    std::vector<clr::ReferenceLine> want = clr::reference_setup_lines(indices, draws, {0}, clip, w, h);
    REQUIRE(want.size() == primitives);

    StageRunner run;
    clr::Pipeline& p = run.p;
    p.indices = run.input(indices);
    p.draws = run.input(draws);
    p.materials = run.input(std::vector<MaterialRecord>{opaque_material()});
    clr::allocate_frame_buffers(p, vertices, primitives, w, h, 1, false);
    p.queue.enqueueWriteBuffer(p.clip_pos, CL_TRUE, 0, clip.size() * 4, clip.data());
    p.params = line_frame(w, h, vertices, primitives);
    p.params.draw_count = 2;
    clr::write_frame_params(p);
    p.line_draws = run.input(std::vector<LineDraw>{{0, 0, 0, 0}, {1, segments, 0, 0}});
    p.line_draw_count = 2;
    p.line_count = primitives;
    p.line_setup = clr::make_buffer(p, CL_MEM_READ_WRITE, primitives * sizeof(LineSetup), "line setup");
    clr::enqueue_setup_triangles(p);
    clr::enqueue_setup_lines(p);
    p.queue.finish();
    std::vector<LineSetup> got = run.read<LineSetup>(p.line_setup, primitives);
    std::vector<TriSetup> slots = run.read<TriSetup>(p.tri_setup, primitives);

    size_t drawn = 0;
    for (uint32_t i = 0; i < primitives; ++i) {
        const clr::ReferenceLine& r = want[i];
        const LineSetup& s = got[i];
        INFO("primitive " << i);
        REQUIRE(s.primitive == r.primitive);
        CHECK(bool(s.flags & CLR_LINE_POINT) == r.point);
        REQUIRE(!(s.flags & CLR_LINE_CULLED) == r.drawn);
        CHECK(slots[i].flags == (CLR_TRI_CULLED | CLR_TRI_LINE));
        CHECK(slots[i].vertex[0] == r.vertex[0]);
        CHECK(slots[i].vertex[1] == r.vertex[1]);
        CHECK(slots[i].draw == r.draw);
        if (!r.drawn) continue;
        ++drawn;
        CHECK(s.x0 == r.x0);  // tolerance: none, clipped ends included
        CHECK(s.y0 == r.y0);
        if (!r.point) {
            CHECK(s.x1 == r.x1);
            CHECK(s.y1 == r.y1);
        }
        for (const std::array<int, 2>& at : clr::reference_line_pixels(r, w, h)) {
            float z = s.z_ref + (float(at[0] - s.origin_x) * s.z_dx + float(at[1] - s.origin_y) * s.z_dy);
            z = z > 0.0f ? z : 0.0f;
            CHECK(std::abs(double(z) - clr::reference_line_depth(r, at[0], at[1])) <=
                  clr::reference_line_depth_tolerance(r, at[0], at[1]));
        }
    }
    CHECK(drawn > 370);
    CHECK_FALSE(want[16].drawn);  // zero length
    CHECK_FALSE(want[17].drawn);  // zero length once snapped
    CHECK_FALSE(want[19].drawn);  // outside
    CHECK(want[20].drawn);        // partly behind the eye: clipped at the near plane
    CHECK(want[20].s1 < 1.0);
    CHECK(want[21].drawn);  // partly beyond the far plane
    CHECK(want[21].s1 < 1.0);
    CHECK_FALSE(want[22].drawn);  // wholly behind the eye
    CHECK(want[15].drawn);        // clipped against the guard band
    CHECK(want[15].s0 > 0.0);

    // Coverage: the keys the stage's definition gives for the kernel's records, on every path.
    std::vector<uint64_t> want_keys(size_t(w) * h, CLR_EMPTY_KEY);
    clr::reference_rasterize_line_setups(got, w, h, want_keys);
    size_t covered = 0, overlapped = 0;
    {
        std::vector<uint32_t> count(size_t(w) * h, 0);
        for (const clr::ReferenceLine& r : want)
            for (const std::array<int, 2>& at : clr::reference_line_pixels(r, w, h))
                ++count[size_t(at[1]) * w + size_t(at[0])];
        for (uint32_t n : count) {
            covered += n > 0;
            overlapped += n > 1;
        }
    }
    CHECK(covered > 2000);
    CHECK(overlapped > 200);
    for (clr::CoveragePath path : {clr::CoveragePath::Atomic64, clr::CoveragePath::Atomic32}) {
        if (path == clr::CoveragePath::Atomic64 && !p.device.int64_atomics) continue;
        p.coverage_path = path;
        p.queue.enqueueFillBuffer(p.visibility, cl_ulong(CLR_EMPTY_KEY), 0, size_t(w) * h * 8);
        clr::enqueue_line_coverage(p);
        p.queue.finish();
        std::vector<uint64_t> keys = run.read<uint64_t>(p.visibility, size_t(w) * h);
        size_t diff = 0;
        for (size_t i = 0; i < keys.size(); ++i) diff += keys[i] != want_keys[i];
        INFO((path == clr::CoveragePath::Atomic64 ? "64-bit atomics" : "32-bit passes"));
        CHECK(diff == 0);  // tolerance: none, ids and depth bits alike
    }
}

TEST_CASE("lines and triangles: depth ties go to the primitive drawn first", "[lines][pipeline]") {
    const int w = 64, h = 64;
    // A screen-filling quad at NDC depth 0 and segments and points at the same depth (window depth
    // 0.5 for all, exactly), plus a segment in front of the quad and one behind it.
    clr::Scene scene;
    scene.source = "ties";
    scene.materials.push_back(clr::Material{});
    scene.materials[0].double_sided = true;
    clr::Mesh quad;
    quad.positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
    quad.normals.assign(4, glm::vec3(0, 0, 1));
    quad.indices = {0, 1, 2, 0, 2, 3};
    quad.material = 0;
    const clr::Mesh tie = line_mesh({ndc3(5.5, 7.25, 0, w, h), ndc3(58.5, 50.5, 0, w, h),
                                     ndc3(10.25, 60.0, 0, w, h), ndc3(50.0, 3.5, 0, w, h)},
                                    clr::Topology::Lines);
    const clr::Mesh front =
        line_mesh({ndc3(3.5, 30.5, -0.25, w, h), ndc3(60.5, 33.0, -0.25, w, h)}, clr::Topology::Lines);
    const clr::Mesh behind =
        line_mesh({ndc3(30.5, 3.5, 0.25, w, h), ndc3(33.0, 60.5, 0.25, w, h)}, clr::Topology::Lines);
    const clr::Mesh dots =
        line_mesh({ndc3(20.5, 40.5, 0, w, h), ndc3(40.0, 20.0, 0, w, h)}, clr::Topology::Points);
    for (bool lines_first : {false, true}) {
        clr::Scene s = scene;
        s.meshes = lines_first ? std::vector<clr::Mesh>{tie, dots, quad, front, behind}
                               : std::vector<clr::Mesh>{quad, tie, dots, front, behind};
        for (int m = 0; m < 5; ++m) s.draws.push_back(clr::Draw{m, glm::mat4(1.0f)});
        std::unique_ptr<clr::Renderer> r = rendered_frame(s, identity_view(), w, h);
        std::vector<uint64_t> vis = r->read_visibility();
        clr::RenderSettings settings;
        settings.width = w;
        settings.height = h;
        clr::ReferenceFrame ref = clr::reference_render(s, identity_view(), settings);
        // Primitive ids in draw order, counted from the meshes.
        uint32_t first[5];
        uint32_t next = 0;
        for (int m = 0; m < 5; ++m) {
            first[m] = next;
            const clr::Mesh& mesh = s.meshes[size_t(m)];
            next += uint32_t(mesh.indices.size() / (mesh.topology == clr::Topology::Triangles ? 3
                                                    : mesh.topology == clr::Topology::Lines   ? 2
                                                                                              : 1));
        }
        const int quad_at = lines_first ? 2 : 0;
        size_t checked = 0;
        for (const clr::ReferenceLine& l : ref.lines) {
            const int m = int(std::upper_bound(first, first + 5, l.primitive) - first) - 1;
            for (const std::array<int, 2>& at : clr::reference_line_pixels(l, w, h)) {
                const uint32_t id = triangle_of(vis[size_t(at[1]) * w + size_t(at[0])]);
                INFO("lines first " << lines_first << ", mesh " << m << ", pixel (" << at[0] << ", " << at[1]
                                    << ")");
                const bool front_here = id == first[3];  // the segment in front crosses here
                if (m == 3) {
                    CHECK(id == l.primitive);  // in front of everything
                } else if (m == 4) {
                    CHECK(id != l.primitive);  // behind the quad
                } else if (lines_first) {
                    CHECK((id < first[quad_at] || front_here));  // tie: a line or point drawn before the quad
                } else {
                    CHECK((id < 2 || front_here));  // tie: the quad, drawn first
                }
                ++checked;
            }
        }
        CHECK(checked > 150);
        // Everything else as the oracle has it, where it is certain.
        size_t mismatches = 0, certain = 0;
        for (size_t i = 0; i < vis.size(); ++i) {
            if (ref.visibility.uncertain[i]) continue;
            ++certain;
            mismatches += triangle_of(vis[i]) != ref.visibility.triangle[i];
        }
        CHECK(mismatches == 0);
        CHECK(certain > vis.size() / 2);
    }
}

TEST_CASE("lines and points: whole frames match the oracle on every coverage path, colours along the line",
          "[lines][pipeline][oracle]") {
    const int w = 96, h = 64;
    std::mt19937 rng(99);
    std::uniform_real_distribution<float> unit(-1.2f, 1.2f), z(-0.6f, 0.6f), c(0.0f, 1.0f);
    clr::Scene scene =
        triangles_scene({{-0.8f, -0.7f, 0.1f}, {0.7f, -0.8f, -0.2f}, {0.1f, 0.9f, 0.3f}}, {0, 1, 2});
    std::vector<glm::vec3> strip, dots;
    std::vector<glm::vec4> strip_colors, dot_colors;
    for (int i = 0; i < 120; ++i) {
        strip.emplace_back(unit(rng), unit(rng), z(rng));
        strip_colors.emplace_back(c(rng), c(rng), c(rng), 1.0f);
    }
    for (int i = 0; i < 60; ++i) {
        dots.emplace_back(unit(rng), unit(rng), z(rng));
        dot_colors.emplace_back(c(rng), c(rng), c(rng), 1.0f);
    }
    scene.meshes.push_back(line_mesh(strip, clr::Topology::Lines, strip_colors));
    scene.meshes.push_back(line_mesh(dots, clr::Topology::Points, dot_colors));
    scene.meshes[0].colors.assign(3, glm::vec4(0.5f, 0.5f, 1.0f, 1.0f));
    scene.draws.push_back(clr::Draw{1, glm::mat4(1.0f)});
    scene.draws.push_back(clr::Draw{2, glm::mat4(1.0f)});
    // A perspective camera, so that the weights along a segment are not affine in the pixel.
    clr::View view = clr::make_view(scene, clr::kAutoCamera, w, h);
    // The simulator (thousands of times slower): both kernel paths of rasterize_lines, one light.
    const bool simulator = running_on_simulator();
    for (clr::CoverageChoice coverage :
         {clr::CoverageChoice::Binned, clr::CoverageChoice::Atomic, clr::CoverageChoice::Atomic32})
        for (clr::LightMode light : {clr::LightMode::Headlight, clr::LightMode::Scene}) {
            if (simulator && (coverage == clr::CoverageChoice::Atomic || light == clr::LightMode::Headlight))
                continue;
            clr::RenderSettings settings;
            settings.coverage = coverage;
            settings.light = light;
            clr::ReferenceFrame ref;
            OracleComparison cmp = render_and_compare(scene, view, w, h, settings, 1e-3, &ref);
            INFO(cmp.summary());
            CHECK(cmp.id_mismatches == 0);
            CHECK(cmp.color_mismatches == 0);
            CHECK(cmp.certain >= cmp.pixels * 9 / 10);
            size_t line_pixels = 0;  // ids from 1 on: the segments, then the points
            for (uint32_t id : ref.visibility.triangle) line_pixels += id != CLR_NO_TRIANGLE && id >= 1;
            CHECK(line_pixels > 500);
        }
}

TEST_CASE("MeshPrimitiveModes draws its points and lines as the oracle does", "[lines][pipeline][shared]") {
    const std::string path =
        std::string(CLRASTER_SOURCE_DIR) + "/../shared/scenes/MeshPrimitiveModes/MeshPrimitiveModes.gltf";
    if (!have_shared_scene("MeshPrimitiveModes/MeshPrimitiveModes.gltf")) return;
    // What the file asks for, from its JSON: primitives per mode from the index counts.
    nlohmann::json gltf = nlohmann::json::parse(std::ifstream(path));
    uint64_t want[7] = {0, 0, 0, 0, 0, 0, 0};  // per mode: points, segments or triangles
    for (const auto& mesh : gltf["meshes"])
        for (const auto& prim : mesh["primitives"]) {
            const int mode = prim.value("mode", 4);
            const uint64_t n = gltf["accessors"][prim["indices"].get<size_t>()]["count"].get<uint64_t>();
            const uint64_t count[7] = {n, n / 2, n, n - 1, n / 3, n - 2, n - 2};
            want[mode] += count[mode];
        }
    const clr::Scene scene = clr::load_gltf(path);
    CHECK(scene.warnings.empty());
    CHECK(scene.point_count() == want[0]);
    CHECK(scene.line_count() == want[1] + want[2] + want[3]);
    CHECK(scene.triangle_count() == want[4] + want[5] + want[6]);
    REQUIRE(scene.point_count() > 0);
    REQUIRE(scene.line_count() > 0);

    const bool simulator = running_on_simulator();
    const int w = simulator ? 120 : 240, h = simulator ? 90 : 180;
    for (clr::LightMode light : {clr::LightMode::Headlight, clr::LightMode::Scene}) {
        if (simulator && light == clr::LightMode::Headlight) continue;
        clr::RenderSettings settings;
        settings.light = light;
        clr::View view = clr::make_view(scene, clr::kAutoCamera, w, h);
        clr::ReferenceFrame ref;
        OracleComparison cmp = render_and_compare(scene, view, w, h, settings, 1e-3, &ref);
        INFO(cmp.summary());
        CHECK(cmp.any_id_mismatches == 0);  // the whole image, certain or not
        CHECK(cmp.color_mismatches == 0);
        // Pixels showing a segment or point, against the oracle's own line coverage.
        std::set<uint32_t> line_ids;
        for (const clr::ReferenceLine& l : ref.lines) line_ids.insert(l.primitive);
        std::unique_ptr<clr::Renderer> r = rendered_frame(scene, view, w, h, settings);
        std::vector<uint64_t> vis = r->read_visibility();
        size_t got_line_pixels = 0, want_line_pixels = 0, point_pixels = 0;
        for (size_t i = 0; i < vis.size(); ++i) {
            got_line_pixels += line_ids.count(triangle_of(vis[i]));
            want_line_pixels += line_ids.count(ref.visibility.triangle[i]);
        }
        for (const clr::ReferenceLine& l : ref.lines)
            point_pixels += l.point ? clr::reference_line_pixels(l, w, h).size() : 0;
        CHECK(got_line_pixels == want_line_pixels);
        CHECK(point_pixels == scene.point_count());  // every point on screen, one pixel each
        CHECK(want_line_pixels > size_t(w) / 2);
    }
}

TEST_CASE("lines and points with --samples 4: rasterized on the sample grid, as the 2x larger render",
          "[lines][pipeline]") {
    const int w = 40, h = 30;
    clr::Scene scene =
        triangles_scene({{-0.8f, -0.7f, 0.1f}, {0.7f, -0.8f, -0.2f}, {0.1f, 0.9f, 0.3f}}, {0, 1, 2});
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> unit(-1.2f, 1.2f), z(-0.6f, 0.6f);
    std::vector<glm::vec3> segments, dots;
    for (int i = 0; i < 40; ++i) segments.emplace_back(unit(rng), unit(rng), z(rng));
    for (int i = 0; i < 20; ++i) dots.emplace_back(unit(rng), unit(rng), z(rng));
    scene.meshes.push_back(line_mesh(segments, clr::Topology::Lines));
    scene.meshes.push_back(line_mesh(dots, clr::Topology::Points));
    scene.draws.push_back(clr::Draw{1, glm::mat4(1.0f)});
    scene.draws.push_back(clr::Draw{2, glm::mat4(1.0f)});
    clr::View view = clr::make_view(scene, clr::kAutoCamera, w, h);
    clr::RenderSettings supersampled;
    supersampled.samples = 4;
    std::vector<uint64_t> samples = rendered_frame(scene, view, w, h, supersampled)->read_visibility();
    std::vector<uint64_t> larger = rendered_frame(scene, view, 2 * w, 2 * h)->read_visibility();
    REQUIRE(samples.size() == larger.size());
    size_t differ = 0, line_samples = 0;
    for (size_t i = 0; i < samples.size(); ++i) {
        differ += samples[i] != larger[i];
        line_samples += triangle_of(samples[i]) != CLR_NO_TRIANGLE && triangle_of(samples[i]) >= 1;
    }
    CHECK(differ == 0);
    CHECK(line_samples > 100);
}
