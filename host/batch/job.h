// job.h: what a batch job (`clraster batch JOB.json`) describes once its file is read and
// checked (job_file.h): the renders, their cameras and settings, and the frames they expand to.
#pragma once

#include <glm/glm.hpp>
#include <string>
#include <vector>

#include "common/error.h"
#include "output/aov.h"
#include "scene/camera.h"
#include "scene/scene.h"
#include "settings/render_settings.h"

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

// "animation": the frames of one glTF animation, `fps` apart from `start`: `frames` of them.
// The job file gives "index" or "name", "fps", and "start"/"end" seconds or "frames" (default:
// from the animation's first key to its last, the last included when it falls on a frame).
struct AnimationSpec {
    bool enabled = false;
    int index = 0;  // resolved from "name" when the file gives a name
    std::string name;
    double fps = 0.0, start = 0.0;
    int frames = 1;

    double time_of(int frame) const { return start + double(frame) / fps; }
};

// {time}: a frame's animation time in seconds with 3 decimals ("1.250").
std::string format_time(double seconds);

struct RenderSpec {
    int index = 0;            // position in "renders"
    std::string scene_path;   // resolved against the job file's directory; empty when synthetic
    std::string synthetic;    // the synthetic spec, or empty
    std::string scene_label;  // {scene}: the file's stem or the spec with ':' as '-'
    CameraSpec camera;
    AnimationSpec animation;
    RenderSettings settings;
    std::vector<AovPass> aovs;
    std::string output_pattern;
    ImageWriteOptions image_options;  // "png_compression", "exr_compression"

    std::string scene_name() const { return synthetic.empty() ? scene_path : synthetic; }
};

struct FrameTask {
    int render = 0;                  // index into Job::renders
    int frame = 0;                   // the render's frame (orbit: the camera's frame modulo its frames)
    std::string output;              // the colour file
    std::vector<std::string> files;  // the colour file and the pass files (what --resume looks for)
    bool animated = false;           // posed at `time` of the render's animation, else at rest
    double time = 0.0;
};

// The frames a render expands to: the animation's when it has one, else the camera's.
int render_frame_count(const RenderSpec& spec);

struct Job {
    std::string path;  // the job file as given, for messages and the report
    std::vector<RenderSpec> renders;
    std::vector<FrameTask> frames;  // job order: renders in order, each render's frames in order
};

// Every problem found in a job file, each one line "JOB.json:LINE:COL: renders[3].camera: ...".
// what() is all of them, joined by line breaks.
struct JobError : Error {
    explicit JobError(std::vector<std::string> problems);
    std::vector<std::string> problems;
};

}  // namespace clr::batch
