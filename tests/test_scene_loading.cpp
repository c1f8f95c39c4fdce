// test_scene_loading.cpp: glTF loading, synthetic scenes and cameras against values worked out by
// hand or from scenes/INDEX.md, never from the loader itself.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <glm/glm.hpp>
#include <limits>
#include <string>
#include <vector>

#include "common/error.h"
#include "scene/camera.h"
#include "scene/gltf_loader.h"
#include "scene/scene.h"
#include "scene/synthetic_scenes.h"
#include "test_support.h"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using test_support::TempDir;

namespace {

const std::string kProjectScenes = CLRASTER_SOURCE_DIR "/scenes";
const std::string kSharedScenes = CLRASTER_SOURCE_DIR "/../shared/scenes";

// A directory that is removed with everything in it when the test ends.
void write_file(const std::string& path, const std::vector<uint8_t>& bytes) {
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

void write_text(const std::string& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary);
    out << text;
}

template <typename T>
std::vector<uint8_t> bytes_of(std::initializer_list<T> values) {
    std::vector<uint8_t> bytes(values.size() * sizeof(T));
    std::memcpy(bytes.data(), values.begin(), bytes.size());
    return bytes;
}

// Builds a .gltf with one external buffer "data.bin" from byte blobs.
struct GltfBuilder {
    std::vector<uint8_t> bin;
    std::vector<std::string> views, accessors;

    int add_view(const std::vector<uint8_t>& bytes, int stride = 0) {
        while (bin.size() % 4 != 0) bin.push_back(0);
        const size_t offset = bin.size();
        bin.insert(bin.end(), bytes.begin(), bytes.end());
        std::string view = "{\"buffer\":0,\"byteOffset\":" + std::to_string(offset) +
                           ",\"byteLength\":" + std::to_string(bytes.size());
        if (stride > 0) view += ",\"byteStride\":" + std::to_string(stride);
        views.push_back(view + "}");
        return static_cast<int>(views.size() - 1);
    }

    int add_accessor(int view, int component_type, int count, const std::string& type,
                     bool normalized = false, size_t byte_offset = 0, const std::string& extra = "") {
        std::string accessor = "{";
        if (view >= 0) accessor += "\"bufferView\":" + std::to_string(view) + ",";
        accessor += "\"byteOffset\":" + std::to_string(byte_offset) +
                    ",\"componentType\":" + std::to_string(component_type) +
                    ",\"count\":" + std::to_string(count) + ",\"type\":\"" + type + "\"";
        if (normalized) accessor += ",\"normalized\":true";
        accessor += extra + "}";
        accessors.push_back(accessor);
        return static_cast<int>(accessors.size() - 1);
    }

    std::string json(const std::string& members) const {
        std::string text = "{\"asset\":{\"version\":\"2.0\"}";
        if (!bin.empty()) {
            text += ",\"buffers\":[{\"uri\":\"data.bin\",\"byteLength\":" + std::to_string(bin.size()) + "}]";
        }
        auto list = [](const std::vector<std::string>& items) {
            std::string joined;
            for (const std::string& item : items) joined += (joined.empty() ? "" : ",") + item;
            return joined;
        };
        if (!views.empty()) text += ",\"bufferViews\":[" + list(views) + "]";
        if (!accessors.empty()) text += ",\"accessors\":[" + list(accessors) + "]";
        if (!members.empty()) text += "," + members;
        return text + "}";
    }

    // Writes data.bin and name (a .gltf) into dir; returns the .gltf path.
    std::string write(const TempDir& dir, const std::string& name, const std::string& members) const {
        if (!bin.empty()) write_file(dir.file("data.bin"), bin);
        write_text(dir.file(name), json(members));
        return dir.file(name);
    }
};

constexpr int kByte = 5120, kUnsignedByte = 5121, kShort = 5122, kUnsignedShort = 5123, kUnsignedInt = 5125,
              kFloat = 5126;

// One mesh "M" with one primitive drawn by one root node.
std::string single_primitive(const std::string& primitive, const std::string& more = "") {
    return "\"meshes\":[{\"name\":\"M\",\"primitives\":[" + primitive +
           "]}],\"nodes\":[{\"mesh\":0}],\"scenes\":[{\"nodes\":[0]}],\"scene\":0" +
           (more.empty() ? "" : "," + more);
}

// ---- a minimal PNG writer (stored deflate blocks), for image decoding tests ----

uint32_t crc32(const uint8_t* data, size_t size, uint32_t crc = 0) {
    crc = ~crc;
    for (size_t i = 0; i < size; ++i) {
        crc ^= data[i];
        for (int bit = 0; bit < 8; ++bit) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return ~crc;
}

void put_be32(std::vector<uint8_t>& out, uint32_t value) {
    for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<uint8_t>(value >> shift));
}

void put_chunk(std::vector<uint8_t>& png, const char* type, const std::vector<uint8_t>& data) {
    put_be32(png, static_cast<uint32_t>(data.size()));
    std::vector<uint8_t> typed(type, type + 4);
    typed.insert(typed.end(), data.begin(), data.end());
    png.insert(png.end(), typed.begin(), typed.end());
    put_be32(png, crc32(typed.data(), typed.size()));
}

// rows: unfiltered scanlines, height rows of equal length.
std::vector<uint8_t> encode_png(uint32_t width, uint32_t height, int bit_depth, int color_type,
                                const std::vector<std::vector<uint8_t>>& rows) {
    std::vector<uint8_t> raw;
    for (const auto& row : rows) {
        raw.push_back(0);  // filter: none
        raw.insert(raw.end(), row.begin(), row.end());
    }
    std::vector<uint8_t> zlib = {0x78, 0x01};
    size_t done = 0;
    do {
        const size_t block = std::min<size_t>(raw.size() - done, 65535);
        zlib.push_back(done + block == raw.size() ? 1 : 0);
        zlib.push_back(static_cast<uint8_t>(block & 0xFF));
        zlib.push_back(static_cast<uint8_t>(block >> 8));
        zlib.push_back(static_cast<uint8_t>(~block & 0xFF));
        zlib.push_back(static_cast<uint8_t>((~block >> 8) & 0xFF));
        zlib.insert(zlib.end(), raw.begin() + static_cast<long>(done),
                    raw.begin() + static_cast<long>(done + block));
        done += block;
    } while (done < raw.size());
    uint32_t a = 1, b = 0;
    for (uint8_t byte : raw) {
        a = (a + byte) % 65521;
        b = (b + a) % 65521;
    }
    put_be32(zlib, (b << 16) | a);

    std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
    std::vector<uint8_t> header;
    put_be32(header, width);
    put_be32(header, height);
    header.insert(header.end(), {static_cast<uint8_t>(bit_depth), static_cast<uint8_t>(color_type), 0, 0, 0});
    put_chunk(png, "IHDR", header);
    put_chunk(png, "IDAT", zlib);
    put_chunk(png, "IEND", {});
    return png;
}

// A textured triangle (TEXCOORD_0) whose material samples image "image.png" in dir.
std::string textured_triangle(const TempDir& dir, const std::vector<uint8_t>& png) {
    write_file(dir.file("image.png"), png);
    GltfBuilder gltf;
    const int positions =
        gltf.add_accessor(gltf.add_view(bytes_of<float>({0, 0, 0, 1, 0, 0, 0, 1, 0})), kFloat, 3, "VEC3");
    const int uvs = gltf.add_accessor(gltf.add_view(bytes_of<float>({0, 0, 1, 0, 0, 1})), kFloat, 3, "VEC2");
    return gltf.write(
        dir, "textured.gltf",
        single_primitive("{\"attributes\":{\"POSITION\":" + std::to_string(positions) +
                             ",\"TEXCOORD_0\":" + std::to_string(uvs) + "},\"material\":0}",
                         "\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0}}}],"
                         "\"textures\":[{\"source\":0}],\"images\":[{\"uri\":\"image.png\"}]"));
}

std::string load_error(const std::string& path) {
    try {
        clr::load_gltf(path);
    } catch (const clr::Error& e) {
        return e.what();
    }
    return "(no error)";
}

void check_vec3(const glm::vec3& actual, float x, float y, float z, float epsilon = 1e-6f) {
    CHECK(actual.x == Approx(x).margin(epsilon));
    CHECK(actual.y == Approx(y).margin(epsilon));
    CHECK(actual.z == Approx(z).margin(epsilon));
}

}  // namespace

// ---- the project's own scenes (always present) ---------------------------------------------------

TEST_CASE("Box loads with its node matrix, material and bounds", "[scene][gltf]") {
    const clr::Scene scene = clr::load_gltf(kProjectScenes + "/Box/Box.gltf");
    CHECK(scene.triangle_count() == 12);
    REQUIRE(scene.meshes.size() == 1);
    REQUIRE(scene.draws.size() == 1);
    const clr::Mesh& mesh = scene.meshes[0];
    CHECK(mesh.positions.size() == 24);
    CHECK(mesh.normals.size() == 24);
    CHECK(mesh.indices.size() == 36);
    CHECK(mesh.texcoords.empty());
    CHECK(mesh.colors.empty());
    CHECK(scene.vertex_count() == 24);
    CHECK_FALSE(scene.has_texcoords());
    CHECK_FALSE(scene.has_colors());
    CHECK(scene.line_count() == 0);
    CHECK(scene.point_count() == 0);
    CHECK(scene.warnings.empty());
    CHECK(scene.cameras.empty());
    // Root matrix columns (1,0,0,0), (0,0,-1,0), (0,1,0,0), (0,0,0,1): (x, y, z) -> (x, z, -y).
    const glm::mat4& world = scene.draws[0].world;
    CHECK(world[1][2] == -1.0f);
    CHECK(world[2][1] == 1.0f);
    CHECK(world[0][0] == 1.0f);
    REQUIRE(scene.materials.size() == 1);
    const clr::Material& red = scene.materials[0];
    CHECK(mesh.material == 0);
    CHECK(red.name == "Red");
    CHECK(red.base_color.r == 0.800000011920929f);
    CHECK(red.base_color.g == 0.0f);
    CHECK(red.base_color.a == 1.0f);
    CHECK(red.metallic == 0.0f);
    CHECK(red.roughness == 1.0f);
    CHECK(red.base_color_texture == -1);
    CHECK_FALSE(red.double_sided);
    CHECK(red.alpha_mode == clr::AlphaMode::Opaque);
    glm::vec3 lo, hi;
    REQUIRE(scene.bounds(lo, hi));
    check_vec3(lo, -0.5f, -0.5f, -0.5f);
    check_vec3(hi, 0.5f, 0.5f, 0.5f);
}

TEST_CASE("Duck loads its texture, sampler and camera", "[scene][gltf]") {
    const clr::Scene scene = clr::load_gltf(kProjectScenes + "/Duck/Duck.gltf");
    CHECK(scene.triangle_count() == 4212);
    REQUIRE(scene.textures.size() == 1);
    const clr::Texture& texture = scene.textures[0];
    CHECK(texture.width == 512);
    CHECK(texture.height == 512);
    CHECK(texture.rgba.size() == 512u * 512u * 4u);
    CHECK(texture.rgba[3] == 255);  // RGB PNG: opaque
    CHECK(texture.min_filter == clr::Filter::NearestMipmapLinear);
    CHECK(texture.mag_filter == clr::Filter::Linear);
    CHECK(texture.wrap_s == clr::WrapMode::Repeat);
    CHECK(texture.wrap_t == clr::WrapMode::Repeat);
    REQUIRE(scene.materials.size() == 1);
    CHECK(scene.materials[0].base_color_texture == 0);
    CHECK(scene.materials[0].base_color_texcoord == 0);
    CHECK(scene.has_texcoords());
    REQUIRE(scene.meshes.size() == 1);
    CHECK(scene.meshes[0].texcoords.size() == scene.meshes[0].positions.size());
    REQUIRE(scene.cameras.size() == 1);
    const clr::Camera& camera = scene.cameras[0];
    CHECK(camera.type == clr::Camera::Type::Perspective);
    CHECK(camera.yfov == 0.6605925559997559f);
    CHECK(camera.aspect == 1.5f);
    CHECK(camera.znear == 1.0f);
    CHECK(camera.zfar == 10000.0f);
    // Root scale 0.01 times the camera node's translation (400.113, 463.264, -431.078).
    check_vec3(glm::vec3(camera.world[3]), 4.00113f, 4.63264f, -4.31078f, 1e-4f);
}

TEST_CASE("BoxVertexColors reads COLOR_0 as linear RGBA", "[scene][gltf]") {
    const clr::Scene scene = clr::load_gltf(kProjectScenes + "/BoxVertexColors/BoxVertexColors.gltf");
    CHECK(scene.triangle_count() == 12);
    REQUIRE(scene.meshes.size() == 1);
    const clr::Mesh& mesh = scene.meshes[0];
    REQUIRE(mesh.colors.size() == 24);
    CHECK(scene.has_colors());
    CHECK(mesh.material == -1);  // no material: the glTF default
    CHECK(mesh.colors[0] == glm::vec4(0.0f, 0.0f, 0.0f, 1.0f));
    CHECK(mesh.colors[1] == glm::vec4(1.0f, 0.0f, 0.0f, 1.0f));
    CHECK(mesh.colors[2] == glm::vec4(1.0f, 1.0f, 0.0f, 1.0f));
}

TEST_CASE("TextureCoordinateTest: five double-sided materials sharing one texture", "[scene][gltf]") {
    const clr::Scene scene =
        clr::load_gltf(kProjectScenes + "/TextureCoordinateTest/TextureCoordinateTest.gltf");
    CHECK(scene.triangle_count() == 10);
    CHECK(scene.textures.size() == 1);
    REQUIRE(scene.materials.size() == 5);
    for (const clr::Material& material : scene.materials) CHECK(material.double_sided);
    CHECK(scene.textures[0].width == 512);
    CHECK(scene.textures[0].height == 512);
}

// ---- the shared scene collection -----------------------------------------------------------------

TEST_CASE("every shared scene loads with the triangle count of INDEX.md", "[scene][gltf][shared]") {
    REQUIRE_SHARED_SCENES();
    struct Expected {
        const char* file;
        uint64_t triangles;
    };
    // SimpleInstancing: 12 x 125 instances (EXT_mesh_gpu_instancing, INDEX.md).
    const Expected expected[] = {
        {"Box/Box.gltf", 12},
        {"BoxTextured/BoxTextured.gltf", 12},
        {"BoxVertexColors/BoxVertexColors.gltf", 12},
        {"Triangle/Triangle.gltf", 1},
        {"TriangleWithoutIndices/TriangleWithoutIndices.gltf", 1},
        {"SimpleMeshes/SimpleMeshes.gltf", 2},
        {"Cameras/Cameras.gltf", 2},
        {"TextureCoordinateTest/TextureCoordinateTest.gltf", 10},
        {"TextureSettingsTest/TextureSettingsTest.gltf", 72},
        {"OrientationTest/OrientationTest.gltf", 524},
        {"AlphaBlendModeTest/AlphaBlendModeTest.gltf", 61},
        {"MultiUVTest/MultiUVTest.gltf", 12},
        {"NormalTangentTest/NormalTangentTest.gltf", 7774},
        {"VertexColorTest/VertexColorTest.gltf", 36},
        {"Duck/Duck.gltf", 4212},
        {"Avocado/Avocado.gltf", 682},
        {"WaterBottle/WaterBottle.gltf", 4510},
        {"Suzanne/Suzanne.gltf", 3936},
        {"MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.gltf", 1040409},
        {"MeshPrimitiveModes/MeshPrimitiveModes.gltf", 16},
        {"TwoSidedPlane/TwoSidedPlane.gltf", 2},
        {"BoxInterleaved/BoxInterleaved.gltf", 12},
        {"BoxTexturedNonPowerOfTwo/BoxTexturedNonPowerOfTwo.gltf", 12},
        {"TextureLinearInterpolationTest/TextureLinearInterpolationTest.gltf", 642},
        {"TextureEncodingTest/TextureEncodingTest.gltf", 3844},
        {"SimpleSparseAccessor/SimpleSparseAccessor.gltf", 12},
        {"SimpleInstancing/SimpleInstancing.gltf", 1500},
        {"AnimatedTriangle/AnimatedTriangle.gltf", 1},
        {"AnimatedCube/AnimatedCube.gltf", 12},
        {"BoxAnimated/BoxAnimated.gltf", 254},
        {"InterpolationTest/InterpolationTest.gltf", 110},
        {"SimpleSkin/SimpleSkin.gltf", 8},
        {"RiggedSimple/RiggedSimple.gltf", 188},
        {"RiggedFigure/RiggedFigure.gltf", 256},
        {"CesiumMan/CesiumMan.gltf", 4672},
        {"RecursiveSkeletons/RecursiveSkeletons.gltf", 6384},
        {"SimpleMorph/SimpleMorph.gltf", 1},
        {"AnimatedMorphCube/AnimatedMorphCube.gltf", 12},
        {"MorphPrimitivesTest/MorphPrimitivesTest.gltf", 32},
        {"MultipleScenes/MultipleScenes.gltf", 2},
        {"TextureTransformTest/TextureTransformTest.gltf", 24},
        {"UnlitTest/UnlitTest.gltf", 88},
        {"BoxWithSpaces/Box With Spaces.gltf", 12},
    };
    for (const Expected& scene_file : expected) {
        INFO(scene_file.file);
        clr::Scene scene;
        REQUIRE_NOTHROW(scene = clr::load_gltf(kSharedScenes + "/" + scene_file.file));
        CHECK(scene.triangle_count() == scene_file.triangles);
        glm::vec3 lo, hi;
        CHECK(scene.bounds(lo, hi));
    }
}

TEST_CASE("MetalRoughSpheresNoTextures: 1,040,409 triangles from shared accessors", "[scene][gltf][shared]") {
    REQUIRE_SHARED_SCENES();
    const clr::Scene scene =
        clr::load_gltf(kSharedScenes + "/MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.gltf");
    CHECK(scene.triangle_count() == 1040409);
    // 98 sphere primitives (one material each) and 25 label primitives, each in its own node.
    CHECK(scene.meshes.size() == 123);
    CHECK(scene.draws.size() == 123);
    CHECK(scene.materials.size() == 98);
}

TEST_CASE("SimpleMeshes: two nodes draw one stored mesh", "[scene][gltf][shared]") {
    REQUIRE_SHARED_SCENES();
    const clr::Scene scene = clr::load_gltf(kSharedScenes + "/SimpleMeshes/SimpleMeshes.gltf");
    REQUIRE(scene.meshes.size() == 1);
    REQUIRE(scene.draws.size() == 2);
    CHECK(scene.draws[0].mesh == 0);
    CHECK(scene.draws[1].mesh == 0);
    CHECK(scene.draws[0].world == glm::mat4(1.0f));
    check_vec3(glm::vec3(scene.draws[1].world[3]), 1.0f, 0.0f, 0.0f);
    CHECK(scene.triangle_count() == 2);
    CHECK(scene.vertex_count() == 6);
    glm::vec3 lo, hi;
    REQUIRE(scene.bounds(lo, hi));
    check_vec3(lo, 0.0f, 0.0f, 0.0f);
    check_vec3(hi, 2.0f, 1.0f, 0.0f);
}

TEST_CASE("TextureTransformTest: instanced meshes are stored once", "[scene][gltf][shared]") {
    REQUIRE_SHARED_SCENES();
    const clr::Scene scene =
        clr::load_gltf(kSharedScenes + "/TextureTransformTest/TextureTransformTest.gltf");
    CHECK(scene.triangle_count() == 24);
    CHECK(scene.draws.size() > scene.meshes.size());
}

TEST_CASE("SimpleSparseAccessor: sparse values replace the base positions", "[scene][gltf][shared]") {
    REQUIRE_SHARED_SCENES();
    const clr::Scene scene =
        clr::load_gltf(kSharedScenes + "/SimpleSparseAccessor/SimpleSparseAccessor.gltf");
    CHECK(scene.triangle_count() == 12);
    REQUIRE(scene.meshes.size() == 1);
    const clr::Mesh& mesh = scene.meshes[0];
    // No NORMAL: de-indexed. Triangle 0 is (0, 8, 7); sparse moved vertex 8 to (1, 2, 0).
    REQUIRE(mesh.positions.size() == 36);
    CHECK(mesh.positions[0] == glm::vec3(0.0f, 0.0f, 0.0f));
    CHECK(mesh.positions[1] == glm::vec3(1.0f, 2.0f, 0.0f));
    CHECK(mesh.positions[2] == glm::vec3(0.0f, 1.0f, 0.0f));
    // Triangle 4 is (2, 10, 9): vertex 10 moved to (3, 3, 0).
    CHECK(mesh.positions[13] == glm::vec3(3.0f, 3.0f, 0.0f));
    glm::vec3 lo, hi;
    REQUIRE(scene.bounds(lo, hi));
    check_vec3(hi, 6.0f, 4.0f, 0.0f);
}

TEST_CASE("BoxInterleaved has the geometry of Box", "[scene][gltf][shared]") {
    REQUIRE_SHARED_SCENES();
    const clr::Scene box = clr::load_gltf(kSharedScenes + "/Box/Box.gltf");
    const clr::Scene interleaved = clr::load_gltf(kSharedScenes + "/BoxInterleaved/BoxInterleaved.gltf");
    REQUIRE(box.meshes.size() == 1);
    REQUIRE(interleaved.meshes.size() == 1);
    CHECK(box.meshes[0].positions == interleaved.meshes[0].positions);
    CHECK(box.meshes[0].normals == interleaved.meshes[0].normals);
    CHECK(box.meshes[0].indices == interleaved.meshes[0].indices);
}

TEST_CASE("Triangle without normals gets flat normals, de-indexed", "[scene][gltf][shared]") {
    REQUIRE_SHARED_SCENES();
    for (const char* file :
         {"/Triangle/Triangle.gltf", "/TriangleWithoutIndices/TriangleWithoutIndices.gltf"}) {
        INFO(file);
        const clr::Scene scene = clr::load_gltf(kSharedScenes + file);
        REQUIRE(scene.meshes.size() == 1);
        const clr::Mesh& mesh = scene.meshes[0];
        CHECK(mesh.indices == std::vector<uint32_t>{0, 1, 2});
        REQUIRE(mesh.positions.size() == 3);
        CHECK(mesh.positions[0] == glm::vec3(0.0f, 0.0f, 0.0f));
        CHECK(mesh.positions[1] == glm::vec3(1.0f, 0.0f, 0.0f));
        CHECK(mesh.positions[2] == glm::vec3(0.0f, 1.0f, 0.0f));
        REQUIRE(mesh.normals.size() == 3);
        for (const glm::vec3& normal : mesh.normals) CHECK(normal == glm::vec3(0.0f, 0.0f, 1.0f));
    }
}

TEST_CASE("MultipleScenes draws its default scene (1)", "[scene][gltf][shared]") {
    REQUIRE_SHARED_SCENES();
    const clr::Scene scene = clr::load_gltf(kSharedScenes + "/MultipleScenes/MultipleScenes.gltf");
    CHECK(scene.triangle_count() == 2);  // scene 0 would be a single triangle
}

TEST_CASE("Cameras: perspective and orthographic glTF cameras", "[scene][camera][shared]") {
    REQUIRE_SHARED_SCENES();
    const clr::Scene scene = clr::load_gltf(kSharedScenes + "/Cameras/Cameras.gltf");
    REQUIRE(scene.cameras.size() == 2);
    const clr::Camera& perspective = scene.cameras[0];
    CHECK(perspective.type == clr::Camera::Type::Perspective);
    CHECK(perspective.yfov == 0.7f);
    CHECK(perspective.aspect == 1.0f);
    CHECK(perspective.znear == 0.01f);
    CHECK(perspective.zfar == 100.0f);
    CHECK(scene.cameras[1].type == clr::Camera::Type::Orthographic);
    CHECK(scene.cameras[1].xmag == 1.0f);
    CHECK(scene.cameras[1].ymag == 1.0f);

    const clr::View view = clr::make_view(scene, 0, 800, 600);
    CHECK_FALSE(view.orthographic);
    check_vec3(view.eye, 0.5f, 0.5f, 3.0f);
    check_vec3(view.forward, 0.0f, 0.0f, -1.0f);
    check_vec3(glm::vec3(view.view * glm::vec4(0.5f, 0.5f, 3.0f, 1.0f)), 0.0f, 0.0f, 0.0f);
    // The camera's own aspect ratio 1 wins over the viewport's 4/3: proj[0][0] == proj[1][1].
    CHECK(view.proj[1][1] == Approx(1.0 / std::tan(0.35)).epsilon(1e-6));
    CHECK(view.proj[0][0] == Approx(view.proj[1][1]).epsilon(1e-6));
    CHECK(view.znear == 0.01f);
    CHECK(view.zfar == 100.0f);

    const clr::View ortho = clr::make_view(scene, 1, 800, 600);
    CHECK(ortho.orthographic);
    CHECK(ortho.proj[0][0] == Approx(1.0f));
    CHECK(ortho.proj[1][1] == Approx(1.0f));
    CHECK(ortho.proj[2][2] == Approx(-2.0 / (100.0 - 0.01)).epsilon(1e-6));
    CHECK(ortho.proj[3][3] == 1.0f);

    try {
        clr::make_view(scene, 2, 800, 600);
        FAIL("camera 2 accepted");
    } catch (const clr::Error& e) {
        CHECK(std::string(e.what()) == "camera 2: the scene has 2 cameras");
    }
}

// ---- cameras -----------------------------------------------------------------------------------------

TEST_CASE("auto-fit camera of the unit box", "[camera]") {
    const clr::Scene box = clr::load_gltf(kProjectScenes + "/Box/Box.gltf");
    const clr::View view = clr::make_view(box, clr::kAutoCamera, 1024, 768);
    // c = 0, r = sqrt(3)/2, d = r / sin(22.5 deg) = 2.2630334, eye = d * (0.3, 0.4, 1) / sqrt(1.25).
    check_vec3(view.eye, 0.6072356f, 0.8096475f, 2.0241186f, 1e-5f);
    check_vec3(view.forward, -0.2683282f, -0.3577709f, -0.8944272f, 1e-6f);
    CHECK(view.znear == Approx(0.022630334f).epsilon(1e-6));
    CHECK(view.zfar == Approx(22.630334f).epsilon(1e-6));
    CHECK_FALSE(view.orthographic);
    // The centre lies on the view axis at distance d.
    check_vec3(glm::vec3(view.view * glm::vec4(0.0f, 0.0f, 0.0f, 1.0f)), 0.0f, 0.0f, -2.2630334f, 1e-5f);
    CHECK(view.proj[1][1] == Approx(2.4142136f).epsilon(1e-6));  // 1 / tan(22.5 deg)
    CHECK(view.proj[0][0] == Approx(2.4142136f * 768.0f / 1024.0f).epsilon(1e-6));
}

TEST_CASE("quads have a fixed camera looking down -Z", "[camera][synthetic]") {
    const clr::Scene quads = clr::make_synthetic_scene("quads:3", 1024, 768);
    const clr::View view = clr::make_view(quads, clr::kAutoCamera, 1024, 768);
    check_vec3(view.eye, 0.0f, 0.0f, 0.0f);
    check_vec3(view.forward, 0.0f, 0.0f, -1.0f);
    CHECK(view.znear == 0.5f);
    CHECK(view.zfar == 4.0f);
    CHECK(view.view == glm::mat4(1.0f));
    CHECK(view.proj[1][1] == Approx(2.4142136f).epsilon(1e-6));
    CHECK(view.proj[2][2] == Approx(-(4.0 + 0.5) / (4.0 - 0.5)).epsilon(1e-6));
}

TEST_CASE("look-at camera derives near and far from the distance", "[camera]") {
    const clr::View view = clr::make_look_at_view(glm::vec3(0.0f, 0.0f, 5.0f), glm::vec3(0.0f),
                                                  glm::vec3(0.0f, 1.0f, 0.0f), 0.785398163f, 640, 480);
    CHECK(view.znear == Approx(0.05f));
    CHECK(view.zfar == Approx(50.0f));
    check_vec3(view.forward, 0.0f, 0.0f, -1.0f);
    const clr::View given =
        clr::make_look_at_view(glm::vec3(0.0f, 0.0f, 5.0f), glm::vec3(0.0f), glm::vec3(0.0f, 1.0f, 0.0f),
                               0.785398163f, 640, 480, 1.0f, 7.0f);
    CHECK(given.znear == 1.0f);
    CHECK(given.zfar == 7.0f);
    CHECK_THROWS_AS(
        clr::make_look_at_view(glm::vec3(1.0f), glm::vec3(1.0f), glm::vec3(0.0f, 1.0f, 0.0f), 0.7f, 640, 480),
        clr::Error);
}

// ---- synthetic scenes ------------------------------------------------------------------------------

TEST_CASE("sphere triangle counts", "[synthetic]") {
    CHECK(clr::make_synthetic_scene("sphere:10000", 1024, 768).triangle_count() == 10200);
    CHECK(clr::make_synthetic_scene("sphere:1000000", 1024, 768).triangle_count() == 1002000);
    // N = 1: st = max(2, round((1 + sqrt 2) / 2)) = 2, 4 * 2 * 1 = 8 triangles.
    CHECK(clr::make_synthetic_scene("sphere:1", 1024, 768).triangle_count() == 8);
}

TEST_CASE("sphere:10000 vertices, triangles and material", "[synthetic]") {
    const clr::Scene scene = clr::make_synthetic_scene("sphere:10000", 1024, 768);
    REQUIRE(scene.meshes.size() == 1);
    REQUIRE(scene.draws.size() == 1);
    CHECK_FALSE(scene.has_fixed_camera);
    const clr::Mesh& mesh = scene.meshes[0];
    // st = 51, sl = 102: (51 + 1) * (102 + 1) vertices.
    REQUIRE(mesh.positions.size() == 52u * 103u);
    CHECK(mesh.normals == mesh.positions);
    CHECK(mesh.texcoords.empty());
    CHECK(mesh.positions[0] == glm::vec3(0.0f, 1.0f, 0.0f));
    // Vertex (1, 0): phi = pi / 51, theta = 0.
    check_vec3(mesh.positions[103], 0.061560906f, 0.998103329f, 0.0f, 1e-7f);
    // Vertex (1, 51): theta = pi: (-sin phi, cos phi, -sin phi sin pi ~ 0).
    check_vec3(mesh.positions[103 + 51], -0.061560906f, 0.998103329f, 0.0f, 1e-7f);
    // Vertex (1, 25): theta = 2 pi 25 / 102, just short of a quarter turn.
    const double theta = 2.0 * 3.14159265358979323846 * 25 / 102;
    check_vec3(mesh.positions[103 + 25], static_cast<float>(0.061560906 * std::cos(theta)), 0.998103329f,
               static_cast<float>(-0.061560906 * std::sin(theta)), 1e-7f);
    // Last vertex: the south pole on the seam.
    check_vec3(mesh.positions.back(), 0.0f, -1.0f, 0.0f, 1e-7f);
    // Cell (0, 0) only has (a, b, c) = ((0,0), (1,0), (1,1)); cell (1, 0) has both.
    REQUIRE(mesh.indices.size() == 10200u * 3u);
    CHECK(std::vector<uint32_t>(mesh.indices.begin(), mesh.indices.begin() + 3) ==
          std::vector<uint32_t>{0, 103, 104});
    CHECK(std::vector<uint32_t>(mesh.indices.begin() + 3, mesh.indices.begin() + 6) ==
          std::vector<uint32_t>{1, 104, 105});
    const size_t second_row = 102 * 3;  // the pole row has 102 triangles
    CHECK(std::vector<uint32_t>(mesh.indices.begin() + second_row, mesh.indices.begin() + second_row + 6) ==
          std::vector<uint32_t>{103, 206, 207, 103, 207, 104});
    // The last cell (50, 101) only has (a, c, d).
    CHECK(std::vector<uint32_t>(mesh.indices.end() - 3, mesh.indices.end()) ==
          std::vector<uint32_t>{50 * 103 + 101, 51 * 103 + 102, 50 * 103 + 102});
    REQUIRE(scene.materials.size() == 1);
    CHECK(scene.materials[0].base_color == glm::vec4(0.8f, 0.35f, 0.2f, 1.0f));
    CHECK(scene.materials[0].roughness == 0.4f);
    CHECK(scene.materials[0].base_color_texture == -1);
    glm::vec3 lo, hi;
    REQUIRE(scene.bounds(lo, hi));
    check_vec3(lo, -1.0f, -1.0f, -1.0f, 1e-3f);
    check_vec3(hi, 1.0f, 1.0f, 1.0f, 1e-3f);
}

TEST_CASE("sphere:N:tex has uvs and the checker", "[synthetic]") {
    const clr::Scene scene = clr::make_synthetic_scene("sphere:100:tex", 640, 480);
    // st = round((1 + sqrt 101) / 2) = round(5.52) = 6, sl = 12.
    CHECK(scene.triangle_count() == 4u * 6u * 5u);
    const clr::Mesh& mesh = scene.meshes[0];
    REQUIRE(mesh.texcoords.size() == 7u * 13u);
    CHECK(mesh.texcoords[0] == glm::vec2(0.0f, 0.0f));
    CHECK(mesh.texcoords[13 * 2 + 3] == glm::vec2(3.0f / 12.0f, 2.0f / 6.0f));
    CHECK(mesh.texcoords.back() == glm::vec2(1.0f, 1.0f));
    REQUIRE(scene.textures.size() == 1);
    CHECK(scene.materials[0].base_color == glm::vec4(1.0f));
    CHECK(scene.materials[0].base_color_texture == 0);
}

TEST_CASE("quads:3 geometry, materials and far-to-near order", "[synthetic]") {
    const clr::Scene scene = clr::make_synthetic_scene("quads:3", 1024, 768);
    CHECK(scene.triangle_count() == 6);
    REQUIRE(scene.meshes.size() == 3);
    REQUIRE(scene.draws.size() == 3);
    CHECK(scene.draws[0].mesh == 2);
    CHECK(scene.draws[1].mesh == 1);
    CHECK(scene.draws[2].mesh == 0);
    CHECK(scene.has_fixed_camera);
    CHECK(scene.fixed_near == 0.5f);
    CHECK(scene.fixed_far == 4.0f);
    const clr::Mesh& near_quad = scene.meshes[0];
    // hy = 1.25 tan(22.5 deg) = 0.51776695, hx = hy * 1024 / 768 = 0.69035594.
    REQUIRE(near_quad.positions.size() == 4);
    check_vec3(near_quad.positions[0], -0.69035594f, -0.51776695f, -1.0f);
    check_vec3(near_quad.positions[2], 0.69035594f, 0.51776695f, -1.0f);
    check_vec3(scene.meshes[2].positions[1], 3.0f * 0.69035594f, -3.0f * 0.51776695f, -3.0f, 1e-5f);
    CHECK(near_quad.indices == std::vector<uint32_t>{0, 1, 2, 0, 2, 3});
    for (const glm::vec3& normal : near_quad.normals) CHECK(normal == glm::vec3(0.0f, 0.0f, 1.0f));
    // hsv(0, 0.6, 0.9) = (0.9, 0.36, 0.36); hsv(1/3, ...) = (0.36, 0.9, 0.36); hsv(2/3, ...) = (0.36, 0.36,
    // 0.9).
    REQUIRE(scene.materials.size() == 3);
    check_vec3(glm::vec3(scene.materials[size_t(scene.meshes[0].material)].base_color), 0.9f, 0.36f, 0.36f);
    check_vec3(glm::vec3(scene.materials[size_t(scene.meshes[1].material)].base_color), 0.36f, 0.9f, 0.36f);
    check_vec3(glm::vec3(scene.materials[size_t(scene.meshes[2].material)].base_color), 0.36f, 0.36f, 0.9f);
    for (const clr::Material& material : scene.materials) CHECK(material.roughness == 0.5f);
}

TEST_CASE("quads:L:tex uses the checker with uvs", "[synthetic]") {
    const clr::Scene scene = clr::make_synthetic_scene("quads:2:tex", 800, 600);
    CHECK(scene.triangle_count() == 4);
    REQUIRE(scene.textures.size() == 1);
    for (const clr::Mesh& mesh : scene.meshes) {
        CHECK(mesh.texcoords == std::vector<glm::vec2>{{0, 0}, {1, 0}, {1, 1}, {0, 1}});
        REQUIRE(mesh.material >= 0);
        CHECK(scene.materials[size_t(mesh.material)].base_color == glm::vec4(1.0f));
        CHECK(scene.materials[size_t(mesh.material)].base_color_texture == 0);
    }
    CHECK(scene.fixed_far == 3.0f);
}

TEST_CASE("checker texture cells", "[synthetic]") {
    const clr::Texture checker = clr::make_checker_texture();
    REQUIRE(checker.width == 512);
    REQUIRE(checker.height == 256);
    REQUIRE(checker.rgba.size() == 512u * 256u * 4u);
    auto texel = [&](int x, int y) {
        const uint8_t* p = &checker.rgba[(size_t(y) * 512 + size_t(x)) * 4];
        return std::vector<int>{p[0], p[1], p[2], p[3]};
    };
    CHECK(texel(0, 0) == std::vector<int>{235, 235, 235, 255});
    CHECK(texel(31, 31) == std::vector<int>{235, 235, 235, 255});
    CHECK(texel(32, 0) == std::vector<int>{40, 90, 200, 255});
    CHECK(texel(0, 32) == std::vector<int>{40, 90, 200, 255});
    CHECK(texel(32, 32) == std::vector<int>{235, 235, 235, 255});
    CHECK(texel(511, 255) == std::vector<int>{235, 235, 235, 255});  // cell (15, 7): even
    CHECK(texel(480, 0) == std::vector<int>{40, 90, 200, 255});      // cell (15, 0): odd
    CHECK(checker.wrap_s == clr::WrapMode::Repeat);
    CHECK(checker.wrap_t == clr::WrapMode::Repeat);
}

TEST_CASE("malformed synthetic specs", "[synthetic]") {
    for (const char* spec :
         {"", "sphere", "sphere:", "sphere:abc", "sphere:-5", "sphere:0", "sphere:1.5", "cube:5",
          "sphere:10:foo", "quads:3:tex:x", "sphere:999999999999", "quads:9999999"}) {
        INFO(spec);
        try {
            clr::make_synthetic_scene(spec, 1024, 768);
            FAIL("accepted");
        } catch (const clr::Error& e) {
            CHECK_THAT(std::string(e.what()), StartsWith("synthetic scene '" + std::string(spec) + "': "));
        }
    }
    CHECK_THROWS_AS(clr::make_synthetic_scene("quads:2", 0, 768), clr::Error);
}

// ---- conversions on small hand-written files -------------------------------------------------------

TEST_CASE("strips, fans and lists become triangle lists in the conventional order", "[scene][gltf]") {
    TempDir dir;
    GltfBuilder gltf;
    const int positions = gltf.add_accessor(
        gltf.add_view(bytes_of<float>({0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0, 0, 2, 0})), kFloat, 5, "VEC3");
    const int normals = gltf.add_accessor(
        gltf.add_view(bytes_of<float>({0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1})), kFloat, 5, "VEC3");
    const int five =
        gltf.add_accessor(gltf.add_view(bytes_of<uint8_t>({0, 1, 2, 3, 4})), kUnsignedByte, 5, "SCALAR");
    const int seven = gltf.add_accessor(gltf.add_view(bytes_of<uint32_t>({4, 3, 2, 0, 1, 2, 3})),
                                        kUnsignedInt, 7, "SCALAR");
    const std::string attributes = "\"attributes\":{\"POSITION\":" + std::to_string(positions) +
                                   ",\"NORMAL\":" + std::to_string(normals) + "}";
    const std::string members =
        "\"meshes\":[{\"name\":\"M\",\"primitives\":["
        "{" +
        attributes + ",\"indices\":" + std::to_string(five) +
        ",\"mode\":5},"
        "{" +
        attributes + ",\"indices\":" + std::to_string(five) +
        ",\"mode\":6},"
        "{" +
        attributes + ",\"indices\":" + std::to_string(seven) +
        "},"
        "{" +
        attributes +
        ",\"mode\":5},"
        "{" +
        attributes +
        ",\"mode\":1}]}],"
        "\"nodes\":[{\"mesh\":0}],\"scenes\":[{\"nodes\":[0]}]";
    const clr::Scene scene = clr::load_gltf(gltf.write(dir, "modes.gltf", members));
    REQUIRE(scene.meshes.size() == 5);
    REQUIRE(scene.draws.size() == 5);
    CHECK(scene.meshes[0].indices == std::vector<uint32_t>{0, 1, 2, 2, 1, 3, 2, 3, 4});  // strip
    CHECK(scene.meshes[1].indices == std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 0, 3, 4});  // fan
    CHECK(scene.meshes[2].indices == std::vector<uint32_t>{4, 3, 2, 0, 1, 2});  // list, 1 index dropped
    CHECK(scene.meshes[3].indices == std::vector<uint32_t>{0, 1, 2, 2, 1, 3, 2, 3, 4});  // non-indexed strip
    CHECK(scene.meshes[4].topology == clr::Topology::Lines);  // non-indexed LINES: 1 vertex dropped
    CHECK(scene.meshes[4].indices == std::vector<uint32_t>{0, 1, 2, 3});
    CHECK(scene.triangle_count() == 3 + 3 + 2 + 3);
    CHECK(scene.line_count() == 2);
    CHECK(scene.warnings.empty());
}

TEST_CASE("points and lines: LINE_LOOP closes, LINE_STRIP chains, no normals are generated",
          "[scene][gltf]") {
    TempDir dir;
    GltfBuilder gltf;
    const int positions = gltf.add_accessor(
        gltf.add_view(bytes_of<float>({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 2, 2, 2})), kFloat, 5, "VEC3");
    const int four =
        gltf.add_accessor(gltf.add_view(bytes_of<uint16_t>({3, 0, 1, 2})), kUnsignedShort, 4, "SCALAR");
    const int bad = gltf.add_accessor(gltf.add_view(bytes_of<uint8_t>({0, 5})), kUnsignedByte, 2, "SCALAR");
    const std::string attributes = "\"attributes\":{\"POSITION\":" + std::to_string(positions) + "}";
    auto primitive = [&](int mode, int indices) {
        return "{" + attributes + (indices >= 0 ? ",\"indices\":" + std::to_string(indices) : std::string()) +
               ",\"mode\":" + std::to_string(mode) + "}";
    };
    auto scene_of = [&](const std::string& name, const std::string& primitives) {
        return clr::load_gltf(gltf.write(dir, name,
                                         "\"meshes\":[{\"name\":\"M\",\"primitives\":[" + primitives +
                                             "]}],\"nodes\":[{\"mesh\":0}],\"scenes\":[{\"nodes\":[0]}]"));
    };
    const clr::Scene scene =
        scene_of("lines.gltf", primitive(2, four) + "," + primitive(3, four) + "," + primitive(1, four) +
                                   "," + primitive(0, -1) + "," + primitive(3, -1));
    REQUIRE(scene.meshes.size() == 5);
    CHECK(scene.warnings.empty());
    const clr::Mesh& loop = scene.meshes[0];
    CHECK(loop.topology == clr::Topology::Lines);
    CHECK(loop.indices == std::vector<uint32_t>{3, 0, 0, 1, 1, 2, 2, 3});       // closed
    CHECK(scene.meshes[1].indices == std::vector<uint32_t>{3, 0, 0, 1, 1, 2});  // strip
    CHECK(scene.meshes[2].indices == std::vector<uint32_t>{3, 0, 1, 2});        // pairs
    CHECK(scene.meshes[3].topology == clr::Topology::Points);                   // in order
    CHECK(scene.meshes[3].indices == std::vector<uint32_t>{0, 1, 2, 3, 4});
    CHECK(scene.meshes[4].indices == std::vector<uint32_t>{0, 1, 1, 2, 2, 3, 3, 4});
    // No NORMAL: the vertices stay shared (no de-indexing for flat normals).
    CHECK(loop.positions.size() == 5);
    CHECK(loop.normals.size() == 5);
    CHECK(scene.line_count() == 4 + 3 + 2 + 4);
    CHECK(scene.point_count() == 5);
    CHECK(scene.triangle_count() == 0);
    // Bounds include the point (2, 2, 2) that only the points and the strips reach.
    glm::vec3 lo, hi;
    REQUIRE(scene.bounds(lo, hi));
    check_vec3(hi, 2.0f, 2.0f, 2.0f);
    // Indices are validated as for triangles.
    const std::string path = gltf.write(dir, "bad.gltf",
                                        "\"meshes\":[{\"primitives\":[" + primitive(1, bad) +
                                            "]}],\"nodes\":[{\"mesh\":0}],\"scenes\":[{\"nodes\":[0]}]");
    CHECK_THAT(load_error(path), Contains("index 5 out of range for 5 vertices"));
}

TEST_CASE("normalized integer attributes use the conventional formulas", "[scene][gltf]") {
    TempDir dir;
    write_file(dir.file("image.png"), encode_png(1, 1, 8, 2, {{10, 20, 30}}));
    GltfBuilder gltf;
    const int positions =
        gltf.add_accessor(gltf.add_view(bytes_of<float>({0, 0, 0, 1, 0, 0, 0, 1, 0})), kFloat, 3, "VEC3");
    // NORMAL as normalized signed bytes, padded to 4 bytes per element.
    const int normals =
        gltf.add_accessor(gltf.add_view(bytes_of<int8_t>({127, -128, 0, 0, 64, -127, 1, 0, 0, 0, -1, 0}), 4),
                          kByte, 3, "VEC3", true);
    const int colors =
        gltf.add_accessor(gltf.add_view(bytes_of<uint8_t>({0, 128, 255, 51, 255, 255, 255, 255, 1, 2, 3, 4})),
                          kUnsignedByte, 3, "VEC4", true);
    const int uvs = gltf.add_accessor(gltf.add_view(bytes_of<uint16_t>({0, 65535, 32768, 1, 65535, 0})),
                                      kUnsignedShort, 3, "VEC2", true);
    const std::string path = gltf.write(
        dir, "normalized.gltf",
        single_primitive("{\"attributes\":{\"POSITION\":" + std::to_string(positions) + ",\"NORMAL\":" +
                             std::to_string(normals) + ",\"COLOR_0\":" + std::to_string(colors) +
                             ",\"TEXCOORD_0\":" + std::to_string(uvs) + "},\"material\":0}",
                         "\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0}}}],"
                         "\"textures\":[{\"source\":0}],\"images\":[{\"uri\":\"image.png\"}]"));
    const clr::Scene scene = clr::load_gltf(path);
    REQUIRE(scene.meshes.size() == 1);
    const clr::Mesh& mesh = scene.meshes[0];
    REQUIRE(mesh.normals.size() == 3);
    CHECK(mesh.normals[0] == glm::vec3(1.0f, -1.0f, 0.0f));  // 127/127, max(-128/127, -1)
    CHECK(mesh.normals[1].x == 64.0f / 127.0f);
    CHECK(mesh.normals[1].y == -1.0f);
    CHECK(mesh.normals[1].z == 1.0f / 127.0f);
    CHECK(mesh.normals[2] == glm::vec3(0.0f, 0.0f, -1.0f / 127.0f));
    REQUIRE(mesh.colors.size() == 3);
    CHECK(mesh.colors[0] == glm::vec4(0.0f, 128.0f / 255.0f, 1.0f, 0.2f));
    CHECK(mesh.colors[0].g == Approx(0.50196078));
    CHECK(mesh.colors[1] == glm::vec4(1.0f));
    REQUIRE(mesh.texcoords.size() == 3);
    CHECK(mesh.texcoords[0] == glm::vec2(0.0f, 1.0f));
    CHECK(mesh.texcoords[1] == glm::vec2(32768.0f / 65535.0f, 1.0f / 65535.0f));
    CHECK(mesh.texcoords[1].x == Approx(0.50000763));
    CHECK(mesh.texcoords[2] == glm::vec2(1.0f, 0.0f));
    REQUIRE(scene.textures.size() == 1);
    CHECK(scene.textures[0].rgba == std::vector<uint8_t>{10, 20, 30, 255});
}

TEST_CASE("signed shorts clamp at -1 and interleaved views honour byteStride and byteOffset",
          "[scene][gltf]") {
    TempDir dir;
    GltfBuilder gltf;
    // Interleaved: position (3 floats) then normal (3 shorts + 2 padding bytes) -> 20-byte stride.
    std::vector<uint8_t> interleaved;
    auto put = [&](const std::vector<uint8_t>& bytes) {
        interleaved.insert(interleaved.end(), bytes.begin(), bytes.end());
    };
    put(bytes_of<float>({0, 0, 0}));
    put(bytes_of<int16_t>({-32768, 16384, 32767, 0}));
    put(bytes_of<float>({2, 0, 0}));
    put(bytes_of<int16_t>({0, 0, 32767, 0}));
    put(bytes_of<float>({0, 3, 0}));
    put(bytes_of<int16_t>({-32767, 0, 0, 0}));
    const int view = gltf.add_view(interleaved, 20);
    const int positions = gltf.add_accessor(view, kFloat, 3, "VEC3");
    const int normals = gltf.add_accessor(view, kShort, 3, "VEC3", true, 12);
    const clr::Scene scene = clr::load_gltf(
        gltf.write(dir, "interleaved.gltf",
                   single_primitive("{\"attributes\":{\"POSITION\":" + std::to_string(positions) +
                                    ",\"NORMAL\":" + std::to_string(normals) + "}}")));
    const clr::Mesh& mesh = scene.meshes[0];
    CHECK(mesh.positions == std::vector<glm::vec3>{{0, 0, 0}, {2, 0, 0}, {0, 3, 0}});
    CHECK(mesh.normals[0] == glm::vec3(-1.0f, 16384.0f / 32767.0f, 1.0f));
    CHECK(mesh.normals[1] == glm::vec3(0.0f, 0.0f, 1.0f));
    CHECK(mesh.normals[2] == glm::vec3(-1.0f, 0.0f, 0.0f));
}

TEST_CASE("a sparse accessor without a bufferView starts from zeros", "[scene][gltf]") {
    TempDir dir;
    GltfBuilder gltf;
    const int sparse_indices = gltf.add_view(bytes_of<uint16_t>({1, 2}));
    const int sparse_values = gltf.add_view(bytes_of<float>({1, 0, 0, 0, 1, 0}));
    const int positions = gltf.add_accessor(
        -1, kFloat, 3, "VEC3", false, 0,
        ",\"sparse\":{\"count\":2,\"indices\":{\"bufferView\":" + std::to_string(sparse_indices) +
            ",\"componentType\":5123},\"values\":{\"bufferView\":" + std::to_string(sparse_values) + "}}");
    const clr::Scene scene = clr::load_gltf(
        gltf.write(dir, "sparse.gltf",
                   single_primitive("{\"attributes\":{\"POSITION\":" + std::to_string(positions) + "}}")));
    REQUIRE(scene.meshes.size() == 1);
    CHECK(scene.meshes[0].positions == std::vector<glm::vec3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
}

TEST_CASE("flat normals of a degenerate triangle are +Z, colours are de-indexed with the positions",
          "[scene][gltf]") {
    TempDir dir;
    GltfBuilder gltf;
    const int positions = gltf.add_accessor(
        gltf.add_view(bytes_of<float>({0, 0, 0, 0, 0, 2, 0, 2, 0, 5, 5, 5})), kFloat, 4, "VEC3");
    const int colors = gltf.add_accessor(gltf.add_view(bytes_of<float>({0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f,
                                                                        0.7f, 0.8f, 0.9f, 1.0f, 1.0f, 1.0f})),
                                         kFloat, 4, "VEC3");
    // (0, 2, 1): cross((0,2,0), (0,0,2)) = (4, 0, 0) -> +X. (3, 3, 3): degenerate -> +Z.
    const int indices =
        gltf.add_accessor(gltf.add_view(bytes_of<uint16_t>({0, 2, 1, 3, 3, 3})), kUnsignedShort, 6, "SCALAR");
    const clr::Scene scene = clr::load_gltf(gltf.write(
        dir, "flat.gltf",
        single_primitive("{\"attributes\":{\"POSITION\":" + std::to_string(positions) + ",\"COLOR_0\":" +
                         std::to_string(colors) + "},\"indices\":" + std::to_string(indices) + "}")));
    const clr::Mesh& mesh = scene.meshes[0];
    REQUIRE(mesh.positions.size() == 6);
    CHECK(mesh.indices == std::vector<uint32_t>{0, 1, 2, 3, 4, 5});
    CHECK(mesh.positions[1] == glm::vec3(0.0f, 2.0f, 0.0f));
    for (int k = 0; k < 3; ++k) CHECK(mesh.normals[size_t(k)] == glm::vec3(1.0f, 0.0f, 0.0f));
    for (int k = 3; k < 6; ++k) CHECK(mesh.normals[size_t(k)] == glm::vec3(0.0f, 0.0f, 1.0f));
    REQUIRE(mesh.colors.size() == 6);
    CHECK(mesh.colors[1] == glm::vec4(0.7f, 0.8f, 0.9f, 1.0f));
    CHECK(mesh.colors[3] == glm::vec4(1.0f, 1.0f, 1.0f, 1.0f));
    // Bounds cover only referenced vertices, transformed: here all four.
    glm::vec3 lo, hi;
    REQUIRE(scene.bounds(lo, hi));
    check_vec3(hi, 5.0f, 5.0f, 5.0f);
}

TEST_CASE("bounds ignore unreferenced vertices and apply the node hierarchy", "[scene][gltf]") {
    TempDir dir;
    GltfBuilder gltf;
    const int positions = gltf.add_accessor(
        gltf.add_view(bytes_of<float>({0, 0, 0, 1, 0, 0, 0, 1, 0, 100, 100, 100})), kFloat, 4, "VEC3");
    const int indices =
        gltf.add_accessor(gltf.add_view(bytes_of<uint8_t>({0, 1, 2})), kUnsignedByte, 3, "SCALAR");
    // Parent: translate (10, 0, 0); child: scale 2, rotate 90 deg about Z (x -> y).
    const std::string members =
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":" + std::to_string(positions) +
        "},\"indices\":" + std::to_string(indices) +
        "}]}],\"nodes\":[{\"translation\":[10,0,0],\"children\":[1]},"
        "{\"mesh\":0,\"scale\":[2,2,2],\"rotation\":[0,0,1.4142135,1.4142135]}],\"scenes\":[{\"nodes\":[0]}]";
    const clr::Scene scene = clr::load_gltf(gltf.write(dir, "hierarchy.gltf", members));
    glm::vec3 lo, hi;
    REQUIRE(scene.bounds(lo, hi));
    // (1,0,0) -> (0,2,0) + (10,0,0); (0,1,0) -> (-2,0,0) + (10,0,0).
    check_vec3(lo, 8.0f, 0.0f, 0.0f, 1e-5f);
    check_vec3(hi, 10.0f, 2.0f, 0.0f, 1e-5f);
}

TEST_CASE("materials, KHR extensions, lights and cameras", "[scene][gltf]") {
    TempDir dir;
    write_file(dir.file("image.png"), encode_png(1, 1, 8, 2, {{1, 2, 3}}));
    GltfBuilder gltf;
    const int positions =
        gltf.add_accessor(gltf.add_view(bytes_of<float>({0, 0, 0, 1, 0, 0, 0, 1, 0})), kFloat, 3, "VEC3");
    const int uv0 = gltf.add_accessor(gltf.add_view(bytes_of<float>({0, 0, 1, 0, 0, 1})), kFloat, 3, "VEC2");
    const int uv1 =
        gltf.add_accessor(gltf.add_view(bytes_of<float>({0.25f, 0.5f, 1, 0, 0, 0})), kFloat, 3, "VEC2");
    const std::string members =
        "\"extensionsUsed\":[\"KHR_lights_punctual\",\"KHR_materials_emissive_strength\",\"KHR_texture_"
        "transform\","
        "\"KHR_materials_unlit\",\"EXT_foo\",\"EXT_bar\"],"
        "\"extensionsRequired\":[\"KHR_materials_unlit\"],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":" +
        std::to_string(positions) + ",\"TEXCOORD_0\":" + std::to_string(uv0) +
        ",\"TEXCOORD_1\":" + std::to_string(uv1) +
        "},\"material\":0}]}],"
        "\"materials\":[{\"name\":\"glow\",\"emissiveFactor\":[1,0.5,0],\"alphaMode\":\"MASK\","
        "\"alphaCutoff\":0.25,"
        "\"doubleSided\":true,\"extensions\":{\"KHR_materials_emissive_strength\":{\"emissiveStrength\":4},"
        "\"KHR_materials_unlit\":{}},"
        "\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.5,0.25,1,0.75],\"roughnessFactor\":0.3,"
        "\"metallicFactor\":0.1,\"baseColorTexture\":{\"index\":0,\"extensions\":{\"KHR_texture_transform\":"
        "{\"offset\":[0.5,0],\"scale\":[2,2],\"texCoord\":1}}}}}],"
        "\"textures\":[{\"source\":0,\"sampler\":0}],\"images\":[{\"uri\":\"image.png\"}],"
        "\"samplers\":[{\"wrapS\":33071,\"wrapT\":33648,\"minFilter\":9728,\"magFilter\":9728}],"
        "\"extensions\":{\"KHR_lights_punctual\":{\"lights\":[{\"name\":\"spot\",\"type\":\"spot\",\"color\":"
        "[1,0,0],"
        "\"intensity\":3,\"range\":9,\"spot\":{\"innerConeAngle\":0.1,\"outerConeAngle\":0.5}}]}},"
        "\"cameras\":[{\"type\":\"perspective\",\"perspective\":{\"yfov\":1.0,\"znear\":0.5}}],"
        "\"nodes\":[{\"mesh\":0},{\"translation\":[1,2,3],\"rotation\":[0.70710678,0,0,0.70710678],"
        "\"extensions\":{\"KHR_lights_punctual\":{\"light\":0}}},{\"camera\":0,\"translation\":[0,0,5]}],"
        "\"scenes\":[{\"nodes\":[0,1,2]}]";
    const clr::Scene scene = clr::load_gltf(gltf.write(dir, "features.gltf", members));
    REQUIRE(scene.materials.size() == 1);
    const clr::Material& material = scene.materials[0];
    CHECK(material.base_color == glm::vec4(0.5f, 0.25f, 1.0f, 0.75f));
    CHECK(material.roughness == 0.3f);
    CHECK(material.metallic == 0.1f);
    CHECK(material.emissive == glm::vec3(4.0f, 2.0f, 0.0f));
    CHECK(material.alpha_mode == clr::AlphaMode::Mask);
    CHECK(material.alpha_cutoff == 0.25f);
    CHECK(material.double_sided);
    CHECK(material.unlit);
    CHECK(material.base_color_texture == 0);
    CHECK(material.base_color_texcoord == 1);
    // TEXCOORD_1 with T * R * S applied: (0.25, 0.5) * 2 + (0.5, 0) = (1, 1); (1, 0) -> (2.5, 0).
    const clr::Mesh& mesh = scene.meshes[0];
    REQUIRE(mesh.texcoords.size() == 3);
    CHECK(mesh.texcoords[0] == glm::vec2(1.0f, 1.0f));
    CHECK(mesh.texcoords[1] == glm::vec2(2.5f, 0.0f));
    REQUIRE(scene.textures.size() == 1);
    const clr::Texture& texture = scene.textures[0];
    CHECK(texture.wrap_s == clr::WrapMode::ClampToEdge);
    CHECK(texture.wrap_t == clr::WrapMode::MirroredRepeat);
    CHECK(texture.min_filter == clr::Filter::Nearest);
    CHECK(texture.mag_filter == clr::Filter::Nearest);

    REQUIRE(scene.lights.size() == 1);
    const clr::Light& light = scene.lights[0];
    CHECK(light.type == clr::Light::Type::Spot);
    CHECK(light.color == glm::vec3(1.0f, 0.0f, 0.0f));
    CHECK(light.intensity == 3.0f);
    CHECK(light.range == 9.0f);
    CHECK(light.inner_cone == 0.1f);
    CHECK(light.outer_cone == 0.5f);
    check_vec3(light.position, 1.0f, 2.0f, 3.0f);
    // 90 degrees about +X turns -Z into +Y.
    check_vec3(light.direction, 0.0f, 1.0f, 0.0f, 1e-6f);

    REQUIRE(scene.cameras.size() == 1);
    CHECK(scene.cameras[0].zfar == 0.0f);
    const clr::View view = clr::make_view(scene, 0, 200, 100);
    // Infinite far plane: proj[2][2] = -1, proj[3][2] = -2 znear; aspect from the viewport.
    CHECK(view.proj[2][2] == Approx(-1.0f));
    CHECK(view.proj[3][2] == Approx(-1.0f));
    CHECK(view.proj[0][0] == Approx(view.proj[1][1] / 2.0f));
    CHECK(view.zfar == 0.0f);
    check_vec3(view.eye, 0.0f, 0.0f, 5.0f);

    int extension_warnings = 0;
    for (const std::string& warning : scene.warnings) {
        if (warning.find("EXT_foo") != std::string::npos) {
            ++extension_warnings;
            CHECK_THAT(warning, Contains("EXT_bar"));
            CHECK_THAT(warning, !Contains("KHR_"));
        }
    }
    CHECK(extension_warnings == 1);
}

TEST_CASE("images: grey, grey+alpha and 16-bit channels become RGBA8", "[scene][gltf]") {
    struct Case {
        int bit_depth, color_type;
        std::vector<uint8_t> row;
        std::vector<uint8_t> rgba;
    };
    // 16-bit values are big-endian in PNG: 0x1234 = 4660 -> (4660 + 128) / 257 = 18; 0xFFFF -> 255;
    // 0x0080 = 128 -> 0; 0x0081 = 129 -> 1.
    const Case cases[] = {
        {8, 0, {77}, {77, 77, 77, 255}},
        {8, 4, {77, 9}, {77, 77, 77, 9}},
        {8, 6, {1, 2, 3, 4}, {1, 2, 3, 4}},
        {16, 6, {0x12, 0x34, 0xFF, 0xFF, 0x00, 0x80, 0x00, 0x81}, {18, 255, 0, 1}},
        {16, 0, {0x80, 0x00}, {128, 128, 128, 255}},  // 32768 -> 32896 / 257 = 128
    };
    for (const Case& image : cases) {
        INFO("bit depth " << image.bit_depth << ", colour type " << image.color_type);
        TempDir dir;
        const clr::Scene scene = clr::load_gltf(
            textured_triangle(dir, encode_png(1, 1, image.bit_depth, image.color_type, {image.row})));
        REQUIRE(scene.textures.size() == 1);
        CHECK(scene.textures[0].width == 1);
        CHECK(scene.textures[0].rgba == image.rgba);
    }
}

TEST_CASE("GLB files load from their BIN chunk", "[scene][gltf]") {
    TempDir dir;
    GltfBuilder gltf;
    const int positions =
        gltf.add_accessor(gltf.add_view(bytes_of<float>({0, 0, 0, 1, 0, 0, 0, 1, 0})), kFloat, 3, "VEC3");
    std::string json =
        gltf.json(single_primitive("{\"attributes\":{\"POSITION\":" + std::to_string(positions) + "}}"));
    // The BIN chunk replaces the external buffer: drop its uri.
    const std::string external = "\"uri\":\"data.bin\",";
    json.erase(json.find(external), external.size());
    while (json.size() % 4 != 0) json += ' ';
    std::vector<uint8_t> bin = gltf.bin;
    while (bin.size() % 4 != 0) bin.push_back(0);
    std::vector<uint8_t> glb;
    auto put32 = [&](uint32_t value) {
        for (int shift = 0; shift < 32; shift += 8) glb.push_back(static_cast<uint8_t>(value >> shift));
    };
    glb.insert(glb.end(), {'g', 'l', 'T', 'F'});
    put32(2);
    put32(static_cast<uint32_t>(12 + 8 + json.size() + 8 + bin.size()));
    put32(static_cast<uint32_t>(json.size()));
    put32(0x4E4F534A);
    glb.insert(glb.end(), json.begin(), json.end());
    put32(static_cast<uint32_t>(bin.size()));
    put32(0x004E4942);
    glb.insert(glb.end(), bin.begin(), bin.end());
    write_file(dir.file("triangle.glb"), glb);
    const clr::Scene scene = clr::load_gltf(dir.file("triangle.glb"));
    CHECK(scene.triangle_count() == 1);

    // A BIN chunk claiming more bytes than the file holds.
    std::vector<uint8_t> truncated(glb.begin(), glb.end() - 8);
    for (int k = 0; k < 4; ++k) truncated[size_t(8 + k)] = static_cast<uint8_t>(truncated.size() >> (8 * k));
    write_file(dir.file("truncated.glb"), truncated);
    CHECK_THAT(load_error(dir.file("truncated.glb")),
               StartsWith(dir.file("truncated.glb") + ": invalid GLB"));

    write_text(dir.file("text.glb"), "{\"asset\":{\"version\":\"2.0\"}}");
    CHECK_THAT(load_error(dir.file("text.glb")), StartsWith(dir.file("text.glb") + ": ") && Contains("GLB"));
}

// ---- errors and warnings -----------------------------------------------------------------------------

TEST_CASE("load errors are one line and start with the path", "[scene][gltf][errors]") {
    TempDir dir;
    SECTION("missing file") {
        const std::string path = dir.file("does_not_exist.gltf");
        const std::string message = load_error(path);
        CHECK_THAT(message, StartsWith(path + ": ") && Contains("cannot open"));
    }
    SECTION("a directory") {
        CHECK_THAT(load_error(dir.path.string()), StartsWith(dir.path.string() + ": "));
    }
    SECTION("truncated JSON") {
        std::ifstream box(kProjectScenes + "/Box/Box.gltf");
        std::string text((std::istreambuf_iterator<char>(box)), std::istreambuf_iterator<char>());
        REQUIRE(text.size() > 100);
        write_text(dir.file("truncated.gltf"), text.substr(0, text.size() / 2));
        const std::string message = load_error(dir.file("truncated.gltf"));
        CHECK_THAT(message, StartsWith(dir.file("truncated.gltf") + ": "));
        CHECK(message.find('\n') == std::string::npos);
    }
    SECTION("index out of range") {
        GltfBuilder gltf;
        const int positions =
            gltf.add_accessor(gltf.add_view(bytes_of<float>({0, 0, 0, 1, 0, 0, 0, 1, 0})), kFloat, 3, "VEC3");
        const int indices =
            gltf.add_accessor(gltf.add_view(bytes_of<uint16_t>({0, 1, 57})), kUnsignedShort, 3, "SCALAR");
        const std::string path =
            gltf.write(dir, "index.gltf",
                       single_primitive("{\"attributes\":{\"POSITION\":" + std::to_string(positions) +
                                        "},\"indices\":" + std::to_string(indices) + "}"));
        CHECK(load_error(path) == path + ": index 57 out of range for 3 vertices in mesh 'M' primitive 0");
    }
    SECTION("accessor past the end of its bufferView") {
        GltfBuilder gltf;
        const int positions =
            gltf.add_accessor(gltf.add_view(bytes_of<float>({0, 0, 0, 1, 0, 0, 0, 1, 0})), kFloat, 4, "VEC3");
        const std::string path =
            gltf.write(dir, "accessor.gltf",
                       single_primitive("{\"attributes\":{\"POSITION\":" + std::to_string(positions) + "}}"));
        const std::string message = load_error(path);
        CHECK_THAT(message, StartsWith(path + ": accessor 0") && Contains("bufferView 0"));
    }
    SECTION("interleaved accessor whose last element runs past the view") {
        GltfBuilder gltf;
        const int view = gltf.add_view(std::vector<uint8_t>(60, 0), 24);
        const int positions =
            gltf.add_accessor(view, kFloat, 3, "VEC3", false, 12);  // needs 12 + 48 + 12 = 72
        const std::string path =
            gltf.write(dir, "stride.gltf",
                       single_primitive("{\"attributes\":{\"POSITION\":" + std::to_string(positions) + "}}"));
        CHECK_THAT(load_error(path), StartsWith(path + ": accessor 0") && Contains("[12, 72)"));
    }
    SECTION("bufferView past the end of its buffer") {
        GltfBuilder gltf;
        gltf.add_accessor(gltf.add_view(bytes_of<float>({0, 0, 0, 1, 0, 0, 0, 1, 0})), kFloat, 3, "VEC3");
        gltf.views[0] = "{\"buffer\":0,\"byteOffset\":4,\"byteLength\":36}";
        const std::string path =
            gltf.write(dir, "view.gltf", single_primitive("{\"attributes\":{\"POSITION\":0}}"));
        CHECK_THAT(load_error(path),
                   StartsWith(path + ": bufferView 0") && Contains("out of range of buffer 0"));
    }
    SECTION("sparse index out of range") {
        GltfBuilder gltf;
        const int sparse_indices = gltf.add_view(bytes_of<uint8_t>({3, 0, 0, 0}));
        const int sparse_values = gltf.add_view(bytes_of<float>({1, 0, 0}));
        const int positions = gltf.add_accessor(
            -1, kFloat, 3, "VEC3", false, 0,
            ",\"sparse\":{\"count\":1,\"indices\":{\"bufferView\":" + std::to_string(sparse_indices) +
                ",\"componentType\":5121},\"values\":{\"bufferView\":" + std::to_string(sparse_values) +
                "}}");
        const std::string path =
            gltf.write(dir, "sparse.gltf",
                       single_primitive("{\"attributes\":{\"POSITION\":" + std::to_string(positions) + "}}"));
        CHECK_THAT(load_error(path), StartsWith(path + ": accessor 0") && Contains("sparse index 3"));
    }
    SECTION("unsupported required extension") {
        GltfBuilder gltf;
        const std::string path = gltf.write(dir, "draco.gltf",
                                            "\"extensionsUsed\":[\"KHR_draco_mesh_compression\"],"
                                            "\"extensionsRequired\":[\"KHR_draco_mesh_compression\"]");
        CHECK_THAT(load_error(path), StartsWith(path + ": ") && Contains("KHR_draco_mesh_compression"));
    }
    SECTION("no triangles") {
        GltfBuilder gltf;
        const std::string path = gltf.write(dir, "empty.gltf", "\"nodes\":[{}],\"scenes\":[{\"nodes\":[0]}]");
        CHECK(load_error(path) == path + ": the scene has no triangles, lines or points to draw");
    }
    SECTION("node cycle") {
        GltfBuilder gltf;
        const std::string path =
            gltf.write(dir, "cycle.gltf",
                       "\"nodes\":[{\"children\":[1]},{\"children\":[0]}],\"scenes\":[{\"nodes\":[0]}]");
        CHECK_THAT(load_error(path), StartsWith(path + ": node 0") && Contains("ancestor"));
    }
    SECTION("missing image") {
        const std::string path = textured_triangle(dir, {});
        fs::remove(dir.file("image.png"));
        CHECK_THAT(load_error(path), StartsWith(path + ": texture 0 ('image.png')"));
    }
    SECTION("absurd image size") {
        std::vector<uint8_t> png = encode_png(1, 1, 8, 2, {{0, 0, 0}});
        png[16] = 0x00;  // IHDR width = 0x000186A0 = 100000
        png[17] = 0x01;
        png[18] = 0x86;
        png[19] = 0xA0;
        const std::string path = textured_triangle(dir, png);
        CHECK_THAT(load_error(path), StartsWith(path + ": ") && Contains("100000 x 1"));
    }
    SECTION("image bufferView past the end of its buffer") {
        GltfBuilder gltf;
        const int positions =
            gltf.add_accessor(gltf.add_view(bytes_of<float>({0, 0, 0, 1, 0, 0, 0, 1, 0})), kFloat, 3, "VEC3");
        gltf.add_view(std::vector<uint8_t>(8, 0));
        gltf.views.back() = "{\"buffer\":0,\"byteOffset\":36,\"byteLength\":4000}";
        const std::string path =
            gltf.write(dir, "image_view.gltf",
                       single_primitive("{\"attributes\":{\"POSITION\":" + std::to_string(positions) + "}}",
                                        "\"images\":[{\"bufferView\":1,\"mimeType\":\"image/png\"}]"));
        CHECK_THAT(load_error(path),
                   StartsWith(path + ": ") && Contains("image 0") && Contains("out of range"));
    }
    SECTION("material that does not exist") {
        GltfBuilder gltf;
        const int positions =
            gltf.add_accessor(gltf.add_view(bytes_of<float>({0, 0, 0, 1, 0, 0, 0, 1, 0})), kFloat, 3, "VEC3");
        const std::string path =
            gltf.write(dir, "material.gltf",
                       single_primitive("{\"attributes\":{\"POSITION\":" + std::to_string(positions) +
                                        "},\"material\":4}"));
        CHECK_THAT(load_error(path), StartsWith(path + ": mesh 'M' primitive 0: material 4"));
    }
}

TEST_CASE("every error message is a single line", "[scene][gltf][errors]") {
    TempDir dir;
    const std::vector<std::string> broken = {
        "",
        "{",
        "[1,2]",
        "{\"asset\":{}}",
        "{\"asset\":{\"version\":\"2.0\"},\"buffers\":[{\"byteLength\":8}]}",
        "{\"asset\":{\"version\":\"2.0\"},\"buffers\":[{\"uri\":\"missing.bin\",\"byteLength\":8}]}",
        "{\"asset\":{\"version\":\"2.0\"},\"accessors\":[{\"componentType\":5126,\"count\":1}]}",
        "{\"asset\":{\"version\":\"2.0\"},\"scene\":3}",
    };
    for (size_t i = 0; i < broken.size(); ++i) {
        INFO(broken[i]);
        const std::string path = dir.file("broken" + std::to_string(i) + ".gltf");
        write_text(path, broken[i]);
        const std::string message = load_error(path);
        CHECK_THAT(message, StartsWith(path + ": "));
        CHECK(message.find('\n') == std::string::npos);
    }
}

TEST_CASE("non-finite positions drop their triangles with a warning", "[scene][gltf]") {
    TempDir dir;
    GltfBuilder gltf;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const int positions = gltf.add_accessor(
        gltf.add_view(bytes_of<float>({0, 0, 0, 1, 0, 0, 0, 1, 0, nan, 0, 0})), kFloat, 4, "VEC3");
    const int indices =
        gltf.add_accessor(gltf.add_view(bytes_of<uint8_t>({0, 1, 2, 0, 3, 2})), kUnsignedByte, 6, "SCALAR");
    const clr::Scene scene = clr::load_gltf(
        gltf.write(dir, "nan.gltf",
                   single_primitive("{\"attributes\":{\"POSITION\":" + std::to_string(positions) +
                                    "},\"indices\":" + std::to_string(indices) + "}")));
    CHECK(scene.triangle_count() == 1);
    REQUIRE(scene.warnings.size() == 1);
    CHECK_THAT(scene.warnings[0], Contains("POSITION accessor 0") && Contains("dropped 1 triangle"));
    glm::vec3 lo, hi;
    REQUIRE(scene.bounds(lo, hi));
    check_vec3(hi, 1.0f, 1.0f, 0.0f);
}

TEST_CASE("a node the scene reaches twice is drawn once, with a warning", "[scene][gltf]") {
    TempDir dir;
    GltfBuilder gltf;
    const int positions =
        gltf.add_accessor(gltf.add_view(bytes_of<float>({0, 0, 0, 1, 0, 0, 0, 1, 0})), kFloat, 3, "VEC3");
    const clr::Scene scene = clr::load_gltf(
        gltf.write(dir, "twice.gltf",
                   "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":" + std::to_string(positions) +
                       "}}]}],\"nodes\":[{\"children\":[1]},{\"mesh\":0}],\"scenes\":[{\"nodes\":[0,1,0]}]"));
    CHECK(scene.draws.size() == 1);
    REQUIRE(scene.warnings.size() == 2);
    CHECK_THAT(scene.warnings[0], Contains("node 1 is reached more than once"));
    CHECK_THAT(scene.warnings[1], Contains("node 0 is reached more than once"));
}

TEST_CASE("without scenes every parentless node is a root, in order", "[scene][gltf]") {
    TempDir dir;
    GltfBuilder gltf;
    const int positions =
        gltf.add_accessor(gltf.add_view(bytes_of<float>({0, 0, 0, 1, 0, 0, 0, 1, 0})), kFloat, 3, "VEC3");
    const clr::Scene scene = clr::load_gltf(
        gltf.write(dir, "rootless.gltf",
                   "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":" + std::to_string(positions) +
                       "}}]}],\"nodes\":[{\"mesh\":0,\"translation\":[1,0,0]},{\"children\":[0],"
                       "\"translation\":[0,5,0]},"
                       "{\"mesh\":0,\"translation\":[0,0,7]}]"));
    // Roots: node 1 (with child 0) then node 2.
    REQUIRE(scene.draws.size() == 2);
    check_vec3(glm::vec3(scene.draws[0].world[3]), 1.0f, 5.0f, 0.0f);
    check_vec3(glm::vec3(scene.draws[1].world[3]), 0.0f, 0.0f, 7.0f);
    CHECK(scene.meshes.size() == 1);
}
