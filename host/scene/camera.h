// camera.h: view and projection for a frame (CONVENTIONS.md, "Camera").
#pragma once

#include <glm/glm.hpp>

#include "scene/scene.h"

namespace clr {

struct View {
    glm::mat4 view{1.0f};
    glm::mat4 proj{1.0f};
    glm::vec3 eye{0.0f};
    glm::vec3 forward{0.0f, 0.0f, -1.0f};  // unit, world space
    bool orthographic = false;
    float znear = 0.0f, zfar = 0.0f;  // zfar 0: infinite
};

constexpr int kAutoCamera = -1;

// The auto-fit camera (camera_index == kAutoCamera; a synthetic scene's fixed camera instead when
// it has one) or the scene's glTF camera camera_index. Throws clr::Error for an unknown index.
View make_view(const Scene& scene, int camera_index, int width, int height);

// An explicit look-at camera: near = |eye - target| / 100, far = |eye - target| * 10 unless given.
View make_look_at_view(glm::vec3 eye, glm::vec3 target, glm::vec3 up, float yfov_radians, int width,
                       int height, float znear = 0.0f, float zfar = 0.0f);

}  // namespace clr
