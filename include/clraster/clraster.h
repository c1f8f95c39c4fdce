// clraster.h: the public C++ API of clraster, the OpenCL rasterizer for glTF 2.0 scenes.
//
//   #include <clraster/clraster.h>
//   clraster::Scene scene = clraster::Scene::load("Duck.gltf");
//   clraster::Renderer renderer;                  // the first OpenCL device
//   clraster::RenderOptions options;
//   options.settings.set("width", "640");         // any render option of `clraster render`
//   clraster::Image image = renderer.render(scene, options);   // image.rgba8: sRGB, rows top first
//
// The same pipeline, settings and messages as the `clraster` command: an image rendered here is
// the image `clraster render` writes, bit for bit. Every failure throws clraster::Error with the
// command's one-line message. This header (and clraster/stages.h) pulls in no OpenCL, GLM or
// tinygltf header; everything behind it is private to libclraster.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#if defined(_WIN32)
#define CLRASTER_API __declspec(dllexport)
#else
#define CLRASTER_API __attribute__((visibility("default")))
#endif

namespace clraster {

// Every failure: one line naming the file, option or device at fault, as `clraster` prints it
// after "clraster: ".
class CLRASTER_API Error : public std::runtime_error {
  public:
    explicit Error(const std::string& message);
    ~Error() override;
};

// "0.1.0"
CLRASTER_API std::string version();

// One OpenCL device, as `clraster devices` lists it.
struct Device {
    int index = 0;         // position in devices(); Renderer("N") selects it
    std::string name;      // device name
    std::string platform;  // platform name
    std::string version;   // CL_DEVICE_VERSION
    std::string driver;    // CL_DRIVER_VERSION
    std::string type;      // "cpu", "gpu", "accelerator" or "other"
    bool int64_atomics = false;
    uint64_t global_memory_bytes = 0, max_allocation_bytes = 0;
    uint32_t compute_units = 0;
    std::string label;  // "pthread-... (Portable Computing Language)"
};

// Every device of every platform, in platform order; empty without an OpenCL platform.
CLRASTER_API std::vector<Device> devices();

// A time in a scene's animations (glTF animation samplers), as the loader read it.
struct AnimationInfo {
    std::string name;
    float start = 0.0f, end = 0.0f;  // first and last key time over its samplers, seconds
};

// A scene to render: immutable once made, cheap to copy (copies share the data), safe to render
// from several renderers at once.
class CLRASTER_API Scene {
  public:
    // A .gltf or .glb file. Recoverable problems become warnings(); anything that cannot be
    // rendered throws Error("<path>: <problem>").
    static Scene load(const std::string& path);
    // The same from bytes in memory: `name` stands for the file in messages and decides .gltf or
    // .glb (by extension and magic); relative URIs (buffers, images) resolve in base_dir.
    static Scene load_from_memory(const void* data, size_t size, const std::string& name,
                                  const std::string& base_dir = ".");
    // A benchmark scene: "sphere:N", "sphere:N:tex", "quads:L", "quads:L:tex". quads fill the
    // viewport, so they are built at the size of each render.
    static Scene synthetic(const std::string& spec);

    const std::string& source() const;  // the path, name or spec
    // Submitted triangles over all draws (instances count); a synthetic quads scene counts at
    // the default 1024 x 768 viewport.
    uint64_t triangle_count() const;
    int camera_count() const;  // glTF cameras (Camera::gltf indices)
    std::vector<AnimationInfo> animations() const;
    const std::vector<std::string>& warnings() const;

    struct Impl;
    explicit Scene(std::shared_ptr<Impl> impl);
    const Impl& impl() const { return *impl_; }

  private:
    std::shared_ptr<Impl> impl_;
};

// Where the camera is: the auto-fit camera (a synthetic scene's fixed one), a glTF camera of the
// scene, or an explicit look-at camera.
class CLRASTER_API Camera {
  public:
    Camera();  // automatic()
    static Camera automatic();
    static Camera gltf(int index);  // the scene's camera `index` (Error when it has none such)
    // Looking from eye at target; yfov in degrees; near = |eye - target| / 100 and
    // far = |eye - target| x 10 where 0.
    static Camera look_at(const std::array<float, 3>& eye, const std::array<float, 3>& target,
                          const std::array<float, 3>& up = {0.0f, 1.0f, 0.0f}, float yfov_degrees = 45.0f,
                          float znear = 0.0f, float zfar = 0.0f);

    enum class Kind { Automatic, Gltf, LookAt };
    Kind kind() const { return kind_; }
    int index() const { return index_; }
    const std::array<float, 3>& eye() const { return eye_; }
    const std::array<float, 3>& target() const { return target_; }
    const std::array<float, 3>& up() const { return up_; }
    float yfov_degrees() const { return yfov_degrees_; }
    float znear() const { return znear_; }
    float zfar() const { return zfar_; }

  private:
    Kind kind_ = Kind::Automatic;
    int index_ = -1;
    std::array<float, 3> eye_{}, target_{}, up_{{0.0f, 1.0f, 0.0f}};
    float yfov_degrees_ = 45.0f, znear_ = 0.0f, zfar_ = 0.0f;
};

// One render option: the table behind `clraster render --help` and batch jobs, so the names,
// forms and help here are those.
struct OptionInfo {
    std::string name;        // "shading": --shading on the command line
    std::string value_form;  // "phong|gouraud|flat"
    std::string help;
    std::string default_value;  // in the value form
};

// The render options, by name and value in the command line's text form ("width" "640",
// "shading" "flat", "attenuation" "1,0,0.5"): one definition shared with the CLI and batch jobs.
class CLRASTER_API Settings {
  public:
    Settings();
    Settings(const Settings& other);
    Settings& operator=(const Settings& other);
    ~Settings();

    // Throws Error("--NAME 'VALUE': problem") for a bad value, Error("--NAME: unknown render
    // option ...") for an unknown name. Combinations (the sample grid's size) are checked when
    // rendering.
    Settings& set(const std::string& name, const std::string& value);
    std::string get(const std::string& name) const;  // the value, given or default
    bool is_set(const std::string& name) const;      // given with set()
    int width() const;
    int height() const;
    static std::vector<OptionInfo> options();  // every option, in --help order

    struct Impl;
    const Impl& impl() const { return *impl_; }

  private:
    std::unique_ptr<Impl> impl_;
};

// Render passes beside the colour (`clraster render --aov`; docs in the README).
enum class Pass { Depth, Normal, Triangle, Material, Coverage };
CLRASTER_API const char* pass_name(Pass pass);                         // "depth", ...
CLRASTER_API std::vector<Pass> parse_passes(const std::string& list);  // "depth,normal" or "all"
constexpr uint32_t kNoId = 0xFFFFFFFFu;                                // triangle and material where empty
constexpr uint32_t kDefaultMaterial = 0xFFFFFFFEu;                     // material of a primitive without one

enum class ColorFormat {
    Srgb8,        // 8-bit sRGB RGBA, what .png output holds
    LinearFloat,  // linear RGBA float, what .exr output holds
    None,         // no colour readback (passes only)
};

struct RenderOptions {
    Camera camera;
    Settings settings;
    ColorFormat color = ColorFormat::Srgb8;
    std::vector<Pass> passes;  // need samples 1
    // Seconds into the scene's animation (clamped to its key range), as `clraster render --time`.
    // Empty: the rest pose the loader built. Scenes without animations look the same at every
    // time; a scene with several animations throws Error for a time.
    std::optional<double> time;
};

// Per-frame figures from OpenCL profiling, as `clraster render --stats` prints them.
struct FrameStats {
    double frame_ms = 0.0;
    double compile_ms = 0.0;  // program build or cache load of this render's scene load (0: reused)
    double upload_ms = 0.0;   // scene upload of this render (0: the scene was already on the device)
    bool program_from_cache = false;
    bool general_program = false;
    uint64_t triangles = 0;
    uint64_t device_bytes = 0;
};

// A rendered frame: colour and passes in image rows (top row first), width x height pixels.
struct Image {
    int width = 0, height = 0;
    std::vector<uint8_t> rgba8;                // ColorFormat::Srgb8: 4 bytes per pixel
    std::vector<float> linear;                 // ColorFormat::LinearFloat: 4 floats per pixel
    std::vector<float> depth, window_depth;    // Pass::Depth: eye depth (+inf empty), window z
    std::vector<float> normal;                 // Pass::Normal: x, y, z per pixel
    std::vector<uint32_t> triangle, material;  // Pass::Triangle, Pass::Material (kNoId empty)
    std::vector<uint32_t> coverage;            // Pass::Coverage
    FrameStats stats;
};

// Caller memory for a frame: each non-null pointer receives its plane in image rows, and must
// hold width x height x the plane's channels elements (rgba8 and linear 4, normal 3, others 1).
// Colour is read into rgba8 or linear (at most one); passes are rendered for the non-null ones.
struct OutputBuffers {
    uint8_t* rgba8 = nullptr;
    float* linear = nullptr;
    float* depth = nullptr;
    float* window_depth = nullptr;  // needs depth too (one pass)
    float* normal = nullptr;
    uint32_t* triangle = nullptr;
    uint32_t* material = nullptr;
    uint32_t* coverage = nullptr;
};

// The per-triangle record of triangle setup (the pipeline's TriSetup, same layout): edges
// E_i = edge_c[i] + 256 (edge_a[i] px + edge_b[i] py) in 1/256 pixel, counter-clockwise, a pixel
// covered where every E_i >= 0; pixel box; depth plane at the centre of (min_x, min_y).
struct TriangleSetup {
    int64_t edge_c[4];
    int32_t edge_a[4];
    int32_t edge_b[4];
    int32_t min_x, min_y, max_x, max_y;
    float z_ref, z_dx, z_dy;
    uint32_t vertex[3];
    uint32_t draw;
    uint32_t flags;  // kTriangle* bits
};
constexpr uint32_t kTriangleCulled = 1u;     // back-facing, degenerate, non-finite, outside
constexpr uint32_t kTriangleBackFace = 2u;   // visible back face of a double-sided material
constexpr uint32_t kTriangleClipped = 4u;    // clipped against the near plane or the guard band
constexpr uint32_t kTriangleNonFinite = 8u;  // culled for a NaN or infinite vertex
constexpr uint32_t kTriangleAlphaTest = 16u;
constexpr uint32_t kTriangleBlend = 32u;

// Visibility key: (window depth float bits << 32) | triangle index; kEmptyKey where nothing is.
constexpr uint64_t kEmptyKey = 0x3F800000FFFFFFFFull;
inline uint32_t key_triangle(uint64_t key) {
    return uint32_t(key & 0xFFFFFFFFu);
}

// Renders frames on one device. The scene and program of the last render stay on the device, so
// rendering the same scene with the same settings again uploads and compiles nothing. One render
// at a time per renderer (calls from several threads wait for each other).
class CLRASTER_API Renderer {
  public:
    // By index ("1") or a case-insensitive part of "platform device" ("pthread", "basic"); empty:
    // the first device. Error naming the choice when nothing matches.
    explicit Renderer(const std::string& device = "");
    explicit Renderer(const Device& device);
    Renderer(Renderer&&) noexcept;
    Renderer& operator=(Renderer&&) noexcept;
    ~Renderer();

    const Device& device() const;

    Image render(const Scene& scene, const RenderOptions& options = {});
    // The same into caller memory (see OutputBuffers); returns the frame's figures.
    FrameStats render(const Scene& scene, const RenderOptions& options, const OutputBuffers& out);

    // The last frame's stage buffers, as the pipeline left them (per sample with samples > 1):
    // clip positions (x, y, z, w per transformed vertex, draws end to end), triangle setup
    // records, and visibility keys in window rows (row 0 at the bottom).
    std::vector<float> clip_positions();
    std::vector<TriangleSetup> triangle_setup();
    std::vector<uint64_t> visibility();
    int frame_width() const;  // the visibility grid: width x samples per axis
    int frame_height() const;

    struct Impl;

  private:
    std::unique_ptr<Impl> impl_;
};

}  // namespace clraster
