// test_devices.cpp: device selection, OpenCL error reporting, allocation limits, build logs, and
// agreement between devices (the same scene must give bit-identical visibility everywhere).
//
// Tags: [devices] runs on every device entry of the suite (CMakeLists.txt); [cl-errors] marks
// tests that provoke OpenCL errors on purpose, which the Oclgrind entry leaves out because
// Oclgrind's API check reports every failed call.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "common/error.h"
#include "common/json_reader.h"
#include "pipeline/opencl_device.h"
#include "pipeline/pipeline.h"
#include "pipeline/program_cache.h"
#include "pipeline/renderer.h"
#include "scene/synthetic_scenes.h"
#include "test_support.h"

using namespace test_support;
namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

namespace {

std::string lowered(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
    return s;
}

std::string uppered(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::toupper(c); });
    return s;
}

// The message of the clr::Error that `f` throws, or "" when it throws nothing.
template <typename F>
std::string error_of(F&& f) {
    try {
        f();
    } catch (const clr::Error& e) {
        return e.what();
    }
    return "";
}

const clr::DeviceInfo* find_device(const std::vector<clr::DeviceInfo>& devices, const std::string& part) {
    for (const clr::DeviceInfo& d : devices)
        if (lowered(d.platform_name + " " + d.device_name).find(part) != std::string::npos) return &d;
    return nullptr;
}

struct Frame {
    std::vector<uint64_t> visibility;
    std::vector<uint8_t> rgba8;
};

Frame render_on(const clr::DeviceInfo& device, const clr::Scene& scene, const clr::View& view, int w, int h) {
    clr::RenderSettings settings;
    settings.width = w;
    settings.height = h;
    clr::Renderer renderer(device);
    renderer.load(scene, settings);
    renderer.render(view);
    return {renderer.read_visibility(), renderer.read_rgba8()};
}

// Largest 8-bit difference over the RGB channels of two images of the same size.
int max_code_difference(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
    int worst = 0;
    for (size_t i = 0; i < a.size(); ++i)
        if (i % 4 != 3) worst = std::max(worst, std::abs(int(a[i]) - int(b[i])));
    return worst;
}

using Run = test_support::CliRun;
using test_support::run_cli;
using test_support::run_cli_with_env;

size_t occurrences(const std::string& text, const std::string& part) {
    size_t n = 0;
    for (size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
    return n;
}

}  // namespace

TEST_CASE("select_device: by index, by case-insensitive substring, and a one-line error otherwise",
          "[devices]") {
    std::vector<clr::DeviceInfo> devices = clr::list_devices();
    REQUIRE(!devices.empty());
    for (size_t i = 0; i < devices.size(); ++i) {
        INFO("device " << i << ": " << devices[i].label());
        CHECK(devices[i].index == int(i));
        CHECK(clr::select_device(std::to_string(i)).index == int(i));
        // A substring selects the first device whose "platform device" contains it, in any case.
        const clr::DeviceInfo* first = find_device(devices, lowered(devices[i].device_name));
        REQUIRE(first != nullptr);
        CHECK(clr::select_device(devices[i].device_name).index == first->index);
        CHECK(clr::select_device(uppered(devices[i].device_name)).index == first->index);
        CHECK(clr::select_device(lowered(devices[i].device_name)).index == first->index);
    }
    CHECK(clr::select_device("").index == 0);

    std::string unknown = error_of([] { clr::select_device("no-such-device-xyz"); });
    CHECK_THAT(unknown, Contains("'no-such-device-xyz'"));
    CHECK(unknown.find('\n') == std::string::npos);
    std::string beyond = std::to_string(devices.size() + 7);
    std::string out_of_range = error_of([&] { clr::select_device(beyond); });
    CHECK_THAT(out_of_range, StartsWith("device " + beyond + ":"));
    CHECK_THAT(out_of_range, Contains(std::to_string(devices.size()) + " OpenCL devices"));
    CHECK(out_of_range.find('\n') == std::string::npos);
}

TEST_CASE("OpenCL errors are named, and a failed call names the call and the device", "[devices]") {
    CHECK(clr::cl_error_name(-5) == "CL_OUT_OF_RESOURCES");
    CHECK(clr::cl_error_name(CL_OUT_OF_RESOURCES) == "CL_OUT_OF_RESOURCES");
    CHECK(clr::cl_error_name(-4) == "CL_MEM_OBJECT_ALLOCATION_FAILURE");
    CHECK(clr::cl_error_name(-11) == "CL_BUILD_PROGRAM_FAILURE");
    CHECK(clr::cl_error_name(-54) == "CL_INVALID_WORK_GROUP_SIZE");
    CHECK(clr::cl_error_name(-61) == "CL_INVALID_BUFFER_SIZE");
    CHECK(clr::cl_error_name(-1001) == "CL_PLATFORM_NOT_FOUND_KHR");
    CHECK(clr::cl_error_name(-9999) == "OpenCL error -9999");

    clr::DeviceInfo device = test_device();
    std::string message =
        clr::describe_cl_error(cl::Error(CL_OUT_OF_RESOURCES, "clEnqueueNDRangeKernel"), device);
    CHECK(message == "clEnqueueNDRangeKernel on " + device.device_name + ": CL_OUT_OF_RESOURCES");
}

TEST_CASE("a buffer beyond the device's allocation limit is refused before anything is allocated",
          "[devices]") {
    clr::DeviceInfo device = test_device();
    SECTION("make_buffer checks the limit itself") {
        clr::Pipeline p;
        clr::create_pipeline(p, device);
        // One byte over the limit: the runtime would fail this with CL_INVALID_BUFFER_SIZE; the
        // host must say which buffer, how much it needs and what the device allows instead.
        std::string message = error_of([&] {
            clr::make_buffer(p, CL_MEM_READ_WRITE, size_t(device.max_alloc_bytes) + 1, "test buffer");
        });
        CHECK_THAT(message, StartsWith("test buffer: needs "));
        CHECK_THAT(message,
                   Contains(device.device_name + " allows at most " +
                            std::to_string((device.max_alloc_bytes + (1u << 20) - 1) >> 20) + " MiB"));
        CHECK(message.find('\n') == std::string::npos);
    }
    SECTION("a frame buffer too large for a small device, at render settings") {
        // The same device with a 4 MiB limit stands for a small GPU: a 1024 x 768 visibility buffer
        // needs 6 MiB (8 bytes a pixel).
        clr::DeviceInfo small = device;
        small.max_alloc_bytes = 4u << 20;
        clr::Scene scene = clr::make_synthetic_scene("sphere:200", 1024, 768);
        clr::RenderSettings settings;
        settings.width = 1024;
        settings.height = 768;
        clr::Renderer renderer(small);
        std::string message = error_of([&] { renderer.load(scene, settings); });
        CHECK_THAT(message, Contains(": needs "));
        CHECK_THAT(message, Contains(device.device_name + " allows at most 4 MiB"));
        CHECK(message.find('\n') == std::string::npos);
    }
    SECTION("the largest viewport, on a device whose real limit is below that frame's buffers") {
        // 16384^2 pixels of 8-byte visibility keys: 2 GiB. Oclgrind allows 128 MiB, so its test
        // entry refuses this frame for real; PoCL allows more than any buffer of it, and the frame
        // is not rendered there (it would allocate gigabytes).
        const uint64_t visibility_bytes = uint64_t(CLR_MAX_VIEWPORT) * CLR_MAX_VIEWPORT * 8;
        if (device.max_alloc_bytes < visibility_bytes) {
            clr::Scene scene = clr::make_synthetic_scene("sphere:200", CLR_MAX_VIEWPORT, CLR_MAX_VIEWPORT);
            clr::RenderSettings settings;
            settings.width = settings.height = CLR_MAX_VIEWPORT;
            clr::Renderer renderer(device);
            std::string message = error_of([&] { renderer.load(scene, settings); });
            CHECK_THAT(message, Contains(": needs "));
            CHECK_THAT(message, Contains(device.device_name + " allows at most "));
            CHECK(message.find('\n') == std::string::npos);
        }
    }
}

TEST_CASE("a kernel that fails to compile reports the device, the error name and the build log",
          "[devices][cl-errors]") {
    clr::DeviceInfo device = test_device();
    cl::Context context(device.device);
    // Renaming the FrameParams typedef to int turns its declaration into "typedef struct {...} int"
    // and every frame->field into an error: a compile failure on any OpenCL C compiler.
    std::string message = error_of(
        [&] { clr::build_program(context, device, clr::ProgramGroup::Shading, "-DFrameParams=int"); });
    CHECK_THAT(message, StartsWith("kernel build (shading program) on " + device.device_name +
                                   " failed (CL_BUILD_PROGRAM_FAILURE):\n"));
    CHECK_THAT(message, Contains("error"));
    CHECK_THAT(message, Contains("not a structure or union"));  // the compiler's own words, from the log

    // An option the compiler rejects is reported the same way, naming the option (PoCL says
    // CL_INVALID_BUILD_OPTIONS, Oclgrind CL_BUILD_PROGRAM_FAILURE).
    std::string bad_option = error_of(
        [&] { clr::build_program(context, device, clr::ProgramGroup::Setup, "-cl-no-such-option"); });
    CHECK_THAT(bad_option,
               StartsWith("kernel build (setup program) on " + device.device_name + " failed (CL_"));
    CHECK_THAT(bad_option, Contains("-cl-no-such-option"));
}

TEST_CASE("a device without 64-bit atomics gets the two-pass 32-bit program and the same image",
          "[devices]") {
    // The device under test, described as lacking cl_khr_int64_*_atomics: the program is built
    // without CLR_HAVE_INT64_ATOMICS (no atom_min in it at all) and coverage takes two passes.
    clr::DeviceInfo device = test_device();
    clr::DeviceInfo without = device;
    without.int64_atomics = false;
    const int w = 128, h = 96;
    clr::Scene scene = clr::make_synthetic_scene("sphere:2000", w, h);
    clr::View view = clr::make_view(scene, clr::kAutoCamera, w, h);
    clr::RenderSettings settings;
    settings.width = w;
    settings.height = h;
    settings.coverage = clr::CoverageChoice::Atomic;  // not the binned path CPUs get by default
    clr::Renderer renderer(without);
    renderer.load(scene, settings);
    CHECK(renderer.pipeline().coverage_path == clr::CoveragePath::Atomic32);
    CHECK_FALSE(renderer.pipeline().rasterize_atomic());  // the 64-bit kernel is not in the program
    renderer.render(view);
    Frame fallback{renderer.read_visibility(), renderer.read_rgba8()};
    Frame native = render_on(device, scene, view, w, h);
    CHECK(fallback.visibility == native.visibility);
    CHECK(fallback.rgba8 == native.rgba8);
}

TEST_CASE("every device renders a synthetic scene like the first: identical visibility, colour within 1",
          "[devices]") {
    std::vector<clr::DeviceInfo> devices = test_devices();
    REQUIRE(!devices.empty());
    const int w = 160, h = 120;  // small: the Oclgrind simulator may be among the devices
    clr::Scene scene = clr::make_synthetic_scene("sphere:2000", w, h);
    clr::View view = clr::make_view(scene, clr::kAutoCamera, w, h);
    Frame reference = render_on(devices[0], scene, view, w, h);
    size_t covered = 0;
    for (uint64_t key : reference.visibility) covered += triangle_of(key) != CLR_NO_TRIANGLE;
    CHECK(covered > size_t(w * h) / 8);  // the sphere fills about a fifth of the frame
    for (size_t i = 1; i < devices.size(); ++i) {
        INFO(devices[i].label() << " against " << devices[0].label());
        Frame f = render_on(devices[i], scene, view, w, h);
        CHECK(f.visibility == reference.visibility);
        CHECK(max_code_difference(f.rgba8, reference.rgba8) <= 1);
    }
}

TEST_CASE("PoCL pthread and basic render bit-identical visibility and colours within one code value",
          "[devices]") {
    const char* pocl_devices = std::getenv("POCL_DEVICES");
    std::string requested = pocl_devices ? pocl_devices : "";
    std::vector<clr::DeviceInfo> devices = clr::list_devices();
    const clr::DeviceInfo* pthread = find_device(devices, "pthread");
    const clr::DeviceInfo* basic = find_device(devices, "basic");
    if (requested.find("basic") == std::string::npos || requested.find("pthread") == std::string::npos) {
        SKIP_TEST("POCL_DEVICES='" + requested + "': set POCL_DEVICES=\"basic pthread\" to compare the two");
    }
    REQUIRE(pthread != nullptr);
    REQUIRE(basic != nullptr);
    for (const char* spec : {"sphere:5000", "quads:4"}) {
        INFO(spec);
        const int w = 200, h = 150;
        clr::Scene scene = clr::make_synthetic_scene(spec, w, h);
        clr::View view = clr::make_view(scene, clr::kAutoCamera, w, h);
        Frame a = render_on(*pthread, scene, view, w, h), b = render_on(*basic, scene, view, w, h);
        REQUIRE(a.visibility.size() == size_t(w) * h);
        CHECK(a.visibility == b.visibility);
        CHECK(max_code_difference(a.rgba8, b.rgba8) <= 1);
    }
}

TEST_CASE("check-devices prints the comparison table and exits 0 when the devices agree", "[devices][cli]") {
    // Both PoCL devices through the command line, whatever this test process was started with.
    const std::string env = "POCL_DEVICES='basic pthread'";
    Run json = run_cli_with_env(env,
                                "check-devices --synthetic sphere:500 --width 96 --height 72 --frames 1 "
                                "--devices pthread,basic --json");
    INFO("stdout: " << json.out << "\nstderr: " << json.err);
    REQUIRE(json.status == 0);
    const clr::json::Json result = clr::json::Json::parse(json.out);
    CHECK(result.at("pass").get<bool>());
    CHECK(result.at("tolerance").get<int>() == 1);
    REQUIRE(result.at("runs").size() == 2);
    int references = 0;
    for (const auto& run : result.at("runs")) {
        CHECK(run.at("status").get<std::string>() == "ok");
        CHECK(run.at("visibility_identical").get<bool>());
        CHECK(run.at("max_abs_error").get<int>() <= 1);
        references += run.at("reference").get<bool>();
    }
    CHECK(references == 1);

    const std::string box = std::string(CLRASTER_SOURCE_DIR) + "/scenes/Box";
    Run table = run_cli_with_env(
        env, "check-devices '" + box + "' --width 64 --height 48 --frames 1 --devices basic,pthread");
    INFO("stdout: " << table.out << "\nstderr: " << table.err);
    REQUIRE(table.status == 0);
    for (const char* column : {"scene", "device", "compile ms", "median frame ms", "pixels differing",
                               "max abs error", "visibility identical"})
        CHECK_THAT(table.out, Contains(column));
    CHECK(occurrences(table.out, "Box.gltf") == 2);
    CHECK_THAT(table.out, Contains("reference"));
    CHECK_THAT(table.out, Contains("all devices agree"));
}

TEST_CASE("check-devices: one-line errors for bad arguments", "[devices][cli]") {
    struct Case {
        std::string args, must_mention;
    };
    for (const Case& c :
         std::vector<Case>{{"check-devices", "no SCENE"},
                           {"check-devices --synthetic sphere:10 --devices no-such-device", "no-such-device"},
                           {"check-devices --synthetic sphere:10 --tolerance 300", "--tolerance"},
                           {"check-devices --synthetic sphere:10 --frames 0", "--frames"},
                           {"check-devices '" + (fs::temp_directory_path() / "no_such.gltf").string() + "'",
                            "no_such.gltf"}}) {
        Run r = run_cli(c.args);
        INFO("clraster " << c.args << "\nstderr: " << r.err);
        CHECK(r.status == 1);
        CHECK(occurrences(r.err, "\n") == 1);
        CHECK_THAT(r.err, Contains(c.must_mention));
    }
}

TEST_CASE("check-devices reports a device that cannot render as failed and exits 1", "[devices][cli]") {
    std::vector<clr::DeviceInfo> devices = clr::list_devices();
    if (!find_device(devices, "oclgrind") || !find_device(devices, "pthread")) {
        SKIP_TEST("needs the Oclgrind and PoCL pthread devices (the suite's Oclgrind entry has both)");
    }
    // Oclgrind given 1 MiB of memory stands for a small device: a 480 x 360 visibility buffer (8
    // bytes a pixel, 1.4 MB) is refused there, and PoCL, listed after it, still renders.
    Run r =
        run_cli_with_env("OCLGRIND_GLOBAL_MEM_SIZE=1048576",
                         "check-devices --synthetic sphere:200 --width 480 --height 360 --frames 1 --devices "
                         "oclgrind,pthread");
    INFO("stdout: " << r.out << "\nstderr: " << r.err);
    CHECK(r.status == 1);
    CHECK_THAT(r.out, Contains("failed: visibility buffer: needs 2 MiB in one buffer, but Oclgrind Simulator "
                               "allows at most 1 MiB"));
    CHECK_THAT(r.out, Contains("reference"));  // pthread, the first device that rendered
    CHECK_THAT(r.out, Contains("1 of 2 runs failed or differ beyond the tolerance"));
}
