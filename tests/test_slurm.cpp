// Batch jobs on Slurm: the share arithmetic of --shard slurm and --shard-order, merge-reports, and,
// tagged [slurm-cluster] (hidden: the ctest entry slurm.cluster runs them, skipped without Slurm),
// scripts/slurm-render on a real one-node cluster that scripts/slurm-cluster starts in a temporary
// folder: images bit for bit those of one `clraster batch` run, a cancelled task resumed, a
// failing frame in the merged report and the exit status, a task cancelled mid-render leaving only
// whole images.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "batch/batch_job.h"
#include "batch/report_merge.h"
#include "batch/slurm_shard.h"
#include "common/error.h"
#include "test_support.h"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using clr::batch::Shard;
using clr::batch::ShardOrder;
using nlohmann::json;
using test_support::TempDir;

namespace {

const std::string kSource = CLRASTER_SOURCE_DIR;
const std::string kScenes = kSource + "/scenes";

using Environment = std::map<std::string, std::string>;

Shard shard_of(const Environment& env) {
    return clr::batch::shard_from_slurm_array([&](const char* name) -> const char* {
        auto it = env.find(name);
        return it == env.end() ? nullptr : it->second.c_str();
    });
}

// The environment Slurm gives task `id` of --array=MIN-MAX:STEP, with or without STEP and COUNT.
Environment array_task(long id, long min, long max, long step, bool with_step, bool with_count) {
    Environment env{{"SLURM_JOB_ID", "42"},
                    {"SLURM_ARRAY_TASK_ID", std::to_string(id)},
                    {"SLURM_ARRAY_TASK_MIN", std::to_string(min)},
                    {"SLURM_ARRAY_TASK_MAX", std::to_string(max)}};
    if (with_step) env["SLURM_ARRAY_TASK_STEP"] = std::to_string(step);
    if (with_count) env["SLURM_ARRAY_TASK_COUNT"] = std::to_string((max - min) / step + 1);
    return env;
}

std::string shell_word(const fs::path& p) {
    return "'" + p.string() + "'";
}

struct ShellRun {
    int status = -1;
    std::string out, err;
};

// `command` through the shell, both streams captured.
ShellRun shell(const std::string& command) {
    static int counter = 0;
    const fs::path dir = fs::temp_directory_path() / ("clraster_slurm_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const fs::path out = dir / ("out" + std::to_string(counter)),
                   err = dir / ("err" + std::to_string(counter++));
    const int raw = std::system((command + " >" + shell_word(out) + " 2>" + shell_word(err)).c_str());
    ShellRun r;
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    r.out = test_support::read_file(out);
    r.err = test_support::read_file(err);
    std::error_code ignored;
    fs::remove(out, ignored);
    fs::remove(err, ignored);
    fs::remove(dir, ignored);  // once empty
    return r;
}

// Three scenes, 15 frames at a tiny size; 15 splits unevenly into 4 shares.
std::string three_scene_job(const std::string& extra_render = "") {
    return "{\"defaults\": {\"width\": 48, \"height\": 36, \"output\": "
           "\"out/{render}_{scene}_{frame:02}.png\"},\n"
           " \"renders\": [\n"
           "  {\"scene\": \"" +
           kScenes + "/Duck/Duck.gltf\", \"camera\": {\"orbit\": {\"frames\": 6}}},\n  {\"scene\": \"" +
           kScenes +
           "/Box/Box.gltf\", \"camera\": {\"orbit\": {\"frames\": 5, \"elevation_degrees\": 30}}, "
           "\"shading\": "
           "\"flat\"},\n"
           "  {\"scene\": \"" +
           kScenes + "/BoxVertexColors/BoxVertexColors.gltf\", \"camera\": {\"orbit\": {\"frames\": 4}}}" +
           extra_render + "]}\n";
}

std::vector<size_t> indices_of(const json& array) {
    std::vector<size_t> v;
    for (const json& x : array) v.push_back(x.get<size_t>());
    return v;
}

}  // namespace

TEST_CASE("slurm: --shard slurm maps every task of 0-7, 1-8 and 0-14:2 to its share", "[slurm]") {
    struct Range {
        long min, max, step;
    };
    for (Range range : {Range{0, 7, 1}, Range{1, 8, 1}, Range{0, 14, 2}, Range{3, 3, 1}, Range{5, 29, 3}})
        for (int vars = 0; vars < 3; ++vars) {  // STEP and COUNT, STEP only, COUNT only
            const bool with_step = vars != 2, with_count = vars != 1;
            std::vector<int> indices;
            int count = 0;
            for (long id = range.min; id <= range.max; id += range.step) {
                INFO("array " << range.min << "-" << range.max << ":" << range.step << " task " << id
                              << (with_step ? " STEP" : "") << (with_count ? " COUNT" : ""));
                const Shard shard =
                    shard_of(array_task(id, range.min, range.max, range.step, with_step, with_count));
                indices.push_back(shard.index);
                count = shard.count;
            }
            // The tasks in id order are shares 1..N, N being the number of tasks.
            CHECK(count == int(indices.size()));
            for (size_t k = 0; k < indices.size(); ++k) CHECK(indices[k] == int(k) + 1);
        }
}

TEST_CASE("slurm: --shard slurm refuses what is no regular array task, in one line", "[slurm]") {
    auto refused = [](const Environment& env) {
        try {
            shard_of(env);
        } catch (const clr::Error& e) {
            const std::string message = e.what();
            CHECK(message.rfind("--shard slurm: ", 0) == 0);
            CHECK(message.find('\n') == std::string::npos);
            return message;
        }
        FAIL("accepted");
        return std::string();
    };
    CHECK_THAT(refused({}), Contains("not a Slurm array task"));
    CHECK_THAT(refused({{"SLURM_JOB_ID", "7"}}), Contains("has no --array"));
    // --array=1,3,8: what Slurm 22.05 sets for a list (STEP 1, COUNT 3).
    CHECK_THAT(refused({{"SLURM_ARRAY_TASK_ID", "3"},
                        {"SLURM_ARRAY_TASK_MIN", "1"},
                        {"SLURM_ARRAY_TASK_MAX", "8"},
                        {"SLURM_ARRAY_TASK_STEP", "1"},
                        {"SLURM_ARRAY_TASK_COUNT", "3"}}),
               Contains("list of task ids"));
    // COUNT alone that cannot be evenly spaced.
    CHECK_THAT(refused({{"SLURM_ARRAY_TASK_ID", "0"},
                        {"SLURM_ARRAY_TASK_MIN", "0"},
                        {"SLURM_ARRAY_TASK_MAX", "7"},
                        {"SLURM_ARRAY_TASK_COUNT", "3"}}),
               Contains("evenly spaced"));
    CHECK_THAT(refused(array_task(3, 0, 14, 2, true, true)), Contains("task 3 is not in array 0-14:2"));
    CHECK_THAT(refused(array_task(16, 0, 14, 2, true, false)), Contains("not in array"));
    Environment bad = array_task(1, 0, 7, 1, true, true);
    bad["SLURM_ARRAY_TASK_ID"] = "1x";
    CHECK_THAT(refused(bad), Contains("SLURM_ARRAY_TASK_ID='1x'"));
    Environment no_range = array_task(1, 0, 7, 1, false, false);
    CHECK_THAT(refused(no_range), Contains("neither SLURM_ARRAY_TASK_STEP nor SLURM_ARRAY_TASK_COUNT"));
}

TEST_CASE("slurm: interleaved shares take every N-th frame, contiguous ones runs; both cover the job once",
          "[slurm]") {
    using clr::batch::shard_frames;
    CHECK(clr::batch::parse_shard_order("interleaved") == ShardOrder::Interleaved);
    CHECK(clr::batch::parse_shard_order("contiguous") == ShardOrder::Contiguous);
    CHECK_THROWS_WITH(clr::batch::parse_shard_order("random"), Contains("--shard-order 'random'"));
    for (size_t total : {0u, 1u, 3u, 15u, 109u})
        for (int n : {1, 2, 4, 7}) {
            std::vector<int> owner(total, 0);
            for (int i = 1; i <= n; ++i) {
                const std::vector<size_t> interleaved = shard_frames(total, {i, n}, ShardOrder::Interleaved);
                CHECK(std::is_sorted(interleaved.begin(), interleaved.end()));
                for (size_t f : interleaved) {
                    CHECK(f % size_t(n) == size_t(i - 1));
                    ++owner[f];
                }
                const std::vector<size_t> contiguous = shard_frames(total, {i, n}, ShardOrder::Contiguous);
                const auto [first, last] = clr::batch::shard_range(total, {i, n});
                REQUIRE(contiguous.size() == last - first);
                for (size_t k = 0; k < contiguous.size(); ++k) CHECK(contiguous[k] == first + k);
            }
            for (size_t f = 0; f < total; ++f) CHECK(owner[f] == 1);
        }
}

TEST_CASE("slurm: merge-reports lists every frame once, failed and missing ones too, and its exit status",
          "[slurm]") {
    TempDir dir;
    test_support::write_file(
        dir / "job.json",
        three_scene_job(",\n  {\"scene\": \"" + kScenes +
                        "/Box/Box.gltf\", \"camera\": 7, \"output\": \"out/nocamera.png\"}"));
    const clr::batch::Job job = clr::batch::load_job(dir.file("job.json"));
    const size_t total = job.frames.size();
    const size_t failing = total - 1;  // Box has no glTF camera 7
    // Shares 1 and 3 of 3, interleaved; share 2 never ran.
    fs::create_directories(dir / "reports");
    for (int i : {1, 3}) {
        test_support::CliRun r = test_support::run_cli(
            "batch " + shell_word(dir / "job.json") + " --quiet --shard-order interleaved --shard " +
            std::to_string(i) + "/3 --report " +
            shell_word(dir / ("reports/" + std::to_string(i) + ".json")));
        INFO(r.err);
        CHECK(r.status == (failing % 3 == size_t(i - 1) ? 1 : 0));
    }
    const json one = json::parse(test_support::read_file(dir / "reports/1.json"));
    CHECK(one["shard_order"] == "interleaved");
    for (const json& f : one["frames"]) CHECK(f["index"].get<size_t>() % 3 == 0);

    test_support::CliRun merged =
        test_support::run_cli("merge-reports " + shell_word(dir / "job.json") + " --reports " +
                              shell_word(dir / "reports") + " -o " + shell_word(dir / "merged.json"));
    INFO(merged.out << merged.err);
    CHECK(merged.status == 1);
    const json report = json::parse(test_support::read_file(dir / "merged.json"));
    REQUIRE(report["frames"].size() == total);
    std::vector<size_t> expect_missing, expect_failed;
    for (size_t f = 0; f < total; ++f) {
        const json& entry = report["frames"][f];
        CHECK(entry["index"].get<size_t>() == f);
        CHECK(entry["output"] == job.frames[f].output);
        const std::string expected = f % 3 == 1 ? "missing" : f == failing ? "failed" : "ok";
        CHECK(entry["status"] == expected);
        if (expected == "missing") expect_missing.push_back(f);
        if (expected == "failed") expect_failed.push_back(f);
    }
    CHECK(indices_of(report["missing_frames"]) == expect_missing);
    CHECK(indices_of(report["failed_frames"]) == expect_failed);
    CHECK(report["ok"].get<size_t>() == total - expect_missing.size() - expect_failed.size());
    CHECK_THAT(report["frames"][failing]["error"].get<std::string>(), Contains("camera"));
    CHECK_THAT(merged.err, Contains(clr::batch::index_ranges(expect_missing)));

    // The missing share rendered (resuming): only the failing frame is left, and an image deleted
    // after its report said ok is missing again.
    const test_support::CliRun share2 =
        test_support::run_cli("batch " + shell_word(dir / "job.json") +
                              " --quiet --resume --shard-order interleaved --shard 2/3 "
                              "--report " +
                              shell_word(dir / "reports/2.json"));
    CHECK(share2.status == 0);
    fs::remove(job.frames[0].output);
    merged = test_support::run_cli("merge-reports " + shell_word(dir / "job.json") + " --reports " +
                                   shell_word(dir / "reports") + " -o " + shell_word(dir / "merged.json"));
    CHECK(merged.status == 1);
    const json again = json::parse(test_support::read_file(dir / "merged.json"));
    CHECK(indices_of(again["missing_frames"]) == std::vector<size_t>{0});
    CHECK(indices_of(again["failed_frames"]) == expect_failed);

    // Rendered again: of two renderings the later report's counts (reports merge oldest first).
    const test_support::CliRun rerun =
        test_support::run_cli("batch " + shell_word(dir / "job.json") +
                              " --quiet --resume --shard-order interleaved --shard 1/3 --report " +
                              shell_word(dir / "reports/1-again.json"));
    CHECK(rerun.status == (failing % 3 == 0 ? 1 : 0));
    merged = test_support::run_cli("merge-reports " + shell_word(dir / "job.json") + " --reports " +
                                   shell_word(dir / "reports") + " -o " + shell_word(dir / "merged.json"));
    CHECK(merged.status == 1);  // the failing frame is still failing
    const json third = json::parse(test_support::read_file(dir / "merged.json"));
    CHECK(third["missing"].get<size_t>() == 0);
    CHECK(third["frames"][0]["status"] == "ok");
    CHECK(third["frames"][0]["report"] == (dir / "reports/1-again.json").string());
    CHECK(third["frames"][3]["report"] == (dir / "reports/1.json").string());

    // Bad input: one line naming the file, exit 1, no merged report written.
    test_support::write_file(dir / "bad/broken.json", "{\"job_frames\": ");
    const fs::path none = dir / "none.json";
    test_support::CliRun bad =
        test_support::run_cli("merge-reports " + shell_word(dir / "job.json") + " --reports " +
                              shell_word(dir / "bad") + " -o " + shell_word(none));
    CHECK(bad.status == 1);
    CHECK_THAT(bad.err, Contains((dir / "bad/broken.json").string() + ": not a JSON report"));
    CHECK(std::count(bad.err.begin(), bad.err.end(), '\n') == 1);
    CHECK_FALSE(fs::exists(none));
    test_support::write_file(dir / "other/report.json", "{\"job_frames\": 3, \"frames\": []}");
    bad = test_support::run_cli("merge-reports " + shell_word(dir / "job.json") + " --reports " +
                                shell_word(dir / "other") + " -o " + shell_word(none));
    CHECK(bad.status == 1);
    CHECK_THAT(bad.err, Contains("a report of a job of 3 frames"));
    CHECK_FALSE(fs::exists(none));
}

// ---- on a real cluster ------------------------------------------------------------------------

namespace {

// One local cluster for every [slurm-cluster] test of this process, stopped at exit.
struct LocalCluster {
    fs::path dir;
    std::string env;  // "SLURM_CONF=... CLRASTER_CACHE_DIR=..."
    bool started = false;
    std::string failure;

    LocalCluster() {
        dir = fs::temp_directory_path() / ("clraster_slurm_cluster_" + std::to_string(::getpid()));
        fs::remove_all(dir);
        const auto start = std::chrono::steady_clock::now();
        ShellRun r = shell("timeout 120 " + shell_word(kSource + "/scripts/slurm-cluster") + " start " +
                           shell_word(dir / "cluster"));
        started = r.status == 0;
        failure = r.out + r.err;
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (started) WARN("local Slurm cluster started in " << seconds << " s");
        env = "SLURM_CONF=" + shell_word(dir / "cluster/slurm.conf") +
              " CLRASTER_CACHE_DIR=" + shell_word(dir / "cache") + " CLRASTER=" + shell_word(CLRASTER_BINARY);
    }
    ~LocalCluster() {
        shell("timeout 60 " + shell_word(kSource + "/scripts/slurm-cluster") + " stop " +
              shell_word(dir / "cluster"));
        std::error_code ignored;
        fs::remove_all(dir, ignored);
    }
};

LocalCluster* cluster() {
    static std::unique_ptr<LocalCluster> instance;
    if (!instance) instance = std::make_unique<LocalCluster>();
    return instance.get();
}

bool slurm_available() {
    return shell(shell_word(kSource + "/scripts/slurm-cluster") + " available").status == 0;
}

long job_id_after(const std::string& text, const std::string& label) {
    std::smatch m;
    if (!std::regex_search(text, m, std::regex(label + " job ([0-9]+)"))) return -1;
    return std::stol(m[1]);
}

// Waits (at most `seconds`) until the job has left the queue's active states; its final state.
std::string wait_for_job(const LocalCluster& c, long id, int seconds) {
    for (int i = 0; i < seconds * 2; ++i) {
        ShellRun r = shell(c.env + " scontrol show job -o " + std::to_string(id));
        std::smatch m;
        std::string state = std::regex_search(r.out, m, std::regex("JobState=([A-Z_]+)")) ? m[1].str() : "";
        if (!state.empty() && state != "PENDING" && state != "RUNNING" && state != "CONFIGURING" &&
            state != "COMPLETING")
            return state;
        std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
    return "TIMEOUT-WAITING";
}

// The job's images, by name, from a folder (no hidden temporary files allowed among them).
std::map<std::string, std::string> images_in(const fs::path& dir) {
    std::map<std::string, std::string> images;
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) return images;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.is_regular_file()) images[e.path().filename().string()] = test_support::read_file(e.path());
    return images;
}

// One `clraster batch` run of the same job in another folder: the images a cluster run must match.
std::map<std::string, std::string> reference_images(const LocalCluster& c, const fs::path& dir,
                                                    const std::string& job) {
    test_support::write_file(dir / "job.json", job);
    ShellRun r =
        shell(c.env + " " + shell_word(CLRASTER_BINARY) + " batch --quiet " + shell_word(dir / "job.json"));
    INFO(r.err);
    return images_in(dir / "out");
}

#define REQUIRE_CLUSTER()                                                             \
    if (!slurm_available()) {                                                         \
        WARN("Slurm, MUNGE or root rights are missing: Slurm cluster tests skipped"); \
        return;                                                                       \
    }                                                                                 \
    LocalCluster& c = *cluster();                                                     \
    INFO(c.failure);                                                                  \
    REQUIRE(c.started)

}  // namespace

TEST_CASE("slurm cluster: 4 array tasks over three scenes give one batch run's images and a full report",
          "[.][slurm-cluster]") {
    REQUIRE_CLUSTER();
    const std::string job_text = three_scene_job();
    const auto reference = reference_images(c, c.dir / "reference", job_text);
    REQUIRE(reference.size() == 15);
    test_support::write_file(c.dir / "array/job.json", job_text);
    ShellRun r = shell(c.env + " timeout 180 " + shell_word(kSource + "/scripts/slurm-render") + " " +
                       shell_word(c.dir / "array/job.json") + " --tasks 4 --wait");
    INFO(r.out << r.err);
    CHECK(r.status == 0);
    CHECK(job_id_after(r.out, "array") > 0);
    CHECK(job_id_after(r.out, "merge") > job_id_after(r.out, "array"));
    const fs::path out = c.dir / "array/out";
    const auto images = images_in(out);
    CHECK(images.size() == reference.size());
    for (const auto& [name, bytes] : reference) {
        INFO(name);
        auto it = images.find(name);
        REQUIRE(it != images.end());
        CHECK(it->second == bytes);  // bit for bit
    }
    const json report = json::parse(test_support::read_file(out / "slurm-job/report.json"));
    CHECK(report["job_frames"].get<size_t>() == reference.size());
    CHECK(report["ok"].get<size_t>() == reference.size());
    CHECK(report["reports"].size() == 4);
    size_t rendered = 0;
    std::set<std::string> shards;
    for (const json& source : report["reports"]) {
        rendered += source["rendered"].get<size_t>();
        shards.insert(source["shard"].get<std::string>());
    }
    CHECK(rendered == reference.size());  // each frame rendered by exactly one task
    CHECK(shards == std::set<std::string>{"1/4", "2/4", "3/4", "4/4"});
    for (size_t f = 0; f < report["frames"].size(); ++f) {
        CHECK(report["frames"][f]["index"].get<size_t>() == f);
        CHECK(report["frames"][f]["status"] == "ok");
    }
}

TEST_CASE(
    "slurm cluster: a cancelled array task leaves frames missing; a --resume submission renders just those",
    "[.][slurm-cluster]") {
    REQUIRE_CLUSTER();
    const std::string job_text = three_scene_job();
    const auto reference = reference_images(c, c.dir / "reference-resume", job_text);
    REQUIRE(reference.size() == 15);
    const fs::path job = c.dir / "resume/job.json";
    test_support::write_file(job, job_text);
    const std::string render = c.env + " timeout 180 " + shell_word(kSource + "/scripts/slurm-render") + " " +
                               shell_word(job) + " --tasks 4 --shard-order interleaved";
    // Held, so task 1 is cancelled before it can start, whatever the machine's speed.
    ShellRun first = shell(render + " -- --hold");
    INFO(first.out << first.err);
    REQUIRE(first.status == 0);
    const long array = job_id_after(first.out, "array"), merge = job_id_after(first.out, "merge");
    REQUIRE(array > 0);
    REQUIRE(shell(c.env + " scancel " + std::to_string(array) + "_1").status == 0);
    REQUIRE(shell(c.env + " scontrol release " + std::to_string(array)).status == 0);
    CHECK(wait_for_job(c, merge, 150) == "FAILED");  // the merge exits 1: frames are missing

    const clr::batch::Job loaded = clr::batch::load_job(job.string());
    const std::vector<size_t> cancelled_share =
        clr::batch::shard_frames(loaded.frames.size(), {2, 4}, ShardOrder::Interleaved);
    const fs::path run_dir = c.dir / "resume/out/slurm-job";
    CHECK(test_support::read_file(run_dir / "merge-status") == "1\n");
    const json partial = json::parse(test_support::read_file(run_dir / "report.json"));
    CHECK(indices_of(partial["missing_frames"]) == cancelled_share);
    CHECK(partial["ok"].get<size_t>() == loaded.frames.size() - cancelled_share.size());
    const auto before = images_in(c.dir / "resume/out");
    CHECK(before.size() == loaded.frames.size() - cancelled_share.size());  // no partial or temporary file

    // Without --resume an earlier submission's folder is refused.
    ShellRun refused = shell(render);
    CHECK(refused.status == 1);
    CHECK_THAT(refused.err, Contains("add --resume"));

    ShellRun resumed = shell(render + " --resume --wait");
    INFO(resumed.out << resumed.err);
    CHECK(resumed.status == 0);
    const long second_array = job_id_after(resumed.out, "array");
    const auto images = images_in(c.dir / "resume/out");
    REQUIRE(images.size() == reference.size());
    for (const auto& [name, bytes] : reference) {
        INFO(name);
        CHECK(images.at(name) == bytes);
    }
    const json report = json::parse(test_support::read_file(run_dir / "report.json"));
    CHECK(report["ok"].get<size_t>() == loaded.frames.size());
    CHECK(report["missing"].get<size_t>() == 0);
    // The second submission rendered exactly the cancelled task's frames.
    std::vector<size_t> rendered_again;
    for (int task = 0; task < 4; ++task) {
        const fs::path task_report =
            run_dir / "reports" / (std::to_string(second_array) + "_" + std::to_string(task) + ".json");
        REQUIRE(fs::exists(task_report));
        const json task_frames = json::parse(test_support::read_file(task_report))["frames"];
        for (const json& f : task_frames)
            if (f["status"] == "ok") rendered_again.push_back(f["index"].get<size_t>());
    }
    std::sort(rendered_again.begin(), rendered_again.end());
    CHECK(rendered_again == cancelled_share);
}

TEST_CASE("slurm cluster: a frame that fails shows in the merged report and the exit status",
          "[.][slurm-cluster]") {
    REQUIRE_CLUSTER();
    const fs::path job = c.dir / "failing/job.json";
    test_support::write_file(
        job, three_scene_job(",\n  {\"scene\": \"" + kScenes +
                             "/Box/Box.gltf\", \"camera\": 7, \"output\": \"out/nocamera.png\"}"));
    const clr::batch::Job loaded = clr::batch::load_job(job.string());
    ShellRun r = shell(c.env + " timeout 180 " + shell_word(kSource + "/scripts/slurm-render") + " " +
                       shell_word(job) + " --tasks 2 --wait");
    INFO(r.out << r.err);
    CHECK(r.status == 1);
    CHECK_THAT(r.out, Contains("exit status 1"));
    const json report = json::parse(test_support::read_file(c.dir / "failing/out/slurm-job/report.json"));
    const size_t failing = loaded.frames.size() - 1;
    CHECK(indices_of(report["failed_frames"]) == std::vector<size_t>{failing});
    CHECK(report["ok"].get<size_t>() == loaded.frames.size() - 1);
    CHECK(report["frames"][failing]["status"] == "failed");
    CHECK_THAT(report["frames"][failing]["error"].get<std::string>(), Contains("camera"));
    CHECK_FALSE(fs::exists(c.dir / "failing/out/nocamera.png"));
    // The task that rendered it failed too (its batch exit status), the other completed.
    const long array = job_id_after(r.out, "array");
    const std::string last_task = std::to_string(array) + "_1";
    CHECK(wait_for_job(c, array, 10) != "TIMEOUT-WAITING");
    ShellRun task = shell(c.env + " scontrol show job -o " + last_task);
    CHECK_THAT(task.out, Contains("JobState=FAILED"));
}

TEST_CASE(
    "slurm cluster: a task cancelled while it renders stops after a whole frame, and --resume completes it",
    "[.][slurm-cluster]") {
    REQUIRE_CLUSTER();
    // Enough frames that the task is still rendering when the cancel lands: 80 small Duck frames
    // were all done within the poll and scancel's latency once the kernels got faster. Small
    // frames keep the writer queue short, so the task drains it within Slurm's KillWait.
    const size_t frames = 400;
    const std::string job_text =
        "{\"defaults\": {\"width\": 640, \"height\": 480, \"output\": "
        "\"out/{frame:03}.png\"},\n \"renders\": [{\"scene\": \"" +
        kScenes + "/Duck/Duck.gltf\", \"camera\": {\"orbit\": {\"frames\": " + std::to_string(frames) +
        "}}}]}\n";
    const auto reference = reference_images(c, c.dir / "reference-cancel", job_text);
    REQUIRE(reference.size() == frames);
    const fs::path job = c.dir / "cancel/job.json";
    test_support::write_file(job, job_text);
    const std::string render = c.env + " timeout 180 " + shell_word(kSource + "/scripts/slurm-render") + " " +
                               shell_word(job) + " --tasks 1";
    ShellRun first = shell(render);
    INFO(first.out << first.err);
    REQUIRE(first.status == 0);
    const long array = job_id_after(first.out, "array");
    const fs::path log = c.dir / "cancel/out/slurm-job/logs" / (std::to_string(array) + "_0.out");
    size_t frames_logged = 0;
    for (int i = 0; i < 240 && frames_logged < 3; ++i) {
        const std::string text = test_support::read_file(log);
        frames_logged = 0;
        for (size_t at = text.find("] ok "); at != std::string::npos; at = text.find("] ok ", at + 1))
            ++frames_logged;
        if (frames_logged < 3) std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
    REQUIRE(frames_logged >= 3);
    REQUIRE(shell(c.env + " scancel " + std::to_string(array) + "_0").status == 0);
    CHECK(wait_for_job(c, array, 60) == "CANCELLED");
    CHECK_THAT(test_support::read_file(log), Contains("stopped by signal 15"));

    // Whole images only: none hidden (a temporary file), each one the reference's bytes.
    const auto partial = images_in(c.dir / "cancel/out");
    CHECK(partial.size() >= frames_logged);
    CHECK(partial.size() < reference.size());
    for (const auto& [name, bytes] : partial) {
        INFO(name);
        CHECK(name[0] != '.');
        REQUIRE(reference.count(name) == 1);
        CHECK(bytes == reference.at(name));
    }

    ShellRun resumed = shell(render + " --resume --wait");
    INFO(resumed.out << resumed.err);
    CHECK(resumed.status == 0);
    const auto images = images_in(c.dir / "cancel/out");
    CHECK(images == reference);
    const json task_report = json::parse(
        test_support::read_file(c.dir / "cancel/out/slurm-job/reports" /
                                (std::to_string(job_id_after(resumed.out, "array")) + "_0.json")));
    CHECK(task_report["skipped"].get<size_t>() == partial.size());
    CHECK(task_report["rendered"].get<size_t>() == reference.size() - partial.size());
}

TEST_CASE(
    "slurm: batch --shard slurm outside an array task and a bad --shard-order fail in one line, rendering "
    "nothing",
    "[slurm]") {
    TempDir dir;
    test_support::write_file(dir / "job.json", three_scene_job());
    const std::string batch = "batch " + shell_word(dir / "job.json");
    test_support::CliRun outside = test_support::run_cli_with_env(
        "env -u SLURM_ARRAY_TASK_ID SLURM_JOB_ID=12", batch + " --shard slurm");
    CHECK(outside.status == 1);
    CHECK_THAT(outside.err, Contains("--shard slurm: SLURM_ARRAY_TASK_ID is not set"));
    CHECK(std::count(outside.err.begin(), outside.err.end(), '\n') == 1);
    test_support::CliRun order = test_support::run_cli(batch + " --shard 1/2 --shard-order striped");
    CHECK(order.status == 1);
    CHECK_THAT(order.err, Contains("--shard-order 'striped'"));
    CHECK(std::count(order.err.begin(), order.err.end(), '\n') == 1);
    CHECK_FALSE(fs::exists(dir / "out"));
    // Inside one: task 5 of --array=1-8 renders share 5 of 8, contiguous.
    test_support::CliRun inside = test_support::run_cli_with_env(
        "SLURM_ARRAY_TASK_ID=5 SLURM_ARRAY_TASK_MIN=1 SLURM_ARRAY_TASK_MAX=8 SLURM_ARRAY_TASK_STEP=1 "
        "SLURM_ARRAY_TASK_COUNT=8",
        batch + " --quiet --shard slurm --report " + shell_word(dir / "report.json"));
    INFO(inside.err);
    CHECK(inside.status == 0);
    const json report = json::parse(test_support::read_file(dir / "report.json"));
    CHECK(report["shard"] == "5/8");
    const auto [first, last] = clr::batch::shard_range(report["job_frames"].get<size_t>(), {5, 8});
    std::vector<size_t> expected;
    for (size_t f = first; f < last; ++f) expected.push_back(f);
    std::vector<size_t> got;
    for (const json& f : report["frames"]) got.push_back(f["index"].get<size_t>());
    CHECK(got == expected);
}
