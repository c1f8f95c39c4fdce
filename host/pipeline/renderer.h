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
#include "scene/camera.h"
#include "scene/scene.h"
#include "settings/render_settings.h"

namespace clr {

struct TextureUpload;

// The coverage path a choice means on a device.
CoveragePath coverage_path_for(CoverageChoice choice, const DeviceInfo& device);
// Pixels per work-item in shading for a --shading-width (0: auto) on a device: 1, 8 or 16.
int shading_lanes_for(int shading_width, const DeviceInfo& device);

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

    // Renders one frame from `view` into the device colour buffers and waits for it.
    FrameTimes render(const View& view);

    // Colour at the output size (settings.width x height), resolved when samples > 1; the
    // visibility, coverage counts and triangle setup are those of the sample grid (k width x k
    // height, sample (k x + i, k y + j) belonging to pixel (x, y)).
    std::vector<uint8_t> read_rgba8();             // sRGB RGBA8, image rows (top first)
    std::vector<float> read_color_linear();        // linear RGBA float, image rows (top first)
    std::vector<uint64_t> read_visibility();       // keys, window rows (row 0 = bottom)
    std::vector<uint32_t> read_coverage_counts();  // runs count_coverage; window rows
    std::vector<TriSetup> read_tri_setup();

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
    uint64_t triangle_count() const { return pipeline_.params.triangle_count; }
    uint64_t device_bytes() const { return pipeline_.device_bytes(); }  // every buffer held now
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

    Pipeline pipeline_;
    RenderSettings settings_;
    std::vector<LightRecord> scene_lights_;   // world-space lights of the scene
    std::vector<LightRecord> frame_lights_;   // what the current frame's light upload reads
    std::vector<BlendDraw> blend_draws_;      // alpha-BLEND draws, sorted per frame
    std::vector<uint32_t> frame_blend_list_;  // what the current frame's blend-list upload reads
    double upload_ms_ = 0.0;
    uint64_t texel_bytes_ = 0;
    std::vector<ProgramBuild> program_builds_;
    std::string specialised_options_;
    ProgramPolicy policy_ = ProgramPolicy::Specialised;
    bool general_program_ = false;
    bool linear_color_current_ = false;  // `color` holds the last frame's linear colour
    bool resolved_current_ = false;      // `resolved` holds it filtered (samples > 1)

  public:
    // What the last frame's vertex transform wrote, per transformed vertex (draws end to end):
    // the render passes (host/output/aov.cpp) rebuild each pixel's surface normal from them.
    std::vector<float> read_clip_positions();   // x, y, z, w
    std::vector<float> read_world_positions();  // x, y, z
    std::vector<float> read_world_normals();    // x, y, z, as transformed (not normalised)
};

}  // namespace clr
