// pipeline.h: the device-side state of the pipeline (every buffer of clraster_types.h's table and
// every kernel) and the host functions that launch each stage. Each stage's launcher lives beside
// its kernel's name: host/pipeline/vertex_transform.cpp drives kernels/vertex_transform.cl, and so on.
// Tests run single stages through these functions on buffers they fill themselves.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "clraster_types.h"
#include "pipeline/opencl_device.h"
#include "pipeline/program_groups.h"

namespace clr {

// Coverage paths with the same visibility buffer: one 64-bit atomic min per fragment (the GPU
// design), two passes of 32-bit atomics for devices without cl_khr_int64_extended_atomics, or
// triangles binned to tiles and each tile resolved privately (the CPU design).
enum class CoveragePath { Atomic64, Atomic32, Binned };

struct Pipeline {
    DeviceInfo device;
    cl::Context context;
    cl::CommandQueue queue;  // in order, with profiling
    // One program per group of stages (program_groups.h) and the options it was built with.
    std::array<cl::Program, kProgramGroupCount> programs;
    ProgramOptions program_options;
    // Every program this pipeline has built, by group and options: a batch that alternates
    // between scenes of different specialisations builds (or loads from the disk cache) each one
    // only once.
    std::map<std::pair<ProgramGroup, std::string>, cl::Program> programs_built;

    cl::Kernel vertex_transform, vertex_transform_groups, project_vertices, setup_triangles,
        project_vertex_groups, setup_triangle_groups, setup_attributes, rasterize_atomic, rasterize_depth32,
        rasterize_id32, pack_visibility, count_coverage, shade_pixels, shade_pixels_srgb8, shade_spans,
        shade_spans_srgb8, blend_pixels, encode_srgb8, sample_texture_points, sample_texture_points_lanes,
        count_bins, scan_bin_chunks, scan_tiles, scatter_bins, rasterize_tiles, rasterize_small_triangles,
        clear_keys_outside_grid, fill_background_srgb8;
    cl::Kernel complete_culled_records;  // the records setup_triangle_groups leaves out, for readback
    // Segments and points (kernels/rasterize_lines.cl); rasterize_lines needs 64-bit atomics.
    cl::Kernel setup_lines, rasterize_lines, split_visibility, rasterize_lines_depth32, drop_superseded_ids,
        rasterize_lines_id32;

    // Scene data (uploaded once per scene); unused ones are 16-byte placeholders.
    cl::Buffer positions, normals, texcoords, colors, indices, draws, materials, textures, texels, line_draws;
    // The scene's segments and points (0: no line kernel runs) and their draws.
    uint32_t line_count = 0, line_draw_count = 0;
    // Normal maps: object-space tangents (scene data) and world-space tangents (a stage output),
    // placeholders unless the scene has them; world_tan grows with allocate_tangent_buffer.
    cl::Buffer tangents, world_tan;
    uint32_t tangent_capacity = 0;
    // Skin and morph-target streams of the meshes (placeholders without skins or morphs).
    cl::Buffer skin_joints, skin_weights, morph_deltas;
    // Per-frame inputs. joint_matrices and morph_weights are the pose (Renderer::set_pose).
    cl::Buffer frame, lights, blend_list, joint_matrices, morph_weights;
    // Written once per pipeline: the linear -> byte tables of the output encode.
    cl::Buffer srgb8_codes;
    // Stage outputs.
    cl::Buffer clip_pos, world_pos, world_nrm, vtx_light, window_pos, tri_setup, tri_attrib, tri_bounds,
        visibility, depth32, ids32, coverage, color, rgba8, line_setup;
    // Supersampling (samples_per_axis k > 1): visibility and color hold the k x k sample grid
    // (params.width = k x the output width); rgba8 and `resolved` (linear, allocated only when
    // k > 1) hold the output size. The resolve kernels are in kernels/frame_buffer.cl.
    cl::Buffer resolved;
    cl::Kernel resolve_samples, resolve_samples_srgb8;
    // The binned coverage path (kernels/rasterize_binned.cl), allocated on first use.
    cl::Buffer bin_grid, bin_counts, tile_totals, tile_offsets, bins;
    BinGrid bin_grid_params{};  // the host copy of `bin_grid`
    size_t bin_count_capacity = 0;
    uint32_t tile_capacity = 0, bins_allocated = 0, bins_wanted = 0;  // bins_wanted: after an overflow
    cl_uint bin_entries = 0;  // the last frame's bin entries, read back with the frame

    FrameParams params{};  // the host copy of `frame`
    CoveragePath coverage_path = CoveragePath::Atomic64;
    // Pixels per work-item in shading: 1 runs shade_pixels*, 8 or 16 the SIMD shade_spans* (built
    // with CLR_SHADE_LANES = 16 for 16).
    int shading_lanes = 1;
    // Vertices and triangles per work-item in setup: 1 runs project_vertices and setup_triangles,
    // 8 or 16 the SIMD project_vertex_groups and setup_triangle_groups (CLR_SETUP_LANES = 16 for 16).
    int setup_lanes = 1;
    // setup_triangle_groups left the records of the triangles it culled unwritten this frame (the
    // frame's kernels read their empty bounds instead): readers of whole records complete them
    // first (enqueue_culled_record_completion).
    bool culled_records_pending = false;
    // The window pixels (inclusive; rows bottom first) that the fused 8-bit shading visits: where
    // the frame's geometry can reach; the rest is the background (fill_background_srgb8). Set per
    // frame by the renderer; the whole frame unless it knows better.
    struct PixelRect {
        int x0 = 0, y0 = 0, x1 = -1, y1 = -1;  // x1 < x0: empty
    };
    bool shade_whole_frame = true;
    PixelRect shaded;
    // rgba8 holds the background's code everywhere outside `background_outside` (when
    // background_known): the last frame's shaded rectangle. The next frame's fill then writes only
    // what that rectangle leaves for the background. Frames that write rgba8 whole forget it.
    bool background_known = false;
    PixelRect background_outside;
    // Every visibility key outside `keys_grid` (pixels, the last binned frame's grid) is
    // CLR_EMPTY_KEY, when keys_outside_grid_empty: the next binned frame clears only what that
    // grid covered and its own does not. Frames that write keys anywhere (the atomic paths) and
    // new buffers forget it.
    bool keys_outside_grid_empty = false;
    PixelRect keys_grid;
    uint32_t vertex_capacity = 0, triangle_capacity = 0, light_capacity = 0, blend_capacity = 0;
    bool vertex_lighting_allocated = false;
    int pixel_width = 0, pixel_height = 0;  // size the frame buffers were allocated for
    int samples_per_axis = 1;               // ... and their k (output size = pixel size / k)

    size_t pixel_count() const { return size_t(params.width) * size_t(params.height); }  // samples
    size_t output_pixel_count() const { return pixel_count() / size_t(samples_per_axis * samples_per_axis); }

    // Bytes of every buffer this pipeline holds now (queried from OpenCL, so nothing is missed).
    uint64_t device_bytes() const;

    // The kernel's preferred work-group multiple and its work-group size limit on this device,
    // queried once per kernel.
    struct GroupLimits {
        size_t multiple = 1, limit = 1;
    };
    std::map<cl_kernel, GroupLimits> group_limits;
    // The kernel behind each kernel launch's event, for the per-kernel times of --stats: filled
    // by note_launch, cleared by each frame (events of other commands are named by their type).
    std::map<cl_event, std::string> launched_kernels;
    GroupLimits kernel_limits(const cl::Kernel& kernel);
    size_t kernel_group_limit(const cl::Kernel& kernel) { return kernel_limits(kernel).limit; }
};

// Creates the context and the in-order profiling queue for one device.
void create_pipeline(Pipeline& p, const DeviceInfo& device);

// Where each group's program came from in a build_kernels call.
enum class ProgramSource {
    Compiled,  // compiled from source (and written to the disk cache)
    Cached,    // loaded from the disk cache
    Kept,      // already built by this pipeline
};
const char* program_source_name(ProgramSource source);  // "compiled", "cached", "kept"
struct ProgramBuild {
    ProgramGroup group;
    ProgramSource source;
    double ms = 0.0;
    std::string options;
};

// Builds each group's program with its options and creates its kernels, keeping a group whose
// program already has exactly these options; a program built earlier by this pipeline is reused
// from programs_built. Returns what happened to each group, in pipeline order.
std::vector<ProgramBuild> build_kernels(Pipeline& p, const ProgramOptions& options);
// Every group with the same options (the kernel-level tests); *from_cache: nothing was compiled.
// Returns the build time.
double build_kernels(Pipeline& p, const std::string& options, bool* from_cache = nullptr);

// Allocates (or keeps, when large enough) the per-vertex, per-triangle and per-pixel buffers;
// vtx_light only for flat and Gouraud shading. Checks each against the device's allocation limit
// first and throws clr::Error naming it. width x height is the output size; with samples_per_axis
// k > 1 the per-sample buffers are k width x k height.
void allocate_frame_buffers(Pipeline& p, uint32_t vertex_count, uint32_t triangle_count, int width,
                            int height, uint32_t light_count, bool vertex_lighting, int samples_per_axis = 1);

// world_tan for `vertex_count` transformed vertices (kept when large enough), for normal maps.
void allocate_tangent_buffer(Pipeline& p, uint32_t vertex_count);

// The linear colour buffer (16 bytes per sample), allocated the first time a frame needs it:
// blending, supersampling or a float readback; frames shaded straight to 8 bits never do.
void ensure_color_buffer(Pipeline& p);

// Sets kernel arguments first, first + 1, ... to `args`, in the kernel's parameter order; returns
// the index after the last.
template <typename... Args>
cl_uint set_args(cl::Kernel& kernel, cl_uint first, const Args&... args) {
    (kernel.setArg(first++, args), ...);
    return first;
}

// Sets the surface buffers (CLR_SURFACE_BUFFERS in clraster_types.h) as the arguments from
// `first` on, in their order; returns the index of the next argument.
cl_uint set_surface_args(Pipeline& p, cl::Kernel& kernel, cl_uint first = 0);

// A buffer of at least `bytes` (OpenCL forbids empty buffers), checked against the device limit.
cl::Buffer make_buffer(Pipeline& p, cl_mem_flags flags, size_t bytes, const char* what,
                       const void* host = nullptr);

// Global size rounded up to a work-group size chosen from the device's preferred multiple and
// the kernel's limit; `per_item_heavy` keeps groups small for kernels whose items do a lot of work.
cl::Event launch_1d(Pipeline& p, cl::Kernel& kernel, size_t items, bool per_item_heavy,
                    const std::vector<cl::Event>* wait = nullptr);

// A 2D launch over the frame's pixels: get_global_id(0) = x, get_global_id(1) = y (window rows),
// so pixel kernels never divide to find their coordinates.
cl::Event launch_pixels(Pipeline& p, cl::Kernel& kernel);
// The same over a width x height grid (the resolve kernels run at output size), optionally
// starting at (x0, y0): get_global_id counts from there.
cl::Event launch_pixels(Pipeline& p, cl::Kernel& kernel, size_t width, size_t height, size_t x0 = 0,
                        size_t y0 = 0);

// Stage launchers; each returns the events of the commands it enqueued, in order.
std::vector<cl::Event> enqueue_vertex_transform(Pipeline& p);
std::vector<cl::Event> enqueue_setup_triangles(Pipeline& p);
// Before reading every TriSetup record (host readback, count_coverage): writes the culled
// triangles' records that setup_triangle_groups left out, if it did; nothing otherwise.
std::vector<cl::Event> enqueue_culled_record_completion(Pipeline& p);
// After setup: the barycentric planes of every drawn triangle (tri_attrib), which shading reads.
std::vector<cl::Event> enqueue_setup_attributes(Pipeline& p);
std::vector<cl::Event> enqueue_coverage(Pipeline& p);  // clear + rasterize into `visibility`
// Segments and points (host/pipeline/rasterize_lines.cpp), when line_count > 0: their setup after
// setup_triangles and setup_attributes (it fills their TriSetup and TriAttributes slots), and
// their fragments into `visibility` after the triangles' coverage, whichever path produced it.
std::vector<cl::Event> enqueue_setup_lines(Pipeline& p);
std::vector<cl::Event> enqueue_line_coverage(Pipeline& p);
std::vector<cl::Event> enqueue_coverage_count(Pipeline& p);  // clear + count into `coverage`
// The binned path (enqueue_coverage calls it for CoveragePath::Binned). Bins grow only on
// overflow: after the frame's commands finish, binned_coverage_complete returns false when the
// bins were too small, having grown them, and the frame's coverage must be enqueued again.
void prepare_binned_coverage(Pipeline& p);
std::vector<cl::Event> enqueue_binned_coverage(Pipeline& p);
bool binned_coverage_complete(Pipeline& p);
std::vector<cl::Event> enqueue_shade_pixels(Pipeline& p);  // shade into `color`, then blend (if any)
// Linear colour into `color` for the pixels of p.shaded only (frames without blending that shaded
// only that rectangle): the rest of `color` is left as it was; its pixels are the background.
std::vector<cl::Event> enqueue_shade_pixels_shaded_rect(Pipeline& p);
// Shade and encode into `rgba8` in one pass (frames without blending).
std::vector<cl::Event> enqueue_shade_pixels_srgb8(Pipeline& p);
std::vector<cl::Event> enqueue_encode_srgb8(Pipeline& p);
// encode_srgb8 over a rectangle (inclusive), in work-groups of the usual size: the last ones of a
// row run on past its right edge (to the frame's), encoding what `color` holds there.
std::vector<cl::Event> enqueue_encode_srgb8(Pipeline& p, const Pipeline::PixelRect& rect);
// The background's 8-bit code in `rgba8` outside p.shaded (frames that shade only that
// rectangle): only in the pixels the last frame's rectangle covered, when rgba8 is known to hold
// the background outside it (background_known). No command when the rectangle is the same.
std::vector<cl::Event> enqueue_fill_background_srgb8(Pipeline& p);
// Supersampling: the box filter of each output pixel's k x k samples of `color`, into `resolved`
// (linear) or, fused with the encode, into `rgba8`.
std::vector<cl::Event> enqueue_resolve_samples(Pipeline& p);
std::vector<cl::Event> enqueue_resolve_samples_srgb8(Pipeline& p);

// thresholds[k]: the smallest float whose exact sRGB encoding rounds to code k (k = 1..255;
// thresholds[256] = +inf).
std::vector<float> srgb8_thresholds();
// kernels/raster_common.cl's srgb8_from_linear table: per interval, the code at its start and the
// offset of the next code's threshold in it.
std::vector<uint32_t> srgb8_codes(const std::vector<float>& thresholds);

// Uploads p.params to the `frame` buffer.
void write_frame_params(Pipeline& p);

// Records that `event` is a launch of `kernel` (launch_1d and launch_pixels do it), so that
// command_name can name it.
void note_launch(Pipeline& p, const cl::Kernel& kernel, const cl::Event& event);
// The kernel's name for a launch noted by note_launch, else the command's type (fill_buffer for a
// clear, write_buffer, read_buffer, copy_buffer).
std::string command_name(const Pipeline& p, const cl::Event& event);

// Milliseconds between an event's start and end (profiling), 0 if unavailable.
double event_ms(const cl::Event& e);
double events_span_ms(const std::vector<cl::Event>& events);

}  // namespace clr
