// camera.cpp: view and projection matrices (CONVENTIONS.md, "Camera").
#include "scene/camera.h"

#include <cmath>
#include <glm/gtc/matrix_transform.hpp>
#include <string>

#include "common/error.h"

namespace clr {

namespace {

constexpr float kAutoFovy = 0.785398163f;  // 45 degrees

void check_viewport(int width, int height) {
    if (width <= 0 || height <= 0) {
        throw Error("viewport " + std::to_string(width) + " x " + std::to_string(height) +
                    ": width and height must be positive");
    }
}

bool finite(float value) {
    return std::isfinite(value);
}

// view = glm::lookAt, proj = glm::perspective; the shared tail of every look-at camera.
View look_at(glm::vec3 eye, glm::vec3 target, glm::vec3 up, float yfov, float aspect, float znear,
             float zfar) {
    View view;
    view.view = glm::lookAt(eye, target, up);
    view.proj = glm::perspective(yfov, aspect, znear, zfar);
    view.eye = eye;
    view.forward = glm::normalize(target - eye);
    view.orthographic = false;
    view.znear = znear;
    view.zfar = zfar;
    return view;
}

View auto_fit_view(const Scene& scene, int width, int height) {
    glm::vec3 lo(0.0f), hi(0.0f);
    if (!scene.bounds(lo, hi)) lo = hi = glm::vec3(0.0f);
    const glm::vec3 center = (lo + hi) / 2.0f;
    float radius = glm::length(hi - lo) / 2.0f;
    if (radius == 0.0f) radius = 1.0f;
    const float distance = radius / std::sin(kAutoFovy / 2.0f);
    const glm::vec3 direction = glm::normalize(glm::vec3(0.3f, 0.4f, 1.0f));
    const glm::vec3 eye = center + distance * direction;
    return look_at(eye, center, glm::vec3(0.0f, 1.0f, 0.0f), kAutoFovy,
                   static_cast<float>(width) / static_cast<float>(height), distance / 100.0f,
                   distance * 10.0f);
}

View gltf_camera_view(const Camera& camera, int index, int width, int height) {
    const std::string what = "camera " + std::to_string(index) +
                             (camera.name.empty() ? std::string() : " ('" + camera.name + "')");
    const float determinant = glm::determinant(camera.world);
    if (!(determinant != 0.0f && finite(determinant))) {
        throw Error(what + ": its node's world matrix is not invertible");
    }
    View view;
    view.view = glm::inverse(camera.world);
    view.eye = glm::vec3(camera.world[3]);
    view.forward = glm::normalize(glm::mat3(camera.world) * glm::vec3(0.0f, 0.0f, -1.0f));
    view.znear = camera.znear;
    view.zfar = camera.zfar;
    if (camera.type == Camera::Type::Orthographic) {
        if (!(camera.xmag != 0.0f && camera.ymag != 0.0f && finite(camera.xmag) && finite(camera.ymag))) {
            throw Error(what + ": xmag and ymag must be non-zero");
        }
        if (!(camera.znear >= 0.0f && camera.zfar > camera.znear && finite(camera.zfar))) {
            throw Error(what + ": orthographic zfar must be greater than znear >= 0");
        }
        view.orthographic = true;
        view.proj =
            glm::ortho(-camera.xmag, camera.xmag, -camera.ymag, camera.ymag, camera.znear, camera.zfar);
        return view;
    }
    if (!(camera.yfov > 0.0f && camera.yfov < 3.14159265f)) {
        throw Error(what + ": yfov must be between 0 and pi radians");
    }
    if (!(camera.znear > 0.0f && finite(camera.znear))) throw Error(what + ": znear must be positive");
    if (!(camera.zfar == 0.0f || (camera.zfar > camera.znear && finite(camera.zfar)))) {
        throw Error(what + ": zfar must be 0 (infinite) or greater than znear");
    }
    const float aspect = camera.aspect > 0.0f && finite(camera.aspect)
                             ? camera.aspect
                             : static_cast<float>(width) / static_cast<float>(height);
    view.orthographic = false;
    view.proj = camera.zfar == 0.0f ? glm::infinitePerspective(camera.yfov, aspect, camera.znear)
                                    : glm::perspective(camera.yfov, aspect, camera.znear, camera.zfar);
    return view;
}

}  // namespace

View make_view(const Scene& scene, int camera_index, int width, int height) {
    check_viewport(width, height);
    if (camera_index == kAutoCamera) {
        if (scene.has_fixed_camera) {
            return look_at(scene.fixed_eye, scene.fixed_target, scene.fixed_up, scene.fixed_yfov,
                           static_cast<float>(width) / static_cast<float>(height), scene.fixed_near,
                           scene.fixed_far);
        }
        return auto_fit_view(scene, width, height);
    }
    if (camera_index < 0 || static_cast<size_t>(camera_index) >= scene.cameras.size()) {
        throw Error("camera " + std::to_string(camera_index) + ": the scene has " +
                    std::to_string(scene.cameras.size()) +
                    (scene.cameras.size() == 1 ? " camera" : " cameras"));
    }
    return gltf_camera_view(scene.cameras[static_cast<size_t>(camera_index)], camera_index, width, height);
}

View make_look_at_view(glm::vec3 eye, glm::vec3 target, glm::vec3 up, float yfov_radians, int width,
                       int height, float znear, float zfar) {
    check_viewport(width, height);
    const float distance = glm::length(eye - target);
    if (!(distance > 0.0f) || !finite(distance)) {
        throw Error("look-at camera: eye and target must be distinct finite points");
    }
    const glm::vec3 side = glm::cross(target - eye, up);
    if (!(glm::length(side) > 0.0f)) {
        throw Error("look-at camera: up must not be parallel to the view direction");
    }
    if (!(yfov_radians > 0.0f && yfov_radians < 3.14159265f)) {
        throw Error("look-at camera: the field of view must be between 0 and 180 degrees");
    }
    const float near_plane = znear > 0.0f ? znear : distance / 100.0f;
    const float far_plane = zfar > 0.0f ? zfar : distance * 10.0f;
    if (!(far_plane > near_plane)) {
        throw Error("look-at camera: far plane " + std::to_string(far_plane) +
                    " must lie beyond near plane " + std::to_string(near_plane));
    }
    return look_at(eye, target, up, yfov_radians, static_cast<float>(width) / static_cast<float>(height),
                   near_plane, far_plane);
}

}  // namespace clr
