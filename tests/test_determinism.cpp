// Determinism: the same scene renders bit-identically over 20 runs, and on PoCL's pthread and
// basic devices. PoCL exposes both only when POCL_DEVICES="basic pthread" is set before the
// OpenCL platform loads, so the cross-device check runs this test binary again in a child process
// with that environment (the hidden test case below) and compares what it wrote.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "scene/synthetic_scenes.h"
#include "test_support.h"

using namespace test_support;

namespace {

// A lit, textured sphere: coverage, shared edges, shading and texture filtering all take part.
clr::Scene determinism_scene(int w, int h) {
    return clr::make_synthetic_scene("sphere:3000:tex", w, h);
}

// Everything a frame produces, as bytes: visibility keys, linear colour, sRGB8.
std::vector<uint8_t> render_bytes(const clr::DeviceInfo& device, const clr::Scene& scene, int w, int h) {
    clr::RenderSettings settings;
    settings.width = w;
    settings.height = h;
    clr::Renderer renderer(device);
    renderer.load(scene, settings);
    renderer.render(clr::make_view(scene, clr::kAutoCamera, w, h));
    std::vector<uint64_t> vis = renderer.read_visibility();
    std::vector<float> color = renderer.read_color_linear();
    std::vector<uint8_t> rgba = renderer.read_rgba8();
    std::vector<uint8_t> out(vis.size() * 8 + color.size() * 4);
    std::memcpy(out.data(), vis.data(), vis.size() * 8);
    std::memcpy(out.data() + vis.size() * 8, color.data(), color.size() * 4);
    out.insert(out.end(), rgba.begin(), rgba.end());
    return out;
}

constexpr int kWidth = 96, kHeight = 72;

}  // namespace

TEST_CASE("determinism: 20 renders of the same scene are bit-identical", "[oracle][determinism]") {
    clr::Scene scene = determinism_scene(kWidth, kHeight);
    clr::RenderSettings settings;
    settings.width = kWidth;
    settings.height = kHeight;
    clr::Renderer renderer(test_device());
    renderer.load(scene, settings);
    clr::View view = clr::make_view(scene, clr::kAutoCamera, kWidth, kHeight);
    renderer.render(view);
    std::vector<uint64_t> first_vis = renderer.read_visibility();
    std::vector<uint8_t> first_rgba = renderer.read_rgba8();
    std::vector<float> first_color = renderer.read_color_linear();
    int differing = 0;
    const int runs = running_on_simulator() ? 4 : 20;  // the simulator: ~2 s a frame
    for (int run = 1; run < runs; ++run) {
        renderer.render(view);
        bool same =
            renderer.read_visibility() == first_vis && renderer.read_rgba8() == first_rgba &&
            std::memcmp(renderer.read_color_linear().data(), first_color.data(), first_color.size() * 4) == 0;
        differing += !same;
    }
    CHECK(differing == 0);
    // The 32-bit two-pass coverage path gives the same frame.
    settings.coverage = clr::CoverageChoice::Atomic32;
    clr::Renderer fallback(test_device());
    fallback.load(scene, settings);
    fallback.render(view);
    CHECK(fallback.read_visibility() == first_vis);
    CHECK(fallback.read_rgba8() == first_rgba);
}

// Run by the test below in a child process that sees both PoCL devices: writes each device's
// frame to $CLRASTER_DETERMINISM_OUT.<device>.
TEST_CASE("determinism child: render on the basic and pthread devices", "[.][determinism-child]") {
    const char* out = std::getenv("CLRASTER_DETERMINISM_OUT");
    REQUIRE(out != nullptr);
    clr::Scene scene = determinism_scene(kWidth, kHeight);
    for (const char* name : {"basic", "pthread"}) {
        std::vector<uint8_t> bytes = render_bytes(clr::select_device(name), scene, kWidth, kHeight);
        std::ofstream file(std::string(out) + "." + name, std::ios::binary);
        file.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
        REQUIRE(file.good());
    }
}

TEST_CASE("determinism: PoCL's basic and pthread devices render bit-identical frames",
          "[oracle][determinism]") {
    std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("clraster-determinism-" + std::to_string(getpid()));
    std::filesystem::create_directories(dir);
    std::string prefix = (dir / "frame").string();
    std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
    std::string command = "POCL_DEVICES='basic pthread' CLRASTER_DETERMINISM_OUT='" + prefix + "' '" + self +
                          "' '[determinism-child]' > '" + prefix + ".log' 2>&1";
    int status = std::system(command.c_str());
    auto slurp = [](const std::string& path) {
        std::ifstream f(path, std::ios::binary);
        return std::vector<uint8_t>(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
    };
    std::vector<uint8_t> log = slurp(prefix + ".log");
    INFO("child: " << std::string(log.begin(), log.end()));
    REQUIRE(status == 0);
    std::vector<uint8_t> basic = slurp(prefix + ".basic"), pthread = slurp(prefix + ".pthread");
    CHECK(basic.size() == size_t(kWidth) * kHeight * (8 + 16 + 4));
    CHECK(basic == pthread);
    std::filesystem::remove_all(dir);
}
