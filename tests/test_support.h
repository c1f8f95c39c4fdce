// test_support.h: small helpers shared by the test files: the device under test, scenes built
// from window-space triangles, and rendering to host arrays.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <catch2/catch.hpp>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "common/srgb.h"
#include "oracle/reference_renderer.h"
#include "pipeline/opencl_device.h"
#include "pipeline/pipeline.h"
#include "pipeline/renderer.h"
#include "pipeline/stage_inputs.h"
#include "scene/camera.h"
#include "scene/scene.h"

namespace test_support {

// CLRASTER_TEST_DEVICE selects the device (index or name substring, as --device); default: first.
inline clr::DeviceInfo test_device() {
    const char* choice = std::getenv("CLRASTER_TEST_DEVICE");
    return clr::select_device(choice ? choice : "");
}

// True when the device under test is the Oclgrind simulator, which runs kernels thousands of
// times slower than PoCL: heavy tests use smaller images there (the kernel paths stay the same).
inline bool running_on_simulator() {
    static const bool simulator = [] {
        clr::DeviceInfo d = test_device();
        std::string name = d.platform_name + " " + d.device_name;
        std::transform(name.begin(), name.end(), name.begin(),
                       [](unsigned char c) { return std::tolower(c); });
        return name.find("oclgrind") != std::string::npos;
    }();
    return simulator;
}

// The devices the cross-device tests compare: CLRASTER_TEST_DEVICES (comma-separated indices or
// name substrings) when set, else every device of every platform.
inline std::vector<clr::DeviceInfo> test_devices() {
    const char* list = std::getenv("CLRASTER_TEST_DEVICES");
    if (!list || !*list) return clr::list_devices();
    std::vector<clr::DeviceInfo> out;
    std::stringstream ss(list);
    std::string choice;
    while (std::getline(ss, choice, ',')) out.push_back(clr::select_device(choice));
    return out;
}

// The main glTF file of every scene folder in scenes/ and ../shared/scenes/. On the Oclgrind
// simulator (thousands of times slower than PoCL) the repository's own scenes stand for all.
inline std::vector<std::string> scene_files() {
    std::vector<std::string> files;
    std::vector<const char*> roots = {"/scenes"};
    if (!running_on_simulator()) roots.push_back("/../shared/scenes");
    for (const char* root : roots) {
        std::filesystem::path dir = std::filesystem::path(CLRASTER_SOURCE_DIR).concat(root);
        if (!std::filesystem::is_directory(dir)) continue;
        std::vector<std::filesystem::path> folders;
        for (const auto& entry : std::filesystem::directory_iterator(dir))
            if (entry.is_directory()) folders.push_back(entry.path());
        std::sort(folders.begin(), folders.end());
        for (const auto& folder : folders) {
            std::filesystem::path main = folder / (folder.filename().string() + ".gltf");
            if (!std::filesystem::exists(main)) main = folder / (folder.filename().string() + ".glb");
            if (std::filesystem::exists(main)) files.push_back(main.string());
        }
    }
    return files;
}

// A view whose view and projection are the identity: clip = world, w = 1, so NDC = position and a
// window coordinate x maps to position (2 x / width - 1), exactly for binary fractions.
inline clr::View identity_view() {
    clr::View v;
    v.eye = glm::vec3(0.0f, 0.0f, 10.0f);
    v.forward = glm::vec3(0.0f, 0.0f, -1.0f);
    return v;
}

// NDC position of a window-space point for a width x height viewport.
inline glm::vec3 ndc(double wx, double wy, double z, int width, int height) {
    return glm::vec3(float(2.0 * wx / width - 1.0), float(2.0 * wy / height - 1.0), float(z));
}

// One mesh, identity transform, normals +Z, one double-sided material (so winding never culls
// unless asked).
inline clr::Scene triangles_scene(const std::vector<glm::vec3>& positions,
                                  const std::vector<uint32_t>& indices, bool double_sided = true) {
    clr::Scene scene;
    scene.source = "test scene";
    clr::Mesh mesh;
    mesh.positions = positions;
    mesh.normals.assign(positions.size(), glm::vec3(0.0f, 0.0f, 1.0f));
    mesh.indices = indices;
    mesh.material = 0;
    clr::Material material;
    material.double_sided = double_sided;
    scene.materials.push_back(material);
    scene.meshes.push_back(mesh);
    scene.draws.push_back(clr::Draw{0, glm::mat4(1.0f)});
    return scene;
}

struct Rendered {
    std::vector<uint64_t> visibility;  // window rows, bottom first
    std::vector<float> color;          // linear RGBA, image rows, top first
    std::vector<uint8_t> rgba8;        // image rows, top first
};

// A renderer on the test device that has loaded `scene` at width x height and rendered one frame
// from `view`, for tests that read its buffers.
inline std::unique_ptr<clr::Renderer> rendered_frame(const clr::Scene& scene, const clr::View& view,
                                                     int width, int height,
                                                     clr::RenderSettings settings = {}) {
    settings.width = width;
    settings.height = height;
    auto renderer = std::make_unique<clr::Renderer>(test_device());
    renderer->load(scene, settings);
    renderer->render(view);
    return renderer;
}

inline Rendered render(const clr::Scene& scene, const clr::View& view, int width, int height,
                       clr::RenderSettings settings = {}) {
    std::unique_ptr<clr::Renderer> r = rendered_frame(scene, view, width, height, settings);
    return {r->read_visibility(), r->read_color_linear(), r->read_rgba8()};
}

inline uint32_t triangle_of(uint64_t key) {
    return uint32_t(key & 0xFFFFFFFFu);
}

inline float depth_of(uint64_t key) {
    uint32_t bits = uint32_t(key >> 32);
    float z;
    std::memcpy(&z, &bits, 4);
    return z;
}

// One pipeline for running single stages on buffers a test fills itself (the kernel-level tests).
// options: the program's build options ("" reads every setting from FrameParams at run time).
struct StageRunner {
    clr::Pipeline p;

    explicit StageRunner(const std::string& options = "", const clr::DeviceInfo& device = test_device()) {
        clr::create_pipeline(p, device);
        clr::build_kernels(p, options);
    }

    template <typename T>
    cl::Buffer input(const std::vector<T>& data, const char* what = "test input") {
        return clr::stage_input(p, data, what);
    }
    template <typename T>
    std::vector<T> read(const cl::Buffer& buffer, size_t count) {
        return clr::read_stage_output<T>(p, buffer, count);
    }
};

// clraster against the oracle for one frame.
struct OracleComparison {
    size_t pixels = 0;
    size_t certain = 0;            // pixels with no uncertainty: ids must match there
    size_t id_mismatches = 0;      // certain pixels whose triangle id differs
    size_t any_id_mismatches = 0;  // pixels whose triangle id differs, certain or not
    size_t coverage_checked = 0;   // pixels not next to a clipped edge: counts must match there
    size_t coverage_mismatches = 0;
    size_t any_coverage_mismatches = 0;  // anywhere, certain or not
    size_t uncertain_depth = 0, uncertain_edge = 0, uncertain_alpha = 0;
    size_t covered = 0;            // pixels the oracle's opaque pass covers
    size_t color_checked = 0;      // pixels with equal ids whose colour was compared
    size_t color_mismatches = 0;   // ... beyond the tolerance
    double max_color_error = 0.0;  // over the compared pixels, linear, any channel
    size_t nonfinite = 0;          // non-finite values in clraster's linear output
    std::string first_mismatch;    // the first id or coverage difference, for the test log

    std::string summary() const {
        std::ostringstream o;
        o << "pixels " << pixels << ", certain " << certain << ", id mismatches " << id_mismatches
          << " (anywhere " << any_id_mismatches << ")"
          << ", coverage mismatches " << coverage_mismatches << " of " << coverage_checked
          << ", uncertain depth " << uncertain_depth << " edge " << uncertain_edge << " alpha "
          << uncertain_alpha << ", covered " << covered << ", colour mismatches " << color_mismatches
          << " of " << color_checked << ", max colour error " << max_color_error << ", non-finite "
          << nonfinite;
        if (!first_mismatch.empty()) o << "; first: " << first_mismatch;
        return o.str();
    }
};

// Colour bound for the comparison: linear, per channel, relative to max(1, |oracle|).
// color_tolerance < 0 skips the colour comparison.
inline OracleComparison compare_with_oracle(clr::Renderer& renderer, const clr::ReferenceFrame& ref,
                                            double color_tolerance) {
    OracleComparison c;
    const int w = ref.width, h = ref.height;
    std::vector<uint64_t> vis = renderer.read_visibility();
    std::vector<uint32_t> counts = renderer.read_coverage_counts();
    std::vector<float> color = renderer.read_color_linear();  // image rows
    c.pixels = vis.size();
    for (int py = 0; py < h; ++py)
        for (int px = 0; px < w; ++px) {
            size_t p = size_t(py) * size_t(w) + size_t(px);
            uint8_t u = ref.visibility.uncertain[p];
            uint32_t id = triangle_of(vis[p]), ref_id = ref.visibility.triangle[p];
            c.uncertain_depth += (u & clr::kUncertainDepth) != 0;
            c.uncertain_edge += (u & clr::kUncertainEdge) != 0;
            c.uncertain_alpha += (u & clr::kUncertainAlpha) != 0;
            c.covered += ref_id != CLR_NO_TRIANGLE;
            auto describe = [&](const char* what, uint64_t got, uint64_t want) {
                if (!c.first_mismatch.empty()) return;
                std::ostringstream o;
                o << what << " at pixel (" << px << ", " << py << "): clraster " << got << ", oracle "
                  << want;
                c.first_mismatch = o.str();
            };
            c.any_id_mismatches += id != ref_id;
            if (u == 0) {
                ++c.certain;
                if (id != ref_id) {
                    ++c.id_mismatches;
                    describe("triangle id", id, ref_id);
                }
            }
            c.any_coverage_mismatches += counts[p] != ref.visibility.coverage[p];
            if (!(u & clr::kUncertainEdge)) {
                ++c.coverage_checked;
                if (counts[p] != ref.visibility.coverage[p]) {
                    ++c.coverage_mismatches;
                    describe("coverage count", counts[p], ref.visibility.coverage[p]);
                }
            }
            const float* rgb = &color[(size_t(h - 1 - py) * size_t(w) + size_t(px)) * 4];
            for (int ch = 0; ch < 3; ++ch) c.nonfinite += !std::isfinite(rgb[ch]);
            if (color_tolerance < 0.0 || id != ref_id) continue;
            ++c.color_checked;
            double worst = 0.0;
            bool bad = false;
            for (int ch = 0; ch < 3; ++ch) {
                double want = ref.color[p][ch], err = std::abs(double(rgb[ch]) - want);
                worst = std::max(worst, err / std::max(1.0, std::abs(want)));
                bad = bad || !(err <= color_tolerance * std::max(1.0, std::abs(want)));
            }
            c.max_color_error = std::max(c.max_color_error, worst);
            c.color_mismatches += bad;
        }
    return c;
}

// Renders `scene` with clraster and with the oracle and compares them.
inline OracleComparison render_and_compare(const clr::Scene& scene, const clr::View& view, int width,
                                           int height, clr::RenderSettings settings, double color_tolerance,
                                           clr::ReferenceFrame* reference_out = nullptr) {
    settings.width = width;
    settings.height = height;
    clr::Renderer renderer(test_device());
    renderer.load(scene, settings);
    renderer.render(view);
    clr::ReferenceFrame ref = clr::reference_render(scene, view, settings);
    OracleComparison c = compare_with_oracle(renderer, ref, color_tolerance);
    if (reference_out) *reference_out = std::move(ref);
    return c;
}

// ---- helpers of the texture, material and shading tests ----------------------------------------

// A fresh folder under the system's temporary directory, removed with everything in it at the end
// of the scope.
struct TempDir {
    std::filesystem::path path;
    TempDir() {
        static std::atomic<int> counter{0};
        path = std::filesystem::temp_directory_path() /
               ("clraster_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
        std::filesystem::remove_all(path);
        std::filesystem::create_directories(path);
    }
    ~TempDir() {
        std::error_code ignored;
        std::filesystem::remove_all(path, ignored);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    std::filesystem::path operator/(const std::string& name) const { return path / name; }
    std::string file(const std::string& name) const { return (path / name).string(); }
};

// A whole file's bytes ("" when it cannot be read).
inline std::string read_file(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Writes `text` to `p`, creating its directories.
inline void write_file(const std::filesystem::path& p, const std::string& text) {
    std::filesystem::create_directories(p.parent_path());
    std::ofstream out(p, std::ios::binary);
    out << text;
}

// ---- skipped tests ------------------------------------------------------------------------------
// Catch2 2.13 has no SKIP: a test case that cannot run here calls SKIP_TEST (or mark_skipped and
// returns), and the runner (tests/main.cpp) exits with kSkipExitCode when every test case it ran
// was skipped, which ctest's SKIP_RETURN_CODE shows as skipped rather than passed.
constexpr int kSkipExitCode = 77;
// Whether the running test case was skipped; the runner's listener resets it per test case.
inline bool& current_test_skipped() {
    static bool skipped = false;
    return skipped;
}
inline void mark_skipped(const std::string& reason) {
    current_test_skipped() = true;
    WARN("skipped: " << reason);
}
#define SKIP_TEST(reason)                   \
    do {                                    \
        test_support::mark_skipped(reason); \
        return;                             \
    } while (0)

// The shared glTF collection (../shared/scenes) is absent on some machines: tests that read it
// skip without it. With it present, a scene the test names must exist: a missing one fails.
inline std::string shared_scene_path(const std::string& relative) {
    return std::string(CLRASTER_SOURCE_DIR "/../shared/scenes/") + relative;
}
inline bool shared_scenes_present() {
    return std::filesystem::is_directory(CLRASTER_SOURCE_DIR "/../shared/scenes");
}
#define REQUIRE_SHARED_SCENES()                                                              \
    do {                                                                                     \
        if (!test_support::shared_scenes_present()) SKIP_TEST("../shared/scenes not found"); \
    } while (0)
// For a test that loops over shared scenes or looks one up in a helper: false (and the test case
// marked skipped) without the collection; false and a failed check when the collection is there
// but the named scene is not.
inline bool have_shared_scene(const std::string& relative) {
    if (!shared_scenes_present()) {
        mark_skipped("../shared/scenes not found");
        return false;
    }
    const bool found = std::filesystem::exists(shared_scene_path(relative));
    if (!found) FAIL_CHECK("shared scene " << shared_scene_path(relative) << " is missing");
    return found;
}

inline double srgb_byte_to_linear(int byte) {
    return clr::srgb_decode(byte / 255.0);
}

// Linear RGBA of window pixel (px, py) (GL orientation, row 0 at the bottom) of a rendered image.
inline const float* linear_at(const Rendered& r, int width, int height, int px, int py) {
    return &r.color[(size_t(height - 1 - py) * size_t(width) + size_t(px)) * 4];
}
inline const uint8_t* rgba8_at(const Rendered& r, int width, int height, int px, int py) {
    return &r.rgba8[(size_t(height - 1 - py) * size_t(width) + size_t(px)) * 4];
}
inline uint64_t visibility_at(const Rendered& r, int width, int px, int py) {
    return r.visibility[size_t(py) * size_t(width) + size_t(px)];
}

// Window coordinates (x, y in pixels, GL orientation) and NDC depth of a world point, in double.
inline glm::dvec3 window_of(const clr::View& view, int width, int height, glm::dvec3 world) {
    glm::dvec4 c = glm::dmat4(view.proj) * glm::dmat4(view.view) * glm::dvec4(world, 1.0);
    return glm::dvec3((c.x / c.w + 1.0) * 0.5 * width, (c.y / c.w + 1.0) * 0.5 * height, c.z / c.w);
}

// The world-space ray (origin, unit direction) through window point (wx, wy) of a perspective view.
inline void ray_through(const clr::View& view, int width, int height, double wx, double wy,
                        glm::dvec3* origin, glm::dvec3* direction) {
    glm::dmat4 inverse = glm::inverse(glm::dmat4(view.proj) * glm::dmat4(view.view));
    glm::dvec4 far_point = inverse * glm::dvec4(2.0 * wx / width - 1.0, 2.0 * wy / height - 1.0, 1.0, 1.0);
    *origin = glm::dvec3(view.eye);
    *direction = glm::normalize(glm::dvec3(far_point) / far_point.w - *origin);
}

// The clraster CLI run through the shell as "<env> clraster <args>" with both streams captured.
struct CliRun {
    int status = -1;  // exit status, -1 if it did not exit normally
    std::string out, err;
};

inline CliRun run_cli_with_env(const std::string& env, const std::string& args) {
    static int counter = 0;
    std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("clraster_cli_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    std::filesystem::path out = dir / ("out" + std::to_string(counter)),
                          err = dir / ("err" + std::to_string(counter++));
    std::string command =
        env + " '" + CLRASTER_BINARY + "' " + args + " >'" + out.string() + "' 2>'" + err.string() + "'";
    int raw = std::system(command.c_str());
    CliRun r;
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    auto slurp = [](const std::filesystem::path& p) {
        std::ifstream in(p, std::ios::binary);
        return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    };
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
}

inline CliRun run_cli(const std::string& args) {
    return run_cli_with_env("", args);
}

}  // namespace test_support
