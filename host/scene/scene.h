// scene.h: the renderer's in-memory scene, independent of glTF and of OpenCL.
//
// A Scene is what the loader (gltf_loader.cpp) or the synthetic generators (synthetic_scenes.cpp)
// produce and what the renderer uploads. Meshes hold object-space triangle lists; draws are node
// instances of meshes in draw order (CONVENTIONS.md: depth-first visit order, then primitive
// order), so a mesh referenced by several nodes is stored once.
#pragma once

#include <cstdint>
#include <glm/glm.hpp>
#include <string>
#include <vector>

namespace clr {

enum class AlphaMode { Opaque, Mask, Blend };

enum class WrapMode { Repeat, ClampToEdge, MirroredRepeat };

// glTF sampler filters, as glTF names them.
enum class Filter {
    Nearest,
    Linear,
    NearestMipmapNearest,
    LinearMipmapNearest,
    NearestMipmapLinear,
    LinearMipmapLinear
};

struct Texture {
    std::string name;  // image URI or name, for messages
    int width = 0;
    int height = 0;
    std::vector<uint8_t> rgba;  // width * height * 4 bytes, row 0 = first row of the image file
    WrapMode wrap_s = WrapMode::Repeat;
    WrapMode wrap_t = WrapMode::Repeat;
    Filter min_filter = Filter::LinearMipmapLinear;
    Filter mag_filter = Filter::Linear;
};

struct Material {
    std::string name;
    glm::vec4 base_color{1.0f};  // linear, baseColorFactor
    float roughness = 1.0f;      // roughnessFactor
    float metallic = 1.0f;       // metallicFactor (ignored by the Blinn-Phong mapping)
    glm::vec3 emissive{0.0f};    // emissiveFactor x KHR_materials_emissive_strength
    bool double_sided = false;
    AlphaMode alpha_mode = AlphaMode::Opaque;
    float alpha_cutoff = 0.5f;
    int base_color_texture = -1;          // index into Scene::textures (sRGB)
    int base_color_texcoord = 0;          // TEXCOORD_n set the base colour texture uses
    int emissive_texture = -1;            // sRGB; Mesh::emissive_texcoords
    int metallic_roughness_texture = -1;  // linear, roughness in G; Mesh::roughness_texcoords
    bool unlit = false;                   // KHR_materials_unlit: colour = base, no lighting
};

// One glTF primitive after conversion to an indexed triangle list, in object space.
struct Mesh {
    std::string name;
    std::vector<glm::vec3> positions;
    std::vector<glm::vec3> normals;  // same count as positions (generated flat when absent)
    // UVs of each texture slot of the material, KHR_texture_transform applied: empty, or one per
    // position. texcoords: base colour; the others only where the material has that texture.
    std::vector<glm::vec2> texcoords;
    std::vector<glm::vec2> emissive_texcoords;
    std::vector<glm::vec2> roughness_texcoords;
    // The base colour slot's UVs without KHR_texture_transform, for --light headlight
    // (CONVENTIONS.md's reference ignores the extension); empty when there is no transform.
    std::vector<glm::vec2> untransformed_texcoords;
    std::vector<glm::vec4> colors;  // empty, or same count as positions (COLOR_0, linear RGBA)
    std::vector<uint32_t> indices;  // 3 per triangle, each < positions.size()
    int material = -1;              // index into Scene::materials, -1 = glTF default material
};

struct Draw {
    int mesh = 0;
    glm::mat4 world{1.0f};
};

struct Camera {
    enum class Type { Perspective, Orthographic };
    std::string name;
    Type type = Type::Perspective;
    float yfov = 0.785398163f;  // radians
    float aspect = 0.0f;        // 0: use the viewport's
    float znear = 0.01f;
    float zfar = 0.0f;  // 0: infinite (perspective only)
    float xmag = 1.0f, ymag = 1.0f;
    glm::mat4 world{1.0f};  // camera node's world transform (looks down its -Z)
};

struct Light {
    enum class Type { Directional, Point, Spot };
    std::string name;
    Type type = Type::Directional;
    glm::vec3 color{1.0f};
    float intensity = 1.0f;
    float range = 0.0f;  // 0: unlimited
    float inner_cone = 0.0f, outer_cone = 0.785398163f;
    glm::vec3 position{0.0f};                // world space
    glm::vec3 direction{0.0f, 0.0f, -1.0f};  // world space, the way the light travels
};

struct Scene {
    std::string source;  // file path or synthetic spec, for messages
    std::vector<Mesh> meshes;
    std::vector<Draw> draws;
    std::vector<Material> materials;
    std::vector<Texture> textures;
    std::vector<Camera> cameras;
    std::vector<Light> lights;
    std::vector<std::string> warnings;  // shown to the user by the CLI
    uint64_t skipped_primitives = 0;    // points and lines
    // Synthetic scenes fix their camera (CONVENTIONS.md); glTF scenes leave this unset.
    bool has_fixed_camera = false;
    glm::vec3 fixed_eye{0.0f}, fixed_target{0.0f, 0.0f, -1.0f}, fixed_up{0.0f, 1.0f, 0.0f};
    float fixed_yfov = 0.785398163f, fixed_near = 0.1f, fixed_far = 100.0f;

    uint64_t triangle_count() const;  // submitted triangles over all draws (instances count)
    uint64_t vertex_count() const;    // transformed vertices over all draws
    bool has_texcoords() const;
    bool has_colors() const;
    // World-space bounds of every vertex a drawn triangle references; false if there is none.
    bool bounds(glm::vec3& lo, glm::vec3& hi) const;
};

}  // namespace clr
