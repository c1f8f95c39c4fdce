// pipeline.cpp: context, program, buffers and launch geometry shared by every stage.
#include "pipeline/pipeline.h"

#include <algorithm>
#include <cstring>

#include "common/error.h"
#include "pipeline/program_cache.h"

namespace clr {

void create_pipeline(Pipeline& p, const DeviceInfo& device) {
    p.device = device;
    try {
        p.context = cl::Context(device.device);
        p.queue = cl::CommandQueue(p.context, device.device, CL_QUEUE_PROFILING_ENABLE);
    } catch (const cl::Error& e) {
        throw Error(describe_cl_error(e, device));
    }
    p.coverage_path = device.int64_atomics ? CoveragePath::Atomic64 : CoveragePath::Atomic32;
    p.frame = make_buffer(p, CL_MEM_READ_ONLY, sizeof(FrameParams), "frame parameters");
    std::vector<uint32_t> codes = srgb8_codes(srgb8_thresholds());
    p.srgb8_codes = make_buffer(p, CL_MEM_READ_ONLY, codes.size() * 4, "sRGB table", codes.data());
    for (cl::Buffer* placeholder : {&p.texcoords, &p.colors, &p.textures, &p.texels, &p.blend_list,
                                    &p.vtx_light, &p.tangents, &p.world_tan, &p.skin_joints, &p.skin_weights,
                                    &p.morph_deltas, &p.joint_matrices, &p.morph_weights})
        *placeholder = make_buffer(p, CL_MEM_READ_ONLY, 16, "placeholder");
}

namespace {

// Every kernel of the pipeline and the member it lives in; each is created from the program of
// its file's group (group_of_kernel).
struct KernelSlot {
    cl::Kernel Pipeline::*kernel;
    const char* name;
    bool needs_int64_atomics;
};
constexpr KernelSlot kKernelSlots[] = {
    {&Pipeline::vertex_transform, "vertex_transform", false},
    {&Pipeline::vertex_transform_groups, "vertex_transform_groups", false},
    {&Pipeline::project_vertices, "project_vertices", false},
    {&Pipeline::setup_triangles, "setup_triangles", false},
    {&Pipeline::project_vertex_groups, "project_vertex_groups", false},
    {&Pipeline::setup_triangle_groups, "setup_triangle_groups", false},
    {&Pipeline::complete_culled_records, "complete_culled_records", false},
    {&Pipeline::setup_attributes, "setup_attributes", false},
    {&Pipeline::rasterize_atomic, "rasterize_atomic", true},
    {&Pipeline::rasterize_depth32, "rasterize_depth32", false},
    {&Pipeline::rasterize_id32, "rasterize_id32", false},
    {&Pipeline::pack_visibility, "pack_visibility", false},
    {&Pipeline::count_coverage, "count_coverage", false},
    {&Pipeline::shade_pixels, "shade_pixels", false},
    {&Pipeline::shade_pixels_srgb8, "shade_pixels_srgb8", false},
    {&Pipeline::shade_spans, "shade_spans", false},
    {&Pipeline::shade_spans_srgb8, "shade_spans_srgb8", false},
    {&Pipeline::blend_pixels, "blend_pixels", false},
    {&Pipeline::sample_texture_points, "sample_texture_points", false},
    {&Pipeline::sample_texture_points_lanes, "sample_texture_points_lanes", false},
    {&Pipeline::encode_srgb8, "encode_srgb8", false},
    {&Pipeline::resolve_samples, "resolve_samples", false},
    {&Pipeline::resolve_samples_srgb8, "resolve_samples_srgb8", false},
    {&Pipeline::fill_background_srgb8, "fill_background_srgb8", false},
    {&Pipeline::count_bins, "count_bins", false},
    {&Pipeline::scan_bin_chunks, "scan_bin_chunks", false},
    {&Pipeline::scan_tiles, "scan_tiles", false},
    {&Pipeline::scatter_bins, "scatter_bins", false},
    {&Pipeline::rasterize_tiles, "rasterize_tiles", false},
    {&Pipeline::rasterize_small_triangles, "rasterize_small_triangles", true},
    {&Pipeline::clear_keys_outside_grid, "clear_keys_outside_grid", false},
    {&Pipeline::setup_lines, "setup_lines", false},
    {&Pipeline::rasterize_lines, "rasterize_lines", true},
    {&Pipeline::split_visibility, "split_visibility", false},
    {&Pipeline::rasterize_lines_depth32, "rasterize_lines_depth32", false},
    {&Pipeline::drop_superseded_ids, "drop_superseded_ids", false},
    {&Pipeline::rasterize_lines_id32, "rasterize_lines_id32", false},
};

}  // namespace

const char* program_source_name(ProgramSource source) {
    switch (source) {
        case ProgramSource::Compiled:
            return "compiled";
        case ProgramSource::Cached:
            return "cached";
        case ProgramSource::Kept:
            break;
    }
    return "kept";
}

std::vector<ProgramBuild> build_kernels(Pipeline& p, const ProgramOptions& options) {
    const DeviceInfo& device = p.device;
    std::vector<ProgramBuild> builds;
    for (ProgramGroup group : kProgramGroups) {
        const size_t g = size_t(group);
        const std::string& wanted = options[group];
        ProgramBuild build{group, ProgramSource::Kept, 0.0, wanted};
        if (p.programs[g]() && p.program_options[group] == wanted) {
            builds.push_back(build);
            continue;
        }
        auto known = p.programs_built.find({group, wanted});
        if (known != p.programs_built.end()) {
            p.programs[g] = known->second;
        } else {
            BuiltProgram built = build_program(p.context, device, group, wanted);
            build.source = built.from_cache ? ProgramSource::Cached : ProgramSource::Compiled;
            build.ms = built.build_ms;
            p.programs_built.emplace(std::make_pair(group, wanted), built.program);
            p.programs[g] = built.program;
        }
        p.program_options[group] = wanted;
        try {
            for (const KernelSlot& slot : kKernelSlots)
                if (group_of_kernel(slot.name) == group)
                    p.*slot.kernel = slot.needs_int64_atomics && !device.int64_atomics
                                         ? cl::Kernel()
                                         : cl::Kernel(p.programs[g], slot.name);
        } catch (const cl::Error& e) {
            throw Error(describe_cl_error(e, device));
        }
        p.group_limits.clear();  // new kernel objects
        builds.push_back(build);
    }
    return builds;
}

double build_kernels(Pipeline& p, const std::string& options, bool* from_cache) {
    double ms = 0.0;
    bool none_compiled = true;
    for (const ProgramBuild& b : build_kernels(p, uniform_group_options(options))) {
        ms += b.ms;
        none_compiled &= b.source != ProgramSource::Compiled;
    }
    if (from_cache) *from_cache = none_compiled;
    return ms;
}

static std::string mib(uint64_t bytes) {
    return std::to_string((bytes + (1u << 20) - 1) >> 20) + " MiB";
}

uint64_t Pipeline::device_bytes() const {
    uint64_t total = 0;
    for (const cl::Buffer* b :
         {&positions,  &normals,    &texcoords,   &colors,       &indices,    &draws,       &materials,
          &textures,   &texels,     &frame,       &lights,       &blend_list, &srgb8_codes, &clip_pos,
          &world_pos,  &world_nrm,  &vtx_light,   &window_pos,   &tri_setup,  &tri_attrib,  &tri_bounds,
          &visibility, &depth32,    &ids32,       &coverage,     &color,      &rgba8,       &resolved,
          &bin_grid,   &bin_counts, &tile_totals, &tile_offsets, &bins})
        if ((*b)()) total += b->getInfo<CL_MEM_SIZE>();
    for (const cl::Buffer* b : {&tangents, &world_tan})  // normal maps
        if ((*b)()) total += b->getInfo<CL_MEM_SIZE>();
    return total;
}

cl::Buffer make_buffer(Pipeline& p, cl_mem_flags flags, size_t bytes, const char* what, const void* host) {
    const size_t host_bytes = bytes;
    bytes = std::max<size_t>(bytes, 16);
    if (bytes > p.device.max_alloc_bytes)
        throw Error(std::string(what) + ": needs " + mib(bytes) + " in one buffer, but " +
                    p.device.device_name + " allows at most " + mib(p.device.max_alloc_bytes));
    // A buffer padded to 16 bytes copies from a padded copy, never past the caller's data.
    std::vector<unsigned char> padded;
    if (host && host_bytes < bytes) {
        padded.assign(bytes, 0);
        std::memcpy(padded.data(), host, host_bytes);
        host = padded.data();
    }
    try {
        if (host) return cl::Buffer(p.context, flags | CL_MEM_COPY_HOST_PTR, bytes, const_cast<void*>(host));
        return cl::Buffer(p.context, flags, bytes);
    } catch (const cl::Error& e) {
        throw Error(std::string(what) + ": " + describe_cl_error(e, p.device));
    }
}

void allocate_tangent_buffer(Pipeline& p, uint32_t vertex_count) {
    if (vertex_count <= p.tangent_capacity) return;
    p.world_tan = make_buffer(p, CL_MEM_READ_WRITE, size_t(vertex_count) * 16, "world-space tangents");
    p.tangent_capacity = vertex_count;
}

void allocate_frame_buffers(Pipeline& p, uint32_t vertex_count, uint32_t triangle_count, int width,
                            int height, uint32_t light_count, bool vertex_lighting, int samples_per_axis) {
    if (vertex_count > p.vertex_capacity) {
        p.clip_pos = make_buffer(p, CL_MEM_READ_WRITE, size_t(vertex_count) * 16, "clip-space vertices");
        p.world_pos = make_buffer(p, CL_MEM_READ_WRITE, size_t(vertex_count) * 12, "world-space vertices");
        p.world_nrm = make_buffer(p, CL_MEM_READ_WRITE, size_t(vertex_count) * 12, "world-space normals");
        p.window_pos = make_buffer(p, CL_MEM_READ_WRITE, size_t(vertex_count) * sizeof(WindowVertex),
                                   "window-space vertices");
        p.vertex_capacity = vertex_count;
        p.vertex_lighting_allocated = false;
    }
    if (vertex_lighting && !p.vertex_lighting_allocated) {
        p.vtx_light =
            make_buffer(p, CL_MEM_READ_WRITE, size_t(p.vertex_capacity) * 48, "per-vertex lighting");
        p.vertex_lighting_allocated = true;
    }
    if (triangle_count > p.triangle_capacity) {
        p.tri_setup =
            make_buffer(p, CL_MEM_READ_WRITE, size_t(triangle_count) * sizeof(TriSetup), "triangle setup");
        p.tri_attrib = make_buffer(p, CL_MEM_READ_WRITE, size_t(triangle_count) * sizeof(TriAttributes),
                                   "triangle attribute planes");
        p.tri_bounds = make_buffer(p, CL_MEM_READ_WRITE, size_t(triangle_count) * 16, "triangle bounds");
        p.triangle_capacity = triangle_count;
    }
    if (light_count > p.light_capacity || !p.lights()) {
        p.lights = make_buffer(p, CL_MEM_READ_ONLY, std::max<size_t>(light_count, 1) * sizeof(LightRecord),
                               "lights");
        p.light_capacity = std::max<uint32_t>(light_count, 1);
    }
    const int k = samples_per_axis;
    if (width * k != p.pixel_width || height * k != p.pixel_height || k != p.samples_per_axis) {
        size_t outputs = size_t(width) * size_t(height), pixels = outputs * size_t(k) * size_t(k);
        p.visibility = make_buffer(p, CL_MEM_READ_WRITE, pixels * 8, "visibility buffer");
        p.color = cl::Buffer();  // ensure_color_buffer: only frames that need linear colour
        p.rgba8 = make_buffer(p, CL_MEM_WRITE_ONLY, outputs * 4, "8-bit colour buffer");
        p.background_known = false;
        p.keys_outside_grid_empty = false;
        p.resolved =
            k > 1 ? make_buffer(p, CL_MEM_READ_WRITE, outputs * 16, "resolved colour buffer") : cl::Buffer();
        // Allocated on first use: the 32-bit fallback's buffers and the coverage-count AOV.
        p.depth32 = p.ids32 = p.coverage = cl::Buffer();
        p.pixel_width = width * k;
        p.pixel_height = height * k;
        p.samples_per_axis = k;
    }
}

Pipeline::GroupLimits Pipeline::kernel_limits(const cl::Kernel& kernel) {
    auto found = group_limits.find(kernel());
    if (found != group_limits.end()) return found->second;
    GroupLimits g;
    g.limit = std::min(kernel.getWorkGroupInfo<CL_KERNEL_WORK_GROUP_SIZE>(device.device),
                       std::max<size_t>(device.max_work_item_size, 1));
    g.multiple = std::max<size_t>(
        1, std::min(kernel.getWorkGroupInfo<CL_KERNEL_PREFERRED_WORK_GROUP_SIZE_MULTIPLE>(device.device),
                    g.limit));
    group_limits.emplace(kernel(), g);
    return g;
}

void ensure_color_buffer(Pipeline& p) {
    if (!p.color()) p.color = make_buffer(p, CL_MEM_READ_WRITE, p.pixel_count() * 16, "colour buffer");
}

cl::Event launch_1d(Pipeline& p, cl::Kernel& kernel, size_t items, bool per_item_heavy,
                    const std::vector<cl::Event>* wait) {
    const auto [multiple, limit] = p.kernel_limits(kernel);
    // Pixel kernels: groups of about 256 vectorise well. Triangle kernels do unequal work per
    // item: groups of one preferred multiple spread it over the compute units.
    size_t local =
        per_item_heavy ? multiple : std::max(multiple, (std::min<size_t>(256, limit) / multiple) * multiple);
    size_t global = std::max<size_t>(1, (items + local - 1) / local) * local;
    cl::Event event;
    p.queue.enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(global), cl::NDRange(local), wait,
                                 &event);
    note_launch(p, kernel, event);
    return event;
}

cl::Event launch_pixels(Pipeline& p, cl::Kernel& kernel) {
    return launch_pixels(p, kernel, size_t(p.params.width), size_t(p.params.height));
}

cl::Event launch_pixels(Pipeline& p, cl::Kernel& kernel, size_t w, size_t h, size_t x0, size_t y0) {
    const auto [multiple, limit] = p.kernel_limits(kernel);
    // Rows of pixels as work-groups of about 256 along x (the vectorised dimension), one row high;
    // narrower groups for a narrow launch, so few items lie beyond it.
    size_t local_x = std::max(multiple, (std::min<size_t>(256, limit) / multiple) * multiple);
    while (local_x / 2 >= w && local_x / 2 >= multiple && (local_x / 2) % multiple == 0) local_x /= 2;
    size_t global_x = (w + local_x - 1) / local_x * local_x;
    cl::Event event;
    p.queue.enqueueNDRangeKernel(kernel, x0 || y0 ? cl::NDRange(x0, y0) : cl::NullRange,
                                 cl::NDRange(global_x, h), cl::NDRange(local_x, 1), nullptr, &event);
    note_launch(p, kernel, event);
    return event;
}

cl_uint set_surface_args(Pipeline& p, cl::Kernel& k, cl_uint i) {
    // The kernels' parameter list, expanded from the same table: each buffer is the Pipeline
    // member named like the parameter, so a missing or renamed one does not compile.
#define SET_SURFACE_ARG(qualifiers, type, name) k.setArg(i++, p.name);
    CLR_SURFACE_BUFFERS(SET_SURFACE_ARG, CLR_LIST_NOTHING)
#undef SET_SURFACE_ARG
    return i;
}

void write_frame_params(Pipeline& p) {
    p.queue.enqueueWriteBuffer(p.frame, CL_FALSE, 0, sizeof(FrameParams), &p.params);
}

void note_launch(Pipeline& p, const cl::Kernel& kernel, const cl::Event& event) {
    p.launched_kernels[event()] = kernel.getInfo<CL_KERNEL_FUNCTION_NAME>();
}

std::string command_name(const Pipeline& p, const cl::Event& event) {
    auto kernel = p.launched_kernels.find(event());
    if (kernel != p.launched_kernels.end()) return kernel->second;
    switch (event.getInfo<CL_EVENT_COMMAND_TYPE>()) {
        case CL_COMMAND_FILL_BUFFER:
            return "fill_buffer";
        case CL_COMMAND_WRITE_BUFFER:
            return "write_buffer";
        case CL_COMMAND_READ_BUFFER:
            return "read_buffer";
        case CL_COMMAND_COPY_BUFFER:
            return "copy_buffer";
        default:
            return "command";
    }
}

double event_ms(const cl::Event& e) {
    try {
        cl_ulong start = e.getProfilingInfo<CL_PROFILING_COMMAND_START>();
        cl_ulong end = e.getProfilingInfo<CL_PROFILING_COMMAND_END>();
        return end > start ? double(end - start) * 1e-6 : 0.0;
    } catch (const cl::Error&) {
        return 0.0;
    }
}

double events_span_ms(const std::vector<cl::Event>& events) {
    double total = 0.0;
    for (const cl::Event& e : events) total += event_ms(e);
    return total;
}

}  // namespace clr

// The layouts in clraster_types.h are shared with the kernels: these sizes are what OpenCL C
// gives the same structs (no padding anywhere).
static_assert(sizeof(DrawRecord) == 168, "DrawRecord layout");
static_assert(sizeof(MaterialRecord) == 132, "MaterialRecord layout");
static_assert(sizeof(TextureSlot) == 12, "TextureSlot layout");
static_assert(sizeof(TextureRecord) == 104, "TextureRecord layout");
static_assert(sizeof(LightRecord) == 64, "LightRecord layout");
static_assert(sizeof(FrameParams) == 168, "FrameParams layout");
static_assert(sizeof(TriSetup) == 112, "TriSetup layout");
static_assert(sizeof(TriAttributes) == 64, "TriAttributes layout");
static_assert(sizeof(BinGrid) == 32, "BinGrid layout");
static_assert(sizeof(WindowVertex) == 16, "WindowVertex layout");
static_assert(sizeof(LineDraw) == 16, "LineDraw layout");
static_assert(sizeof(LineSetup) == 48, "LineSetup layout");
