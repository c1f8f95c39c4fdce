// animation.cpp: sampler evaluation and scene posing (animation.h).
#include "scene/animation.h"

#include <algorithm>
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>

#include "common/error.h"

namespace clr {

namespace {

// Local transform parts of one node, as written or as a channel sets them.
struct NodePose {
    glm::vec3 translation{0.0f};
    glm::quat rotation{1.0f, 0.0f, 0.0f, 0.0f};
    glm::vec3 scale{1.0f};
    std::vector<float> weights;
    bool animated = false;  // a channel set one of the parts above
};

// glTF writes x, y, z, w; glm::quat takes w first.
glm::quat quat_from_xyzw(const float* v) {
    return glm::quat(v[3], v[0], v[1], v[2]);
}

glm::quat normalized_or_identity(const glm::quat& q) {
    const float length = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
    if (!(length > 0.0f) || !std::isfinite(length)) return glm::quat(1.0f, 0.0f, 0.0f, 0.0f);
    return glm::quat(q.w / length, q.x / length, q.y / length, q.z / length);
}

glm::mat4 trs_matrix(const glm::vec3& translation, const glm::quat& rotation, const glm::vec3& scale) {
    glm::mat4 transform = glm::translate(glm::mat4(1.0f), translation);
    // An identity rotation is skipped so a node without one keeps the exact product.
    if (rotation != glm::quat(1.0f, 0.0f, 0.0f, 0.0f)) transform *= glm::mat4_cast(rotation);
    if (scale != glm::vec3(1.0f)) transform = glm::scale(transform, scale);
    return transform;
}

// World transforms of every node: each parentless node's subtree, depth first, without
// recursion (chains can be deep). Nodes on a cycle (unreachable from a parentless node; the
// loader rejects those the scene reaches) keep the identity.
std::vector<glm::mat4> node_worlds(const Scene& scene, const std::vector<NodePose>& poses) {
    const size_t count = scene.nodes.size();
    std::vector<glm::mat4> worlds(count, glm::mat4(1.0f));
    std::vector<std::pair<int, glm::mat4>> stack;
    for (size_t root = 0; root < count; ++root) {
        if (scene.nodes[root].parent >= 0) continue;
        stack.push_back({int(root), glm::mat4(1.0f)});
        while (!stack.empty()) {
            const auto [n, parent_world] = stack.back();
            stack.pop_back();
            const Node& node = scene.nodes[size_t(n)];
            const NodePose& pose = poses[size_t(n)];
            const glm::mat4 local = node.has_matrix && !pose.animated
                                        ? node.matrix
                                        : trs_matrix(pose.translation, pose.rotation, pose.scale);
            worlds[size_t(n)] = parent_world * local;
            for (int child : node.children) {
                if (child >= 0 && size_t(child) < count) stack.push_back({child, worlds[size_t(n)]});
            }
        }
    }
    return worlds;
}

// Where key interval [times[k], times[k + 1]] holds `time`, and how far along it (0..1).
void find_interval(const std::vector<float>& times, float time, size_t& k, double& u) {
    const auto upper = std::upper_bound(times.begin(), times.end(), time);
    k = size_t(upper - times.begin()) - 1;
    const double t0 = times[k], t1 = times[k + 1];
    u = (double(time) - t0) / (t1 - t0);
}

}  // namespace

glm::quat slerp_shortest(const glm::quat& a, const glm::quat& b_in, float u) {
    double ax = a.x, ay = a.y, az = a.z, aw = a.w;
    double bx = b_in.x, by = b_in.y, bz = b_in.z, bw = b_in.w;
    double cosine = ax * bx + ay * by + az * bz + aw * bw;
    if (cosine < 0.0) {  // q and -q are the same rotation: take the shorter arc
        bx = -bx, by = -by, bz = -bz, bw = -bw;
        cosine = -cosine;
    }
    double wa = 1.0 - u, wb = u;
    // Nearly parallel: sin(theta) vanishes, and linear interpolation is exact enough.
    if (cosine < 1.0 - 1e-9) {
        const double theta = std::acos(std::min(cosine, 1.0));
        const double sine = std::sin(theta);
        wa = std::sin((1.0 - u) * theta) / sine;
        wb = std::sin(u * theta) / sine;
    }
    const glm::quat q(float(wa * aw + wb * bw), float(wa * ax + wb * bx), float(wa * ay + wb * by),
                      float(wa * az + wb * bz));
    return normalized_or_identity(q);
}

void sample_animation(const AnimationSampler& sampler, float time, bool rotation_path, float* out) {
    const size_t n = sampler.components > 0 ? size_t(sampler.components) : 0;
    const size_t keys = sampler.times.size();
    const bool cubic = sampler.interpolation == AnimationSampler::Interpolation::CubicSpline;
    // Key k's value: for CUBICSPLINE the middle of its (in-tangent, value, out-tangent) triple.
    auto value = [&](size_t k) { return &sampler.values[(cubic ? 3 * k + 1 : k) * n]; };
    auto finish = [&]() {
        if (!rotation_path) return;
        const glm::quat q = normalized_or_identity(quat_from_xyzw(out));
        out[0] = q.x, out[1] = q.y, out[2] = q.z, out[3] = q.w;
    };
    if (keys == 0 || n == 0) return;
    if (keys == 1 || !(time > sampler.times.front())) {  // before the first key (or NaN): clamp
        std::copy(value(0), value(0) + n, out);
        return finish();
    }
    if (time >= sampler.times.back()) {
        std::copy(value(keys - 1), value(keys - 1) + n, out);
        return finish();
    }
    size_t k = 0;
    double u = 0.0;
    find_interval(sampler.times, time, k, u);
    switch (sampler.interpolation) {
        case AnimationSampler::Interpolation::Step:
            std::copy(value(k), value(k) + n, out);
            return finish();
        case AnimationSampler::Interpolation::Linear:
            if (rotation_path && n == 4) {
                const glm::quat q =
                    slerp_shortest(quat_from_xyzw(value(k)), quat_from_xyzw(value(k + 1)), float(u));
                out[0] = q.x, out[1] = q.y, out[2] = q.z, out[3] = q.w;
                return;
            }
            for (size_t c = 0; c < n; ++c) out[c] = float((1.0 - u) * value(k)[c] + u * value(k + 1)[c]);
            return finish();
        case AnimationSampler::Interpolation::CubicSpline: {
            // p(u) = (2u^3 - 3u^2 + 1) v_k + (u^3 - 2u^2 + u) d b_k + (-2u^3 + 3u^2) v_k+1
            //        + (u^3 - u^2) d a_k+1, d the key interval, b the out- and a the in-tangents.
            const double d = double(sampler.times[k + 1]) - double(sampler.times[k]);
            const double u2 = u * u, u3 = u2 * u;
            const double h00 = 2.0 * u3 - 3.0 * u2 + 1.0, h10 = u3 - 2.0 * u2 + u;
            const double h01 = -2.0 * u3 + 3.0 * u2, h11 = u3 - u2;
            const float* v0 = value(k);
            const float* b0 = v0 + n;  // out-tangent of key k
            const float* v1 = value(k + 1);
            const float* a1 = v1 - n;  // in-tangent of key k + 1
            for (size_t c = 0; c < n; ++c)
                out[c] = float(h00 * v0[c] + h10 * d * b0[c] + h01 * v1[c] + h11 * d * a1[c]);
            return finish();
        }
    }
}

glm::mat4 node_local_matrix(const Node& node) {
    if (node.has_matrix) return node.matrix;
    return trs_matrix(node.translation, node.rotation, node.scale);
}

void pose_scene(Scene& scene, int animation, float time) {
    if (animation != kRestPose && (animation < 0 || size_t(animation) >= scene.animations.size())) {
        throw Error(scene.source + ": animation " + std::to_string(animation) +
                    " does not exist (the scene has " + std::to_string(scene.animations.size()) + ")");
    }
    std::vector<NodePose> poses(scene.nodes.size());
    for (size_t n = 0; n < scene.nodes.size(); ++n) {
        const Node& node = scene.nodes[n];
        poses[n].translation = node.translation;
        poses[n].rotation = node.rotation;
        poses[n].scale = node.scale;
        poses[n].weights = node.weights;
    }
    if (animation != kRestPose) {
        const Animation& a = scene.animations[size_t(animation)];
        std::vector<float> sampled;
        for (const AnimationChannel& channel : a.channels) {
            if (channel.node < 0 || size_t(channel.node) >= poses.size()) continue;
            if (channel.sampler < 0 || size_t(channel.sampler) >= a.samplers.size()) continue;
            const AnimationSampler& sampler = a.samplers[size_t(channel.sampler)];
            // A sampler whose values do not match its keys (the loader rejects those) is skipped
            // rather than read out of bounds.
            const size_t per_key =
                size_t(std::max(sampler.components, 0)) *
                (sampler.interpolation == AnimationSampler::Interpolation::CubicSpline ? 3 : 1);
            if (sampler.times.empty() || sampler.values.size() != sampler.times.size() * per_key) continue;
            NodePose& pose = poses[size_t(channel.node)];
            const bool rotation = channel.path == AnimationChannel::Path::Rotation;
            sampled.assign(size_t(std::max(sampler.components, 0)), 0.0f);
            sample_animation(sampler, time, rotation, sampled.data());
            switch (channel.path) {
                case AnimationChannel::Path::Translation:
                    if (sampled.size() == 3) pose.translation = glm::vec3(sampled[0], sampled[1], sampled[2]);
                    break;
                case AnimationChannel::Path::Rotation:
                    if (sampled.size() == 4) pose.rotation = quat_from_xyzw(sampled.data());
                    break;
                case AnimationChannel::Path::Scale:
                    if (sampled.size() == 3) pose.scale = glm::vec3(sampled[0], sampled[1], sampled[2]);
                    break;
                case AnimationChannel::Path::Weights:
                    pose.weights = sampled;
                    break;
            }
            if (channel.path != AnimationChannel::Path::Weights) pose.animated = true;
        }
    }
    const std::vector<glm::mat4> worlds = node_worlds(scene, poses);

    for (Draw& draw : scene.draws) {
        if (draw.node < 0 || size_t(draw.node) >= scene.nodes.size()) continue;
        const Node& node = scene.nodes[size_t(draw.node)];
        draw.world = worlds[size_t(draw.node)];
        if (draw.instance >= 0 && size_t(draw.instance) < node.instances.size())
            draw.world = draw.world * node.instances[size_t(draw.instance)];
        draw.joint_matrices.clear();
        if (node.skin >= 0 && size_t(node.skin) < scene.skins.size()) {
            const Skin& skin = scene.skins[size_t(node.skin)];
            draw.joint_matrices.resize(skin.joints.size());
            for (size_t j = 0; j < skin.joints.size(); ++j) {
                const int joint = skin.joints[j];
                const glm::mat4 joint_world =
                    joint >= 0 && size_t(joint) < worlds.size() ? worlds[size_t(joint)] : glm::mat4(1.0f);
                draw.joint_matrices[j] =
                    j < skin.inverse_bind.size() ? joint_world * skin.inverse_bind[j] : joint_world;
            }
        }
        draw.morph_weights.clear();
        if (draw.mesh >= 0 && size_t(draw.mesh) < scene.meshes.size()) {
            const Mesh& mesh = scene.meshes[size_t(draw.mesh)];
            const size_t targets = mesh.morph_targets.size();
            if (targets > 0) {
                const std::vector<float>& given = poses[size_t(draw.node)].weights;
                const std::vector<float>& source = !given.empty() ? given : mesh.default_weights;
                draw.morph_weights.assign(targets, 0.0f);
                std::copy_n(source.begin(), std::min(targets, source.size()), draw.morph_weights.begin());
            }
        }
    }
    for (Camera& camera : scene.cameras) {
        if (camera.node >= 0 && size_t(camera.node) < worlds.size())
            camera.world = worlds[size_t(camera.node)];
    }
    for (Light& light : scene.lights) {
        if (light.node < 0 || size_t(light.node) >= worlds.size()) continue;
        const glm::mat4& world = worlds[size_t(light.node)];
        light.position = glm::vec3(world[3]);
        // A light shines down its node's -Z.
        const glm::vec3 direction = glm::mat3(world) * glm::vec3(0.0f, 0.0f, -1.0f);
        const float length = glm::length(direction);
        light.direction =
            length > 0.0f && std::isfinite(length) ? direction / length : glm::vec3(0.0f, 0.0f, -1.0f);
    }
}

std::string animation_label(const Scene& scene, int animation) {
    const std::string& name = scene.animations[size_t(animation)].name;
    return name.empty() ? std::to_string(animation) : "'" + name + "'";
}

int find_animation(const Scene& scene, const std::string& text) {
    for (size_t a = 0; a < scene.animations.size(); ++a)
        if (!text.empty() && scene.animations[a].name == text) return int(a);
    bool digits = !text.empty() && text.size() < 10;
    for (char c : text) digits = digits && c >= '0' && c <= '9';
    if (digits && size_t(std::stoul(text)) < scene.animations.size()) return int(std::stoul(text));
    std::string known;
    for (size_t a = 0; a < scene.animations.size() && a < 12; ++a)
        known += (a ? ", " : "") + std::to_string(a) +
                 (scene.animations[a].name.empty() ? "" : " '" + scene.animations[a].name + "'");
    if (scene.animations.size() > 12) known += ", ...";
    throw Error(scene.source + ": animation '" + text + "': " +
                (scene.animations.empty() ? std::string("the scene has no animations")
                                          : "no such animation (the scene has " + known + ")"));
}

}  // namespace clr
