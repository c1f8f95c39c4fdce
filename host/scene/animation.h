// animation.h: glTF animations evaluated at a time, and the scene posed from its nodes.
//
// The loader keeps the node hierarchy, skins and animations as written (scene.h); pose_scene
// recomputes every node's world transform from them and, from those, every draw (world, joint
// matrices, morph weights), camera and light. The loader poses the rest pose through the same
// function, so a scene at rest and a scene at a time differ only in the channels applied.
#pragma once

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>
#include <string>
#include <vector>

#include "scene/scene.h"

namespace clr {

// No animation: the rest pose (nodes as written).
constexpr int kRestPose = -1;

// A sampler's value at `time` (seconds), `components` floats into out: clamped to the first and
// last keys outside the key range; STEP holds a key until the next; LINEAR interpolates
// componentwise; CUBICSPLINE is the glTF specification's cubic Hermite spline with the tangents
// scaled by the key interval. Rotations (rotation_path) take the shortest-path spherical
// interpolation under LINEAR and are normalised under every interpolation.
void sample_animation(const AnimationSampler& sampler, float time, bool rotation_path, float* out);

// Spherical linear interpolation from a to b by u in [0, 1] along the shorter arc, normalised.
glm::quat slerp_shortest(const glm::quat& a, const glm::quat& b, float u);

// A node's local transform as glTF defines it: its matrix, or T * R * S.
glm::mat4 node_local_matrix(const Node& node);

// Poses the scene: node worlds from the roots with the channels of animation `animation`
// (kRestPose: none) evaluated at `time`, then every draw's world (times its instance transform),
// joint matrices (joint world * inverse bind matrix) and morph weights (the node's, animated or
// written, else the mesh's default weights), and every camera's and light's world placement.
// Draws, cameras and lights without a node (synthetic scenes) are left as they are. Throws
// clr::Error for an animation index the scene does not have.
void pose_scene(Scene& scene, int animation, float time);

// The animation `text` names: its index in the scene, or its name. Throws clr::Error
// "animation 'TEXT': ..." listing what the scene has when there is no such animation.
int find_animation(const Scene& scene, const std::string& text);

// "'name'" or "N" (unnamed), for messages and listings.
std::string animation_label(const Scene& scene, int animation);

}  // namespace clr
