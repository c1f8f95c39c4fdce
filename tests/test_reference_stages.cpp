// Kernel-level tests: each stage runs alone on the device with inputs prepared here, and its output
// buffer is compared with the oracle's (host/oracle/reference_renderer.h) for the same inputs.
#include <catch2/catch.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <random>

#include "test_support.h"

using namespace test_support;

namespace {

constexpr double kRoundoff = 0x1p-24;  // float32 unit roundoff

bool same_bits(float a, float b) {
    return std::memcmp(&a, &b, 4) == 0;
}

DrawRecord draw_record(uint32_t first_vertex, uint32_t vertices, uint32_t first_index,
                       uint32_t first_triangle, uint32_t triangles, uint32_t material) {
    DrawRecord d{};
    glm::mat4 identity(1.0f);
    std::memcpy(d.world, &identity[0][0], sizeof d.world);
    for (int c = 0; c < 3; ++c) d.normal_matrix[4 * c + c] = 1.0f;
    d.src_vertex_offset = d.dst_vertex_offset = first_vertex;
    d.vertex_count = vertices;
    d.src_index_offset = first_index;
    d.dst_triangle_offset = first_triangle;
    d.triangle_count = triangles;
    d.material = material;
    return d;
}

MaterialRecord material_record(bool double_sided, float roughness = 1.0f) {
    MaterialRecord m{};
    for (int c = 0; c < 4; ++c) m.base_color[c] = 1.0f;
    m.base_color[0] = 0.8f;
    m.base_color[1] = 0.5f;
    m.base_color[2] = 0.25f;
    m.roughness = roughness;
    m.specular = clr::specular_from_roughness(roughness);
    m.shininess = clr::shininess_from_roughness(roughness);
    m.alpha_cutoff = 0.5f;
    m.flags = double_sided ? CLR_MATERIAL_DOUBLE_SIDED : 0u;
    m.base_color_texture.texture = m.emissive_texture.texture = m.metallic_roughness_texture.texture = -1;
    m.normal_texture.texture = m.occlusion_texture.texture = -1;
    m.normal_scale = m.occlusion_strength = 1.0f;
    return m;
}

// Random clip-space triangles of every kind setup must handle: on-screen ones at random depth and
// perspective, slivers, sub-pixel ones, ones far outside the viewport (guard band), ones crossing
// the near plane, vertices with w <= 0 and non-finite vertices.
std::vector<float> random_clip_triangles(std::mt19937& rng, int count) {
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    std::vector<float> clip;
    auto push = [&](float x, float y, float z, float w) { clip.insert(clip.end(), {x, y, z, w}); };
    for (int t = 0; t < count; ++t) {
        int kind = t % 8;
        float cx = unit(rng) * 1.4f - 0.7f, cy = unit(rng) * 1.4f - 0.7f;
        for (int i = 0; i < 3; ++i) {
            float w = 0.2f + 5.0f * unit(rng), x, y, z = (unit(rng) * 1.8f - 0.9f);
            float spread = kind == 1 ? 0.002f : kind == 2 ? 0.5f : 0.3f;
            x = cx + spread * (unit(rng) * 2.0f - 1.0f);
            y = cy + spread * (unit(rng) * 2.0f - 1.0f);
            if (kind == 2 && i == 2) {  // sliver: third vertex almost on the first two's line
                x = 0.5f * (clip[clip.size() - 8] / clip[clip.size() - 5] +
                            clip[clip.size() - 4] / clip[clip.size() - 1]);
                y = 0.5f * (clip[clip.size() - 7] / clip[clip.size() - 5] +
                            clip[clip.size() - 3] / clip[clip.size() - 1]) +
                    1e-4f;
            }
            if (kind == 3) x *= 40000.0f;                    // beyond the guard band
            if (kind == 4 && i == 0) z = -1.5f;              // crossing the near plane
            if (kind == 5 && i == 1) w = -0.5f - unit(rng);  // w < 0
            if (kind == 6 && i == 2) w = 1e-7f;              // w just above 0
            if (kind == 7 && t % 16 == 7 && i == 0) x = std::nanf("");
            push(x * w, y * w, z * w, w);
        }
    }
    return clip;
}

}  // namespace

TEST_CASE("vertex transform: clip, world positions and normals match the oracle bit for bit",
          "[oracle][stages][vertex]") {
    std::mt19937 rng(20240613);
    std::uniform_real_distribution<float> coord(-50.0f, 50.0f), unit(-1.0f, 1.0f);
    const uint32_t per_draw = 700, draws = 3, vertices = per_draw * draws;
    std::vector<float> positions, normals;
    for (uint32_t v = 0; v < vertices; ++v) {
        float scale = v % 7 == 0 ? 1e6f : v % 11 == 0 ? 1e-6f : 1.0f;  // wide magnitudes too
        for (int c = 0; c < 3; ++c) {
            positions.push_back(coord(rng) * scale);
            normals.push_back(unit(rng) * (v % 5 == 0 ? 30.0f : 1.0f));
        }
    }
    std::vector<DrawRecord> records;
    for (uint32_t d = 0; d < draws; ++d) {
        DrawRecord r = draw_record(d * per_draw, per_draw, 0, 0, 0, 0);
        glm::mat4 world =
            glm::translate(glm::mat4(1.0f), glm::vec3(coord(rng), coord(rng), coord(rng))) *
            glm::rotate(glm::mat4(1.0f), 3.0f * unit(rng),
                        glm::normalize(glm::vec3(unit(rng), unit(rng), 1.0f))) *
            glm::scale(glm::mat4(1.0f), glm::vec3(0.5f + unit(rng), 2.0f, d == 2 ? -1.0f : 1.0f));
        std::memcpy(r.world, &world[0][0], sizeof r.world);
        glm::mat3 nm = glm::transpose(glm::inverse(glm::mat3(world)));
        for (int c = 0; c < 3; ++c)
            for (int k = 0; k < 3; ++k) r.normal_matrix[4 * c + k] = nm[c][k];
        records.push_back(r);
    }
    glm::mat4 view_proj = glm::perspective(0.9f, 1.3f, 0.05f, 400.0f) *
                          glm::lookAt(glm::vec3(3, 40, 120), glm::vec3(0, 0, 0), glm::vec3(0, 1, 0));

    StageRunner run;
    clr::Pipeline& p = run.p;
    p.positions = run.input(positions);
    p.normals = run.input(normals);
    p.draws = run.input(records);
    p.materials = run.input(std::vector<MaterialRecord>{material_record(false)});
    clr::allocate_frame_buffers(p, vertices, 1, 8, 8, 1, false);
    p.lights = run.input(std::vector<LightRecord>(1));
    p.params = clr::stage_frame_params(8, 8, vertices, 0, draws);
    std::memcpy(p.params.view_proj, &view_proj[0][0], sizeof p.params.view_proj);
    clr::write_frame_params(p);
    clr::enqueue_vertex_transform(p);
    std::vector<float> clip = run.read<float>(p.clip_pos, 4 * vertices);
    std::vector<float> world = run.read<float>(p.world_pos, 3 * vertices);
    std::vector<float> normal = run.read<float>(p.world_nrm, 3 * vertices);

    clr::ReferenceVertices ref =
        clr::reference_vertex_transform(positions, normals, records, p.params.view_proj);
    // Tolerance: none. The stage is defined as float32 products summed left to right without
    // contraction, which the oracle performs with the same operations.
    size_t clip_diff = 0, world_diff = 0, normal_diff = 0;
    for (size_t i = 0; i < clip.size(); ++i) clip_diff += !same_bits(clip[i], ref.clip[i]);
    for (size_t i = 0; i < world.size(); ++i) world_diff += !same_bits(world[i], ref.world[i]);
    for (size_t i = 0; i < normal.size(); ++i) normal_diff += !same_bits(normal[i], ref.normal[i]);
    CHECK(clip_diff == 0);
    CHECK(world_diff == 0);
    CHECK(normal_diff == 0);
}

TEST_CASE("triangle setup: snapped edges, bounding boxes, culling and depth planes match the oracle",
          "[oracle][stages][setup]") {
    const int w = 200, h = 150;
    std::mt19937 rng(77031);
    const int count = 4000;
    std::vector<float> clip = random_clip_triangles(rng, count);
    const uint32_t vertices = uint32_t(clip.size() / 4);
    std::vector<uint32_t> indices(vertices);
    for (uint32_t i = 0; i < vertices; ++i) indices[i] = i;
    // Two draws: single-sided (back faces culled) and mirrored double-sided.
    const uint32_t half = uint32_t(count / 2);
    std::vector<DrawRecord> draws = {
        draw_record(0, 3 * half, 0, 0, half, 0),
        draw_record(3 * half, vertices - 3 * half, 3 * half, half, count - half, 1)};
    draws[1].flags = CLR_DRAW_MIRRORED;
    std::vector<MaterialRecord> materials = {material_record(false), material_record(true)};

    StageRunner run;
    clr::Pipeline& p = run.p;
    p.indices = run.input(indices);
    p.draws = run.input(draws);
    p.materials = run.input(materials);
    clr::allocate_frame_buffers(p, vertices, uint32_t(count), w, h, 1, false);
    p.queue.enqueueWriteBuffer(p.clip_pos, CL_TRUE, 0, clip.size() * 4, clip.data());
    p.params = clr::stage_frame_params(w, h, vertices, uint32_t(count), 2);
    clr::write_frame_params(p);
    clr::enqueue_setup_triangles(p);
    std::vector<TriSetup> got = run.read<TriSetup>(p.tri_setup, size_t(count));

    std::vector<clr::ReferenceSetupMaterial> setup_materials(2);
    setup_materials[1].double_sided = true;
    std::vector<clr::ReferenceTriangle> ref =
        clr::reference_setup_triangles(indices, draws, setup_materials, clip, w, h);
    REQUIRE(ref.size() == size_t(count));

    std::ostringstream detail;  // the first differences, for the log
    size_t visible = 0, clipped = 0, culled = 0, flag_diff = 0, edge_diff = 0, box_diff = 0, plane_diff = 0,
           clipped_decision_diff = 0;
    for (size_t t = 0; t < ref.size(); ++t) {
        const clr::ReferenceTriangle& r = ref[t];
        const TriSetup& s = got[t];
        INFO("triangle " << t);
        CHECK(s.draw == r.draw);
        CHECK((s.vertex[0] == r.vertex[0] && s.vertex[1] == r.vertex[1] && s.vertex[2] == r.vertex[2]));
        if (r.clipped()) {
            // Clipped in float by the kernel and in double here: the decision to draw may differ
            // only for a clip vertex within its error bound of a culling threshold.
            ++clipped;
            clipped_decision_diff +=
                ((s.flags & CLR_TRI_CULLED) != 0) != !r.visible() && !r.uncertain_everywhere;
            continue;
        }
        // Unclipped: the viewport transform and snapping are float32 by definition, everything
        // after them integer: flags, edges and boxes must be identical. (The CLIPPED bit of a
        // triangle outside one frustum plane is left to the trivial-reject test below.)
        const bool trivially_rejected = !r.visible() && r.x.empty() && !(r.flags & CLR_TRI_NONFINITE);
        if (trivially_rejected && (s.flags & ~uint32_t(CLR_TRI_CLIPPED)) == r.flags) {
            ++culled;
            continue;
        }
        if (s.flags != r.flags && flag_diff < 5)
            detail << "flags of " << t << ": clraster " << s.flags << ", oracle " << r.flags << " clip "
                   << clip[12 * t] << " " << clip[12 * t + 1] << " " << clip[12 * t + 2] << " "
                   << clip[12 * t + 3] << " / " << clip[12 * t + 4] << " " << clip[12 * t + 5] << " "
                   << clip[12 * t + 6] << " " << clip[12 * t + 7] << " / " << clip[12 * t + 8] << " "
                   << clip[12 * t + 9] << " " << clip[12 * t + 10] << " " << clip[12 * t + 11] << "; ";
        flag_diff += s.flags != r.flags;
        if (!r.visible()) {
            ++culled;
            continue;
        }
        ++visible;
        for (size_t e = 0; e < 4; ++e) {
            int64_t a = 0, b = 0, c = 0;
            if (e < r.edges.size()) {
                const clr::ReferenceEdge& g = r.edges[e];
                a = -g.dy;
                b = g.dx;
                // clraster_types.h's folded form: E = c + 256 (a px + b py), -1 when not top-left.
                c = g.dx * (128 - g.y0) - g.dy * (128 - g.x0) - (g.top_left ? 0 : 1);
            }
            edge_diff += s.edge_a[e] != a || s.edge_b[e] != b || s.edge_c[e] != c;
        }
        box_diff += s.min_x != r.min_x || s.min_y != r.min_y || s.max_x != r.max_x || s.max_y != r.max_y;
        // Plane: z_dx = 256 gx is off by at most 6u 256 gx_scale (see reference_depth_tolerance);
        // z_ref is the plane at the box corner, bounded by reference_depth_tolerance there.
        double dx_bound = 16.0 * kRoundoff * 256.0 * r.gx_scale + 1e-300;
        double dy_bound = 16.0 * kRoundoff * 256.0 * r.gy_scale + 1e-300;
        double z_ref = clr::reference_depth(r, r.min_x, r.min_y);
        bool plane_ok = std::abs(double(s.z_dx) - 256.0 * r.gx) <= dx_bound &&
                        std::abs(double(s.z_dy) - 256.0 * r.gy) <= dy_bound &&
                        std::abs(double(std::max(s.z_ref, 0.0f)) - z_ref) <=
                            clr::reference_depth_tolerance(r, r.min_x, r.min_y);
        if (!plane_ok && plane_diff < 5)
            detail << "plane of " << t << ": z_ref " << s.z_ref << " vs " << z_ref << ", z_dx " << s.z_dx
                   << " vs " << 256.0 * r.gx << ", z_dy " << s.z_dy << " vs " << 256.0 * r.gy << "; ";
        plane_diff += !plane_ok;
    }
    INFO("visible " << visible << ", culled " << culled << ", clipped " << clipped << "; " << detail.str());
    CHECK(flag_diff == 0);
    CHECK(edge_diff == 0);
    CHECK(box_diff == 0);
    CHECK(plane_diff == 0);
    CHECK(clipped_decision_diff == 0);
    // The generator must exercise every path.
    CHECK(visible > 300);
    CHECK(culled > 500);
    CHECK(clipped > 200);
}

TEST_CASE("coverage: the visibility buffer and coverage counts match the oracle bit for bit",
          "[oracle][stages][coverage]") {
    const int w = 160, h = 120;
    std::mt19937 rng(5150);
    // Prepared TriSetup records: the oracle's setup of random on-screen triangles (exact edges and
    // boxes) with its double depth plane rounded to float, plus one BLEND record (left to blending).
    std::vector<float> clip = random_clip_triangles(rng, 1600);
    std::vector<uint32_t> indices(clip.size() / 4);
    for (uint32_t i = 0; i < indices.size(); ++i) indices[i] = i;
    std::vector<DrawRecord> draws = {draw_record(0, uint32_t(indices.size()), 0, 0, 1600, 0)};
    std::vector<clr::ReferenceSetupMaterial> materials(1);
    materials[0].double_sided = true;
    std::vector<clr::ReferenceTriangle> ref =
        clr::reference_setup_triangles(indices, draws, materials, clip, w, h);
    std::vector<TriSetup> setups;
    for (const clr::ReferenceTriangle& r : ref) {
        TriSetup s{};
        s.flags = r.flags & ~uint32_t(CLR_TRI_CLIPPED);
        s.min_x = r.min_x;
        s.max_x = r.max_x;
        s.min_y = r.min_y;
        s.max_y = r.max_y;
        for (size_t e = 0; e < r.edges.size() && e < 4; ++e) {
            const clr::ReferenceEdge& g = r.edges[e];
            s.edge_a[e] = int32_t(-g.dy);
            s.edge_b[e] = int32_t(g.dx);
            s.edge_c[e] = g.dx * (128 - g.y0) - g.dy * (128 - g.x0) - (g.top_left ? 0 : 1);
        }
        s.z_ref = float(clr::reference_depth(r, r.min_x, r.min_y));
        s.z_dx = float(256.0 * r.gx);
        s.z_dy = float(256.0 * r.gy);
        setups.push_back(s);
    }
    size_t drawn = 0;
    for (const TriSetup& s : setups) drawn += !(s.flags & CLR_TRI_CULLED);
    REQUIRE(drawn > 300);
    for (TriSetup& s : setups)
        if (!(s.flags & CLR_TRI_CULLED)) {
            s.flags |= CLR_TRI_BLEND;  // the first drawn one: counted, never in the visibility buffer
            break;
        }

    std::vector<uint64_t> want_keys = clr::reference_rasterize_setups(setups, w, h);
    std::vector<uint32_t> want_counts = clr::reference_count_coverage(setups, w, h);
    size_t covered = 0, overlapped = 0;
    for (size_t i = 0; i < want_keys.size(); ++i) {
        covered += triangle_of(want_keys[i]) != CLR_NO_TRIANGLE;
        overlapped += want_counts[i] > 1;
    }
    CHECK(covered > size_t(w * h / 4));
    CHECK(overlapped > 1000);  // depth is really resolved

    // The binned path reads the compact boxes setup_triangles writes beside each record.
    std::vector<cl_int4> bounds;
    for (const TriSetup& s : setups) {
        const bool drawn = !(s.flags & (CLR_TRI_CULLED | CLR_TRI_BLEND));
        bounds.push_back(drawn ? cl_int4{{s.min_x, s.min_y, s.max_x, s.max_y}} : cl_int4{{1, 1, 0, 0}});
    }
    for (clr::CoveragePath path :
         {clr::CoveragePath::Atomic64, clr::CoveragePath::Atomic32, clr::CoveragePath::Binned}) {
        StageRunner run;
        clr::Pipeline& p = run.p;
        if (path == clr::CoveragePath::Atomic64 && !p.device.int64_atomics) continue;
        p.coverage_path = path;
        p.draws = run.input(std::vector<DrawRecord>{draw_record(0, 3, 0, 0, uint32_t(setups.size()), 0)});
        p.materials = run.input(std::vector<MaterialRecord>{material_record(true)});
        clr::allocate_frame_buffers(p, 3, uint32_t(setups.size()), w, h, 1, false);
        p.queue.enqueueWriteBuffer(p.tri_setup, CL_TRUE, 0, setups.size() * sizeof(TriSetup), setups.data());
        p.queue.enqueueWriteBuffer(p.tri_bounds, CL_TRUE, 0, bounds.size() * sizeof(cl_int4), bounds.data());
        p.params = clr::stage_frame_params(w, h, 3, uint32_t(setups.size()), 1);
        clr::write_frame_params(p);
        int runs = 0;
        do {  // as Renderer::render: the binned path reruns once when its bins had to grow
            clr::enqueue_coverage(p);
            p.queue.finish();
            ++runs;
        } while (!clr::binned_coverage_complete(p));
        CHECK(runs <= 2);
        std::vector<uint64_t> keys = run.read<uint64_t>(p.visibility, size_t(w) * h);
        clr::enqueue_coverage_count(p);
        std::vector<uint32_t> counts = run.read<uint32_t>(p.coverage, size_t(w) * h);
        size_t key_diff = 0, count_diff = 0;
        for (size_t i = 0; i < keys.size(); ++i) {
            key_diff += keys[i] != want_keys[i];
            count_diff += counts[i] != want_counts[i];
        }
        INFO((path == clr::CoveragePath::Atomic64   ? "64-bit atomics"
              : path == clr::CoveragePath::Atomic32 ? "32-bit two-pass"
                                                    : "binned"));
        CHECK(key_diff == 0);    // tolerance: none, ids and depth bits alike
        CHECK(count_diff == 0);  // tolerance: none
    }
}

// Triangles entirely outside one frustum plane are rejected before clipping, as the oracle does:
// flags CULLED only (not CLIPPED), and one entirely beyond the far plane is never counted by the
// coverage AOV.
TEST_CASE("triangle setup: triangles outside one frustum plane are trivially rejected",
          "[oracle][stages][setup]") {
    const int w = 64, h = 64;
    // 0: beyond the far plane (z > w at every vertex), on screen in x and y.
    // 1: right of the viewport (x > w), crossing the guard band.
    std::vector<float> clip = {-0.5f,    -0.5f, 2.0f,  1.0f,  0.5f,     -0.5f,  2.0f,  1.0f,
                               0.0f,     0.5f,  2.0f,  1.0f,  68618.0f, -0.75f, 0.6f,  2.9f,
                               13216.0f, -0.2f, -0.7f, 0.95f, 63846.0f, -2.4f,  0.77f, 4.2f};
    std::vector<uint32_t> indices = {0, 1, 2, 3, 4, 5};
    std::vector<DrawRecord> draws = {draw_record(0, 6, 0, 0, 2, 0)};
    StageRunner run;
    clr::Pipeline& p = run.p;
    p.indices = run.input(indices);
    p.draws = run.input(draws);
    p.materials = run.input(std::vector<MaterialRecord>{material_record(true)});
    clr::allocate_frame_buffers(p, 6, 2, w, h, 1, false);
    p.queue.enqueueWriteBuffer(p.clip_pos, CL_TRUE, 0, clip.size() * 4, clip.data());
    p.params = clr::stage_frame_params(w, h, 6, 2, 1);
    clr::write_frame_params(p);
    clr::enqueue_setup_triangles(p);
    std::vector<TriSetup> got = run.read<TriSetup>(p.tri_setup, 2);
    clr::enqueue_coverage_count(p);
    std::vector<uint32_t> counts = run.read<uint32_t>(p.coverage, size_t(w) * h);

    std::vector<clr::ReferenceSetupMaterial> materials(1);
    materials[0].double_sided = true;
    std::vector<clr::ReferenceTriangle> ref =
        clr::reference_setup_triangles(indices, draws, materials, clip, w, h);
    CHECK(ref[0].flags == uint32_t(CLR_TRI_CULLED));
    CHECK(ref[1].flags == uint32_t(CLR_TRI_CULLED));
    CHECK(got[0].flags == ref[0].flags);
    CHECK(got[1].flags == ref[1].flags);
    size_t counted = 0;
    for (uint32_t c : counts) counted += c;
    CHECK(counted == 0);
}

TEST_CASE("shading: linear colour matches the oracle's double-precision Blinn-Phong within the stated bound",
          "[oracle][stages][shading]") {
    const int w = 128, h = 96;
    std::mt19937 rng(90210);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
    // Random triangles in front of a perspective camera, with random (unnormalised) normals.
    const int triangles = 300;
    std::vector<float> positions, normals;
    for (int t = 0; t < triangles; ++t) {
        glm::vec3 c(2.0f * unit(rng), 1.5f * unit(rng), -4.0f + 2.0f * unit(rng));
        for (int i = 0; i < 3; ++i) {
            glm::vec3 p = c + 0.6f * glm::vec3(unit(rng), unit(rng), unit(rng));
            glm::vec3 n = glm::vec3(unit(rng), unit(rng), 1.5f) * (0.5f + unit(rng) * 0.4f);
            positions.insert(positions.end(), {p.x, p.y, p.z});
            normals.insert(normals.end(), {n.x, n.y, n.z});
        }
    }
    const uint32_t vertices = uint32_t(3 * triangles), per_draw = vertices / 4;
    const float roughness[4] = {1.0f, 0.5f, 0.2f, 0.05f};  // shininess 1, 30, 1248, 10000
    std::vector<DrawRecord> draws;
    std::vector<MaterialRecord> materials;
    for (uint32_t d = 0; d < 4; ++d) {
        draws.push_back(draw_record(d * per_draw, per_draw, d * per_draw, d * per_draw / 3, per_draw / 3, d));
        materials.push_back(material_record(true, roughness[d]));
    }
    std::vector<uint32_t> indices(vertices);
    for (uint32_t i = 0; i < vertices; ++i) indices[i] = i % per_draw;
    std::vector<LightRecord> lights(3);
    lights[0].type = CLR_LIGHT_DIRECTIONAL;
    glm::vec3 dir = glm::normalize(glm::vec3(0.3f, 0.5f, 1.0f));
    std::memcpy(lights[0].direction, &dir, 12);
    lights[0].radiance[0] = lights[0].radiance[1] = lights[0].radiance[2] = 0.8f;
    lights[0].attenuation[0] = 1.0f;
    lights[1].type = CLR_LIGHT_POINT;
    lights[1].position[0] = 1.0f, lights[1].position[1] = 1.0f, lights[1].position[2] = -2.0f;
    lights[1].radiance[0] = 2.0f, lights[1].radiance[1] = 1.0f, lights[1].radiance[2] = 0.5f;
    lights[1].range = 6.0f;
    lights[1].attenuation[2] = 1.0f;
    lights[2].type = CLR_LIGHT_SPOT;
    lights[2].position[2] = 1.0f;
    lights[2].direction[2] = -1.0f;
    lights[2].radiance[0] = lights[2].radiance[1] = lights[2].radiance[2] = 3.0f;
    lights[2].cos_inner = 0.98f;
    lights[2].cos_outer = 0.9f;
    lights[2].attenuation[0] = 0.5f, lights[2].attenuation[1] = 0.2f, lights[2].attenuation[2] = 0.1f;

    glm::vec3 eye(0.2f, 0.3f, 1.0f);
    glm::mat4 view_proj = glm::perspective(0.8f, float(w) / h, 0.1f, 50.0f) *
                          glm::lookAt(eye, glm::vec3(0.0f, 0.0f, -4.0f), glm::vec3(0, 1, 0));
    // Inputs as the earlier stages would leave them, from the oracle's (bit-exact) vertex stage
    // and its visibility.
    clr::ReferenceShadingState state;
    state.width = w;
    state.height = h;
    state.vertices = clr::reference_vertex_transform(positions, normals, draws, &view_proj[0][0]);
    state.draws = draws;
    for (const MaterialRecord& m : materials) state.materials.push_back(clr::reference_material(m));
    for (const LightRecord& l : lights) state.lights.push_back(clr::reference_light(l));
    state.eye = glm::dvec3(eye);
    state.ambient = 0.1f;
    state.scene_lighting = true;
    std::vector<clr::ReferenceSetupMaterial> setup_materials(4);
    for (auto& m : setup_materials) m.double_sided = true;
    std::vector<clr::ReferenceTriangle> tris =
        clr::reference_setup_triangles(indices, draws, setup_materials, state.vertices.clip, w, h);
    clr::ReferenceVisibility vis = clr::reference_coverage(tris, w, h);
    std::vector<uint64_t> keys(vis.triangle.size());
    std::vector<TriSetup> setups(tris.size());
    for (size_t i = 0; i < keys.size(); ++i) keys[i] = (uint64_t(0x3F000000u) << 32) | vis.triangle[i];
    for (size_t t = 0; t < tris.size(); ++t) {
        setups[t].flags = tris[t].flags;
        for (int k = 0; k < 3; ++k) setups[t].vertex[k] = tris[t].vertex[size_t(k)];
        setups[t].draw = tris[t].draw;
    }

    StageRunner run;
    clr::Pipeline& p = run.p;
    clr::allocate_frame_buffers(p, vertices, uint32_t(tris.size()), w, h, 3, false);  // before inputs: it
    p.draws = run.input(draws);                                                       // replaces `lights`
    p.materials = run.input(materials);
    p.lights = run.input(lights);
    p.queue.enqueueWriteBuffer(p.clip_pos, CL_TRUE, 0, vertices * 16, state.vertices.clip.data());
    p.queue.enqueueWriteBuffer(p.world_pos, CL_TRUE, 0, vertices * 12, state.vertices.world.data());
    p.queue.enqueueWriteBuffer(p.world_nrm, CL_TRUE, 0, vertices * 12, state.vertices.normal.data());
    p.queue.enqueueWriteBuffer(p.tri_setup, CL_TRUE, 0, setups.size() * sizeof(TriSetup), setups.data());
    p.queue.enqueueWriteBuffer(p.visibility, CL_TRUE, 0, keys.size() * 8, keys.data());
    p.params = clr::stage_frame_params(w, h, vertices, uint32_t(tris.size()), 4, 3);
    std::memcpy(p.params.view_proj, &view_proj[0][0], sizeof p.params.view_proj);
    std::memcpy(p.params.eye, &eye, 12);
    float bg = float(clr::reference_background());
    p.params.background[0] = p.params.background[1] = p.params.background[2] = bg;
    clr::write_frame_params(p);
    clr::enqueue_setup_attributes(p);
    clr::enqueue_shade_pixels(p);
    std::vector<float> color = run.read<float>(p.color, size_t(w) * h * 4);

    // Tolerance, per channel, on linear values: float32 evaluation of the same formulas with
    // OpenCL's built-ins (length, normalisation and division within a few ulp, pow within 16 ulp)
    // is good to ~100 roundings of the result, 100 u (1 + |c|) ~ 6e-6 (1 + |c|). The specular lobe
    // turns an error e in n.h into s e relative: n.h comes from float-interpolated normals and
    // positions, off by ~20 u, so ks s 20 u per unit radiance; with ks <= 0.04 and the lights'
    // radiance sum 7.5 that is s * 1e-7. Twice the sum.
    size_t shaded = 0, worse = 0;
    double max_error = 0.0;
    for (int py = 0; py < h; ++py)
        for (int px = 0; px < w; ++px) {
            size_t pix = size_t(py) * w + size_t(px);
            uint32_t t = vis.triangle[pix];
            if (t == CLR_NO_TRIANGLE) continue;
            ++shaded;
            const clr::ReferenceTriangle& tri = tris[t];
            glm::dvec3 want = clr::reference_shade_pixel(state, px, py, tri.vertex, tri.draw,
                                                         (tri.flags & CLR_TRI_BACKFACE) != 0);
            double s = state.materials[draws[tri.draw].material].shininess;
            for (int c = 0; c < 3; ++c) {
                double got = color[pix * 4 + size_t(c)], err = std::abs(got - want[c]);
                double bound = 2.0 * (100.0 * kRoundoff * (1.0 + std::abs(want[c])) + s * 1e-7);
                max_error = std::max(max_error, err / bound);
                worse += !(err <= bound);
            }
        }
    INFO("shaded " << shaded << ", worst error / bound " << max_error);
    CHECK(shaded > size_t(w * h / 3));
    CHECK(worse == 0);
}
