// renderer.h: the whole pipeline for one device: uploads a scene once, renders frames of it.
#pragma once

#include <cstdint>
#include <glm/glm.hpp>
#include <string>
#include <utility>
#include <vector>

#include "scene/camera.h"
#include "pipeline/pipeline.h"
#include "scene/scene.h"

namespace clr {

enum class LightMode {
    Scene,      // the scene's KHR_lights_punctual lights (a headlight when it has none), vertex
                // colours and emissive
    Headlight,  // exactly CONVENTIONS.md: one headlight, no vertex colours, no emissive
};

enum class ShadingMode { Flat, Gouraud, Phong };  // CONVENTIONS.md "Light and shading"

// --filter: the samplers' own filters, or one filter for every texture. The headlight
// (CONVENTIONS.md) filters trilinearly whatever the samplers say.
enum class FilterChoice { Sampler, Nearest, Bilinear, Trilinear };

// --coverage: binned on CPUs and atomic elsewhere (auto), or one path whatever the device; all
// give the same visibility buffer. atomic: 64-bit atomics, or the 32-bit fallback without them.
enum class CoverageChoice { Auto, Atomic, Atomic32, Binned };

struct RenderSettings {
    int width = 1024, height = 768;
    LightMode light = LightMode::Scene;
    ShadingMode shading = ShadingMode::Phong;
    bool specular = true;  // false: Lambert only
    FilterChoice filter = FilterChoice::Sampler;
    float ambient = 0.1f;                     // La = ambient x base colour (CONVENTIONS.md)
    glm::vec3 attenuation{0.0f, 0.0f, 1.0f};  // kc, kl, kq of point and spot lights
    CoverageChoice coverage = CoverageChoice::Auto;  // --coverage
    bool general_kernels = false;             // one program for every scene, no specialisation
    // Supersampling: 1, 4 or 16 samples per pixel on an ordered grid (k x k sub-pixel positions
    // at the centres of the sub-cells, k = 1, 2, 4), shaded at every sample (the pipeline renders
    // a k width x k height viewport with the same camera) and box-filtered in linear light.
    int samples = 1;
    // --shading-width: pixels per work-item in shading. 0 (auto): a SIMD run per work-item on CPU
    // devices (16 where the device's native float vectors are that wide, else 8), one pixel
    // elsewhere; or 1, 8, 16 whatever the device. Every width gives the same image.
    int shading_width = 0;
};

// k for `samples` = k x k samples per pixel (1, 4, 16; 64 too with allow_64, for the oracle), or
// 0 for any other count.
int samples_per_axis(int samples, bool allow_64 = false);
// What is wrong with rendering `samples` per pixel at width x height ("expected 1, 4 or 16", or
// the sample grid beyond CLR_MAX_VIEWPORT), or "" when nothing is; for one-line errors that
// name the option.
std::string samples_problem(int samples, int width, int height, bool allow_64 = false);

struct StageTime {
    std::string stage;
    double ms = 0.0;
};

struct FrameTimes {
    double frame_ms = 0.0;          // wall clock, first enqueue to finished colour buffer
    std::vector<StageTime> stages;  // from OpenCL profiling events
};

// The coverage path a choice means on a device.
CoveragePath coverage_path_for(CoverageChoice choice, const DeviceInfo& device);
// Pixels per work-item in shading for a --shading-width (0: auto) on a device: 1, 8 or 16.
int shading_lanes_for(int shading_width, const DeviceInfo& device);

// The glTF metallic-roughness -> Blinn-Phong mapping of CONVENTIONS.md.
float specular_from_roughness(float roughness);
float shininess_from_roughness(float roughness);

// Throws clr::Error("<scene>: <problem>") for anything the device must never see: indices out of
// range, attribute arrays of the wrong length, bad material or mesh references, too many
// triangles for 32-bit ids.
void validate_scene(const Scene& scene);

class Renderer {
  public:
    explicit Renderer(const DeviceInfo& device);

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
    double compile_ms() const { return compile_ms_; }
    bool program_from_cache() const { return program_from_cache_; }
    double upload_ms() const { return upload_ms_; }
    double last_readback_ms() const { return readback_ms_; }
    uint64_t triangle_count() const { return pipeline_.params.triangle_count; }
    uint64_t device_bytes() const { return pipeline_.device_bytes(); }  // every buffer held now
    int output_width() const { return settings_.width; }     // the image read_rgba8 returns
    int output_height() const { return settings_.height; }
    int samples() const { return settings_.samples; }

  private:
    void upload_lights(const View& view);
    void upload_blend_list(const View& view);

    Pipeline pipeline_;
    RenderSettings settings_;
    std::vector<LightRecord> scene_lights_;  // world-space lights of the scene
    std::vector<LightRecord> frame_lights_;  // what the current frame's light upload reads
    // Alpha-BLEND draws: their triangle range and world-space centre, sorted per frame.
    struct BlendDraw {
        uint32_t first_triangle, triangle_count;
        glm::vec3 centre;
    };
    std::vector<BlendDraw> blend_draws_;
    std::vector<uint32_t> frame_blend_list_;  // what the current frame's blend-list upload reads
    double compile_ms_ = 0.0, upload_ms_ = 0.0, readback_ms_ = 0.0;
    bool program_from_cache_ = false;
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
