// scene.h: the renderer's in-memory scene, independent of glTF and of OpenCL.
//
// A Scene is what the loader (gltf_loader.cpp) or the synthetic generators (synthetic_scenes.cpp)
// produce and what the renderer uploads. Meshes hold object-space triangle lists; draws are node
// instances of meshes in draw order (CONVENTIONS.md: depth-first visit order, then primitive
// order), so a mesh referenced by several nodes is stored once.
#pragma once

#include <cstdint>
#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>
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
    // Normal and occlusion maps (linear; applied with --light scene only, CONVENTIONS.md).
    int normal_texture = -1;          // tangent-space normals in RGB; Mesh::normal_texcoords
    float normal_scale = 1.0f;        // normalTexture.scale: scales the map's X and Y
    int occlusion_texture = -1;       // ambient occlusion in R; Mesh::occlusion_texcoords
    float occlusion_strength = 1.0f;  // occlusionTexture.strength
};

// Displacements of one glTF morph target, one per position of the mesh (empty where the target
// does not move that attribute).
struct MorphTarget {
    std::vector<glm::vec3> positions;
    std::vector<glm::vec3> normals;
    std::vector<glm::vec3> tangents;
};

// What a mesh's `indices` describe: 3 per triangle, 2 per line segment (LINES, LINE_LOOP and
// LINE_STRIP converted to segments), or 1 per point.
enum class Topology { Triangles, Lines, Points };

// One glTF primitive after conversion to an indexed list, in object space.
struct Mesh {
    std::string name;
    Topology topology = Topology::Triangles;
    std::vector<glm::vec3> positions;
    std::vector<glm::vec3> normals;  // same count as positions (generated flat when absent)
    // The normals were generated flat: the triangles are de-indexed, vertices 3t, 3t+1, 3t+2
    // form triangle t, so a posed draw can take the face normal of its posed corners.
    bool flat_normals = false;
    // UVs of each texture slot of the material, KHR_texture_transform applied: empty, or one per
    // position. texcoords: base colour; the others only where the material has that texture.
    std::vector<glm::vec2> texcoords;
    std::vector<glm::vec2> emissive_texcoords;
    std::vector<glm::vec2> roughness_texcoords;
    std::vector<glm::vec2> normal_texcoords;
    std::vector<glm::vec2> occlusion_texcoords;
    // The base colour slot's UVs without KHR_texture_transform, for --light headlight
    // (CONVENTIONS.md's reference ignores the extension); empty when there is no transform.
    std::vector<glm::vec2> untransformed_texcoords;
    std::vector<glm::vec4> colors;    // empty, or same count as positions (COLOR_0, linear RGBA)
    std::vector<glm::vec4> tangents;  // empty, or one per position (TANGENT or generated; w = +-1)
    // Skinning: JOINTS_n / WEIGHTS_n, n = 0, 1; empty, or one per position. Joint numbers index
    // the skin's joint list (Draw::joint_matrices).
    std::vector<glm::uvec4> joints[2];
    std::vector<glm::vec4> weights[2];
    std::vector<MorphTarget> morph_targets;
    std::vector<float> default_weights;  // mesh.weights, one per morph target (0 when absent)
    std::vector<uint32_t> indices;       // per Topology, each < positions.size()
    int material = -1;                   // index into Scene::materials, -1 = glTF default material
};

// One drawn instance of a mesh, posed: the loader fills it at rest, pose_scene (animation) at a
// time. A skinned draw (joint_matrices not empty) ignores `world`: its vertices are placed by
// the joints alone, as glTF defines.
struct Draw {
    Draw() = default;
    Draw(int mesh_index, const glm::mat4& world_matrix) : mesh(mesh_index), world(world_matrix) {}

    int mesh = 0;
    glm::mat4 world{1.0f};
    int node = -1;      // Scene::nodes index it came from, -1: none (synthetic)
    int instance = -1;  // Node::instances index (EXT_mesh_gpu_instancing), -1: the node itself
    std::vector<glm::mat4> joint_matrices;  // joint world * inverse bind matrix, per skin joint
    std::vector<float> morph_weights;       // one per mesh morph target: node's, else mesh's
};

// A glTF node as written, so the scene can be posed again at any time.
struct Node {
    std::string name;
    int parent = -1;
    std::vector<int> children;
    bool has_matrix = false;  // matrix given: not animatable (glTF)
    glm::mat4 matrix{1.0f};
    glm::vec3 translation{0.0f};
    glm::quat rotation{1.0f, 0.0f, 0.0f, 0.0f};  // glm order w, x, y, z
    glm::vec3 scale{1.0f};
    std::vector<float> weights;  // morph weights given on the node (empty: the mesh's)
    int mesh = -1;               // glTF mesh index
    int skin = -1;               // Scene::skins index
    int camera = -1;             // Scene::cameras index of the camera this node carries
    int light = -1;              // Scene::lights index of the light this node carries
    // EXT_mesh_gpu_instancing: one local transform (T * R * S) per instance, drawn as
    // node world * instance; empty when the node is not instanced.
    std::vector<glm::mat4> instances;
};

struct Skin {
    std::string name;
    std::vector<int> joints;              // Scene::nodes indices
    std::vector<glm::mat4> inverse_bind;  // one per joint (identity when absent)
    int skeleton = -1;
};

struct AnimationSampler {
    enum class Interpolation { Step, Linear, CubicSpline };
    Interpolation interpolation = Interpolation::Linear;
    std::vector<float> times;   // strictly increasing, seconds
    std::vector<float> values;  // components per key (x3 for CUBICSPLINE: in-tangent, value, out)
    int components = 0;         // 3 translation/scale, 4 rotation, morph target count for weights
};

struct AnimationChannel {
    enum class Path { Translation, Rotation, Scale, Weights };
    int node = 0;  // Scene::nodes index
    Path path = Path::Translation;
    int sampler = 0;  // index into Animation::samplers
};

struct Animation {
    std::string name;
    std::vector<AnimationSampler> samplers;
    std::vector<AnimationChannel> channels;
    float start = 0.0f, end = 0.0f;  // first and last key time over all samplers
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
    int node = -1;          // Scene::nodes index carrying it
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
    int node = -1;                           // Scene::nodes index carrying it
};

struct Scene {
    std::string source;  // file path or synthetic spec, for messages
    std::vector<Mesh> meshes;
    std::vector<Draw> draws;
    std::vector<Material> materials;
    std::vector<Texture> textures;
    std::vector<Camera> cameras;
    std::vector<Light> lights;
    // The node hierarchy, skins and animations as written (empty for synthetic scenes).
    std::vector<Node> nodes;
    std::vector<int> roots;  // root nodes of the scene drawn, in draw order
    std::vector<Skin> skins;
    std::vector<Animation> animations;
    std::vector<std::string> warnings;  // shown to the user by the CLI
    // Synthetic scenes fix their camera (CONVENTIONS.md); glTF scenes leave this unset.
    bool has_fixed_camera = false;
    glm::vec3 fixed_eye{0.0f}, fixed_target{0.0f, 0.0f, -1.0f}, fixed_up{0.0f, 1.0f, 0.0f};
    float fixed_yfov = 0.785398163f, fixed_near = 0.1f, fixed_far = 100.0f;

    uint64_t triangle_count() const;  // submitted triangles over all draws (instances count)
    uint64_t line_count() const;      // submitted line segments (LINE_LOOP/STRIP as segments)
    uint64_t point_count() const;     // submitted points
    // Primitives of every topology: the pipeline's primitive ids (visibility keys) number them.
    uint64_t primitive_count() const { return triangle_count() + line_count() + point_count(); }
    uint64_t vertex_count() const;  // transformed vertices over all draws
    bool has_texcoords() const;
    bool has_colors() const;
    // World-space bounds of every vertex a drawn primitive references, posed (morph targets and
    // skins applied, posed_geometry.h); false if there is none.
    bool bounds(glm::vec3& lo, glm::vec3& hi) const;
};

}  // namespace clr
