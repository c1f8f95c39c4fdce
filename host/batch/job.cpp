// job.cpp: cameras of batch renders and the job error.
#include "batch/job.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace clr::batch {

namespace {

constexpr double kPi = 3.14159265358979323846;

}  // namespace

std::string format_time(double seconds) {
    char text[64];
    std::snprintf(text, sizeof text, "%.3f", seconds);
    return text;
}

int render_frame_count(const RenderSpec& spec) {
    return spec.animation.enabled ? spec.animation.frames : spec.camera.frame_count();
}

std::string CameraSpec::label() const {
    switch (kind) {
        case Kind::Auto:
            return "auto";
        case Kind::Gltf:
            return "cam" + std::to_string(gltf_index);
        case Kind::LookAt:
            return "lookat";
        case Kind::Orbit:
            return "orbit";
    }
    return "?";
}

View make_frame_view(const Scene& scene, const CameraSpec& camera, int frame, int width, int height) {
    switch (camera.kind) {
        case CameraSpec::Kind::Auto:
            return make_view(scene, kAutoCamera, width, height);
        case CameraSpec::Kind::Gltf:
            return make_view(scene, camera.gltf_index, width, height);
        case CameraSpec::Kind::LookAt:
            return make_look_at_view(camera.eye, camera.target, camera.up,
                                     float(camera.fov_degrees * kPi / 180.0), width, height, camera.znear,
                                     camera.zfar);
        case CameraSpec::Kind::Orbit:
            break;
    }
    // The turntable starts at the auto camera and turns about the vertical through its target,
    // keeping its field of view and its near and far planes (scaled with the distance).
    const View start = make_view(scene, kAutoCamera, width, height);
    glm::vec3 centre(0.0f);
    glm::vec3 lo, hi;
    if (scene.has_fixed_camera)
        centre = scene.fixed_target;
    else if (scene.bounds(lo, hi))
        centre = (lo + hi) * 0.5f;
    const glm::dvec3 offset = glm::dvec3(start.eye) - glm::dvec3(centre);
    double distance = glm::length(offset);
    if (!(distance > 0.0)) throw Error("orbit camera: the auto camera stands at its own target");
    const double elevation = camera.orbit_elevation_given
                                 ? camera.orbit_elevation_degrees * kPi / 180.0
                                 : std::asin(std::clamp(offset.y / distance, -1.0, 1.0));
    const double azimuth =
        std::atan2(offset.x, offset.z) + 2.0 * kPi * (frame % camera.orbit_frames) / camera.orbit_frames;
    distance *= camera.orbit_distance_scale;
    const glm::dvec3 eye = glm::dvec3(centre) +
                           distance * glm::dvec3(std::cos(elevation) * std::sin(azimuth), std::sin(elevation),
                                                 std::cos(elevation) * std::cos(azimuth));
    const float yfov = float(2.0 * std::atan(1.0 / double(start.proj[1][1])));
    return make_look_at_view(glm::vec3(eye), centre, glm::vec3(0.0f, 1.0f, 0.0f), yfov, width, height,
                             start.znear * camera.orbit_distance_scale,
                             start.zfar * camera.orbit_distance_scale);
}

JobError::JobError(std::vector<std::string> problem_list)
    : Error([&] {
          std::string all;
          for (size_t i = 0; i < problem_list.size(); ++i) all += (i ? "\n" : "") + problem_list[i];
          return all;
      }()),
      problems(std::move(problem_list)) {}

}  // namespace clr::batch
