// gltf_loader.cpp: glTF 2.0 -> clr::Scene with tinygltf, following CONVENTIONS.md ("Scene traversal
// and geometry"). tinygltf parses the JSON, loads buffers and decodes images; everything it hands
// over is re-checked here, because it does not bounds-check accessors and a bad file must give a
// one-line clr::Error, never a crash.
#include "scene/gltf_loader.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <limits>
#include <map>
#include <new>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "common/error.h"
#include "scene/animation.h"
#include "scene/tangents.h"

namespace clr {

namespace {

constexpr int kMaxTextureSize = 16384;
// Elements of an accessor without a bufferView (zeros, perhaps with sparse substitutions): a
// forged count must not allocate gigabytes.
constexpr size_t kMaxUnbackedAccessorElements = size_t(1) << 24;

const char* const kSupportedExtensions[] = {"KHR_lights_punctual", "KHR_materials_emissive_strength",
                                            "KHR_texture_transform", "KHR_materials_unlit",
                                            "EXT_mesh_gpu_instancing"};

bool is_supported_extension(const std::string& name) {
    for (const char* supported : kSupportedExtensions) {
        if (name == supported) return true;
    }
    return false;
}

// tinygltf reports several problems as several lines; a clr::Error is one line.
std::string one_line(const std::string& text) {
    std::string result, line;
    std::istringstream lines(text);
    while (std::getline(lines, line)) {
        const size_t first = line.find_first_not_of(" \t\r");
        if (first == std::string::npos) continue;
        const size_t last = line.find_last_not_of(" \t\r");
        if (!result.empty()) result += "; ";
        result += line.substr(first, last - first + 1);
    }
    return result;
}

std::string join(const std::vector<std::string>& items, const char* separator) {
    std::string result;
    for (const std::string& item : items) {
        if (!result.empty()) result += separator;
        result += item;
    }
    return result;
}

uint32_t read_le32(const unsigned char* bytes) {
    return uint32_t(bytes[0]) | uint32_t(bytes[1]) << 8 | uint32_t(bytes[2]) << 16 | uint32_t(bytes[3]) << 24;
}

uint32_t read_be32(const unsigned char* bytes) {
    return uint32_t(bytes[0]) << 24 | uint32_t(bytes[1]) << 16 | uint32_t(bytes[2]) << 8 | uint32_t(bytes[3]);
}

std::vector<unsigned char> read_file(const std::string& path) {
    std::error_code status;
    if (std::filesystem::is_directory(path, status)) throw Error(path + ": is a directory, not a glTF file");
    std::ifstream file(path, std::ios::binary);
    if (!file) throw Error(path + ": cannot open file (" + std::strerror(errno) + ")");
    std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(file)),
                                     std::istreambuf_iterator<char>());
    if (file.bad()) throw Error(path + ": cannot read file (" + std::strerror(errno) + ")");
    if (bytes.empty()) throw Error(path + ": the file is empty");
    // tinygltf takes 32-bit sizes.
    if (bytes.size() >= std::numeric_limits<uint32_t>::max()) throw Error(path + ": file larger than 4 GiB");
    return bytes;
}

// tinygltf trusts the GLB chunk lengths further than the file goes (its BIN check ignores the
// 8-byte chunk header), so the layout is checked here first.
void check_glb_layout(const std::string& path, const std::vector<unsigned char>& bytes) {
    auto fail = [&](const std::string& problem) { throw Error(path + ": invalid GLB: " + problem); };
    if (bytes.size() < 20) fail("only " + std::to_string(bytes.size()) + " bytes, shorter than its header");
    const uint32_t version = read_le32(&bytes[4]);
    if (version != 2) fail("container version " + std::to_string(version) + ", only 2 is supported");
    const uint64_t length = read_le32(&bytes[8]);
    if (length > bytes.size()) {
        fail("header declares " + std::to_string(length) + " bytes but the file has " +
             std::to_string(bytes.size()));
    }
    const uint64_t json_length = read_le32(&bytes[12]);
    if (read_le32(&bytes[16]) != 0x4E4F534Au) fail("the first chunk is not JSON");
    const uint64_t json_end = 20 + json_length;
    if (json_end > length) fail("the JSON chunk runs past the end of the file");
    if (json_end + 8 <= length && read_le32(&bytes[json_end + 4]) == 0x004E4942u) {
        const uint64_t bin_length = read_le32(&bytes[json_end]);
        if (json_end + 8 + bin_length > length) fail("the BIN chunk runs past the end of the file");
    }
}

// Images whose checks passed during parsing, decoded after it on all cores (a scene's textures
// are independent, and decoding them one after another dominates loading a textured scene).
struct DeferredImages {
    const tinygltf::Model* model = nullptr;
    struct Pending {
        int index;
        int req_width, req_height;
        std::vector<unsigned char> bytes;
    };
    std::vector<Pending> pending;
};

// Image decoder handed to tinygltf: checks what tinygltf does not (an image's bufferView lies in
// its buffer; the PNG header's size is sane) before the decode allocates anything, and keeps the
// bytes for decode_deferred_images.
bool load_image_checked(tinygltf::Image* image, const int image_index, std::string* err, std::string*,
                        int req_width, int req_height, const unsigned char* bytes, int size,
                        void* user_data) {
    auto* deferred = static_cast<DeferredImages*>(user_data);
    const tinygltf::Model* model = deferred->model;
    const std::string what = "image " + std::to_string(image_index);
    if (image->bufferView >= 0) {
        const size_t view_index = size_t(image->bufferView);
        bool in_range = model && view_index < model->bufferViews.size();
        if (in_range) {
            const tinygltf::BufferView& view = model->bufferViews[view_index];
            in_range = view.buffer >= 0 && size_t(view.buffer) < model->buffers.size() && view.byteLength > 0;
            if (in_range) {
                const size_t buffer_size = model->buffers[size_t(view.buffer)].data.size();
                in_range = view.byteOffset <= buffer_size && view.byteLength <= buffer_size - view.byteOffset;
            }
        }
        if (!in_range) {
            if (err)
                *err += what + ": its bufferView " + std::to_string(view_index) +
                        " is out of range of its buffer\n";
            return false;
        }
    }
    if (bytes == nullptr || size <= 0) {
        if (err) *err += what + ": no image data\n";
        return false;
    }
    static const unsigned char kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
    if (size >= 24 && std::memcmp(bytes, kPngSignature, 8) == 0 && std::memcmp(bytes + 12, "IHDR", 4) == 0) {
        const uint32_t width = read_be32(bytes + 16), height = read_be32(bytes + 20);
        if (width == 0 || height == 0 || width > uint32_t(kMaxTextureSize) ||
            height > uint32_t(kMaxTextureSize)) {
            if (err) {
                *err += what + ": " + std::to_string(width) + " x " + std::to_string(height) +
                        " pixels, outside 1 x 1 .. " + std::to_string(kMaxTextureSize) + " x " +
                        std::to_string(kMaxTextureSize) + "\n";
            }
            return false;
        }
    }
    deferred->pending.push_back(
        {image_index, req_width, req_height, std::vector<unsigned char>(bytes, bytes + size)});
    return true;
}

// Decodes the deferred images into model.images, in parallel; the first failure (in image order)
// throws, naming the file. The decoder's warnings go to `warnings`.
void decode_deferred_images(const std::string& path, DeferredImages& deferred, tinygltf::Model& model,
                            std::vector<std::string>& warnings) {
    struct Decoded {
        bool ok = false;
        std::string err, warn;
    };
    std::vector<std::future<Decoded>> decodes;
    for (DeferredImages::Pending& p : deferred.pending) {
        if (p.index < 0 || size_t(p.index) >= model.images.size())
            throw Error(path + ": image " + std::to_string(p.index) + " is not in the file's images");
        tinygltf::Image* image = &model.images[size_t(p.index)];
        decodes.push_back(std::async(std::launch::async, [image, &p] {
            Decoded d;
            d.ok = tinygltf::LoadImageData(image, p.index, &d.err, &d.warn, p.req_width, p.req_height,
                                           p.bytes.data(), int(p.bytes.size()), nullptr);
            return d;
        }));
    }
    std::string first_error;
    for (auto& decode : decodes) {
        const Decoded d = decode.get();
        if (!one_line(d.warn).empty()) warnings.push_back(path + ": " + one_line(d.warn));
        if (!d.ok && first_error.empty())
            first_error = one_line(d.err.empty() ? "an image could not be decoded" : d.err);
    }
    if (!first_error.empty()) throw Error(path + ": " + first_error);
}

// `path` names the file in messages and gives the extension; buffers and images with relative
// URIs are looked up in base_dir.
tinygltf::Model parse_gltf(const std::string& path, const std::vector<unsigned char>& bytes,
                           const std::string& base_dir_or_empty, std::vector<std::string>& warnings) {
    const bool binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
    std::string extension = std::filesystem::path(path).extension().string();
    std::transform(extension.begin(), extension.end(), extension.begin(),
                   [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
    if (extension == ".glb" && !binary) throw Error(path + ": not a GLB file (no 'glTF' magic at its start)");
    if (binary) check_glb_layout(path, bytes);

    std::string base_dir = base_dir_or_empty;
    if (base_dir.empty()) base_dir = ".";
    tinygltf::Model model;
    tinygltf::TinyGLTF parser;
    DeferredImages deferred;
    deferred.model = &model;
    parser.SetImageLoader(&load_image_checked, &deferred);
    std::string err, warn;
    bool ok = false;
    try {
        ok = binary ? parser.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(),
                                                  static_cast<unsigned int>(bytes.size()), base_dir)
                    : parser.LoadASCIIFromString(&model, &err, &warn,
                                                 reinterpret_cast<const char*>(bytes.data()),
                                                 static_cast<unsigned int>(bytes.size()), base_dir);
    } catch (const std::bad_alloc&) {
        throw Error(path + ": out of memory while parsing");
    } catch (const std::exception& e) {
        err = e.what();
        ok = false;
    }
    if (!ok) {
        const std::string problem = one_line(err);
        throw Error(path + ": " + (problem.empty() ? "tinygltf could not parse the file" : problem));
    }
    decode_deferred_images(path, deferred, model, warnings);
    if (!one_line(err).empty()) warnings.push_back(path + ": " + one_line(err));
    if (!one_line(warn).empty()) warnings.push_back(path + ": " + one_line(warn));
    return model;
}

int component_size(int component_type) {
    switch (component_type) {
        case TINYGLTF_COMPONENT_TYPE_BYTE:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            return 1;
        case TINYGLTF_COMPONENT_TYPE_SHORT:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
            return 2;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
        case TINYGLTF_COMPONENT_TYPE_FLOAT:
            return 4;
        default:
            return 0;  // INT and DOUBLE are not glTF component types
    }
}

// Accessor types: their names, and their components as a vertex attribute (0: matrices, which
// are not vertex attributes).
struct AccessorType {
    int type;
    const char* name;
    int components;
};
constexpr AccessorType kAccessorTypes[] = {
    {TINYGLTF_TYPE_SCALAR, "SCALAR", 1}, {TINYGLTF_TYPE_VEC2, "VEC2", 2}, {TINYGLTF_TYPE_VEC3, "VEC3", 3},
    {TINYGLTF_TYPE_VEC4, "VEC4", 4},     {TINYGLTF_TYPE_MAT2, "MAT2", 0}, {TINYGLTF_TYPE_MAT3, "MAT3", 0},
    {TINYGLTF_TYPE_MAT4, "MAT4", 0}};

const AccessorType* accessor_type(int type) {
    for (const AccessorType& t : kAccessorTypes)
        if (t.type == type) return &t;
    return nullptr;
}

int component_count(int type) {
    const AccessorType* t = accessor_type(type);
    return t ? t->components : 0;
}

const char* type_name(int type) {
    const AccessorType* t = accessor_type(type);
    return t ? t->name : "unknown type";
}

// One component of type T; normalized integers per CONVENTIONS.md: max(c/127, -1), c/255,
// max(c/32767, -1), c/65535.
template <typename T>
float component_value(const unsigned char* bytes, bool normalized) {
    T value;
    std::memcpy(&value, bytes, sizeof value);
    const float f = static_cast<float>(value);
    if (!normalized || !std::is_integral_v<T>) return f;
    const float scale = static_cast<float>(std::numeric_limits<T>::max());
    return std::is_signed_v<T> ? std::max(f / scale, -1.0f) : f / scale;
}

float component_as_float(const unsigned char* bytes, int component_type, bool normalized) {
    switch (component_type) {
        case TINYGLTF_COMPONENT_TYPE_BYTE:
            return component_value<int8_t>(bytes, normalized);
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            return component_value<uint8_t>(bytes, normalized);
        case TINYGLTF_COMPONENT_TYPE_SHORT:
            return component_value<int16_t>(bytes, normalized);
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
            return component_value<uint16_t>(bytes, normalized);
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
            return component_value<uint32_t>(bytes, false);  // never normalized in glTF
        default:
            return component_value<float>(bytes, false);
    }
}

uint32_t component_as_uint(const unsigned char* bytes, int component_type) {
    switch (component_type) {
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            return bytes[0];
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            uint16_t value;
            std::memcpy(&value, bytes, 2);
            return value;
        }
        default: {
            uint32_t value;
            std::memcpy(&value, bytes, 4);
            return value;
        }
    }
}

bool is_finite(const glm::vec3& p) {
    return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

WrapMode wrap_mode(int gl_wrap) {
    if (gl_wrap == TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE) return WrapMode::ClampToEdge;
    if (gl_wrap == TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT) return WrapMode::MirroredRepeat;
    return WrapMode::Repeat;
}

Filter filter_mode(int gl_filter, Filter fallback) {
    static const std::pair<int, Filter> filters[] = {
        {TINYGLTF_TEXTURE_FILTER_NEAREST, Filter::Nearest},
        {TINYGLTF_TEXTURE_FILTER_LINEAR, Filter::Linear},
        {TINYGLTF_TEXTURE_FILTER_NEAREST_MIPMAP_NEAREST, Filter::NearestMipmapNearest},
        {TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_NEAREST, Filter::LinearMipmapNearest},
        {TINYGLTF_TEXTURE_FILTER_NEAREST_MIPMAP_LINEAR, Filter::NearestMipmapLinear},
        {TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR, Filter::LinearMipmapLinear}};
    for (const auto& [gl, filter] : filters)
        if (gl == gl_filter) return filter;
    return fallback;  // -1: not given
}

double number_or(const tinygltf::Value& object, const char* key, double fallback) {
    if (!object.IsObject() || !object.Has(key)) return fallback;
    const tinygltf::Value& value = object.Get(key);
    return value.IsNumber() ? value.GetNumberAsDouble() : fallback;
}

// KHR_texture_transform of the base colour texture, baked into the mesh's texture coordinates
// (an affine map commutes with interpolation, so this equals applying it per fragment).
struct UvTransform {
    bool present = false;
    double offset[2] = {0.0, 0.0};
    double rotation = 0.0;
    double scale[2] = {1.0, 1.0};

    // uv' = T * R * S * uv, with R as the extension's reference implementations use it.
    glm::vec2 apply(glm::vec2 uv) const {
        const double su = scale[0] * uv.x, sv = scale[1] * uv.y;
        const double c = std::cos(rotation), s = std::sin(rotation);
        return glm::vec2(static_cast<float>(c * su + s * sv + offset[0]),
                         static_cast<float>(-s * su + c * sv + offset[1]));
    }
};

struct PrimitiveAttributes {
    std::vector<glm::vec3> positions, normals;
    // Base colour, emissive, metallicRoughness, normal and occlusion slots (kMaterialUvSlots).
    std::vector<glm::vec2> texcoords[5];
    std::vector<glm::vec2> untransformed_texcoords;  // base colour slot, when it has a transform
    std::vector<glm::vec4> colors;
    std::vector<glm::vec4> tangents;    // TANGENT, w forced to +-1
    std::vector<glm::uvec4> joints[2];  // JOINTS_0, JOINTS_1
    std::vector<glm::vec4> weights[2];  // WEIGHTS_0, WEIGHTS_1
    std::vector<MorphTarget> targets;
};

class SceneBuilder {
  public:
    SceneBuilder(const std::string& path, const tinygltf::Model& model, Scene& scene)
        : path_(path), model_(model), scene_(scene) {}

    void build() {
        check_extensions();
        material_ids_.assign(model_.materials.size(), kNotConverted);
        material_uv_.assign(model_.materials.size(), MaterialUv{});
        texture_ids_.assign(model_.textures.size(), kNotConverted);
        mesh_primitives_.assign(model_.meshes.size(), {});
        mesh_converted_.assign(model_.meshes.size(), 0);
        const std::vector<int> roots = scene_roots();
        scene_.roots = roots;
        convert_nodes();
        convert_skins();
        walk_nodes(roots);
        if (scene_.primitive_count() == 0) fail("the scene has no triangles, lines or points to draw");
        convert_animations();
        // The rest pose: the same posing as at any time, with no channel applied.
        pose_scene(scene_, kRestPose, 0.0f);
    }

  private:
    static constexpr int kNotConverted = -2;
    static constexpr int kMat4Components = 16;

    // How one texture slot of a material reads its UVs.
    struct SlotUv {
        int texcoord = -1;                    // TEXCOORD_n the slot samples, -1 without a texture
        int texcoord_without_transform = -1;  // textureInfo.texCoord, before KHR_texture_transform
        UvTransform transform;
    };
    // Base colour, emissive, metallicRoughness, normal, occlusion: the slots a mesh bakes UVs for.
    static constexpr int kMaterialUvSlots = 5;
    struct MaterialUv {
        SlotUv slot[kMaterialUvSlots];
    };

    [[noreturn]] void fail(const std::string& problem) const { throw Error(path_ + ": " + problem); }
    void warn(const std::string& message) { scene_.warnings.push_back(path_ + ": " + message); }

    static std::string quoted_or_index(const char* kind, const std::string& name, size_t index) {
        return std::string(kind) + (name.empty() ? " " + std::to_string(index) : " '" + name + "'");
    }

    void check_extensions() {
        std::vector<std::string> unsupported_required, ignored_used;
        for (const std::string& name : model_.extensionsRequired) {
            if (!is_supported_extension(name)) unsupported_required.push_back(name);
        }
        if (!unsupported_required.empty()) {
            fail("requires unsupported extension" +
                 std::string(unsupported_required.size() > 1 ? "s " : " ") +
                 join(unsupported_required, ", "));
        }
        for (const std::string& name : model_.extensionsUsed) {
            if (!is_supported_extension(name) &&
                std::find(ignored_used.begin(), ignored_used.end(), name) == ignored_used.end()) {
                ignored_used.push_back(name);
            }
        }
        if (!ignored_used.empty()) {
            warn("ignoring unsupported extension" + std::string(ignored_used.size() > 1 ? "s " : " ") +
                 join(ignored_used, ", "));
        }
    }

    // ---- node hierarchy -------------------------------------------------------------------------

    std::vector<int> scene_roots() {
        const size_t node_count = model_.nodes.size();
        std::vector<int> parent_count(node_count, 0);
        for (size_t n = 0; n < node_count; ++n) {
            for (int child : model_.nodes[n].children) {
                if (child < 0 || size_t(child) >= node_count) {
                    fail("node " + std::to_string(n) + ": child " + std::to_string(child) +
                         " does not exist");
                }
                // Several parents would make the hierarchy a graph whose walk can explode.
                if (++parent_count[size_t(child)] > 1) {
                    fail("node " + std::to_string(child) + " is the child of more than one node");
                }
            }
        }
        std::vector<int> roots;
        const tinygltf::Scene* chosen = nullptr;
        if (model_.defaultScene >= 0) {
            if (size_t(model_.defaultScene) >= model_.scenes.size()) {
                fail("default scene " + std::to_string(model_.defaultScene) +
                     " does not exist (the file has " + std::to_string(model_.scenes.size()) + " scenes)");
            }
            chosen = &model_.scenes[size_t(model_.defaultScene)];
        } else if (!model_.scenes.empty()) {
            chosen = &model_.scenes[0];
        }
        if (chosen) {
            for (int root : chosen->nodes) {
                if (root < 0 || size_t(root) >= node_count)
                    fail("scene node " + std::to_string(root) + " does not exist");
                roots.push_back(root);
            }
        } else {
            for (size_t n = 0; n < node_count; ++n) {
                if (parent_count[n] == 0) roots.push_back(int(n));
            }
        }
        return roots;
    }

    // Every node of the file as written (Scene::nodes has the file's node indices), its
    // transform checked; cameras and lights are attached when the walk reaches them.
    void convert_nodes() {
        const size_t node_count = model_.nodes.size();
        scene_.nodes.assign(node_count, Node{});
        for (size_t n = 0; n < node_count; ++n) {
            const tinygltf::Node& source = model_.nodes[n];
            Node& node = scene_.nodes[n];
            node.name = source.name;
            node.children = source.children;  // checked by scene_roots
            node.mesh = source.mesh;
            node.skin = source.skin;
            for (double w : source.weights) node.weights.push_back(static_cast<float>(w));
            set_local_transform(n, node);
        }
        for (size_t n = 0; n < node_count; ++n)
            for (int child : scene_.nodes[n].children) scene_.nodes[size_t(child)].parent = int(n);
    }

    void set_local_transform(size_t node_index, Node& out) const {
        const tinygltf::Node& node = model_.nodes[node_index];
        const std::string what = "node " + std::to_string(node_index);
        if (!node.matrix.empty()) {
            if (node.matrix.size() != 16)
                fail(what + ": matrix has " + std::to_string(node.matrix.size()) + " elements, not 16");
            for (int column = 0; column < 4; ++column) {
                for (int row = 0; row < 4; ++row)
                    out.matrix[column][row] = static_cast<float>(node.matrix[size_t(column * 4 + row)]);
            }
            out.has_matrix = true;
            return;
        }
        auto check_size = [&](const std::vector<double>& values, size_t expected, const char* name) {
            if (!values.empty() && values.size() != expected) {
                fail(what + ": " + name + " has " + std::to_string(values.size()) + " elements, not " +
                     std::to_string(expected));
            }
        };
        check_size(node.translation, 3, "translation");
        check_size(node.rotation, 4, "rotation");
        check_size(node.scale, 3, "scale");
        if (!node.translation.empty()) {
            out.translation =
                glm::vec3(static_cast<float>(node.translation[0]), static_cast<float>(node.translation[1]),
                          static_cast<float>(node.translation[2]));
        }
        if (!node.rotation.empty()) {
            // glTF stores x, y, z, w; glm::quat takes w first.
            glm::quat rotation(static_cast<float>(node.rotation[3]), static_cast<float>(node.rotation[0]),
                               static_cast<float>(node.rotation[1]), static_cast<float>(node.rotation[2]));
            const float length = glm::length(rotation);
            if (length > 0.0f && std::isfinite(length)) out.rotation = rotation / length;
        }
        if (!node.scale.empty()) {
            out.scale = glm::vec3(static_cast<float>(node.scale[0]), static_cast<float>(node.scale[1]),
                                  static_cast<float>(node.scale[2]));
        }
    }

    // Depth first, children in declared order, without recursion (chains can be deep).
    void walk_nodes(const std::vector<int>& roots) {
        struct Pending {
            int node;
        };
        std::vector<char> on_path(model_.nodes.size(), 0), visited(model_.nodes.size(), 0);
        for (int root : roots) {
            std::vector<Pending> stack{{root}};
            std::vector<int> path;  // the ancestors of the node being visited, for cycle detection
            std::vector<size_t> path_stack_size;
            while (!stack.empty()) {
                const Pending pending = stack.back();
                stack.pop_back();
                // Leave the subtrees this entry is not part of.
                while (!path.empty() && stack.size() < path_stack_size.back()) {
                    on_path[size_t(path.back())] = 0;
                    path.pop_back();
                    path_stack_size.pop_back();
                }
                const size_t n = size_t(pending.node);
                if (on_path[n]) fail("node " + std::to_string(n) + " is its own ancestor");
                // A scene listing a node twice, or listing a child, would draw it twice; visiting
                // each node once also bounds the walk by the node count.
                if (visited[n]) {
                    warn("node " + std::to_string(n) +
                         " is reached more than once from the scene; drawn once");
                    continue;
                }
                visited[n] = 1;
                visit_node(n);
                const tinygltf::Node& node = model_.nodes[n];
                if (node.children.empty()) continue;
                on_path[n] = 1;
                path.push_back(int(n));
                path_stack_size.push_back(stack.size());
                for (auto child = node.children.rbegin(); child != node.children.rend(); ++child) {
                    stack.push_back({*child});
                }
            }
            for (int n : path) on_path[size_t(n)] = 0;
        }
    }

    // The node's draws (one per primitive, per instance when instanced), camera and light, in
    // draw order; pose_scene places them.
    void visit_node(size_t node_index) {
        const tinygltf::Node& node = model_.nodes[node_index];
        const std::string what = "node " + std::to_string(node_index);
        if (node.mesh >= 0) {
            if (size_t(node.mesh) >= model_.meshes.size())
                fail(what + ": mesh " + std::to_string(node.mesh) + " does not exist");
            const size_t mesh_index = size_t(node.mesh);
            if (!mesh_converted_[mesh_index]) convert_mesh(mesh_index);
            Node& out = scene_.nodes[node_index];
            out.instances = read_instances(node_index);
            const int instance_count = out.instances.empty() ? 1 : int(out.instances.size());
            for (int instance = 0; instance < instance_count; ++instance) {
                for (int mesh_id : mesh_primitives_[mesh_index]) {
                    if (mesh_id < 0) continue;
                    Draw draw(mesh_id, glm::mat4(1.0f));
                    draw.node = int(node_index);
                    draw.instance = out.instances.empty() ? -1 : instance;
                    scene_.draws.push_back(std::move(draw));
                }
            }
        } else if (node.extensions.count("EXT_mesh_gpu_instancing")) {
            warn(what + ": EXT_mesh_gpu_instancing on a node without a mesh; ignored");
        }
        if (node.camera >= 0) {
            if (size_t(node.camera) >= model_.cameras.size())
                fail(what + ": camera " + std::to_string(node.camera) + " does not exist");
            add_camera(size_t(node.camera), node_index);
        }
        const auto lights = node.extensions.find("KHR_lights_punctual");
        if (lights != node.extensions.end() && lights->second.IsObject() && lights->second.Has("light")) {
            const tinygltf::Value& light = lights->second.Get("light");
            const int light_index = light.IsNumber() ? light.GetNumberAsInt() : -1;
            if (light_index < 0 || size_t(light_index) >= model_.lights.size()) {
                fail(what + ": KHR_lights_punctual light " + std::to_string(light_index) + " does not exist");
            }
            add_light(size_t(light_index), node_index);
        }
    }

    void add_camera(size_t camera_index, size_t node_index) {
        const tinygltf::Camera& source = model_.cameras[camera_index];
        Camera camera;
        camera.name = source.name;
        camera.node = int(node_index);
        if (source.type == "orthographic") {
            camera.type = Camera::Type::Orthographic;
            camera.xmag = static_cast<float>(source.orthographic.xmag);
            camera.ymag = static_cast<float>(source.orthographic.ymag);
            camera.znear = static_cast<float>(source.orthographic.znear);
            camera.zfar = static_cast<float>(source.orthographic.zfar);
        } else if (source.type == "perspective") {
            camera.type = Camera::Type::Perspective;
            camera.yfov = static_cast<float>(source.perspective.yfov);
            camera.aspect = static_cast<float>(source.perspective.aspectRatio);
            camera.znear = static_cast<float>(source.perspective.znear);
            camera.zfar = static_cast<float>(source.perspective.zfar);
        } else {
            return warn_unknown_type("camera", source.name, camera_index, source.type);
        }
        scene_.nodes[node_index].camera = int(scene_.cameras.size());
        scene_.cameras.push_back(camera);
    }

    void warn_unknown_type(const char* what, const std::string& name, size_t index, const std::string& type) {
        warn(quoted_or_index(what, name, index) + " has unknown type '" + type + "'; ignored");
    }

    void add_light(size_t light_index, size_t node_index) {
        const tinygltf::Light& source = model_.lights[light_index];
        Light light;
        light.name = source.name;
        if (source.type == "directional") {
            light.type = Light::Type::Directional;
        } else if (source.type == "point") {
            light.type = Light::Type::Point;
        } else if (source.type == "spot") {
            light.type = Light::Type::Spot;
            light.inner_cone = static_cast<float>(source.spot.innerConeAngle);
            light.outer_cone = static_cast<float>(source.spot.outerConeAngle);
        } else {
            return warn_unknown_type("light", source.name, light_index, source.type);
        }
        if (source.color.size() == 3) {
            light.color = glm::vec3(static_cast<float>(source.color[0]), static_cast<float>(source.color[1]),
                                    static_cast<float>(source.color[2]));
        }
        light.intensity = static_cast<float>(source.intensity);
        light.range = static_cast<float>(source.range);
        light.node = int(node_index);
        scene_.nodes[node_index].light = int(scene_.lights.size());
        scene_.lights.push_back(light);
    }

    // ---- skins, instancing and animations -------------------------------------------------------

    // Accessor `index` as `components` floats per element: FLOAT, or where allowed (rotations and
    // morph weights) normalized 8- and 16-bit integers, converted.
    std::vector<float> read_floats(int index, const std::string& owner, int components,
                                   bool normalized_integers_allowed) const {
        const tinygltf::Accessor& a = accessor(index, owner);
        const int type = a.componentType;
        if (type != TINYGLTF_COMPONENT_TYPE_FLOAT &&
            !(normalized_integers_allowed && a.normalized &&
              (type == TINYGLTF_COMPONENT_TYPE_BYTE || type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
               type == TINYGLTF_COMPONENT_TYPE_SHORT || type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT))) {
            fail("accessor " + std::to_string(index) + " (" + owner + "): component type " +
                 std::to_string(type) + " where FLOAT" +
                 (normalized_integers_allowed ? " or normalized 8- or 16-bit integers are" : " is") +
                 " expected");
        }
        const int size = component_size(type);
        const bool normalized = a.normalized;
        std::vector<float> result;
        visit_accessor(
            index, owner, components, [&](size_t count) { result.assign(count * size_t(components), 0.0f); },
            [&](size_t element, const unsigned char* bytes) {
                for (int c = 0; c < components; ++c) {
                    result[element * size_t(components) + size_t(c)] =
                        component_as_float(bytes + c * size, type, normalized);
                }
            });
        return result;
    }

    void convert_skins() {
        const size_t node_count = model_.nodes.size();
        for (size_t k = 0; k < model_.skins.size(); ++k) {
            const tinygltf::Skin& source = model_.skins[k];
            const std::string what = quoted_or_index("skin", source.name, k);
            Skin skin;
            skin.name = source.name;
            if (source.joints.empty()) fail(what + ": no joints");
            for (int joint : source.joints) {
                if (joint < 0 || size_t(joint) >= node_count)
                    fail(what + ": joint node " + std::to_string(joint) + " does not exist");
                skin.joints.push_back(joint);
            }
            if (source.skeleton >= 0 && size_t(source.skeleton) >= node_count)
                fail(what + ": skeleton node " + std::to_string(source.skeleton) + " does not exist");
            skin.skeleton = source.skeleton;
            if (source.inverseBindMatrices >= 0) {
                const std::vector<float> matrices = read_floats(
                    source.inverseBindMatrices, what + " inverseBindMatrices", kMat4Components, false);
                if (matrices.size() / 16 < skin.joints.size()) {
                    fail(what + ": inverseBindMatrices has " + std::to_string(matrices.size() / 16) +
                         " matrices for " + std::to_string(skin.joints.size()) + " joints");
                }
                for (size_t j = 0; j < skin.joints.size(); ++j) {
                    glm::mat4 m;
                    std::memcpy(&m[0][0], &matrices[j * 16], sizeof m);  // both column-major
                    for (int c = 0; c < 16; ++c) {
                        if (!std::isfinite(matrices[j * 16 + size_t(c)]))
                            fail(what + ": inverse bind matrix " + std::to_string(j) + " is not finite");
                    }
                    skin.inverse_bind.push_back(m);
                }
            } else {
                skin.inverse_bind.assign(skin.joints.size(), glm::mat4(1.0f));
            }
            scene_.skins.push_back(std::move(skin));
        }
        for (size_t n = 0; n < node_count; ++n) {
            const int skin = model_.nodes[n].skin;
            if (skin >= 0 && size_t(skin) >= scene_.skins.size())
                fail("node " + std::to_string(n) + ": skin " + std::to_string(skin) + " does not exist");
            if (skin >= 0 && model_.nodes[n].mesh < 0)
                warn("node " + std::to_string(n) + " has a skin but no mesh; the skin is unused");
        }
    }

    // EXT_mesh_gpu_instancing of a node: each instance's T * R * S (the attributes it lacks are
    // the identity's); empty when the node has no such extension.
    std::vector<glm::mat4> read_instances(size_t node_index) {
        const tinygltf::Node& node = model_.nodes[node_index];
        const auto extension = node.extensions.find("EXT_mesh_gpu_instancing");
        if (extension == node.extensions.end()) return {};
        const std::string what = "node " + std::to_string(node_index) + " EXT_mesh_gpu_instancing";
        const tinygltf::Value& ext = extension->second;
        if (!ext.IsObject() || !ext.Has("attributes") || !ext.Get("attributes").IsObject())
            fail(what + ": no \"attributes\" object");
        const tinygltf::Value& attributes = ext.Get("attributes");
        const char* const names[3] = {"TRANSLATION", "ROTATION", "SCALE"};
        std::vector<float> values[3];
        size_t count = 0;
        bool any = false;
        for (int a = 0; a < 3; ++a) {
            if (!attributes.Has(names[a])) continue;
            const tinygltf::Value& index = attributes.Get(names[a]);
            if (!index.IsNumber()) fail(what + ": " + names[a] + " is not an accessor index");
            const int components = a == 1 ? 4 : 3;
            values[a] = read_floats(index.GetNumberAsInt(), what + " " + names[a], components, a == 1);
            const size_t n = values[a].size() / size_t(components);
            if (any && n != count) {
                fail(what + ": " + names[a] + " has " + std::to_string(n) +
                     " instances where the others have " + std::to_string(count));
            }
            count = n;
            any = true;
        }
        if (!any) fail(what + ": none of TRANSLATION, ROTATION and SCALE is given");
        if (count == 0) fail(what + ": zero instances");
        std::vector<glm::mat4> instances(count);
        for (size_t i = 0; i < count; ++i) {
            Node local;
            if (!values[0].empty()) local.translation = glm::make_vec3(&values[0][i * 3]);
            if (!values[1].empty()) {
                const float* q = &values[1][i * 4];
                const glm::quat rotation(q[3], q[0], q[1], q[2]);
                const float length = glm::length(rotation);
                if (length > 0.0f && std::isfinite(length)) local.rotation = rotation / length;
            }
            if (!values[2].empty()) local.scale = glm::make_vec3(&values[2][i * 3]);
            instances[i] = node_local_matrix(local);
            for (int c = 0; c < 4; ++c) {
                if (!is_finite(glm::vec3(instances[i][c])) || !std::isfinite(instances[i][c][3]))
                    fail(what + ": instance " + std::to_string(i) + " has a non-finite transform");
            }
        }
        return instances;
    }

    // Morph targets of a glTF node's mesh (its first primitive's; glTF asks every primitive to
    // have the same number).
    size_t morph_target_count(int node) const {
        const int mesh = model_.nodes[size_t(node)].mesh;
        if (mesh < 0 || size_t(mesh) >= model_.meshes.size() ||
            model_.meshes[size_t(mesh)].primitives.empty())
            return 0;
        return model_.meshes[size_t(mesh)].primitives[0].targets.size();
    }

    void convert_animations() {
        for (size_t a = 0; a < model_.animations.size(); ++a) {
            const tinygltf::Animation& source = model_.animations[a];
            const std::string what = quoted_or_index("animation", source.name, a);
            Animation animation;
            animation.name = source.name;
            // Each channel decides how many components its sampler's keys have.
            std::vector<int> sampler_components(source.samplers.size(), 0);
            std::vector<int> sampler_channel(source.samplers.size(), -1);
            for (size_t c = 0; c < source.channels.size(); ++c) {
                const tinygltf::AnimationChannel& channel = source.channels[c];
                const std::string channel_what = what + " channel " + std::to_string(c);
                if (channel.sampler < 0 || size_t(channel.sampler) >= source.samplers.size())
                    fail(channel_what + ": sampler " + std::to_string(channel.sampler) + " does not exist");
                if (channel.target_node < 0) continue;  // no target: ignored, as glTF allows
                if (size_t(channel.target_node) >= model_.nodes.size())
                    fail(channel_what + ": target node " + std::to_string(channel.target_node) +
                         " does not exist");
                AnimationChannel out;
                out.node = channel.target_node;
                out.sampler = channel.sampler;
                int components = 0;
                if (channel.target_path == "translation") {
                    out.path = AnimationChannel::Path::Translation, components = 3;
                } else if (channel.target_path == "rotation") {
                    out.path = AnimationChannel::Path::Rotation, components = 4;
                } else if (channel.target_path == "scale") {
                    out.path = AnimationChannel::Path::Scale, components = 3;
                } else if (channel.target_path == "weights") {
                    out.path = AnimationChannel::Path::Weights;
                    components = int(morph_target_count(out.node));
                    if (components == 0) {
                        fail(channel_what + ": animates the weights of node " + std::to_string(out.node) +
                             ", whose mesh has no morph targets");
                    }
                } else {
                    warn(channel_what + ": target path '" + channel.target_path +
                         "' is not supported; ignored");
                    continue;
                }
                if (scene_.nodes[size_t(out.node)].has_matrix &&
                    out.path != AnimationChannel::Path::Weights) {
                    fail(channel_what + ": animates node " + std::to_string(out.node) +
                         ", which has a matrix (glTF allows only TRS on animated nodes)");
                }
                int& known = sampler_components[size_t(out.sampler)];
                if (known != 0 && known != components) {
                    fail(channel_what + ": sampler " + std::to_string(out.sampler) + " drives channel " +
                         std::to_string(sampler_channel[size_t(out.sampler)]) + " with " +
                         std::to_string(known) + " components and this one with " +
                         std::to_string(components));
                }
                known = components;
                sampler_channel[size_t(out.sampler)] = int(c);
                animation.channels.push_back(out);
            }
            bool any_key = false;
            for (size_t k = 0; k < source.samplers.size(); ++k) {
                const tinygltf::AnimationSampler& sampler = source.samplers[k];
                const std::string sampler_what = what + " sampler " + std::to_string(k);
                AnimationSampler out;
                if (sampler.interpolation == "STEP") {
                    out.interpolation = AnimationSampler::Interpolation::Step;
                } else if (sampler.interpolation == "CUBICSPLINE") {
                    out.interpolation = AnimationSampler::Interpolation::CubicSpline;
                } else if (sampler.interpolation == "LINEAR" || sampler.interpolation.empty()) {
                    out.interpolation = AnimationSampler::Interpolation::Linear;
                } else {
                    fail(sampler_what + ": unknown interpolation '" + sampler.interpolation + "'");
                }
                out.components = sampler_components[k];
                if (out.components == 0) {  // drives no channel: kept so indices stay, never sampled
                    animation.samplers.push_back(std::move(out));
                    continue;
                }
                out.times = read_floats(sampler.input, sampler_what + " input", 1, false);
                if (out.times.empty()) fail(sampler_what + ": input has no keys");
                for (size_t t = 0; t < out.times.size(); ++t) {
                    if (!std::isfinite(out.times[t]))
                        fail(sampler_what + ": input time " + std::to_string(t) + " is not finite");
                    if (t > 0 && !(out.times[t] > out.times[t - 1])) {
                        fail(sampler_what + ": input times are not strictly increasing (key " +
                             std::to_string(t) + ": " + format_number(out.times[t]) + " after " +
                             format_number(out.times[t - 1]) + ")");
                    }
                }
                const bool weights = animation_path_of(animation, int(k)) == AnimationChannel::Path::Weights;
                const bool rotation =
                    animation_path_of(animation, int(k)) == AnimationChannel::Path::Rotation;
                // Weights are scalars, out.components of them per key; the others vectors.
                std::vector<float> values = read_floats(sampler.output, sampler_what + " output",
                                                        weights ? 1 : out.components, weights || rotation);
                const size_t per_key =
                    size_t(out.components) *
                    (out.interpolation == AnimationSampler::Interpolation::CubicSpline ? 3 : 1);
                if (values.size() != out.times.size() * per_key) {
                    const size_t elements = weights ? values.size() : values.size() / size_t(out.components);
                    const size_t expected =
                        out.times.size() * per_key / (weights ? 1 : size_t(out.components));
                    fail(sampler_what + ": output has " + std::to_string(elements) + " elements where its " +
                         std::to_string(out.times.size()) + " keys need " + std::to_string(expected) +
                         (out.interpolation == AnimationSampler::Interpolation::CubicSpline
                              ? " (CUBICSPLINE: in-tangent, value and out-tangent per key)"
                              : ""));
                }
                for (size_t v = 0; v < values.size(); ++v) {
                    if (!std::isfinite(values[v]))
                        fail(sampler_what + ": output value " + std::to_string(v) + " is not finite");
                }
                out.values = std::move(values);
                animation.start = any_key ? std::min(animation.start, out.times.front()) : out.times.front();
                animation.end = any_key ? std::max(animation.end, out.times.back()) : out.times.back();
                any_key = true;
                animation.samplers.push_back(std::move(out));
            }
            scene_.animations.push_back(std::move(animation));
        }
    }

    static AnimationChannel::Path animation_path_of(const Animation& animation, int sampler) {
        for (const AnimationChannel& channel : animation.channels)
            if (channel.sampler == sampler) return channel.path;
        return AnimationChannel::Path::Translation;
    }

    static std::string format_number(float value) {
        std::ostringstream text;
        text << value;
        return text.str();
    }

    // ---- accessors ------------------------------------------------------------------------------

    // Start of `count` elements of `element_size` bytes, `stride` apart, at `offset` in a
    // bufferView; every byte is checked to lie inside the view and the view inside its buffer.
    const unsigned char* checked_view_bytes(int view_index, uint64_t offset, uint64_t count,
                                            uint64_t element_size, uint64_t stride,
                                            const std::string& owner) const {
        if (view_index < 0 || size_t(view_index) >= model_.bufferViews.size()) {
            fail(owner + ": bufferView " + std::to_string(view_index) + " does not exist");
        }
        const tinygltf::BufferView& view = model_.bufferViews[size_t(view_index)];
        const std::string view_name = "bufferView " + std::to_string(view_index);
        if (view.buffer < 0 || size_t(view.buffer) >= model_.buffers.size()) {
            fail(view_name + ": buffer " + std::to_string(view.buffer) + " does not exist");
        }
        const uint64_t buffer_size = model_.buffers[size_t(view.buffer)].data.size();
        if (view.byteOffset > buffer_size || view.byteLength > buffer_size - view.byteOffset) {
            fail(view_name + ": bytes [" + std::to_string(view.byteOffset) + ", " +
                 std::to_string(uint64_t(view.byteOffset) + view.byteLength) +
                 ") are out of range of buffer " + std::to_string(view.buffer) + " (" +
                 std::to_string(buffer_size) + " bytes)");
        }
        if (count == 0) return nullptr;
        uint64_t span = 0, end = 0;
        const bool overflow = __builtin_mul_overflow(count - 1, stride, &span) ||
                              __builtin_add_overflow(span, element_size, &span) ||
                              __builtin_add_overflow(span, offset, &end);
        if (overflow || end > view.byteLength) {
            fail(owner + ": needs bytes [" + std::to_string(offset) + ", " +
                 (overflow ? std::string("overflow") : std::to_string(end)) + ") of " + view_name +
                 ", which has " + std::to_string(view.byteLength) + " bytes");
        }
        return model_.buffers[size_t(view.buffer)].data.data() + view.byteOffset + offset;
    }

    const tinygltf::Accessor& accessor(int index, const std::string& owner) const {
        if (index < 0 || size_t(index) >= model_.accessors.size()) {
            fail(owner + ": accessor " + std::to_string(index) + " does not exist");
        }
        return model_.accessors[size_t(index)];
    }

    // Checks the accessor's layout, then calls allocate(count) and store(element, bytes) for each
    // stored element: the dense elements in order, then the sparse substitutions. Elements
    // without a bufferView keep what allocate gave them (zeros).
    template <typename Allocate, typename Store>
    void visit_accessor(int index, const std::string& owner, int expected_components, Allocate&& allocate,
                        Store&& store) const {
        const tinygltf::Accessor& a = accessor(index, owner);
        const std::string what = "accessor " + std::to_string(index) + " (" + owner + ")";
        // kMat4Components asks for MAT4 elements (inverse bind matrices), not a vertex attribute.
        const int components = expected_components == kMat4Components && a.type == TINYGLTF_TYPE_MAT4
                                   ? 16
                                   : component_count(a.type);
        const int size = component_size(a.componentType);
        if (size == 0)
            fail(what + ": component type " + std::to_string(a.componentType) + " is not allowed in glTF");
        if (components == 0 && expected_components != kMat4Components)
            fail(what + ": type " + type_name(a.type) + " is not a vertex attribute type");
        if (components != expected_components) {
            fail(what + ": type " + type_name(a.type) + " where " +
                 type_name(expected_components == 1                 ? TINYGLTF_TYPE_SCALAR
                           : expected_components == kMat4Components ? TINYGLTF_TYPE_MAT4
                                                                    : expected_components) +
                 " is expected");
        }
        if (a.normalized && (a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT ||
                             a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)) {
            fail(what + ": normalized is only allowed for 8- and 16-bit components");
        }
        // Elements backed by a bufferView are bounded by the file; the others only by this.
        if (a.bufferView < 0 && a.count > kMaxUnbackedAccessorElements) {
            fail(what + ": " + std::to_string(a.count) + " elements without a bufferView is too many");
        }
        const uint64_t element_size = uint64_t(components) * uint64_t(size);
        const unsigned char* dense = nullptr;
        uint64_t stride = element_size;
        if (a.bufferView >= 0) {
            if (size_t(a.bufferView) < model_.bufferViews.size()) {
                const size_t view_stride = model_.bufferViews[size_t(a.bufferView)].byteStride;
                if (view_stride != 0) {
                    if (view_stride < element_size) {
                        fail(what + ": byteStride " + std::to_string(view_stride) + " of bufferView " +
                             std::to_string(a.bufferView) + " is smaller than its " +
                             std::to_string(element_size) + "-byte elements");
                    }
                    stride = view_stride;
                }
            }
            dense = checked_view_bytes(a.bufferView, a.byteOffset, a.count, element_size, stride, what);
        }
        size_t sparse_count = 0;
        int index_type = 0;
        uint64_t index_size = 0;
        const unsigned char *sparse_indices = nullptr, *sparse_values = nullptr;
        if (a.sparse.isSparse) {
            if (a.sparse.count < 1 || size_t(a.sparse.count) > a.count) {
                fail(what + ": sparse count " + std::to_string(a.sparse.count) + " is outside 1.." +
                     std::to_string(a.count));
            }
            sparse_count = size_t(a.sparse.count);
            index_type = a.sparse.indices.componentType;
            if (index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
                fail(what + ": sparse indices of component type " + std::to_string(index_type) +
                     " (must be unsigned)");
            }
            if (a.sparse.indices.byteOffset < 0 || a.sparse.values.byteOffset < 0) {
                fail(what + ": negative sparse byteOffset");
            }
            index_size = uint64_t(component_size(index_type));
            sparse_indices =
                checked_view_bytes(a.sparse.indices.bufferView, uint64_t(a.sparse.indices.byteOffset),
                                   sparse_count, index_size, index_size, what + " sparse indices");
            sparse_values =
                checked_view_bytes(a.sparse.values.bufferView, uint64_t(a.sparse.values.byteOffset),
                                   sparse_count, element_size, element_size, what + " sparse values");
        }

        allocate(a.count);
        if (dense) {
            for (size_t i = 0; i < a.count; ++i) store(i, dense + i * stride);
        }
        for (size_t s = 0; s < sparse_count; ++s) {
            const uint32_t target = component_as_uint(sparse_indices + s * index_size, index_type);
            if (target >= a.count) {
                fail(what + ": sparse index " + std::to_string(target) + " out of range for " +
                     std::to_string(a.count) + " elements");
            }
            store(target, sparse_values + s * element_size);
        }
    }

    template <typename Vec>
    std::vector<Vec> read_vectors(int index, const std::string& owner) const {
        constexpr int components = Vec::length();
        const tinygltf::Accessor& a = accessor(index, owner);
        const int type = a.componentType;
        const int size = component_size(type);
        const bool normalized = a.normalized;
        std::vector<Vec> result;
        visit_accessor(
            index, owner, components, [&](size_t count) { result.assign(count, Vec(0.0f)); },
            [&](size_t element, const unsigned char* bytes) {
                for (int c = 0; c < components; ++c) {
                    result[element][c] = component_as_float(bytes + c * size, type, normalized);
                }
            });
        return result;
    }

    // COLOR_0: VEC3 or VEC4, alpha 1 for VEC3.
    std::vector<glm::vec4> read_colors(int index, const std::string& owner) const {
        const tinygltf::Accessor& a = accessor(index, owner);
        const int components = component_count(a.type);
        if (components != 3 && components != 4) {
            fail("accessor " + std::to_string(index) + " (" + owner + "): type " + type_name(a.type) +
                 " where VEC3 or VEC4 is expected");
        }
        const int type = a.componentType;
        const int size = component_size(type);
        const bool normalized = a.normalized;
        std::vector<glm::vec4> result;
        visit_accessor(
            index, owner, components,
            [&](size_t count) {
                result.assign(count, glm::vec4(0.0f, 0.0f, 0.0f, components == 3 ? 1.0f : 0.0f));
            },
            [&](size_t element, const unsigned char* bytes) {
                for (int c = 0; c < components; ++c) {
                    result[element][c] = component_as_float(bytes + c * size, type, normalized);
                }
            });
        return result;
    }

    std::vector<uint32_t> read_indices(int index, const std::string& owner) const {
        const tinygltf::Accessor& a = accessor(index, owner);
        const int type = a.componentType;
        if ((type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
             type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
             type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) ||
            a.normalized) {
            fail("accessor " + std::to_string(index) + " (" + owner +
                 "): indices must be unsigned byte, short or int");
        }
        std::vector<uint32_t> result;
        visit_accessor(
            index, owner, 1, [&](size_t count) { result.assign(count, 0); },
            [&](size_t element, const unsigned char* bytes) {
                result[element] = component_as_uint(bytes, type);
            });
        return result;
    }

    // JOINTS_n: VEC4 of unsigned byte or short (glTF allows no other type).
    std::vector<glm::uvec4> read_joints(int index, const std::string& owner) const {
        const tinygltf::Accessor& a = accessor(index, owner);
        const int type = a.componentType;
        if ((type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
             type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) ||
            a.normalized) {
            fail("accessor " + std::to_string(index) + " (" + owner +
                 "): joint indices must be unsigned byte or unsigned short, not normalized");
        }
        const int size = component_size(type);
        std::vector<glm::uvec4> result;
        visit_accessor(
            index, owner, 4, [&](size_t count) { result.assign(count, glm::uvec4(0u)); },
            [&](size_t element, const unsigned char* bytes) {
                for (int c = 0; c < 4; ++c) result[element][c] = component_as_uint(bytes + c * size, type);
            });
        return result;
    }

    // WEIGHTS_n: VEC4 of float or normalized unsigned byte / short, each finite and >= 0.
    std::vector<glm::vec4> read_weights(int index, const std::string& owner) const {
        const tinygltf::Accessor& a = accessor(index, owner);
        const int type = a.componentType;
        const bool allowed = type == TINYGLTF_COMPONENT_TYPE_FLOAT ||
                             (a.normalized && (type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                                               type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT));
        if (!allowed) {
            fail("accessor " + std::to_string(index) + " (" + owner +
                 "): weights must be float or normalized unsigned byte / short");
        }
        std::vector<glm::vec4> result = read_vectors<glm::vec4>(index, owner);
        for (size_t v = 0; v < result.size(); ++v)
            for (int c = 0; c < 4; ++c)
                if (!(result[v][c] >= 0.0f) || !std::isfinite(result[v][c])) {
                    fail("accessor " + std::to_string(index) + " (" + owner + "): weight " +
                         std::to_string(result[v][c]) + " of vertex " + std::to_string(v) +
                         " is negative or not finite");
                }
        return result;
    }

    // One morph target's displacement: VEC3 of float or normalized signed byte / short, finite.
    std::vector<glm::vec3> read_displacements(int index, const std::string& owner) const {
        const tinygltf::Accessor& a = accessor(index, owner);
        const int type = a.componentType;
        const bool allowed =
            type == TINYGLTF_COMPONENT_TYPE_FLOAT ||
            (a.normalized && (type == TINYGLTF_COMPONENT_TYPE_BYTE || type == TINYGLTF_COMPONENT_TYPE_SHORT));
        if (!allowed) {
            fail("accessor " + std::to_string(index) + " (" + owner +
                 "): displacements must be float or normalized signed byte / short");
        }
        std::vector<glm::vec3> result = read_vectors<glm::vec3>(index, owner);
        for (size_t v = 0; v < result.size(); ++v)
            if (!is_finite(result[v])) {
                fail("accessor " + std::to_string(index) + " (" + owner + "): the displacement of vertex " +
                     std::to_string(v) + " is NaN or infinite");
            }
        return result;
    }

    // ---- materials and textures -----------------------------------------------------------------

    int convert_material(int material_index, const std::string& owner) {
        if (material_index < 0) return -1;
        if (size_t(material_index) >= model_.materials.size()) {
            fail(owner + ": material " + std::to_string(material_index) + " does not exist");
        }
        const size_t m = size_t(material_index);
        if (material_ids_[m] != kNotConverted) return material_ids_[m];
        const tinygltf::Material& source = model_.materials[m];
        const std::string what = quoted_or_index("material", source.name, m);
        const tinygltf::PbrMetallicRoughness& pbr = source.pbrMetallicRoughness;
        Material material;
        material.name = source.name;
        if (pbr.baseColorFactor.size() == 4) {
            material.base_color = glm::vec4(
                static_cast<float>(pbr.baseColorFactor[0]), static_cast<float>(pbr.baseColorFactor[1]),
                static_cast<float>(pbr.baseColorFactor[2]), static_cast<float>(pbr.baseColorFactor[3]));
        }
        material.roughness = static_cast<float>(pbr.roughnessFactor);
        material.metallic = static_cast<float>(pbr.metallicFactor);
        if (source.emissiveFactor.size() == 3) {
            material.emissive = glm::vec3(static_cast<float>(source.emissiveFactor[0]),
                                          static_cast<float>(source.emissiveFactor[1]),
                                          static_cast<float>(source.emissiveFactor[2]));
        }
        const auto strength = source.extensions.find("KHR_materials_emissive_strength");
        if (strength != source.extensions.end()) {
            material.emissive *= static_cast<float>(number_or(strength->second, "emissiveStrength", 1.0));
        }
        material.unlit = source.extensions.count("KHR_materials_unlit") > 0;
        material.double_sided = source.doubleSided;
        if (source.alphaMode == "MASK") {
            material.alpha_mode = AlphaMode::Mask;
        } else if (source.alphaMode == "BLEND") {
            material.alpha_mode = AlphaMode::Blend;
        } else {
            material.alpha_mode = AlphaMode::Opaque;
        }
        material.alpha_cutoff = static_cast<float>(source.alphaCutoff);

        MaterialUv uv;
        material.base_color_texture = convert_slot(pbr.baseColorTexture.index, pbr.baseColorTexture.texCoord,
                                                   pbr.baseColorTexture.extensions, what, uv.slot[0]);
        material.base_color_texcoord = std::max(uv.slot[0].texcoord, 0);
        material.emissive_texture =
            convert_slot(source.emissiveTexture.index, source.emissiveTexture.texCoord,
                         source.emissiveTexture.extensions, what, uv.slot[1]);
        material.metallic_roughness_texture =
            convert_slot(pbr.metallicRoughnessTexture.index, pbr.metallicRoughnessTexture.texCoord,
                         pbr.metallicRoughnessTexture.extensions, what, uv.slot[2]);
        convert_normal_and_occlusion(source, what, material, uv);
        material_uv_[m] = uv;
        material_ids_[m] = int(scene_.materials.size());
        scene_.materials.push_back(material);
        return material_ids_[m];
    }

    // normalTexture (with its scale) and occlusionTexture (with its strength).
    void convert_normal_and_occlusion(const tinygltf::Material& source, const std::string& what,
                                      Material& material, MaterialUv& uv) {
        const tinygltf::NormalTextureInfo& normal = source.normalTexture;
        material.normal_texture =
            convert_slot(normal.index, normal.texCoord, normal.extensions, what, uv.slot[3]);
        material.normal_scale = static_cast<float>(normal.scale);
        if (!std::isfinite(material.normal_scale))
            fail(what + ": normalTexture.scale is not a finite number");
        const tinygltf::OcclusionTextureInfo& occlusion = source.occlusionTexture;
        material.occlusion_texture =
            convert_slot(occlusion.index, occlusion.texCoord, occlusion.extensions, what, uv.slot[4]);
        material.occlusion_strength = static_cast<float>(std::clamp(occlusion.strength, 0.0, 1.0));
    }

    // One textureInfo: the converted texture (or -1) and how it reads its UVs.
    int convert_slot(int texture_index, int texcoord, const tinygltf::ExtensionMap& extensions,
                     const std::string& owner, SlotUv& uv) {
        if (texture_index < 0) return -1;
        const int texture_info_texcoord = texcoord;
        const int texture = convert_texture(texture_index, owner);
        const auto transform = extensions.find("KHR_texture_transform");
        if (transform != extensions.end() && transform->second.IsObject()) {
            const tinygltf::Value& ext = transform->second;
            uv.transform.present = true;
            for (int axis = 0; axis < 2; ++axis) {
                if (ext.Has("offset") && ext.Get("offset").IsArray() && ext.Get("offset").ArrayLen() == 2 &&
                    ext.Get("offset").Get(axis).IsNumber()) {
                    uv.transform.offset[axis] = ext.Get("offset").Get(axis).GetNumberAsDouble();
                }
                if (ext.Has("scale") && ext.Get("scale").IsArray() && ext.Get("scale").ArrayLen() == 2 &&
                    ext.Get("scale").Get(axis).IsNumber()) {
                    uv.transform.scale[axis] = ext.Get("scale").Get(axis).GetNumberAsDouble();
                }
            }
            uv.transform.rotation = number_or(ext, "rotation", 0.0);
            if (ext.Has("texCoord") && ext.Get("texCoord").IsNumber())
                texcoord = ext.Get("texCoord").GetNumberAsInt();
        }
        if (texture >= 0 && texcoord >= 0) uv.texcoord = texcoord;
        if (texture >= 0) uv.texcoord_without_transform = std::max(texture_info_texcoord, 0);
        return texture;
    }

    int convert_texture(int texture_index, const std::string& owner) {
        if (size_t(texture_index) >= model_.textures.size()) {
            fail(owner + ": texture " + std::to_string(texture_index) + " does not exist");
        }
        const size_t t = size_t(texture_index);
        if (texture_ids_[t] != kNotConverted) return texture_ids_[t];
        const tinygltf::Texture& source = model_.textures[t];
        const std::string what = "texture " + std::to_string(t);
        if (source.source < 0) {
            warn(what + " has no image in a format tinygltf decodes; " + owner + " ignores that texture");
            return texture_ids_[t] = -1;
        }
        if (size_t(source.source) >= model_.images.size()) {
            fail(what + ": image " + std::to_string(source.source) + " does not exist");
        }
        const tinygltf::Image& image = model_.images[size_t(source.source)];
        const std::string image_name = !image.uri.empty()    ? image.uri
                                       : !image.name.empty() ? image.name
                                                             : "image " + std::to_string(source.source);
        const std::string image_what = what + " ('" + image_name + "')";
        if (image.image.empty() || image.width <= 0 || image.height <= 0) {
            fail(image_what + ": the image is missing, empty or could not be decoded");
        }
        if (image.width > kMaxTextureSize || image.height > kMaxTextureSize) {
            fail(image_what + ": " + std::to_string(image.width) + " x " + std::to_string(image.height) +
                 " pixels exceeds the " + std::to_string(kMaxTextureSize) + " x " +
                 std::to_string(kMaxTextureSize) + " limit");
        }
        const int channels = image.component;
        const int bytes_per_channel = image.bits == 16 ? 2 : image.bits == 8 ? 1 : 0;
        if (channels < 1 || channels > 4 || bytes_per_channel == 0) {
            fail(image_what + ": unsupported layout of " + std::to_string(channels) + " channels of " +
                 std::to_string(image.bits) + " bits");
        }
        const size_t pixels = size_t(image.width) * size_t(image.height);
        if (image.image.size() != pixels * size_t(channels) * size_t(bytes_per_channel)) {
            fail(image_what + ": decoded data has " + std::to_string(image.image.size()) + " bytes, not " +
                 std::to_string(pixels * size_t(channels) * size_t(bytes_per_channel)));
        }

        Texture texture;
        texture.name = image_name;
        texture.width = image.width;
        texture.height = image.height;
        texture.rgba.resize(pixels * 4);
        const unsigned char* src = image.image.data();
        for (size_t p = 0; p < pixels; ++p) {
            uint8_t channel[4] = {0, 0, 0, 255};
            for (int c = 0; c < channels; ++c) {
                const unsigned char* value =
                    src + (p * size_t(channels) + size_t(c)) * size_t(bytes_per_channel);
                if (bytes_per_channel == 2) {
                    uint16_t wide;
                    std::memcpy(&wide, value, 2);
                    channel[c] = static_cast<uint8_t>((uint32_t(wide) + 128) / 257);
                } else {
                    channel[c] = *value;
                }
            }
            uint8_t* dst = &texture.rgba[p * 4];
            if (channels <= 2) {  // grey or grey + alpha
                dst[0] = dst[1] = dst[2] = channel[0];
                dst[3] = channels == 2 ? channel[1] : 255;
            } else {
                std::memcpy(dst, channel, 4);
            }
        }
        if (source.sampler >= 0) {
            if (size_t(source.sampler) >= model_.samplers.size()) {
                fail(what + ": sampler " + std::to_string(source.sampler) + " does not exist");
            }
            const tinygltf::Sampler& sampler = model_.samplers[size_t(source.sampler)];
            texture.wrap_s = wrap_mode(sampler.wrapS);
            texture.wrap_t = wrap_mode(sampler.wrapT);
            texture.min_filter = filter_mode(sampler.minFilter, texture.min_filter);
            texture.mag_filter = filter_mode(sampler.magFilter, texture.mag_filter);
        }
        texture_ids_[t] = int(scene_.textures.size());
        scene_.textures.push_back(std::move(texture));
        return texture_ids_[t];
    }

    // ---- meshes ---------------------------------------------------------------------------------

    void convert_mesh(size_t mesh_index) {
        const tinygltf::Mesh& mesh = model_.meshes[mesh_index];
        const std::string mesh_what = quoted_or_index("mesh", mesh.name, mesh_index);
        for (size_t p = 0; p < mesh.primitives.size(); ++p) {
            const tinygltf::Primitive& primitive = mesh.primitives[p];
            const int mode = primitive.mode < 0 ? TINYGLTF_MODE_TRIANGLES : primitive.mode;
            const std::string what = mesh_what + " primitive " + std::to_string(p);
            if (mode < TINYGLTF_MODE_POINTS || mode > TINYGLTF_MODE_TRIANGLE_FAN)
                fail(what + ": invalid mode " + std::to_string(mode));
            mesh_primitives_[mesh_index].push_back(convert_primitive(mesh, p, mode, what));
        }
        mesh_converted_[mesh_index] = 1;
    }

    // TANGENT (VEC4): kept only where the material has a normal map to use it with; the
    // handedness is forced to +-1, as glTF requires of it.
    void read_tangents(const tinygltf::Primitive& primitive, const std::string& what,
                       PrimitiveAttributes& in) {
        const int tangent_accessor = attribute(primitive, "TANGENT");
        if (tangent_accessor < 0 || in.texcoords[3].empty()) return;
        in.tangents = read_vectors<glm::vec4>(tangent_accessor, what + " TANGENT");
        if (in.tangents.size() != in.positions.size())
            fail(what + ": TANGENT has " + std::to_string(in.tangents.size()) +
                 " elements but POSITION has " + std::to_string(in.positions.size()));
        for (glm::vec4& t : in.tangents) t.w = t.w < 0.0f ? -1.0f : 1.0f;
    }

    int attribute(const tinygltf::Primitive& primitive, const std::string& name) const {
        const auto found = primitive.attributes.find(name);
        return found == primitive.attributes.end() ? -1 : found->second;
    }

    // JOINTS_0/1 with WEIGHTS_0/1 and the morph targets' POSITION, NORMAL and TANGENT
    // displacements, each checked against POSITION's count; mesh.weights against the targets.
    void read_skin_and_morph_attributes(const tinygltf::Mesh& mesh, const tinygltf::Primitive& primitive,
                                        const std::string& what, PrimitiveAttributes& in) {
        const size_t vertex_total = in.positions.size();
        auto check_count = [&](size_t count, const std::string& name) {
            if (count != vertex_total) {
                fail(what + ": " + name + " has " + std::to_string(count) + " elements but POSITION has " +
                     std::to_string(vertex_total));
            }
        };
        for (int set = 0; set < 2; ++set) {
            const std::string joints = "JOINTS_" + std::to_string(set),
                              weights = "WEIGHTS_" + std::to_string(set);
            const int joint_accessor = attribute(primitive, joints),
                      weight_accessor = attribute(primitive, weights);
            if ((joint_accessor >= 0) != (weight_accessor >= 0))
                fail(what + ": " +
                     (joint_accessor >= 0 ? joints + " without " + weights : weights + " without " + joints));
            if (joint_accessor < 0) continue;
            if (set == 1 && in.joints[0].empty()) fail(what + ": JOINTS_1 without JOINTS_0");
            in.joints[set] = read_joints(joint_accessor, what + " " + joints);
            check_count(in.joints[set].size(), joints);
            in.weights[set] = read_weights(weight_accessor, what + " " + weights);
            check_count(in.weights[set].size(), weights);
        }
        const size_t expected_targets = mesh.primitives.empty() ? 0 : mesh.primitives[0].targets.size();
        if (primitive.targets.size() != expected_targets) {
            fail(what + ": " + std::to_string(primitive.targets.size()) +
                 " morph targets where the mesh's first primitive has " + std::to_string(expected_targets) +
                 " (glTF requires the same number)");
        }
        if (!mesh.weights.empty() && mesh.weights.size() != primitive.targets.size()) {
            fail(what + ": the mesh gives " + std::to_string(mesh.weights.size()) + " morph weights for " +
                 std::to_string(primitive.targets.size()) + " morph targets");
        }
        for (double w : mesh.weights)
            if (!std::isfinite(w)) fail(what + ": the mesh's morph weights include a NaN or infinite value");
        std::vector<std::string> ignored;
        for (size_t t = 0; t < primitive.targets.size(); ++t) {
            MorphTarget target;
            for (const auto& [name, accessor_index] : primitive.targets[t]) {
                std::vector<glm::vec3>* out = name == "POSITION"  ? &target.positions
                                              : name == "NORMAL"  ? &target.normals
                                              : name == "TANGENT" ? &target.tangents
                                                                  : nullptr;
                if (!out) {
                    if (std::find(ignored.begin(), ignored.end(), name) == ignored.end())
                        ignored.push_back(name);
                    continue;
                }
                const std::string owner = what + " morph target " + std::to_string(t) + " " + name;
                *out = read_displacements(accessor_index, owner);
                check_count(out->size(), "morph target " + std::to_string(t) + " " + name);
            }
            in.targets.push_back(std::move(target));
        }
        if (!ignored.empty())
            warn(what + ": morph target attributes " + join(ignored, ", ") + " are not applied");
    }

    // One primitive as a triangle, segment or point list; -1 when it has nothing to draw.
    int convert_primitive(const tinygltf::Mesh& mesh, size_t primitive_index, int mode,
                          const std::string& what) {
        const tinygltf::Primitive& primitive = mesh.primitives[primitive_index];
        const int position_accessor = attribute(primitive, "POSITION");
        if (position_accessor < 0) {
            warn(what + " has no POSITION attribute; skipped");
            return -1;
        }
        PrimitiveAttributes in;
        in.positions = read_vectors<glm::vec3>(position_accessor, what + " POSITION");
        const size_t vertex_total = in.positions.size();
        auto check_count = [&](size_t count, const std::string& name) {
            if (count != vertex_total) {
                fail(what + ": " + name + " has " + std::to_string(count) + " elements but POSITION has " +
                     std::to_string(vertex_total));
            }
        };
        const int normal_accessor = attribute(primitive, "NORMAL");
        if (normal_accessor >= 0) {
            in.normals = read_vectors<glm::vec3>(normal_accessor, what + " NORMAL");
            check_count(in.normals.size(), "NORMAL");
        }
        const int color_accessor = attribute(primitive, "COLOR_0");
        if (color_accessor >= 0) {
            in.colors = read_colors(color_accessor, what + " COLOR_0");
            check_count(in.colors.size(), "COLOR_0");
        }
        read_skin_and_morph_attributes(mesh, primitive, what, in);
        const int material = convert_material(primitive.material, what);
        const MaterialUv uv = material >= 0 ? material_uv_[size_t(primitive.material)] : MaterialUv{};
        const char* const slot_names[kMaterialUvSlots] = {"base colour", "emissive", "metallicRoughness",
                                                          "normal", "occlusion"};
        for (int slot = 0; slot < kMaterialUvSlots; ++slot) {
            const SlotUv& slot_uv = uv.slot[slot];
            if (slot_uv.texcoord < 0) continue;
            const std::string name = "TEXCOORD_" + std::to_string(slot_uv.texcoord);
            const int texcoord_accessor = attribute(primitive, name);
            if (texcoord_accessor < 0) {
                warn(what + ": its " + slot_names[slot] + " texture samples " + name +
                     ", which the primitive lacks; the texture is not applied");
                continue;
            }
            std::vector<glm::vec2>& out = in.texcoords[slot];
            out = read_vectors<glm::vec2>(texcoord_accessor, what + " " + name);
            check_count(out.size(), name);
            if (slot_uv.transform.present) {
                for (glm::vec2& texcoord : out) texcoord = slot_uv.transform.apply(texcoord);
                // CONVENTIONS.md's reference (--light headlight) ignores KHR_texture_transform:
                // keep the base colour slot's untransformed set for it.
                const int raw =
                    attribute(primitive, "TEXCOORD_" + std::to_string(slot_uv.texcoord_without_transform));
                if (slot == 0 && raw >= 0) {
                    in.untransformed_texcoords =
                        read_vectors<glm::vec2>(raw, what + " untransformed TEXCOORD");
                    check_count(in.untransformed_texcoords.size(), "TEXCOORD");
                }
            }
        }

        read_tangents(primitive, what, in);

        // Corner list: the index accessor, or the vertices in order.
        std::vector<uint32_t> corners;
        if (primitive.indices >= 0) {
            corners = read_indices(primitive.indices, what + " indices");
            for (uint32_t index : corners) {
                if (index >= vertex_total) {
                    fail("index " + std::to_string(index) + " out of range for " +
                         std::to_string(vertex_total) + " vertices in " + what);
                }
            }
        } else {
            corners.resize(vertex_total);
            for (size_t v = 0; v < vertex_total; ++v) corners[v] = uint32_t(v);
        }

        if (mode <= TINYGLTF_MODE_LINE_STRIP)
            return convert_points_or_lines(mesh, primitive_index, mode, what, material, in, corners);

        // Strips and fans become lists (CONVENTIONS.md); trailing partial triangles are dropped.
        std::vector<uint32_t> triangles;
        const size_t n = corners.size();
        if (mode == TINYGLTF_MODE_TRIANGLES) {
            triangles.assign(corners.begin(), corners.begin() + ptrdiff_t(n / 3 * 3));
        } else if (n >= 3) {
            triangles.reserve((n - 2) * 3);
            for (size_t i = 0; i + 2 < n; ++i) {
                if (mode == TINYGLTF_MODE_TRIANGLE_FAN) {
                    triangles.insert(triangles.end(), {corners[0], corners[i + 1], corners[i + 2]});
                } else if (i % 2 == 0) {
                    triangles.insert(triangles.end(), {corners[i], corners[i + 1], corners[i + 2]});
                } else {
                    triangles.insert(triangles.end(), {corners[i + 1], corners[i], corners[i + 2]});
                }
            }
        }

        // Triangles touching a non-finite position cannot be rasterized: drop them.
        const size_t dropped = drop_nonfinite(in.positions, 3, triangles);
        if (dropped > 0) {
            warn("POSITION accessor " + std::to_string(position_accessor) + " of " + what +
                 " has NaN or infinite coordinates: dropped " + std::to_string(dropped) + " triangle" +
                 (dropped > 1 ? "s" : ""));
        }
        if (triangles.empty()) return -1;

        Mesh out;
        out.name = primitive_index == 0 && mesh.primitives.size() == 1 ? mesh.name : what;
        if (out.name.empty()) out.name = what;
        out.material = material;
        if (!in.normals.empty()) {
            out.positions = std::move(in.positions);
            out.normals = std::move(in.normals);
            out.texcoords = std::move(in.texcoords[0]);
            out.emissive_texcoords = std::move(in.texcoords[1]);
            out.roughness_texcoords = std::move(in.texcoords[2]);
            out.normal_texcoords = std::move(in.texcoords[3]);
            out.occlusion_texcoords = std::move(in.texcoords[4]);
            out.untransformed_texcoords = std::move(in.untransformed_texcoords);
            out.colors = std::move(in.colors);
            out.tangents = std::move(in.tangents);
            for (int set = 0; set < 2; ++set) {
                out.joints[set] = std::move(in.joints[set]);
                out.weights[set] = std::move(in.weights[set]);
            }
            out.morph_targets = std::move(in.targets);
            out.indices = std::move(triangles);
        } else {
            flat_shade(in, triangles, out);
        }
        if (!out.morph_targets.empty()) {
            // mesh.weights, else 0 for every target (glTF's default).
            out.default_weights.assign(out.morph_targets.size(), 0.0f);
            for (size_t t = 0; t < mesh.weights.size(); ++t)
                out.default_weights[t] = static_cast<float>(mesh.weights[t]);
        }
        scene_.meshes.push_back(std::move(out));
        return int(scene_.meshes.size() - 1);
    }

    // Drops the primitives (`per` indices each) that touch a non-finite position; returns how many.
    static size_t drop_nonfinite(const std::vector<glm::vec3>& positions, size_t per,
                                 std::vector<uint32_t>& list) {
        size_t dropped = 0, kept = 0;
        for (size_t t = 0; t + per <= list.size(); t += per) {
            bool finite = true;
            for (size_t k = 0; k < per; ++k) finite = finite && is_finite(positions[list[t + k]]);
            if (!finite) {
                ++dropped;
                continue;
            }
            std::copy(list.begin() + ptrdiff_t(t), list.begin() + ptrdiff_t(t + per),
                      list.begin() + ptrdiff_t(kept));
            kept += per;
        }
        list.resize(kept);
        return dropped;
    }

    // POINTS, LINES, LINE_LOOP and LINE_STRIP as a point list or a segment list (2 indices each,
    // start then end): LINE_STRIP joins each vertex to the next, LINE_LOOP also the last to the
    // first, LINES pairs them (a trailing single index is dropped). They are unlit: a missing NORMAL
    // generates nothing (the normals are placeholders the vertex stage reads and shading ignores).
    int convert_points_or_lines(const tinygltf::Mesh& mesh, size_t primitive_index, int mode,
                                const std::string& what, int material, PrimitiveAttributes& in,
                                const std::vector<uint32_t>& corners) {
        std::vector<uint32_t> list;
        const size_t n = corners.size();
        if (mode == TINYGLTF_MODE_POINTS) {
            list = corners;
        } else if (mode == TINYGLTF_MODE_LINE) {
            list.assign(corners.begin(), corners.begin() + ptrdiff_t(n / 2 * 2));
        } else if (n >= 2) {
            for (size_t i = 0; i + 1 < n; ++i) list.insert(list.end(), {corners[i], corners[i + 1]});
            if (mode == TINYGLTF_MODE_LINE_LOOP) list.insert(list.end(), {corners[n - 1], corners[0]});
        }
        const bool points = mode == TINYGLTF_MODE_POINTS;
        const size_t dropped = drop_nonfinite(in.positions, points ? 1 : 2, list);
        if (dropped > 0) {
            warn(what + " has NaN or infinite positions: dropped " + std::to_string(dropped) +
                 (points ? " point" : " segment") + (dropped > 1 ? "s" : ""));
        }
        if (list.empty()) return -1;
        Mesh out;
        out.name =
            primitive_index == 0 && mesh.primitives.size() == 1 && !mesh.name.empty() ? mesh.name : what;
        out.topology = points ? Topology::Points : Topology::Lines;
        out.material = material;
        out.positions = std::move(in.positions);
        out.normals = in.normals.empty()
                          ? std::vector<glm::vec3>(out.positions.size(), glm::vec3(0.0f, 0.0f, 1.0f))
                          : std::move(in.normals);
        out.texcoords = std::move(in.texcoords[0]);
        out.emissive_texcoords = std::move(in.texcoords[1]);
        out.roughness_texcoords = std::move(in.texcoords[2]);
        out.untransformed_texcoords = std::move(in.untransformed_texcoords);
        out.colors = std::move(in.colors);
        out.indices = std::move(list);
        scene_.meshes.push_back(std::move(out));
        return int(scene_.meshes.size() - 1);
    }

    // Without NORMAL the glTF spec asks for flat normals: de-index, and give the three vertices
    // of each triangle normalize(cross(p1 - p0, p2 - p0)), or (0, 0, 1) for a degenerate one.
    static void flat_shade(const PrimitiveAttributes& in, const std::vector<uint32_t>& triangles, Mesh& out) {
        const size_t corner_total = triangles.size();
        out.positions.resize(corner_total);
        out.normals.resize(corner_total);
        std::vector<glm::vec2>* uv_out[6] = {&out.texcoords,           &out.emissive_texcoords,
                                             &out.roughness_texcoords, &out.normal_texcoords,
                                             &out.occlusion_texcoords, &out.untransformed_texcoords};
        const std::vector<glm::vec2>* uv_in[6] = {&in.texcoords[0], &in.texcoords[1],
                                                  &in.texcoords[2], &in.texcoords[3],
                                                  &in.texcoords[4], &in.untransformed_texcoords};
        for (int slot = 0; slot < 6; ++slot)
            if (!uv_in[slot]->empty()) uv_out[slot]->resize(corner_total);
        if (!in.colors.empty()) out.colors.resize(corner_total);
        if (!in.tangents.empty()) out.tangents.resize(corner_total);
        for (int set = 0; set < 2; ++set) {
            out.joints[set].resize(in.joints[set].empty() ? 0 : corner_total);
            out.weights[set].resize(in.weights[set].empty() ? 0 : corner_total);
        }
        out.morph_targets.resize(in.targets.size());
        for (size_t t = 0; t < in.targets.size(); ++t) {
            out.morph_targets[t].positions.resize(in.targets[t].positions.empty() ? 0 : corner_total);
            out.morph_targets[t].normals.resize(in.targets[t].normals.empty() ? 0 : corner_total);
            out.morph_targets[t].tangents.resize(in.targets[t].tangents.empty() ? 0 : corner_total);
        }
        out.flat_normals = true;
        out.indices.resize(corner_total);
        for (size_t t = 0; t < corner_total; t += 3) {
            const glm::vec3 p0 = in.positions[triangles[t]], p1 = in.positions[triangles[t + 1]],
                            p2 = in.positions[triangles[t + 2]];
            const glm::vec3 cross = glm::cross(p1 - p0, p2 - p0);
            glm::vec3 normal(0.0f, 0.0f, 1.0f);
            if (glm::dot(cross, cross) > 0.0f) {
                const glm::vec3 unit = glm::normalize(cross);
                if (is_finite(unit)) normal = unit;
            }
            for (size_t k = 0; k < 3; ++k) {
                const uint32_t source = triangles[t + k];
                out.positions[t + k] = in.positions[source];
                out.normals[t + k] = normal;
                for (int slot = 0; slot < 6; ++slot)
                    if (!uv_in[slot]->empty()) (*uv_out[slot])[t + k] = (*uv_in[slot])[source];
                if (!in.colors.empty()) out.colors[t + k] = in.colors[source];
                if (!in.tangents.empty()) out.tangents[t + k] = in.tangents[source];
                for (int set = 0; set < 2; ++set) {
                    if (!in.joints[set].empty()) out.joints[set][t + k] = in.joints[set][source];
                    if (!in.weights[set].empty()) out.weights[set][t + k] = in.weights[set][source];
                }
                for (size_t m = 0; m < in.targets.size(); ++m) {
                    const MorphTarget& target = in.targets[m];
                    MorphTarget& remapped = out.morph_targets[m];
                    if (!target.positions.empty()) remapped.positions[t + k] = target.positions[source];
                    if (!target.normals.empty()) remapped.normals[t + k] = target.normals[source];
                    if (!target.tangents.empty()) remapped.tangents[t + k] = target.tangents[source];
                }
                out.indices[t + k] = uint32_t(t + k);
            }
        }
    }

    const std::string& path_;
    const tinygltf::Model& model_;
    Scene& scene_;
    std::vector<int> material_ids_;  // glTF material -> Scene::materials, kNotConverted
    std::vector<MaterialUv> material_uv_;
    std::vector<int> texture_ids_;                   // glTF texture -> Scene::textures, -1, kNotConverted
    std::vector<std::vector<int>> mesh_primitives_;  // glTF mesh -> Scene::meshes per primitive (-1: none)
    std::vector<char> mesh_converted_;
};

}  // namespace

Scene load_gltf_from_memory(const std::vector<unsigned char>& bytes, const std::string& name,
                            const std::string& base_dir) {
    Scene scene;
    scene.source = name;
    try {
        const tinygltf::Model model = parse_gltf(name, bytes, base_dir, scene.warnings);
        SceneBuilder(name, model, scene).build();
        generate_missing_tangents(scene);
    } catch (const std::bad_alloc&) {
        throw Error(name + ": out of memory while loading");
    }
    return scene;
}

Scene load_gltf(const std::string& path) {
    return load_gltf_from_memory(read_file(path), path, std::filesystem::path(path).parent_path().string());
}

}  // namespace clr
