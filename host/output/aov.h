// aov.h: render passes (arbitrary output values) beside the colour image, shared by
// `clraster render --aov` and batch jobs: what each pass holds, how it is read back from the
// pipeline after a frame, and how colour and passes are written.
//
// Passes (pixels where no opaque triangle is visible hold the "empty" value):
//   depth     linear eye depth (distance along the view axis)   empty: +inf
//             and window z (0 near .. 1 far, GL convention)     empty: 1
//   normal    world-space unit normal the Phong shader uses     empty: (0, 0, 0)
//             (interpolated vertex normals, the geometric normal where they are zero, negated on
//             the visible back face of a double-sided material; with --shading flat the
//             provoking vertex's); alpha-BLEND surfaces are not in the passes
//   triangle  index of the visible triangle over all draws      empty: 0xFFFFFFFF
//             (instances counted separately, in draw order)
//   material  glTF material index; 0xFFFFFFFE for the glTF      empty: 0xFFFFFFFF
//             default material (a primitive without one)
//   coverage  number of triangles passing the edge test at the pixel, whatever their depth
//
// Files: with .exr colour output the passes are extra channels of the colour file (R, G, B, A,
// depth.Z, depth.window, N.X, N.Y, N.Z as float; id.triangle, id.material, coverage as 32-bit
// unsigned int). With any other colour format each pass is a 16-bit PNG beside it,
// OUT-STEM.PASS.png, normalised as:
//   depth.png         65535 x linear depth / far plane (the farthest visible depth when the far
//                     plane is infinite); empty 0
//   depth-window.png  65535 x window z; empty 65535
//   normal.png        RGB 65535 x (n + 1) / 2; empty 0
//   triangle.png      (id + 1) & 0xFFFF, so empty is 0 and ids wrap every 65535 triangles
//   material.png      (id + 1) & 0xFFFF (the default material 0xFFFF); empty 0
//   coverage.png      the raw count (clamped to 65535)
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "output/image_output.h"
#include "scene/camera.h"
#include "scene/scene.h"

namespace clr {

class Renderer;  // pipeline/renderer.h: kept out so batch job headers reach no OpenCL header

enum class AovPass { Depth, Normal, Triangle, Material, Coverage };

constexpr uint32_t kAovNoId = 0xFFFFFFFFu;             // triangle and material id where empty
constexpr uint32_t kAovDefaultMaterial = 0xFFFFFFFEu;  // material id of the glTF default material

// "depth", "normal", ...
const char* aov_name(AovPass pass);

// A comma-separated list of pass names, or "all": the passes in the fixed order above, each once.
// Throws clr::Error("'albedo': expected depth, normal, triangle, material, coverage or all").
std::vector<AovPass> parse_aov_list(const std::string& list);

// The linear eye depth of window depth z_window (0..1) for the view's projection: perspective
// z_eye = 2 n f / ((f + n) - (2 z - 1)(f - n)) (n / (1 - z) with an infinite far plane),
// orthographic n + z (f - n). +inf for z_window >= 1 with a perspective projection.
double linear_depth_from_window(double z_window, const View& view);

// What the passes need to know about the scene that the device does not keep: each uploaded
// draw's triangle range and material, in the order Renderer::load lays them out. (Handedness
// follows the pose: the passes read it from Renderer::draw_records.)
class SceneAovTables {
  public:
    explicit SceneAovTables(const Scene& scene);

    struct DrawInfo {
        uint32_t first_triangle = 0, triangle_count = 0;
        uint32_t material = kAovDefaultMaterial;  // glTF material index
    };
    const std::vector<DrawInfo>& draws() const { return draws_; }
    uint32_t material_of_triangle(uint32_t triangle) const;

  private:
    std::vector<DrawInfo> draws_;
};

// The passes of the frame just rendered, in image rows (top row first).
struct AovImages {
    int width = 0, height = 0;
    std::vector<float> linear_depth, window_depth;  // depth
    std::vector<float> normal;                      // normal: x, y, z per pixel
    std::vector<uint32_t> triangle, material;       // triangle, material
    std::vector<uint32_t> coverage;                 // coverage
};

// Reads back what `passes` need from the device after Renderer::render(view).
AovImages read_aovs(Renderer& renderer, const View& view, const SceneAovTables& tables,
                    const std::vector<AovPass>& passes);

// Every file a frame writes for colour output `output`: the colour file first, then one PNG per
// pass unless the colour file is EXR (which holds the passes as channels).
std::vector<std::string> frame_output_files(const std::string& output, const std::vector<AovPass>& passes);

// Everything a frame writes, read back from the device and owned, so it can be encoded on
// another thread while the device renders the next frame.
struct FrameImages {
    std::string output;  // the colour file; passes go beside it (frame_output_files)
    int width = 0, height = 0;
    std::vector<uint8_t> rgba8;  // colour for 8-bit formats
    std::vector<float> linear;   // colour for EXR
    std::vector<AovPass> passes;
    AovImages aov;
    double far_plane = 0.0;  // the view's far plane (0: infinite), for depth.png
    size_t bytes() const;    // host memory held
};

// Reads back the colour and the passes of the frame just rendered. 8-bit colour goes into
// `rgba8_buffer` (resized to it: a written frame's, FrameWriter::take_rgba8_buffer), else a new one.
FrameImages read_frame_images(Renderer& renderer, const View& view, const SceneAovTables& tables,
                              const std::vector<AovPass>& passes, const std::string& output,
                              std::vector<uint8_t> rgba8_buffer = {});

// Encodes and writes every file of the frame, each to a temporary name renamed into place.
// Touches no device and no shared state: safe on any thread. Throws clr::Error naming the file.
void write_frame_images(const FrameImages& images, const ImageWriteOptions& options);

struct OutputTimes {
    double readback_ms = 0.0;  // colour and passes from the device
    double write_ms = 0.0;     // encoding and writing the files
};

// read_frame_images then write_frame_images, timed.
OutputTimes write_frame_outputs(Renderer& renderer, const View& view, const SceneAovTables& tables,
                                const std::vector<AovPass>& passes, const std::string& output,
                                const ImageWriteOptions& options = {});

}  // namespace clr
