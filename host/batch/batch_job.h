// batch_job.h: batch jobs (`clraster batch JOB.json`): the job file format and its validation,
// the frames a job expands to, sharding, and running the frames on one renderer.
//
// A job file is a JSON object:
//   {
//     "description": "optional text",
//     "defaults": { SETTINGS },
//     "renders": [ { "scene": "Duck/Duck.gltf" | "synthetic": "sphere:64",
//                    "camera": CAMERA, SETTINGS }, ... ]
//   }
// SETTINGS (each optional; a render's own override "defaults"):
//   "width", "height"  integers 1..16384 (default 1024 x 768)
//   "shading"          "phong" | "gouraud" | "flat"
//   "light"            "scene" | "headlight"
//   "filter"           "sampler" | "nearest" | "bilinear" | "trilinear"
//   "specular"         true | false ("on" | "off" also accepted)
//   "ambient"          number >= 0
//   "aov"              "depth,normal" or ["depth", "normal"] (see aov.h), or "all"
//   "samples"          1, 4 or 16 samples per pixel (renderer.h; no "aov" with more than 1)
//   "output"           file name pattern, relative to the job file's directory unless absolute:
//                      {scene} {camera} {frame} {frame:0N} (zero-padded to N digits) {render};
//                      {{ and }} are literal braces
// CAMERA: "auto" (default) | N (the scene's glTF camera N) |
//   {"eye": [x, y, z], "target": [x, y, z], "up": [x, y, z] (default +Y), "fov_degrees": F
//    (default 45), "near": N, "far": F (default |eye - target| / 100 and x 10)} |
//   {"orbit": {"frames": N, "elevation_degrees": E (default: the auto camera's),
//              "distance_scale": S (default 1)}}
//   An orbit is a turntable about the vertical axis through the auto camera's target, starting
//   where the auto camera stands, N frames evenly spaced over 360 degrees.
// Unknown keys are errors (a typo must not be ignored), and so is anything that would make two
// frames write the same file.
#pragma once

#include <cstddef>
#include <glm/glm.hpp>
#include <string>
#include <utility>
#include <vector>

#include "output/aov.h"
#include "scene/camera.h"
#include "common/error.h"
#include "common/json.h"
#include "pipeline/renderer.h"
#include "scene/scene.h"

namespace clr::batch {

struct CameraSpec {
    enum class Kind { Auto, Gltf, LookAt, Orbit };
    Kind kind = Kind::Auto;
    int gltf_index = 0;
    glm::vec3 eye{0.0f}, target{0.0f}, up{0.0f, 1.0f, 0.0f};
    float fov_degrees = 45.0f;
    float znear = 0.0f, zfar = 0.0f;  // 0: make_look_at_view's defaults
    int orbit_frames = 1;
    bool orbit_elevation_given = false;
    float orbit_elevation_degrees = 0.0f;
    float orbit_distance_scale = 1.0f;

    int frame_count() const { return kind == Kind::Orbit ? orbit_frames : 1; }
    std::string label() const;  // {camera}: "auto", "cam0", "lookat", "orbit"
};

// The view of frame `frame` of `camera` for a scene. Throws clr::Error (an unknown glTF camera,
// for one) naming the camera.
View make_frame_view(const Scene& scene, const CameraSpec& camera, int frame, int width, int height);

struct RenderSpec {
    int index = 0;            // position in "renders"
    std::string scene_path;   // resolved against the job file's directory; empty when synthetic
    std::string synthetic;    // the synthetic spec, or empty
    std::string scene_label;  // {scene}: the file's stem or the spec with ':' as '-'
    CameraSpec camera;
    RenderSettings settings;
    std::vector<AovPass> aovs;
    std::string output_pattern;

    std::string scene_name() const { return synthetic.empty() ? scene_path : synthetic; }
};

struct FrameTask {
    int render = 0;                  // index into Job::renders
    int frame = 0;                   // the camera's frame
    std::string output;              // the colour file
    std::vector<std::string> files;  // the colour file and the pass files (what --resume looks for)
};

struct Job {
    std::string path;  // the job file as given, for messages and the report
    std::vector<RenderSpec> renders;
    std::vector<FrameTask> frames;  // job order: renders in order, each render's frames in order
};

// Every problem found in a job file, each one line "JOB.json: renders[3].camera: ...". what() is
// all of them, joined by line breaks.
struct JobError : Error {
    explicit JobError(std::vector<std::string> problems);
    std::vector<std::string> problems;
};

// Reads, parses and validates a job file: types, ranges, unknown keys, missing scene files,
// output patterns, extensions and directories, colliding outputs. Creates nothing.
Job load_job(const std::string& path);
// The same for job text already read; base_dir resolves relative scene and output paths.
Job parse_job(const std::string& text, const std::string& path, const std::string& base_dir);

// Expands an output pattern. Throws clr::Error for an unknown placeholder or a stray brace.
std::string expand_output_pattern(const std::string& pattern, const std::string& scene,
                                  const std::string& camera, int frame, int render);

// --shard I/N: the I-th (1-based) of N contiguous shares of the job's frames, in job order; share
// sizes differ by at most one.
struct Shard {
    int index = 1, count = 1;
};
Shard parse_shard(const std::string& text);                        // throws clr::Error naming the text
std::pair<size_t, size_t> shard_range(size_t total, Shard shard);  // [first, last)

enum class FrameStatus { Ok, Skipped, Failed };

struct FrameResult {
    size_t job_frame = 0;  // index into Job::frames
    FrameStatus status = FrameStatus::Ok;
    std::string error;  // why it failed
    FrameTimes times;   // device stages and the frame's wall time
    double readback_ms = 0.0, write_ms = 0.0;
    double total_ms = 0.0;  // view, render, readback and writing
};

// One scene load and upload, shared by the frames rendered after it.
struct SceneLoad {
    std::string scene;  // path or synthetic spec
    int width = 0, height = 0;
    size_t frames = 0;  // frames rendered (or attempted) with it
    double load_ms = 0.0, upload_ms = 0.0, compile_ms = 0.0;
    bool program_from_cache = false;
    std::string error;  // why the scene could not be loaded or uploaded
};

enum class ShardOrder;  // slurm_shard.h

struct RunOptions {
    Shard shard;
    ShardOrder order{};   // contiguous unless set
    bool resume = false;  // skip frames whose files all exist
    std::string device;   // as --device
};

// What the runner reports while it works (the CLI draws its progress from this).
class Observer {
  public:
    virtual ~Observer() = default;
    virtual void started(size_t frames_in_shard, size_t frames_to_render) = 0;
    virtual void message(const std::string& line) = 0;  // scene warnings
    virtual void frame_done(const FrameResult& result) = 0;
};

struct RunSummary {
    std::string device;
    Shard shard;
    ShardOrder order{};
    size_t first_frame = 0, last_frame = 0;  // the shard's first and last + 1 frames in Job::frames
    std::vector<FrameResult> results;        // the shard's frames, in job order
    std::vector<SceneLoad> scene_loads;      // in the order they happened
    size_t rendered = 0, skipped = 0, failed = 0;
    double total_ms = 0.0;
};

// Renders the shard's frames: grouped by scene and settings so each scene is loaded and uploaded
// once per group and every frame of a group reuses the device buffers; kernels are built once
// per specialisation. A frame that fails is recorded and the rest go on. Throws clr::Error only
// for what stops everything (no such device).
RunSummary run_job(const Job& job, const RunOptions& options, Observer& observer);

// The machine-readable report of a run (clraster batch --report).
json::Value make_report(const Job& job, const RunSummary& summary);

}  // namespace clr::batch
