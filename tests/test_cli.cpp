// The clraster command line: every error path exits non-zero with one line naming the file or
// option at fault and leaves no output file; the informational commands print what they promise.
#include <sys/wait.h>

#include <array>
#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "common/json_reader.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace {

using Json = clr::json::Json;
using Run = test_support::CliRun;
using test_support::run_cli;
using test_support::run_cli_with_env;

size_t line_count(const std::string& s) {
    size_t n = 0;
    for (char c : s) n += c == '\n';
    return n;
}

fs::path scratch_dir() {
    fs::path dir = fs::temp_directory_path() / ("clraster_cli_files_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    return dir;
}

const std::string kBox = std::string(CLRASTER_SOURCE_DIR) + "/scenes/Box/Box.gltf";

}  // namespace

TEST_CASE("render errors: one line naming the problem, non-zero exit, no output file", "[cli][errors]") {
    fs::path dir = scratch_dir();
    fs::path out = dir / "never.png";
    fs::remove(out);
    {
        std::ofstream bad(dir / "truncated.gltf");
        bad << "{\"asset\": {\"version\": \"2.0\"}, \"meshes\": [";
    }
    struct Case {
        std::string args, must_mention;
    };
    const std::string o = " -o '" + out.string() + "'";
    std::vector<Case> cases = {
        {"render '" + (dir / "missing.gltf").string() + "'" + o, "missing.gltf"},
        {"render '" + (dir / "truncated.gltf").string() + "'" + o, "truncated.gltf"},
        {"render '" + kBox + "' -o '" + (dir / "no_such_dir" / "x.png").string() + "'", "no_such_dir"},
        {"render '" + kBox + "' -o '" + (dir / "x.xyz").string() + "'", "x.xyz"},
        {"render '" + kBox + "'", "-o"},
        {"render '" + kBox + "'" + o + " --width 0", "--width"},
        {"render '" + kBox + "'" + o + " --width -5", "--width"},
        {"render '" + kBox + "'" + o + " --height abc", "--height"},
        {"render '" + kBox + "'" + o + " --width 100000", "--width"},
        {"render '" + kBox + "'" + o + " --camera 7", "camera 7"},
        {"render '" + kBox + "'" + o + " --device no-such-device", "no-such-device"},
        {"render '" + kBox + "'" + o + " --device 99", "device 99"},
        {"render '" + kBox + "'" + o + " --light moon", "--light"},
        {"render '" + kBox + "'" + o + " --shading toon", "--shading"},
        {"render '" + kBox + "'" + o + " --filter fuzzy", "--filter"},
        {"render '" + kBox + "'" + o + " --frames 0", "--frames"},
        {"render '" + kBox + "'" + o + " --bogus", "--bogus"},
        {"render '" + kBox + "'" + o + " --aov albedo", "albedo"},
        {"render --synthetic sphere:abc" + o, "sphere:abc"},
        {"render '" + kBox + "' --synthetic sphere:100" + o, "not both"},
        {"frobnicate", "frobnicate"},
        {"info '" + (dir / "missing.gltf").string() + "'", "missing.gltf"},
    };
    for (const Case& c : cases) {
        Run r = run_cli(c.args);
        INFO("clraster " << c.args << "\nstderr: " << r.err);
        CHECK(r.status != 0);
        CHECK(line_count(r.err) == 1);
        CHECK(r.err.find(c.must_mention) != std::string::npos);
        CHECK(r.err.rfind("clraster: ", 0) == 0);
        CHECK(!fs::exists(out));
    }
    // No temporary image is left behind either.
    for (const auto& entry : fs::directory_iterator(dir))
        CHECK(entry.path().filename().string().find(".tmp") == std::string::npos);
}

TEST_CASE("render writes the image, and --stats json reports the frame", "[cli]") {
    fs::path out = scratch_dir() / "box.png";
    fs::remove(out);
    Run r = run_cli("render '" + kBox + "' -o '" + out.string() +
                    "' --width 64 --height 48 --frames 2 --stats json");
    REQUIRE(r.status == 0);
    CHECK(fs::exists(out));
    const Json stats = Json::parse(r.out);
    for (const char* field :
         {"frame_ms_median", "frame_ms_min", "compile_ms", "upload_ms", "readback_ms", "stages"})
        CHECK(stats.contains(field));
    CHECK(stats.at("triangles").get<int>() == 12);
    CHECK(stats.at("width").get<int>() == 64);
    CHECK(stats.at("height").get<int>() == 48);
    CHECK(stats.at("device").is_string());
    CHECK(stats.at("scene").get<std::string>() == kBox);
}

TEST_CASE("JSON output keeps scene paths with quotes, tabs, newlines and non-ASCII characters",
          "[cli][json]") {
    // A copy of Box in a directory whose name needs escaping in JSON.
    const fs::path dir = scratch_dir() / "quote\" tab\t newline\n \xC3\xA9t\xC3\xA9 \xE2\x82\xAC";
    fs::create_directories(dir);
    const fs::path scene_file = dir / "B\"o\tx\xC3\xA9.gltf";
    fs::copy_file(kBox, scene_file, fs::copy_options::overwrite_existing);
    fs::copy_file(fs::path(kBox).parent_path() / "Box0.bin", dir / "Box0.bin",
                  fs::copy_options::overwrite_existing);
    const std::string scene = scene_file.string();
    const fs::path out = scratch_dir() / "odd.png";

    Run render =
        run_cli("render '" + scene + "' -o '" + out.string() + "' --width 16 --height 12 --stats json");
    INFO(render.err);
    REQUIRE(render.status == 0);
    CHECK(Json::parse(render.out).at("scene").get<std::string>() == scene);

    Run check = run_cli("check-devices '" + scene + "' --width 16 --height 12 --frames 1 --json");
    INFO(check.out << check.err);
    const Json runs = Json::parse(check.out).at("runs");
    REQUIRE_FALSE(runs.empty());
    for (const Json& run : runs) CHECK(run.at("scene").get<std::string>() == scene_file.filename().string());

    Json job = Json::object();
    job["renders"] =
        Json::array({Json{{"scene", scene}, {"width", 16}, {"height", 12}, {"output", "odd_{frame}.png"}}});
    const fs::path job_path = dir / "job.json";
    std::ofstream(job_path) << clr::json::dump(job);
    Run batch = run_cli("batch '" + job_path.string() + "' --quiet --report '" +
                        (dir / "report.json").string() + "'");
    INFO(batch.err);
    REQUIRE(batch.status == 0);
    std::ifstream in(dir / "report.json");
    const Json report = Json::parse(in);
    CHECK(report.at("job").get<std::string>() == job_path.string());
    CHECK(report.at("frames").at(0).at("scene").get<std::string>() == scene);
    CHECK(report.at("frames").at(0).at("output").get<std::string>() == (dir / "odd_0.png").string());
}

TEST_CASE("the version, help, devices and info commands print what they promise", "[cli]") {
    Run version = run_cli("--version");
    CHECK(version.status == 0);
    CHECK(version.out.rfind("clraster ", 0) == 0);
    for (const char* command : {"--help", "render --help", "info --help", "devices --help"}) {
        Run help = run_cli(command);
        CHECK(help.status == 0);
        CHECK(help.out.find("usage: clraster") != std::string::npos);
    }
    Run devices = run_cli("devices");
    CHECK(devices.status == 0);
    CHECK(devices.out.find("64-bit atomics") != std::string::npos);
    CHECK(devices.out.find("max allocation") != std::string::npos);
    Run info = run_cli("info '" + kBox + "'");
    CHECK(info.status == 0);
    CHECK(info.out.find("triangles   12") != std::string::npos);
}
