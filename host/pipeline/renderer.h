// renderer.h: the whole pipeline for one device: uploads a scene once, renders frames of it.
#pragma once

#include <cstdint>
#include <glm/glm.hpp>
#include <string>
#include <utility>
#include <vector>

#include "pipeline/frame_times.h"
#include "pipeline/pipeline.h"
#include "pipeline/scene_packing.h"
#include "pipeline/specialization.h"
#include "scene/camera.h"
#include "scene/scene.h"
#include "settings/render_settings.h"

namespace clr {

struct TextureUpload;

// The coverage path a choice means on a device.
CoveragePath coverage_path_for(CoverageChoice choice, const DeviceInfo& device);
// Pixels per work-item in shading for a --shading-width (0: auto) on a device: 1, 8 or 16.
int shading_lanes_for(int shading_width, const DeviceInfo& device);
// Vertices and triangles per work-item in triangle setup for a --setup-width (0: auto): 1, 8 or 16.
int setup_lanes_for(int setup_width, const DeviceInfo& device);

// Throws clr::Error("<scene>: <problem>") for anything the device must never see: indices out of
// range, attribute arrays of the wrong length, bad material or mesh references, too many
// triangles for 32-bit ids.
void validate_scene(const Scene& scene);

// Which program a load builds. Specialised: the program specialised for the scene, compiled when
// no cache has it. PreferCached: when the specialisation is not cached but the general program
// is, the general one (same image, a little slower per frame, no compile wait): right for a
// single render, wrong for a long batch.
enum class ProgramPolicy { Specialised, PreferCached };

// Where a frame's shading program came from: the program its load chose, or a specialisation
// that became ready later (Renderer::use_ready_specialisation).
struct ShadingProgramChoice {
    bool general = false;
    std::string options;
};

class Renderer {
  public:
    explicit Renderer(const DeviceInfo& device);

    void set_program_policy(ProgramPolicy policy) { policy_ = policy; }

    // Validates and uploads the scene, and builds (or fetches from the cache) the program
    // specialised for it. Frame buffers are (re)allocated only when the size grows or changes.
    void load(const Scene& scene, const RenderSettings& settings);
    // The scene last loaded, posed again (pose_scene, at another animation time): uploads only
    // what posing changes (draws' transforms, joint matrices, morph weights, lights), keeping the
    // program and every other buffer. Throws clr::Error when the scene's draws are not those of
    // the last load. The next render shows it.
    void set_pose(const Scene& scene);
    double pose_ms() const { return pose_ms_; }  // the last set_pose: packing, checks and upload
    // The draw records on the device now (the last load's, posed by the last set_pose): their
    // flags say which draws the current pose mirrors.
    const std::vector<DrawRecord>& draw_records() const { return draw_records_; }

    // Renders one frame from `view` into the device colour buffers and waits for it.
    FrameTimes render(const View& view);
    // Whether the next frames are read as linear colour (read_color_linear, for EXR): then render
    // shades them linear once, and read_rgba8 encodes its image from that linear colour (the same
    // bytes) instead of shading straight to 8 bits. Off by default.
    void set_linear_readback(bool linear) { linear_readback_ = linear; }

    // Colour at the output size (settings.width x height), resolved when samples > 1; the
    // visibility, coverage counts and triangle setup are those of the sample grid (k width x k
    // height, sample (k x + i, k y + j) belonging to pixel (x, y)).
    std::vector<uint8_t> read_rgba8();             // sRGB RGBA8, image rows (top first)
    void read_rgba8(std::vector<uint8_t>& out);    // the same into `out` (resized to it)
    std::vector<float> read_color_linear();        // linear RGBA float, image rows (top first)
    std::vector<uint64_t> read_visibility();       // keys, window rows (row 0 = bottom)
    std::vector<uint32_t> read_coverage_counts();  // runs count_coverage; window rows
    std::vector<TriSetup> read_tri_setup();
    std::vector<TriAttributes> read_tri_attributes();  // barycentric planes; written for drawn triangles
    std::vector<int32_t> read_tri_bounds();            // min_x, min_y, max_x, max_y per triangle
    std::vector<WindowVertex> read_window_vertices();  // project_vertices' output, per vertex
    // read_rgba8's image, read without waiting: starts copying the last frame's 8-bit colour into
    // `out` (resized to it; untouched until the returned event completes) on a queue of its own,
    // and gives the next frames a second colour buffer, so the copy runs while they render. The
    // frame is handed over: read_rgba8 after it reads the other buffer. Waits for the previous
    // such read first, since the next frame writes the buffer it read.
    cl::Event start_read_rgba8(std::vector<uint8_t>& out);

    Pipeline& pipeline() { return pipeline_; }
    const DeviceInfo& device() const { return pipeline_.device; }
    // What the last load did for each program (program_groups.h), in pipeline order.
    const std::vector<ProgramBuild>& program_builds() const { return program_builds_; }
    double compile_ms() const;                                 // the last load's program builds, summed
    bool program_from_cache() const;                           // the last load compiled nothing
    bool general_program() const { return general_program_; }  // the shading program is the general one
    // The shading options the last load's scene and settings specialise to (whether or not the
    // general program runs instead).
    const std::string& specialised_options() const { return specialised_options_; }
    // Switches from the general shading program to the specialisation when `built` holds it or
    // the disk cache does; returns whether it switched. The image is the same either way.
    bool use_ready_specialisation();
    // Whether the general shading program for these settings is built or cached on this device.
    bool general_program_cached(const RenderSettings& settings);
    double upload_ms() const { return upload_ms_; }
    // Triangles and the segments and points (lines) of the loaded scene; they share the
    // primitive ids, params.triangle_count of them.
    uint64_t triangle_count() const { return pipeline_.params.triangle_count - pipeline_.line_count; }
    uint64_t line_and_point_count() const { return pipeline_.line_count; }
    uint64_t vertex_count() const { return pipeline_.params.vertex_count; }  // transformed vertices
    uint64_t device_bytes() const { return pipeline_.device_bytes(); }       // every buffer held now
    uint64_t texel_bytes() const { return texel_bytes_; }  // the scene's texels (every mip level)
    int output_width() const { return settings_.width; }   // the image read_rgba8 returns
    int output_height() const { return settings_.height; }
    int samples() const { return settings_.samples; }

  private:
    ProgramOptions choose_program(const SceneFeatures& features);
    void upload_scene(const PackedScene& packed, const TextureUpload& textures, const std::string& source);
    void set_scene_params(const PackedScene& packed, const SceneFeatures& features);
    void upload_lights(const View& view);
    void upload_blend_list(const View& view);
    void find_geometry_bounds(const Scene& scene);
    void choose_shaded_rect(const View& view);

    Pipeline pipeline_;
    RenderSettings settings_;
    std::vector<LightRecord> scene_lights_;              // world-space lights of the scene
    std::vector<LightRecord> frame_lights_;              // what the current frame's light upload reads
    std::vector<BlendDraw> blend_draws_;                 // alpha-BLEND draws, sorted per frame
    std::vector<uint32_t> frame_blend_list_;             // what the current frame's blend-list upload reads
    SceneFeatures features_;                             // of the last load, for set_pose
    std::vector<DrawRecord> draw_records_;               // as uploaded, for set_pose
    std::vector<float> joint_matrices_, morph_weights_;  // the pose uploaded last
    double upload_ms_ = 0.0, pose_ms_ = 0.0;
    uint64_t texel_bytes_ = 0;
    std::vector<ProgramBuild> program_builds_;
    std::string specialised_options_;
    std::string vertex_options_;  // the vertex program's skin and morph options (vertex_program_options)
    ProgramPolicy policy_ = ProgramPolicy::Specialised;
    bool general_program_ = false;
    bool linear_readback_ = false;
    bool linear_color_current_ = false;  // `color` holds the last frame's linear colour
    bool linear_rect_current_ = false;   // ... within the shaded rectangle p.shaded only
    bool rgba8_current_ = true;          // `rgba8` holds the last frame's 8-bit image
    void encode_rgba8_from_linear();     // makes it so from `color`
    bool resolved_current_ = false;      // `resolved` holds it filtered (samples > 1)
    // Overlapped readback (start_read_rgba8): its queue, the colour buffer the frames alternate
    // with, and the read of the last frame handed over.
    cl::CommandQueue readback_queue_;
    cl::Buffer spare_rgba8_;
    cl::Event rgba8_read_;
    // What the spare buffer holds of the background (Pipeline::background_known, _outside): it
    // travels with the buffer when the two swap, so the fill of a frame knows its own buffer.
    bool spare_background_known_ = false;
    Pipeline::PixelRect spare_background_outside_;
    // World-space box around every triangle of the scene, when the vertex stage places vertices by
    // draw matrices alone (no skins, no morph targets, triangles only): frames shade only the
    // pixels it projects to.
    bool geometry_bounds_known_ = false;
    // Object-space box of each mesh's positions, found once per load: a pose moves only draws.
    std::vector<std::pair<glm::vec3, glm::vec3>> mesh_boxes_;
    glm::vec3 geometry_lo_{0.0f}, geometry_hi_{0.0f};

  public:
    // What the last frame's vertex transform wrote, per transformed vertex (draws end to end):
    // the render passes (host/output/aov.cpp) rebuild each pixel's surface normal from them.
    std::vector<float> read_clip_positions();   // x, y, z, w
    std::vector<float> read_world_positions();  // x, y, z
    std::vector<float> read_world_normals();    // x, y, z, as transformed (not normalised)
    std::vector<float> read_world_tangents();   // x, y, z, w; empty without normal maps
};

}  // namespace clr
