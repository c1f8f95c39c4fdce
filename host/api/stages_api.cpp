// stages_api.cpp: single stages on caller inputs (include/clraster/stages.h), through the same
// launchers Renderer::render uses (host/pipeline/), on a pipeline running the general program.
#include <glm/glm.hpp>

#include "api/api_internal.h"
#include "clraster/stages.h"
#include "pipeline/pipeline.h"
#include "pipeline/renderer.h"
#include "pipeline/scene_packing.h"
#include "pipeline/stage_inputs.h"

namespace clraster {

using api_detail::translate_errors;

struct StageRunner::Impl {
    Device device;
    clr::Pipeline p;

    template <typename T>
    cl::Buffer input(const std::vector<T>& data, const char* what) {
        return clr::stage_input(p, data, what);
    }
    template <typename T>
    std::vector<T> read(const cl::Buffer& buffer, size_t count) {
        return clr::read_stage_output<T>(p, buffer, count);
    }
    // What every stage reads: a width x height viewport, Phong, one light, runtime settings.
    void set_frame(int width, int height, uint32_t vertices, uint32_t triangles, uint32_t draws,
                   const float* view_proj = nullptr) {
        FrameParams f = clr::stage_frame_params(width, height, vertices, triangles, draws);
        if (view_proj) std::memcpy(f.view_proj, view_proj, sizeof f.view_proj);
        p.params = f;
        clr::write_frame_params(p);
    }
    // A material per draw (double-sided or not) and one light: what setup and shading index.
    void set_materials(const std::vector<bool>& double_sided) {
        std::vector<MaterialRecord> materials;
        for (bool two_sided : double_sided) {
            MaterialRecord m{};
            for (int c = 0; c < 4; ++c) m.base_color[c] = 1.0f;
            m.roughness = 1.0f;
            m.specular = clr::specular_from_roughness(1.0f);
            m.shininess = clr::shininess_from_roughness(1.0f);
            m.alpha_cutoff = 0.5f;
            m.flags = two_sided ? CLR_MATERIAL_DOUBLE_SIDED : 0u;
            m.base_color_texture.texture = m.emissive_texture.texture = m.metallic_roughness_texture.texture =
                -1;
            materials.push_back(m);
        }
        p.materials = input(materials, "materials");
        p.lights = input(std::vector<LightRecord>(1), "lights");
    }
};

static DrawRecord identity_draw() {
    DrawRecord d{};
    const glm::mat4 identity(1.0f);
    clr::copy_matrix(identity, d.world);
    for (int c = 0; c < 3; ++c) d.normal_matrix[4 * c + c] = 1.0f;
    return d;
}

static void check_viewport(int width, int height, const char* stage) {
    if (width < 1 || height < 1 || width > CLR_MAX_VIEWPORT || height > CLR_MAX_VIEWPORT)
        throw Error(std::string(stage) + ": viewport " + std::to_string(width) + "x" +
                    std::to_string(height) + ": width and height must be between 1 and " +
                    std::to_string(CLR_MAX_VIEWPORT));
}

StageRunner::StageRunner(const std::string& device)
    : impl_(translate_errors([&] {
          auto impl = std::make_unique<Impl>();
          const clr::DeviceInfo info = clr::select_device(device);
          impl->device = api_detail::public_device(info);
          clr::create_pipeline(impl->p, info);
          clr::build_kernels(impl->p, "");  // the general program: settings read at run time
          return impl;
      })) {}
StageRunner::StageRunner(StageRunner&&) noexcept = default;
StageRunner& StageRunner::operator=(StageRunner&&) noexcept = default;
StageRunner::~StageRunner() = default;

const Device& StageRunner::device() const {
    return impl_->device;
}

TransformedVertices StageRunner::vertex_transform(const std::vector<float>& positions,
                                                  const std::vector<float>& normals,
                                                  const std::vector<TransformDraw>& draws,
                                                  const std::array<float, 16>& view_proj) {
    if (positions.size() % 3 != 0) throw Error("vertex_transform: positions: expected 3 floats per vertex");
    if (normals.size() != positions.size())
        throw Error("vertex_transform: normals: expected one per position (" +
                    std::to_string(positions.size() / 3) + "), got " + std::to_string(normals.size() / 3));
    if (draws.empty()) throw Error("vertex_transform: no draws");
    const uint64_t source_vertices = positions.size() / 3;
    std::vector<DrawRecord> records;
    uint64_t total = 0;
    for (size_t d = 0; d < draws.size(); ++d) {
        const TransformDraw& draw = draws[d];
        if (uint64_t(draw.first_vertex) + draw.vertex_count > source_vertices)
            throw Error("vertex_transform: draw " + std::to_string(d) + ": vertices " +
                        std::to_string(draw.first_vertex) + ".." +
                        std::to_string(uint64_t(draw.first_vertex) + draw.vertex_count) + " beyond the " +
                        std::to_string(source_vertices) + " positions");
        DrawRecord r = identity_draw();
        glm::mat4 world;
        std::memcpy(&world[0][0], draw.world.data(), sizeof r.world);
        clr::copy_matrix(world, r.world);
        // As scene packing computes it, so transformed normals match a rendered frame's.
        const glm::mat3 normal_matrix = glm::transpose(glm::inverse(glm::mat3(world)));
        for (int c = 0; c < 3; ++c) clr::store3(&r.normal_matrix[4 * c], normal_matrix[c]);
        r.src_vertex_offset = draw.first_vertex;
        r.dst_vertex_offset = uint32_t(total);
        r.vertex_count = draw.vertex_count;
        total += draw.vertex_count;
        records.push_back(r);
    }
    if (total == 0 || total > 0xFFFFFFF0u) throw Error("vertex_transform: expected 1 to 2^32 - 16 vertices");
    return translate_errors([&] {
        clr::Pipeline& p = impl_->p;
        p.positions = impl_->input(positions, "positions");
        p.normals = impl_->input(normals, "normals");
        p.draws = impl_->input(records, "draws");
        impl_->set_materials({false});
        clr::allocate_frame_buffers(p, uint32_t(total), 1, 8, 8, 1, false);
        impl_->set_frame(8, 8, uint32_t(total), 0, uint32_t(records.size()), view_proj.data());
        clr::enqueue_vertex_transform(p);
        TransformedVertices out;
        out.clip = impl_->read<float>(p.clip_pos, 4 * total);
        out.world = impl_->read<float>(p.world_pos, 3 * total);
        out.normal = impl_->read<float>(p.world_nrm, 3 * total);
        return out;
    });
}

std::vector<TriangleSetup> StageRunner::setup_triangles(const std::vector<float>& clip,
                                                        const std::vector<uint32_t>& indices,
                                                        const std::vector<SetupDraw>& draws, int width,
                                                        int height) {
    check_viewport(width, height, "setup_triangles");
    if (clip.size() % 4 != 0) throw Error("setup_triangles: clip: expected 4 floats per vertex");
    if (draws.empty()) throw Error("setup_triangles: no draws");
    const uint64_t vertices = clip.size() / 4;
    std::vector<DrawRecord> records;
    std::vector<bool> double_sided;
    uint64_t triangles = 0;
    for (size_t d = 0; d < draws.size(); ++d) {
        const SetupDraw& draw = draws[d];
        const std::string name = "setup_triangles: draw " + std::to_string(d) + ": ";
        if (uint64_t(draw.first_vertex) + draw.vertex_count > vertices)
            throw Error(name + "vertices beyond the " + std::to_string(vertices) + " clip positions");
        if (uint64_t(draw.first_index) + 3ull * draw.triangle_count > indices.size())
            throw Error(name + "triangles beyond the " + std::to_string(indices.size()) + " indices");
        for (uint64_t i = draw.first_index; i < draw.first_index + 3ull * draw.triangle_count; ++i)
            if (indices[i] >= draw.vertex_count)
                throw Error(name + "index " + std::to_string(i) + " (" + std::to_string(indices[i]) +
                            ") beyond its " + std::to_string(draw.vertex_count) + " vertices");
        triangles = std::max<uint64_t>(triangles, uint64_t(draw.first_triangle) + draw.triangle_count);
        DrawRecord r = identity_draw();
        r.src_vertex_offset = r.dst_vertex_offset = draw.first_vertex;
        r.vertex_count = draw.vertex_count;
        r.src_index_offset = draw.first_index;
        r.dst_triangle_offset = draw.first_triangle;
        r.triangle_count = draw.triangle_count;
        r.material = uint32_t(d);
        r.flags = draw.mirrored ? CLR_DRAW_MIRRORED : 0u;
        records.push_back(r);
        double_sided.push_back(draw.double_sided);
    }
    if (triangles == 0 || triangles > 0xFFFFFFF0u)
        throw Error("setup_triangles: expected 1 to 2^32 - 16 triangles");
    return translate_errors([&] {
        clr::Pipeline& p = impl_->p;
        p.indices = impl_->input(indices, "indices");
        p.draws = impl_->input(records, "draws");
        impl_->set_materials(double_sided);
        clr::allocate_frame_buffers(p, uint32_t(std::max<uint64_t>(vertices, 1)), uint32_t(triangles), width,
                                    height, 1, false);
        if (!clip.empty()) p.queue.enqueueWriteBuffer(p.clip_pos, CL_TRUE, 0, clip.size() * 4, clip.data());
        impl_->set_frame(width, height, uint32_t(vertices), uint32_t(triangles), uint32_t(records.size()));
        clr::enqueue_setup_triangles(p);
        clr::enqueue_culled_record_completion(p);
        std::vector<TriSetup> setups = impl_->read<TriSetup>(p.tri_setup, triangles);
        std::vector<TriangleSetup> out(setups.size());
        std::memcpy(out.data(), setups.data(), setups.size() * sizeof(TriSetup));
        return out;
    });
}

CoverageBuffers StageRunner::coverage(const std::vector<TriangleSetup>& setups, int width, int height,
                                      CoveragePath path) {
    check_viewport(width, height, "coverage");
    if (setups.empty() || setups.size() > 0xFFFFFFF0u)
        throw Error("coverage: expected 1 to 2^32 - 16 setups");
    // The kernels trust setup's boxes and flags: check what a hand-made record could get wrong.
    std::vector<cl_int4> bounds;
    uint32_t draws = 1;
    for (size_t t = 0; t < setups.size(); ++t) {
        const TriangleSetup& s = setups[t];
        const std::string name = "coverage: setup " + std::to_string(t) + ": ";
        draws = std::max(draws, s.draw + 1);
        if (s.draw >= 0xFFFF) throw Error(name + "draw " + std::to_string(s.draw) + " too large");
        const bool drawn = !(s.flags & CLR_TRI_CULLED);
        if (drawn && (s.flags & CLR_TRI_ALPHA_TEST))
            throw Error(name +
                        "the alpha-test flag needs the scene's textures, which this stage does not have");
        if (drawn && (s.min_x < 0 || s.min_y < 0 || s.max_x >= width || s.max_y >= height ||
                      s.min_x > s.max_x || s.min_y > s.max_y))
            throw Error(name + "pixel box (" + std::to_string(s.min_x) + ", " + std::to_string(s.min_y) +
                        ")..(" + std::to_string(s.max_x) + ", " + std::to_string(s.max_y) + ") outside the " +
                        std::to_string(width) + "x" + std::to_string(height) + " viewport");
        const bool opaque = drawn && !(s.flags & CLR_TRI_BLEND);
        bounds.push_back(opaque ? cl_int4{{s.min_x, s.min_y, s.max_x, s.max_y}} : cl_int4{{1, 1, 0, 0}});
    }
    return translate_errors([&] {
        clr::Pipeline& p = impl_->p;
        const clr::CoverageChoice choice = path == CoveragePath::Atomic     ? clr::CoverageChoice::Atomic
                                           : path == CoveragePath::Atomic32 ? clr::CoverageChoice::Atomic32
                                           : path == CoveragePath::Binned   ? clr::CoverageChoice::Binned
                                                                            : clr::CoverageChoice::Auto;
        p.coverage_path = clr::coverage_path_for(choice, p.device);
        DrawRecord record = identity_draw();
        record.vertex_count = 3;
        record.triangle_count = uint32_t(setups.size());
        std::vector<DrawRecord> records(draws, record);
        for (uint32_t d = 0; d < draws; ++d) records[d].material = d;
        p.draws = impl_->input(records, "draws");
        impl_->set_materials(std::vector<bool>(draws, true));
        clr::allocate_frame_buffers(p, 3, uint32_t(setups.size()), width, height, 1, false);
        p.queue.enqueueWriteBuffer(p.tri_setup, CL_TRUE, 0, setups.size() * sizeof(TriSetup), setups.data());
        p.culled_records_pending = false;  // the records are the caller's, whole
        p.queue.enqueueWriteBuffer(p.tri_bounds, CL_TRUE, 0, bounds.size() * sizeof(cl_int4), bounds.data());
        impl_->set_frame(width, height, 3, uint32_t(setups.size()), draws);
        do {  // as Renderer::render: the binned path runs again when its bins had to grow
            clr::enqueue_coverage(p);
            p.queue.finish();
        } while (!clr::binned_coverage_complete(p));
        CoverageBuffers out;
        out.width = width;
        out.height = height;
        out.visibility = impl_->read<uint64_t>(p.visibility, size_t(width) * height);
        clr::enqueue_coverage_count(p);
        out.coverage = impl_->read<uint32_t>(p.coverage, size_t(width) * height);
        return out;
    });
}

}  // namespace clraster
