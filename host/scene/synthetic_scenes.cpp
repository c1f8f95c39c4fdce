// synthetic_scenes.cpp: the benchmark scenes of CONVENTIONS.md ("Synthetic scenes"), built exactly
// as specified so that images and triangle counts match the reference.
#include "scene/synthetic_scenes.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <glm/gtc/matrix_transform.hpp>
#include <string>
#include <unordered_set>
#include <vector>

#include "common/error.h"

namespace clr {

namespace {

constexpr double kPi = 3.14159265358979323846;
// Beyond these the scenes no longer fit a benchmark run's memory (sphere vertices and indices,
// one draw per quad).
constexpr uint64_t kMaxSphereTriangles = 100000000;
constexpr uint64_t kMaxQuadLayers = 1000000;
constexpr uint64_t kMaxSkinnedTriangles = 50000000;

[[noreturn]] void fail(const std::string& spec, const std::string& problem) {
    throw Error("synthetic scene '" + spec + "': " + problem);
}

// A decimal count without sign or spaces, 1..max_value.
uint64_t parse_count(const std::string& spec, const std::string& text, uint64_t max_value) {
    if (text.empty()) fail(spec, "missing count after ':'");
    uint64_t value = 0;
    for (char ch : text) {
        if (ch < '0' || ch > '9') fail(spec, "'" + text + "' is not a positive integer");
        value = value * 10 + static_cast<uint64_t>(ch - '0');
        if (value > max_value)
            fail(spec, "count " + text + " exceeds the limit of " + std::to_string(max_value));
    }
    if (value == 0) fail(spec, "count must be at least 1");
    return value;
}

std::vector<std::string> split(const std::string& text, char separator) {
    std::vector<std::string> parts;
    size_t start = 0;
    for (;;) {
        const size_t end = text.find(separator, start);
        parts.push_back(text.substr(start, end == std::string::npos ? std::string::npos : end - start));
        if (end == std::string::npos) break;
        start = end + 1;
    }
    return parts;
}

// hsv(h, s, v) = v * mix(1, clamp(|fract(h + (1, 2/3, 1/3)) * 6 - 3| - 1, 0, 1), s)
glm::vec3 hsv_to_rgb(double h, double s, double v) {
    const double offsets[3] = {1.0, 2.0 / 3.0, 1.0 / 3.0};
    glm::vec3 rgb;
    for (int c = 0; c < 3; ++c) {
        const double shifted = h + offsets[c];
        const double fraction = shifted - std::floor(shifted);
        const double hue = std::min(std::max(std::fabs(fraction * 6.0 - 3.0) - 1.0, 0.0), 1.0);
        rgb[c] = static_cast<float>(v * (1.0 + (hue - 1.0) * s));
    }
    return rgb;
}

void make_sphere(Scene& scene, uint64_t requested_triangles, bool textured) {
    const double n = static_cast<double>(requested_triangles);
    const uint32_t stacks =
        static_cast<uint32_t>(std::max(2.0, std::round((1.0 + std::sqrt(1.0 + n)) / 2.0)));
    const uint32_t slices = 2 * stacks;
    const uint32_t row = slices + 1;  // the seam column j = slices duplicates j = 0

    Mesh mesh;
    mesh.name = "sphere";
    const size_t vertex_total = static_cast<size_t>(stacks + 1) * row;
    mesh.positions.reserve(vertex_total);
    mesh.normals.reserve(vertex_total);
    if (textured) mesh.texcoords.reserve(vertex_total);
    for (uint32_t i = 0; i <= stacks; ++i) {
        const double phi = kPi * i / stacks;
        for (uint32_t j = 0; j <= slices; ++j) {
            const double theta = 2.0 * kPi * j / slices;
            const glm::vec3 p(static_cast<float>(std::sin(phi) * std::cos(theta)),
                              static_cast<float>(std::cos(phi)),
                              static_cast<float>(-std::sin(phi) * std::sin(theta)));
            mesh.positions.push_back(p);
            mesh.normals.push_back(p);
            if (textured) {
                mesh.texcoords.emplace_back(static_cast<float>(static_cast<double>(j) / slices),
                                            static_cast<float>(static_cast<double>(i) / stacks));
            }
        }
    }
    mesh.indices.reserve(static_cast<size_t>(4) * stacks * (stacks - 1) * 3);
    for (uint32_t i = 0; i < stacks; ++i) {
        for (uint32_t j = 0; j < slices; ++j) {
            const uint32_t a = i * row + j, b = (i + 1) * row + j, c = (i + 1) * row + j + 1,
                           d = i * row + j + 1;
            if (i != stacks - 1) mesh.indices.insert(mesh.indices.end(), {a, b, c});
            if (i != 0) mesh.indices.insert(mesh.indices.end(), {a, c, d});
        }
    }

    Material material;
    material.name = "sphere";
    material.roughness = 0.4f;
    if (textured) {
        material.base_color = glm::vec4(1.0f);
        material.base_color_texture = 0;
        scene.textures.push_back(make_checker_texture());
    } else {
        material.base_color = glm::vec4(0.8f, 0.35f, 0.2f, 1.0f);
    }
    mesh.material = 0;
    scene.materials.push_back(material);
    scene.meshes.push_back(std::move(mesh));
    scene.draws.push_back(Draw{0, glm::mat4(1.0f)});
}

// skinned:N, the skinning benchmark: an open tube along +Y (radius 0.25, length 4) of at least
// N triangles, bound to a chain of 16 joints with 4 influences per vertex (cubic B-spline
// weights along the axis) and bent 120 degrees about Z, with two morph targets applied at
// weights 0.6 and 0.3 (a radial bulge and a ripple along the axis). The joint matrices are the
// chain's pose times its inverse bind matrices, as a glTF skin defines them.
void make_skinned_tube(Scene& scene, uint64_t requested_triangles) {
    constexpr uint32_t kJoints = 16;
    constexpr double kLength = 4.0, kRadius = 0.25, kBend = 120.0 * kPi / 180.0;
    const double n = static_cast<double>(requested_triangles);
    const uint32_t segments = static_cast<uint32_t>(std::clamp(std::round(std::sqrt(n / 8.0)), 8.0, 128.0));
    const uint32_t rings = static_cast<uint32_t>(std::max(1.0, std::ceil(n / (2.0 * segments))));
    const double joint_spacing = kLength / (kJoints - 1);

    Mesh mesh;
    mesh.name = "skinned tube";
    const size_t vertex_total = static_cast<size_t>(rings + 1) * segments;
    mesh.positions.reserve(vertex_total);
    mesh.normals.reserve(vertex_total);
    mesh.joints[0].reserve(vertex_total);
    mesh.weights[0].reserve(vertex_total);
    MorphTarget bulge, ripple;
    for (uint32_t i = 0; i <= rings; ++i) {
        const double y = kLength * i / rings;
        // Cubic B-spline weights of the joints around y (the end joints repeated at the ends).
        const double t = y / joint_spacing;
        const double cell = std::min(std::floor(t), double(kJoints - 2));
        const double f = t - cell;
        const double w[4] = {(1 - f) * (1 - f) * (1 - f) / 6.0, (3 * f * f * f - 6 * f * f + 4) / 6.0,
                             (-3 * f * f * f + 3 * f * f + 3 * f + 1) / 6.0, f * f * f / 6.0};
        glm::uvec4 joints;
        glm::vec4 weights;
        for (int k = 0; k < 4; ++k) {
            joints[k] = static_cast<uint32_t>(std::clamp(cell - 1.0 + k, 0.0, double(kJoints - 1)));
            weights[k] = static_cast<float>(w[k]);
        }
        for (uint32_t j = 0; j < segments; ++j) {
            const double theta = 2.0 * kPi * j / segments;
            const glm::dvec3 radial(std::cos(theta), 0.0, -std::sin(theta));
            mesh.positions.emplace_back(glm::dvec3(0.0, y, 0.0) + kRadius * radial);
            mesh.normals.emplace_back(radial);
            mesh.joints[0].push_back(joints);
            mesh.weights[0].push_back(weights);
            bulge.positions.emplace_back(0.15 * std::sin(kPi * y / kLength) * radial);
            bulge.normals.emplace_back(0.0f);
            ripple.positions.emplace_back(0.05 * std::sin(6.0 * kPi * y / kLength) * radial);
            ripple.normals.emplace_back(0.0f);
        }
    }
    mesh.morph_targets = {std::move(bulge), std::move(ripple)};
    mesh.default_weights = {0.6f, 0.3f};
    mesh.indices.reserve(static_cast<size_t>(6) * rings * segments);
    for (uint32_t i = 0; i < rings; ++i) {
        for (uint32_t j = 0; j < segments; ++j) {
            const uint32_t next = (j + 1) % segments;
            const uint32_t a = i * segments + j, b = i * segments + next, c = (i + 1) * segments + next,
                           d = (i + 1) * segments + j;
            // Counter-clockwise seen from outside (theta runs clockwise seen from +Y).
            mesh.indices.insert(mesh.indices.end(), {a, b, c, a, c, d});
        }
    }

    Draw draw{0, glm::mat4(1.0f)};
    glm::mat4 parent(1.0f);
    for (uint32_t j = 0; j < kJoints; ++j) {
        const glm::mat4 local =
            glm::translate(glm::mat4(1.0f),
                           glm::vec3(0.0f, j == 0 ? 0.0f : static_cast<float>(joint_spacing), 0.0f)) *
            glm::rotate(glm::mat4(1.0f), static_cast<float>(kBend / kJoints), glm::vec3(0.0f, 0.0f, 1.0f));
        parent = parent * local;
        const glm::mat4 inverse_bind =
            glm::translate(glm::mat4(1.0f), glm::vec3(0.0f, -static_cast<float>(joint_spacing * j), 0.0f));
        draw.joint_matrices.push_back(parent * inverse_bind);
    }
    draw.morph_weights = mesh.default_weights;

    Material material;
    material.name = "skinned tube";
    material.base_color = glm::vec4(0.25f, 0.55f, 0.8f, 1.0f);
    material.roughness = 0.5f;
    material.double_sided = true;  // the open ends show the inside
    mesh.material = 0;
    scene.materials.push_back(material);
    scene.meshes.push_back(std::move(mesh));
    scene.draws.push_back(std::move(draw));
}

// The sphere with its wireframe: every edge once as a segment, on a sphere 0.2% larger, so the
// front edges pass the depth test against the surface and the back ones fail it.
void add_wireframe(Scene& scene) {
    const Mesh& sphere = scene.meshes[0];
    Mesh lines;
    lines.name = "wireframe";
    lines.topology = Topology::Lines;
    for (const glm::vec3& p : sphere.positions) lines.positions.push_back(p * 1.002f);
    lines.normals = sphere.normals;
    std::unordered_set<uint64_t> seen;
    for (size_t t = 0; t + 2 < sphere.indices.size(); t += 3)
        for (int e = 0; e < 3; ++e) {
            uint32_t a = sphere.indices[t + size_t(e)], b = sphere.indices[t + size_t((e + 1) % 3)];
            if (!seen.insert((uint64_t(std::min(a, b)) << 32) | std::max(a, b)).second) continue;
            lines.indices.insert(lines.indices.end(), {a, b});
        }
    Material material;
    material.name = "wireframe";
    material.base_color = glm::vec4(0.1f, 0.9f, 0.3f, 1.0f);
    lines.material = int(scene.materials.size());
    scene.materials.push_back(material);
    scene.meshes.push_back(std::move(lines));
    scene.draws.push_back(Draw{1, glm::mat4(1.0f)});
}

void make_quads(Scene& scene, uint32_t layers, bool textured, int width, int height) {
    const double tan_half_fovy = std::tan(22.5 * kPi / 180.0);
    if (textured) {
        Material material;
        material.name = "quad";
        material.roughness = 0.5f;
        material.base_color_texture = 0;
        scene.materials.push_back(material);
        scene.textures.push_back(make_checker_texture());
    }
    for (uint32_t k = 0; k < layers; ++k) {
        const double hy = 1.25 * (1.0 + k) * tan_half_fovy;
        const float y = static_cast<float>(hy), x = static_cast<float>(hy * width / height);
        const float z = -static_cast<float>(1.0 + k);
        Mesh mesh;
        mesh.name = "quad " + std::to_string(k);
        mesh.positions = {{-x, -y, z}, {x, -y, z}, {x, y, z}, {-x, y, z}};
        mesh.normals.assign(4, glm::vec3(0.0f, 0.0f, 1.0f));
        if (textured) mesh.texcoords = {{0.0f, 0.0f}, {1.0f, 0.0f}, {1.0f, 1.0f}, {0.0f, 1.0f}};
        mesh.indices = {0, 1, 2, 0, 2, 3};
        if (textured) {
            mesh.material = 0;
        } else {
            Material material;
            material.name = mesh.name;
            material.roughness = 0.5f;
            material.base_color = glm::vec4(hsv_to_rgb(static_cast<double>(k) / layers, 0.6, 0.9), 1.0f);
            mesh.material = static_cast<int>(scene.materials.size());
            scene.materials.push_back(material);
        }
        scene.meshes.push_back(std::move(mesh));
    }
    // Far to near, so every layer passes the depth test everywhere.
    for (uint32_t k = layers; k-- > 0;) scene.draws.push_back(Draw{static_cast<int>(k), glm::mat4(1.0f)});

    scene.has_fixed_camera = true;
    scene.fixed_eye = glm::vec3(0.0f);
    scene.fixed_target = glm::vec3(0.0f, 0.0f, -1.0f);
    scene.fixed_up = glm::vec3(0.0f, 1.0f, 0.0f);
    scene.fixed_yfov = static_cast<float>(45.0 * kPi / 180.0);
    scene.fixed_near = 0.5f;
    scene.fixed_far = static_cast<float>(layers) + 1.0f;
}

}  // namespace

Texture make_checker_texture() {
    Texture texture;
    texture.name = "checker";
    texture.width = 512;
    texture.height = 256;
    texture.rgba.resize(static_cast<size_t>(texture.width) * texture.height * 4);
    for (int y = 0; y < texture.height; ++y) {
        for (int x = 0; x < texture.width; ++x) {
            const bool odd = ((x / 32) + (y / 32)) % 2 == 1;
            uint8_t* texel = &texture.rgba[(static_cast<size_t>(y) * texture.width + x) * 4];
            texel[0] = odd ? 40 : 235;
            texel[1] = odd ? 90 : 235;
            texel[2] = odd ? 200 : 235;
            texel[3] = 255;
        }
    }
    texture.wrap_s = WrapMode::Repeat;
    texture.wrap_t = WrapMode::Repeat;
    return texture;
}

Scene make_synthetic_scene(const std::string& spec, int width, int height) {
    const std::vector<std::string> parts = split(spec, ':');
    if (parts.size() < 2 || parts.size() > 3 ||
        (parts[0] != "sphere" && parts[0] != "quads" && parts[0] != "skinned" && parts[0] != "wireframe")) {
        fail(spec, "expected sphere:N, sphere:N:tex, wireframe:N, quads:L, quads:L:tex or skinned:N");
    }
    if (parts[0] == "skinned" && parts.size() == 3) fail(spec, "skinned:N takes no option");
    bool textured = false;
    if (parts.size() == 3) {
        if (parts[2] != "tex") fail(spec, "unknown option '" + parts[2] + "' (expected 'tex')");
        textured = true;
    }
    Scene scene;
    scene.source = spec;
    if (parts[0] == "sphere" || parts[0] == "wireframe") {
        make_sphere(scene, parse_count(spec, parts[1], kMaxSphereTriangles), textured);
        if (parts[0] == "wireframe") add_wireframe(scene);
    } else if (parts[0] == "skinned") {
        make_skinned_tube(scene, parse_count(spec, parts[1], kMaxSkinnedTriangles));
    } else {
        const uint64_t layers = parse_count(spec, parts[1], kMaxQuadLayers);
        if (width <= 0 || height <= 0) {
            fail(spec, "the viewport " + std::to_string(width) + " x " + std::to_string(height) +
                           " must have a positive size");
        }
        make_quads(scene, static_cast<uint32_t>(layers), textured, width, height);
    }
    return scene;
}

}  // namespace clr
