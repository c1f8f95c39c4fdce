// Batch jobs (clraster batch, host/batch/batch_job.h): every bad input is refused before anything is
// rendered, with one line per problem naming the job file and the key; run-time failures stop
// only their own frames; a 100+ frame job over three scenes completes with a full report;
// shards cover a job exactly once and --resume skips what exists.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "batch/batch_job.h"
#include "common/error.h"
#include "common/json_reader.h"
#include "scene/camera.h"
#include "scene/gltf_loader.h"
#include "test_support.h"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using clr::batch::CameraSpec;
using test_support::TempDir;
using Json = clr::json::Json;

namespace {

const std::string kScenes = std::string(CLRASTER_SOURCE_DIR) + "/scenes";
const std::string kBox = kScenes + "/Box/Box.gltf";
const std::string kDuck = kScenes + "/Duck/Duck.gltf";
const std::string kBoxVertexColors = kScenes + "/BoxVertexColors/BoxVertexColors.gltf";

using Run = test_support::CliRun;
using test_support::run_cli;
using test_support::run_cli_with_env;

// A directory for one test's jobs and outputs, removed afterwards.

std::string quoted(const fs::path& p) {
    return "'" + p.string() + "'";
}

// A problem line without its ":LINE:COL" after the job file's name.
std::string without_position(const std::string& line) {
    return std::regex_replace(line, std::regex("\\.json:[0-9]+:[0-9]+: "), ".json: ");
}

// "LINE:COL" of the first `needle` in a job text, counted here (columns in bytes: the texts are ASCII).
std::string where_is(const std::string& text, const std::string& needle) {
    const size_t at = text.find(needle);
    REQUIRE(at != std::string::npos);
    const size_t line_start = text.rfind('\n', at);
    const size_t column = line_start == std::string::npos ? at + 1 : at - line_start;
    return std::to_string(std::count(text.begin(), text.begin() + long(at), '\n') + 1) + ":" +
           std::to_string(column);
}

std::vector<std::string> lines_of(const std::string& text) {
    std::vector<std::string> lines;
    std::string line;
    for (char c : text) {
        if (c == '\n') {
            lines.push_back(line);
            line.clear();
        } else {
            line += c;
        }
    }
    if (!line.empty()) lines.push_back(line);
    return lines;
}

size_t files_under(const fs::path& dir) {
    size_t n = 0;
    std::error_code ec;
    if (!fs::exists(dir, ec)) return 0;
    for (const auto& entry : fs::recursive_directory_iterator(dir))
        if (entry.is_regular_file()) ++n;
    return n;
}

// A job text with the given renders (JSON array elements) at a tiny size.
std::string job_text(const std::string& renders,
                     const std::string& output = "out/{scene}_{camera}_{frame:03}.png") {
    return "{\n  \"defaults\": {\"width\": 32, \"height\": 24, \"output\": \"" + output +
           "\"},\n  \"renders\": [\n" + renders + "\n  ]\n}\n";
}

std::string scene_render(const std::string& scene, const std::string& camera) {
    return "    {\"scene\": \"" + scene + "\", \"camera\": " + camera + "}";
}

}  // namespace

TEST_CASE("batch: output patterns expand every placeholder and refuse the rest", "[batch]") {
    using clr::batch::expand_output_pattern;
    CHECK(expand_output_pattern("f/{scene}_{camera}_{frame:04}.png", "Duck", "orbit", 7, 2) ==
          "f/Duck_orbit_0007.png");
    CHECK(expand_output_pattern("{render}-{frame}-{frame:02}.exr", "s", "c", 123, 4) == "4-123-123.exr");
    CHECK(expand_output_pattern("{{literal}}_{scene}.png", "Box", "auto", 0, 0) == "{literal}_Box.png");
    CHECK_THROWS_WITH(expand_output_pattern("{scen}.png", "a", "b", 0, 0),
                      Contains("unknown placeholder '{scen}'"));
    CHECK_THROWS_WITH(expand_output_pattern("{frame:4}.png", "a", "b", 0, 0), Contains("{frame:0N}"));
    CHECK_THROWS_WITH(expand_output_pattern("{frame:0x}.png", "a", "b", 0, 0), Contains("{frame:0N}"));
    CHECK_THROWS_WITH(expand_output_pattern("{scene.png", "a", "b", 0, 0), Contains("unclosed '{'"));
    CHECK_THROWS_WITH(expand_output_pattern("scene}.png", "a", "b", 0, 0), Contains("stray '}'"));
}

TEST_CASE("batch: shards are contiguous, cover the job once and differ by at most one frame", "[batch]") {
    using clr::batch::parse_shard;
    using clr::batch::shard_range;
    CHECK(parse_shard("2/5").index == 2);
    CHECK(parse_shard("2/5").count == 5);
    for (const char* bad : {"0/3", "4/3", "1/0", "1-3", "a/b", "/3", "3/", "1/2/3", "-1/2", "", "1 /2"})
        CHECK_THROWS_WITH(parse_shard(bad), Contains("--shard '" + std::string(bad) + "'"));
    for (size_t total : {0u, 1u, 7u, 100u, 121u})
        for (int n : {1, 2, 3, 7, 10}) {
            size_t next = 0, smallest = total, largest = 0;
            for (int i = 1; i <= n; ++i) {
                auto [first, last] = shard_range(total, {i, n});
                CHECK(first == next);
                next = last;
                smallest = std::min(smallest, last - first);
                largest = std::max(largest, last - first);
            }
            CHECK(next == total);
            CHECK(largest - smallest <= 1);
        }
}

TEST_CASE("batch: orbit cameras turn about the auto camera's target, starting at the auto camera",
          "[batch]") {
    clr::Scene duck = clr::load_gltf(kDuck);
    const int w = 64, h = 48;
    const clr::View auto_view = clr::make_view(duck, clr::kAutoCamera, w, h);
    CameraSpec orbit;
    orbit.kind = CameraSpec::Kind::Orbit;
    orbit.orbit_frames = 4;
    const clr::View first = clr::batch::make_frame_view(duck, orbit, 0, w, h);
    for (int c = 0; c < 3; ++c) CHECK(first.eye[c] == Approx(auto_view.eye[c]).margin(1e-4));
    CHECK(first.znear == Approx(auto_view.znear));
    CHECK(first.zfar == Approx(auto_view.zfar));
    glm::vec3 lo, hi;
    REQUIRE(duck.bounds(lo, hi));
    const glm::vec3 centre = (lo + hi) * 0.5f;
    // Half way round: the same height, the horizontal offset reversed.
    const clr::View half = clr::batch::make_frame_view(duck, orbit, 2, w, h);
    CHECK(half.eye.y == Approx(auto_view.eye.y).margin(1e-3));
    CHECK(half.eye.x - centre.x == Approx(-(auto_view.eye.x - centre.x)).margin(1e-3));
    CHECK(half.eye.z - centre.z == Approx(-(auto_view.eye.z - centre.z)).margin(1e-3));
    // Elevation and distance scale: straight from the numbers.
    orbit.orbit_elevation_given = true;
    orbit.orbit_elevation_degrees = 30.0f;
    orbit.orbit_distance_scale = 2.0f;
    const clr::View raised = clr::batch::make_frame_view(duck, orbit, 1, w, h);
    const double distance = glm::length(auto_view.eye - centre) * 2.0;
    CHECK(glm::length(raised.eye - centre) == Approx(distance).epsilon(1e-5));
    CHECK(raised.eye.y - centre.y == Approx(distance * 0.5).epsilon(1e-5));
    CHECK(raised.zfar == Approx(auto_view.zfar * 2.0f));
    // Looking at the centre every frame.
    const glm::vec3 towards = glm::normalize(centre - raised.eye);
    for (int c = 0; c < 3; ++c) CHECK(raised.forward[c] == Approx(towards[c]).margin(1e-5));
}

TEST_CASE("batch: every bad job is refused before rendering, one line per problem", "[batch][errors]") {
    TempDir dir;
    test_support::write_file(dir / "blocker", "a regular file where a directory should be");
    struct Case {
        std::string name, text;
        std::vector<std::string> must_mention;  // each somewhere in the output
        size_t problems = 0;                    // lines expected: must_mention.size() when 0
    };
    const std::string box = scene_render(kBox, "\"auto\"");
    std::vector<Case> cases = {
        {"malformed.json",
         "{\n  \"renders\": [\n    {\"scene\": \"x\",}\n  ]\n}",
         {"malformed.json:3:19: syntax error while parsing object key - unexpected '}'"}},
        {"truncated.json",
         "{\"renders\": [",
         {"truncated.json:1:14: syntax error while parsing value - unexpected end of input"}},
        {"toplevel.json", "[1, 2]", {"toplevel.json: expected a JSON object"}},
        {"norenders.json", "{\"defaults\": {}}", {"norenders.json: missing \"renders\""}},
        {"emptyrenders.json",
         "{\"renders\": []}",
         {"emptyrenders.json: renders: expected a non-empty array"}},
        {"types.json",
         job_text("    {\"scene\": \"" + kBox +
                  "\", \"width\": \"big\", \"height\": 24.5, \"specular\": 3, "
                  "\"shading\": \"toon\", \"ambient\": -1, \"aov\": [\"depth\", 7]}"),
         {"types.json: renders[0].width: expected an integer from 1 to 16384, found 'big'",
          "types.json: renders[0].height: expected an integer from 1 to 16384, found 24.5",
          "types.json: renders[0].specular: expected 'on' or 'off', found 3",
          "types.json: renders[0].shading: expected 'phong', 'gouraud' or 'flat', found 'toon'",
          "types.json: renders[0].ambient: expected a number >= 0, found -1",
          "types.json: renders[0].aov: expected a list of passes"}},
        {"unknown.json",
         "{\"defualts\": {}, \"defaults\": {\"widht\": 3}, \"renders\": [{\"scene\": \"" + kBox +
             "\", \"output\": \"a.png\", \"camra\": \"auto\", \"zzz\": 1}, {\"scene\": \"" + kDuck +
             "\", \"output\": \"b{frame}.png\", \"camera\": {\"orbit\": {\"frame\": 3}}}]}",
         {"unknown.json: unknown key 'defualts' (did you mean 'defaults'?)",
          "unknown.json: defaults: unknown key 'widht' (did you mean 'width'?)",
          "unknown.json: renders[0]: unknown key 'camra' (did you mean 'camera'?)",
          "unknown.json: renders[0]: unknown key 'zzz'",
          "unknown.json: renders[1].camera.orbit: unknown key 'frame' (did you mean 'frames'?)",
          "unknown.json: renders[1].camera.orbit: missing \"frames\""}},
        {"missingscene.json",
         job_text(box + ",\n" + scene_render((dir / "Nope.gltf").string(), "0")),
         {"missingscene.json: renders[1].scene: '" + (dir / "Nope.gltf").string() + "' does not exist"}},
        {"noscene.json",
         job_text("    {\"camera\": \"auto\"}"),
         {"noscene.json: renders[0]: missing \"scene\""}},
        {"both.json",
         job_text("    {\"scene\": \"" + kBox + "\", \"synthetic\": \"sphere:8\"}"),
         {"both.json: renders[0]: give either \"scene\" or \"synthetic\""}},
        {"nooutput.json",
         "{\"renders\": [{\"scene\": \"" + kBox + "\"}]}",
         {"nooutput.json: renders[0]: missing \"output\""}},
        {"extension.json",
         job_text(box, "out/{scene}.xyz"),
         {"extension.json: renders[0].output:", ".xyz"},
         1},
        {"pattern.json",
         job_text(box, "out/{scen}.png"),
         {"pattern.json: renders[0].output: 'out/{scen}.png': unknown placeholder '{scen}'"}},
        {"unwritable.json",
         job_text(box, "blocker/sub/{scene}.png"),
         {"unwritable.json: renders[0].output:", "blocker' is not a directory"},
         1},
        {"collide.json",
         job_text(scene_render(kBox, "{\"orbit\": {\"frames\": 3}}"), "out/{scene}.png"),
         {"collide.json: renders[0].output: '" + (dir / "out/Box.png").lexically_normal().string() +
          "' would be written by frames 0 and 1 (add {frame} to the pattern)"}},
        {"collide2.json",
         job_text(box + ",\n" + box, "out/{scene}.png"),
         {"collide2.json: renders[1].output:", "would be written by renders[0] frame 0 too"},
         1},
        {"cameras.json",
         job_text(scene_render(kBox, "-1") + ",\n" + scene_render(kBox, "\"front\"") + ",\n" +
                      scene_render(kBox, "{\"eye\": [1, 1, 1], \"target\": [1, 1, 1]}") + ",\n" +
                      scene_render(kBox, "{\"orbit\": {\"frames\": 0, \"elevation_degrees\": 90}}") + ",\n" +
                      scene_render(kBox, "{\"eye\": [0, 5, 0], \"target\": [0, 0, 0]}") + ",\n" +
                      scene_render(kBox, "{\"eye\": [0, 0, 5]}"),
                  "out/{render}_{frame}.png"),
         {"cameras.json: renders[0].camera: expected an integer from 0 to",
          "cameras.json: renders[1].camera: expected \"auto\", a glTF camera index",
          "cameras.json: renders[2].camera: look-at camera: eye and target must be distinct",
          "cameras.json: renders[3].camera.orbit.frames: expected an integer from 1 to 100000, found 0",
          "cameras.json: renders[3].camera.orbit.elevation_degrees: expected a number between -90 and 90",
          "cameras.json: renders[4].camera: look-at camera: up must not be parallel",
          "cameras.json: renders[5].camera: missing \"target\""}},
    };
    for (const Case& c : cases) {
        test_support::write_file(dir / c.name, c.text);
        std::vector<std::string> problems;
        try {
            clr::batch::load_job((dir / c.name).string());
        } catch (const clr::batch::JobError& e) {
            problems = e.problems;
        }
        std::string all, all_without_positions;
        for (const std::string& p : problems) {
            all += p + "\n";
            all_without_positions += without_position(p) + "\n";
        }
        INFO("job " << c.name << "\n" << c.text << "\nproblems:\n" << all);
        CHECK(problems.size() ==
              (c.problems ? c.problems : c.must_mention.size()));  // all of them, no others
        for (const std::string& p : problems)
            CHECK(std::regex_search(p, std::regex("^[^:]*\\.json:[0-9]+:[0-9]+: ")));
        for (const std::string& p : problems) CHECK(p.rfind((dir / c.name).string(), 0) == 0);
        for (const std::string& m : c.must_mention)
            CHECK_THAT(all_without_positions, Contains(without_position(m)));
        // Problems with a value point at it.
        if (c.name == "types.json") {
            const std::string job = (dir / c.name).string();
            CHECK_THAT(all, Contains(job + ":" + where_is(c.text, "\"big\"") + ": renders[0].width: "));
            CHECK_THAT(all, Contains(job + ":" + where_is(c.text, "24.5") + ": renders[0].height: "));
            CHECK_THAT(all, Contains(job + ":" + where_is(c.text, "\"toon\"") + ": renders[0].shading: "));
        }
        if (c.name == "unknown.json") {
            const std::string job = (dir / c.name).string();
            CHECK_THAT(all, Contains(job + ":" + where_is(c.text, "\"camra\"") +
                                     ": renders[0]: unknown key 'camra'"));
            CHECK_THAT(
                all, Contains(job + ":" + where_is(c.text, "\"widht\"") + ": defaults: unknown key 'widht'"));
        }
    }
    // The command prints them one per line and exits 1 before rendering anything.
    for (const char* name : {"malformed.json", "types.json", "unknown.json", "cameras.json"}) {
        Run r = run_cli("batch " + quoted(dir / name));
        INFO("job " << name << "\nstderr:\n" << r.err);
        CHECK(r.status == 1);
        const size_t expected = std::find_if(cases.begin(), cases.end(), [&](const Case& c) {
                                    return c.name == name;
                                })->must_mention.size();
        CHECK(lines_of(r.err).size() == expected);
        for (const std::string& line : lines_of(r.err))
            CHECK(line.rfind("clraster: " + (dir / name).string(), 0) == 0);
        CHECK(r.out.empty());
    }
    CHECK(files_under(dir / "out") == 0);  // nothing was rendered

    // A directory without write permission (root may write anywhere, so only as another user).
    if (::geteuid() != 0) {
        fs::create_directories(dir / "locked");
        fs::permissions(dir / "locked", fs::perms::owner_read | fs::perms::owner_exec);
        test_support::write_file(dir / "locked.json", job_text(box, "locked/{scene}.png"));
        CHECK_THROWS_WITH(clr::batch::load_job((dir / "locked.json").string()), Contains("is not writable"));
        fs::permissions(dir / "locked", fs::perms::owner_all);
    }

    // Command-line mistakes.
    test_support::write_file(dir / "good.json", job_text(box));
    for (const char* shard : {"0/3", "4/3", "1-3", "x"}) {
        Run r = run_cli("batch " + quoted(dir / "good.json") + " --shard " + shard);
        CHECK(r.status == 1);
        CHECK_THAT(r.err, Contains("--shard '" + std::string(shard) + "'"));
        CHECK(lines_of(r.err).size() == 1);
    }
    Run missing = run_cli("batch " + quoted(dir / "absent.json"));
    CHECK(missing.status == 1);
    CHECK_THAT(missing.err, Contains("absent.json: cannot read the job file"));
    Run no_job = run_cli("batch");
    CHECK(no_job.status == 1);
    CHECK_THAT(no_job.err, Contains("expected one JOB.json"));
    Run bad_report =
        run_cli("batch " + quoted(dir / "good.json") + " --report " + quoted(dir / "nodir/r.json"));
    CHECK(bad_report.status == 1);
    CHECK_THAT(bad_report.err, Contains("--report"));
    Run bad_device = run_cli("batch " + quoted(dir / "good.json") + " --device no-such-device");
    CHECK(bad_device.status == 1);
    CHECK_THAT(bad_device.err, Contains("no-such-device"));
    CHECK(files_under(dir / "out") == 0);
    Run help = run_cli("batch --help");
    CHECK(help.status == 0);
    CHECK_THAT(help.out, Contains("usage: clraster batch JOB.json"));
}

TEST_CASE("batch: a failing render is reported and the rest are rendered", "[batch][errors]") {
    TempDir dir;
    test_support::write_file(dir / "broken.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"meshes\": [");
    const std::string job = job_text(scene_render(kBox, "\"auto\"") + ",\n" + scene_render(kBox, "2") +
                                         ",\n" + scene_render((dir / "broken.gltf").string(), "\"auto\"") +
                                         ",\n" + "    {\"synthetic\": \"sphere:abc\"},\n" +
                                         scene_render(kDuck, "{\"orbit\": {\"frames\": 3}}"),
                                     "out/{render}_{scene}_{frame}.png");
    test_support::write_file(dir / "job.json", job);
    Run r = run_cli("batch " + quoted(dir / "job.json") + " --report " + quoted(dir / "report.json"));
    INFO("stdout:\n" << r.out << "\nstderr:\n" << r.err);
    CHECK(r.status == 1);
    CHECK(fs::exists(dir / "out/0_Box_0.png"));
    CHECK(!fs::exists(dir / "out/1_Box_0.png"));
    CHECK(!fs::exists(dir / "out/2_broken_0.png"));
    for (int f = 0; f < 3; ++f) CHECK(fs::exists(dir / ("out/4_Duck_" + std::to_string(f) + ".png")));
    CHECK_THAT(r.out, Contains("7 frames: 4 rendered, 0 skipped, 3 failed"));
    // The failures, listed at the end.
    CHECK_THAT(r.err, Contains("clraster: 3 frames failed:"));
    CHECK_THAT(r.err, Contains("renders[1] Box cam2 frame 0 -> " + (dir / "out/1_Box_0.png").string() +
                               ": camera 2: the scene has 0 cameras"));
    CHECK_THAT(r.err, Contains("renders[2] broken auto frame 0"));
    CHECK_THAT(r.err, Contains("broken.gltf"));
    CHECK_THAT(r.err, Contains("synthetic scene 'sphere:abc'"));

    const Json report = Json::parse(test_support::read_file(dir / "report.json"));
    CHECK(report.at("failed").get<double>() == 3);
    const auto& frames = report.at("frames");
    REQUIRE(frames.size() == 7);
    const char* expected_status[] = {"ok", "failed", "failed", "failed", "ok", "ok", "ok"};
    for (size_t i = 0; i < frames.size(); ++i) {
        CHECK(frames[i].at("status").get<std::string>() == expected_status[i]);
        CHECK(frames[i].at("index").get<double>() == double(i));
    }
    CHECK_THAT(frames[1].at("error").get<std::string>(), Contains("camera 2"));
    CHECK_FALSE(frames[0].contains("error"));
}

TEST_CASE("batch: a job of 120 frames over three scenes renders unattended with a full report", "[batch]") {
    TempDir dir;
    // The job lives in a subdirectory and names scenes and outputs relative to it.
    const fs::path jobs = dir / "jobs";
    fs::create_directories(jobs);
    const std::string scenes = fs::relative(kScenes, jobs).string();
    const std::string job =
        "{\"description\": \"three turntables\",\n"
        " \"defaults\": {\"width\": 32, \"height\": 24, \"output\": "
        "\"../frames/{scene}_{camera}_{frame:04}.png\"},\n"
        " \"renders\": [\n"
        "  {\"scene\": \"" +
        scenes +
        "/Duck/Duck.gltf\", \"camera\": {\"orbit\": {\"frames\": 50}}},\n"
        "  {\"scene\": \"" +
        scenes +
        "/Box/Box.gltf\", \"camera\": {\"orbit\": {\"frames\": 30, \"elevation_degrees\": -20}}},\n"
        "  {\"scene\": \"" +
        scenes +
        "/BoxVertexColors/BoxVertexColors.gltf\", \"camera\": {\"orbit\": {\"frames\": 36, "
        "\"distance_scale\": 1.5}}, \"shading\": \"gouraud\"},\n"
        "  {\"scene\": \"" +
        scenes +
        "/Duck/Duck.gltf\", \"camera\": {\"eye\": [0, 100, 400], \"target\": [0, 80, 0]},"
        " \"aov\": \"depth,normal\", \"output\": \"../frames/duck_front.exr\"},\n"
        "  {\"scene\": \"" +
        scenes +
        "/Box/Box.gltf\", \"width\": 40, \"camera\": {\"orbit\": {\"frames\": 3}}, "
        "\"output\": \"../frames/wide/{render}_{frame}.png\"}\n"
        " ]}\n";
    test_support::write_file(jobs / "job.json", job);
    Run r = run_cli("batch " + quoted(jobs / "job.json") + " --report " + quoted(dir / "report.json"));
    INFO("stdout:\n" << r.out << "\nstderr:\n" << r.err);
    REQUIRE(r.status == 0);
    CHECK_THAT(r.out, Contains("120 frames: 120 rendered, 0 skipped, 0 failed"));
    // Not a terminal: one progress line per frame.
    size_t progress_lines = 0;
    for (const std::string& line : lines_of(r.err)) progress_lines += line.find("] ok ") != std::string::npos;
    CHECK(progress_lines == 120);
    CHECK_THAT(r.err, Contains("[120/120] ok"));

    const Json report = Json::parse(test_support::read_file(dir / "report.json"));
    CHECK(report.at("job_frames").get<double>() == 120);
    CHECK(report.at("rendered").get<double>() == 120);
    const auto& frames = report.at("frames");
    REQUIRE(frames.size() == 120);
    std::set<std::string> outputs;
    for (const Json& f : frames) {
        INFO(f.dump());
        CHECK(f.at("status").get<std::string>() == "ok");
        const std::string output = f.at("output").get<std::string>();
        CHECK(fs::exists(output));
        outputs.insert(output);
        for (const Json& file : f.at("files")) CHECK(fs::exists(file.get<std::string>()));
        CHECK(f.at("scene").is_string());
        CHECK(f.at("camera").is_string());
        CHECK(f.at("frame").is_number());
        const Json& stages = f.at("stages");
        for (const char* stage : {"vertex_transform", "setup_triangles", "rasterize", "shade_pixels"})
            CHECK(stages.contains(stage));
        CHECK(f.at("frame_ms").get<double>() > 0.0);
        CHECK(f.at("total_ms").get<double>() >= f.at("frame_ms").get<double>());
    }
    CHECK(outputs.size() == 120);
    CHECK(frames[0].at("camera").get<std::string>() == "orbit");
    CHECK(fs::exists(dir / "frames/Duck_orbit_0049.png"));
    CHECK(fs::exists(dir / "frames/BoxVertexColors_orbit_0035.png"));
    CHECK(fs::exists(dir / "frames/wide/4_2.png"));  // missing directories are created
    CHECK(fs::exists(dir / "frames/duck_front.exr"));
    // Each scene file is loaded once; Box twice only because its two renders differ in size.
    const auto& loads = report.at("scene_loads");
    CHECK(loads.size() == 4);
    size_t duck_frames = 0;
    for (const Json& l : loads)
        if (l.at("scene").get<std::string>().find("Duck.gltf") != std::string::npos)
            duck_frames += size_t(l.at("frames").get<double>());
    CHECK(duck_frames == 51);  // both Duck renders share one load: same settings
}

TEST_CASE("batch: shards render every frame exactly once, and --resume skips what exists", "[batch]") {
    TempDir dir;
    const std::string job =
        job_text(scene_render(kBox, "{\"orbit\": {\"frames\": 10}}") + ",\n" +
                     "    {\"synthetic\": \"sphere:16\", \"camera\": {\"orbit\": {\"frames\": 7}}},\n" +
                     scene_render(kBoxVertexColors, "\"auto\""),
                 "out/{render}_{scene}_{frame:02}.png");
    test_support::write_file(dir / "job.json", job);
    const int shards = 4;
    std::vector<std::string> all;
    std::vector<size_t> sizes;
    for (int i = 1; i <= shards; ++i) {
        const fs::path report_path = dir / ("shard" + std::to_string(i) + ".json");
        Run r = run_cli("batch " + quoted(dir / "job.json") + " --quiet --shard " + std::to_string(i) + "/" +
                        std::to_string(shards) + " --report " + quoted(report_path));
        INFO("shard " << i << " stderr:\n" << r.err);
        REQUIRE(r.status == 0);
        CHECK(r.out.empty());  // --quiet
        CHECK(r.err.empty());
        const Json report = Json::parse(test_support::read_file(report_path));
        CHECK(report.at("shard").get<std::string>() == std::to_string(i) + "/" + std::to_string(shards));
        const auto& frames = report.at("frames");
        sizes.push_back(frames.size());
        for (const Json& f : frames) {
            CHECK(f.at("status").get<std::string>() == "ok");
            CHECK(f.at("index").get<double>() == double(all.size()));  // contiguous, in job order
            all.push_back(f.at("output").get<std::string>());
        }
    }
    CHECK(all.size() == 18);
    CHECK(std::set<std::string>(all.begin(), all.end()).size() == 18);
    CHECK(*std::max_element(sizes.begin(), sizes.end()) - *std::min_element(sizes.begin(), sizes.end()) <= 1);
    CHECK(files_under(dir / "out") == 18);

    // Remove three frames; --resume renders only those.
    const auto stamp = fs::last_write_time(all[0]);
    for (size_t i : {3u, 11u, 17u}) fs::remove(all[i]);
    Run resumed =
        run_cli("batch " + quoted(dir / "job.json") + " --resume --report " + quoted(dir / "resume.json"));
    INFO(resumed.err);
    REQUIRE(resumed.status == 0);
    CHECK_THAT(resumed.out, Contains("18 frames: 3 rendered, 15 skipped, 0 failed"));
    const Json report = Json::parse(test_support::read_file(dir / "resume.json"));
    const auto& frames = report.at("frames");
    REQUIRE(frames.size() == 18);
    for (size_t i = 0; i < frames.size(); ++i)
        CHECK(frames[i].at("status").get<std::string>() == (i == 3 || i == 11 || i == 17 ? "ok" : "skipped"));
    CHECK(files_under(dir / "out") == 18);
    CHECK(fs::last_write_time(all[0]) == stamp);  // untouched
    CHECK_THAT(resumed.err, Contains("skipped (exists)"));

    // Everything present: nothing rendered, no scene even loaded.
    Run nothing = run_cli("batch " + quoted(dir / "job.json") + " --resume --quiet --report " +
                          quoted(dir / "none.json"));
    CHECK(nothing.status == 0);
    const Json none = Json::parse(test_support::read_file(dir / "none.json"));
    CHECK(none.at("skipped").get<double>() == 18);
    CHECK(none.at("scene_loads").empty());
}

TEST_CASE("batch: on a terminal the progress is a bar with frames, fps and time left", "[batch]") {
    TempDir dir;
    test_support::write_file(dir / "job.json", job_text(scene_render(kBox, "{\"orbit\": {\"frames\": 12}}")));
    // script(1) gives the command a pseudo-terminal; its typescript captures what was drawn.
    const fs::path typescript = dir / "typescript";
    const std::string command = "script -qec \"'" + std::string(CLRASTER_BINARY) + "' batch '" +
                                (dir / "job.json").string() + "'\" '" + typescript.string() +
                                "' >/dev/null 2>&1";
    int raw = std::system(command.c_str());
    if (!WIFEXITED(raw) || WEXITSTATUS(raw) == 127 || !fs::exists(typescript)) {
        SKIP_TEST("script(1) is not available: the terminal progress bar is not tested");
    }
    CHECK(WEXITSTATUS(raw) == 0);
    const std::string drawn = test_support::read_file(typescript);
    INFO(drawn);
    CHECK_THAT(drawn, Contains("[##############################] 12/12 frames"));
    CHECK_THAT(drawn, Contains(" fps  ETA "));
    CHECK_THAT(drawn, Contains("\r"));  // redrawn in place, not one line per frame
    CHECK(drawn.find("] ok ") == std::string::npos);
    CHECK(files_under(dir / "out") == 12);
}

TEST_CASE("batch: every render option through a job gives the image the command line gives",
          "[batch][settings]") {
    TempDir dir;
    // One non-default value per option, in the command line's text form and the job's JSON form.
    struct Given {
        std::string cli, json;
    };
    const std::vector<std::pair<std::string, Given>> values = {
        {"width", {"40", "40"}},
        {"height", {"20", "20"}},
        {"light", {"headlight", "\"headlight\""}},
        {"shading", {"gouraud", "\"gouraud\""}},
        {"specular", {"off", "false"}},
        {"filter", {"nearest", "\"nearest\""}},
        {"ambient", {"0.37", "0.37"}},
        {"attenuation", {"1,0.5,0.25", "[1, 0.5, 0.25]"}},
        {"coverage", {"atomic", "\"atomic\""}},
        {"kernels", {"general", "\"general\""}},
        {"samples", {"4", "4"}},
        {"shading-width", {"1", "\"1\""}},
        {"setup-width", {"8", "\"8\""}},
    };
    // Every option of the table is exercised.
    REQUIRE(values.size() == clr::setting_options().size());
    for (const auto& [name, given] : values) REQUIRE(clr::find_setting_option(name) != nullptr);

    std::string renders;
    for (size_t i = 0; i < values.size(); ++i)
        renders += std::string(i ? ",\n" : "") + "    {\"scene\": \"" + kDuck + "\", \"" + values[i].first +
                   "\": " + values[i].second.json + ", \"output\": \"job_" + values[i].first + ".png\"}";
    test_support::write_file(
        dir / "options.json",
        "{\"defaults\": {\"width\": 32, \"height\": 24},\n  \"renders\": [\n" + renders + "\n  ]\n}\n");
    Run batch = run_cli("batch " + quoted(dir / "options.json") + " --quiet");
    INFO(batch.err);
    REQUIRE(batch.status == 0);
    for (const auto& [name, given] : values) {
        INFO("option " << name);
        const fs::path cli_out = dir / ("cli_" + name + ".png");
        const std::string size =
            (name == "width" ? "" : " --width 32") + std::string(name == "height" ? "" : " --height 24");
        Run r = run_cli("render " + quoted(fs::path(kDuck)) + " -o " + quoted(cli_out) + size + " --" + name +
                        " " + given.cli);
        INFO(r.err);
        REQUIRE(r.status == 0);
        const std::string from_job = test_support::read_file(dir / ("job_" + name + ".png"));
        CHECK_FALSE(from_job.empty());
        CHECK(from_job == test_support::read_file(cli_out));
    }
    // And a bad value through the job names the allowed words at its line and column.
    test_support::write_file(dir / "bad.json",
                             job_text("    {\"scene\": \"" + kBox + "\", \"coverage\": \"fast\"}"));
    Run bad = run_cli("batch " + quoted(dir / "bad.json"));
    CHECK(bad.status == 1);
    CHECK_THAT(
        bad.err,
        Contains((dir / "bad.json").string() + ":" +
                 where_is(job_text("    {\"scene\": \"" + kBox + "\", \"coverage\": \"fast\"}"), "\"fast\"") +
                 ": renders[0].coverage: expected 'auto', 'binned', 'atomic' or 'atomic32', found 'fast'"));
}
