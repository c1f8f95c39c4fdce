// Batch output off the render path: a file that cannot be written fails its own frame while the
// job goes on (no partial file), --no-output renders and reads back without writing, compression
// keys reach the files, and a job killed with SIGKILL then resumed gives the images of an
// uninterrupted run.
#include <OpenImageIO/imageio.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "batch/batch_job.h"
#include "test_support.h"

namespace fs = std::filesystem;
using test_support::TempDir;

namespace {

const std::string kDuck = std::string(CLRASTER_SOURCE_DIR) + "/scenes/Duck/Duck.gltf";

struct Recorder : clr::batch::Observer {
    std::vector<clr::batch::FrameResult> done;
    void started(size_t, size_t) override {}
    void message(const std::string&) override {}
    void frame_done(const clr::batch::FrameResult& r) override { done.push_back(r); }
};

std::string orbit_job(int frames, int width, int height, const std::string& extra = "") {
    return "{\"defaults\": {\"width\": " + std::to_string(width) + ", \"height\": " + std::to_string(height) +
           ", \"output\": \"out/f{frame:03}.png\"" + extra + "},\n \"renders\": [{\"scene\": \"" + kDuck +
           "\", \"camera\": {\"orbit\": {\"frames\": " + std::to_string(frames) + "}}}]}\n";
}

std::vector<uint8_t> pixels_of(const fs::path& path) {
    auto in = OIIO::ImageInput::open(path.string());
    REQUIRE(in);
    const OIIO::ImageSpec& spec = in->spec();
    std::vector<uint8_t> pixels(size_t(spec.width) * size_t(spec.height) * size_t(spec.nchannels));
    REQUIRE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, pixels.data()));
    return pixels;
}

size_t files_named_like(const fs::path& dir, const std::string& part) {
    size_t n = 0;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().filename().string().find(part) != std::string::npos) ++n;
    return n;
}

}  // namespace

TEST_CASE("batch output: a frame whose file cannot be written fails alone, the job goes on",
          "[batch][output]") {
    TempDir dir;
    const int frames = 6;
    const clr::batch::Job job =
        clr::batch::parse_job(orbit_job(frames, 48, 32), (dir / "job.json").string(), dir.path.string());
    // After validation, something takes the place of frame 2's file: its rename must fail.
    fs::create_directories(dir / "out/f002.png");
    Recorder recorder;
    const clr::batch::RunSummary summary = clr::batch::run_job(job, {}, recorder);
    REQUIRE(summary.results.size() == size_t(frames));
    CHECK(summary.failed == 1);
    CHECK(summary.rendered == size_t(frames - 1));
    CHECK(recorder.done.size() == size_t(frames));  // every frame reported once
    for (const auto& r : summary.results) {
        INFO("frame " << r.job_frame << ": " << r.error);
        if (r.job_frame == 2) {
            CHECK(r.status == clr::batch::FrameStatus::Failed);
            CHECK(r.error.find("f002.png") != std::string::npos);
        } else {
            CHECK(r.status == clr::batch::FrameStatus::Ok);
            CHECK(r.error.empty());
            CHECK(fs::is_regular_file(job.frames[r.job_frame].output));
            CHECK(r.write_ms > 0.0);
            CHECK(r.write_wait_ms >= 0.0);
        }
    }
    // The report says per frame how long writing took and how long rendering waited for a writer.
    const auto report = clr::batch::make_report(job, summary);
    for (const auto& entry : report.at("frames")) {
        CHECK(entry.at("write_wait_ms").get<double>() >= 0.0);
        CHECK(entry.at("write_ms").get<double>() >= 0.0);
    }
    CHECK(report.at("frames").at(2).at("status") == "failed");
    CHECK(fs::is_directory(dir / "out/f002.png"));
    CHECK(files_named_like(dir / "out", ".tmp") == 0);  // no partial file anywhere
}

TEST_CASE("batch output: --no-output renders and reads back every frame and writes nothing",
          "[batch][output]") {
    TempDir dir;
    const clr::batch::Job job =
        clr::batch::parse_job(orbit_job(4, 48, 32), (dir / "job.json").string(), dir.path.string());
    clr::batch::RunOptions options;
    options.write_outputs = false;
    Recorder recorder;
    const clr::batch::RunSummary summary = clr::batch::run_job(job, options, recorder);
    CHECK(summary.rendered == 4);
    CHECK(summary.failed == 0);
    for (const auto& r : summary.results) {
        CHECK(r.status == clr::batch::FrameStatus::Ok);
        CHECK(r.times.frame_ms > 0.0);
        CHECK(r.write_ms == 0.0);
    }
    CHECK_FALSE(fs::exists(dir / "out"));
}

TEST_CASE("batch output: png_compression and exr_compression from the job reach the files",
          "[batch][output]") {
    TempDir dir;
    const std::string job_text =
        "{\"defaults\": {\"width\": 64, \"height\": 48},\n \"renders\": [\n"
        "  {\"scene\": \"" +
        kDuck +
        "\", \"output\": \"stored.png\", \"png_compression\": 0},\n"
        "  {\"scene\": \"" +
        kDuck +
        "\", \"output\": \"packed.png\", \"png_compression\": 9},\n"
        "  {\"scene\": \"" +
        kDuck + "\", \"output\": \"piz.exr\", \"exr_compression\": \"piz\"}]}\n";
    const clr::batch::Job job =
        clr::batch::parse_job(job_text, (dir / "job.json").string(), dir.path.string());
    Recorder recorder;
    REQUIRE(clr::batch::run_job(job, {}, recorder).rendered == 3);
    CHECK(pixels_of(dir / "stored.png") == pixels_of(dir / "packed.png"));
    CHECK(fs::file_size(dir / "stored.png") >= size_t(64 * 48 * 3));  // level 0 stores
    CHECK(fs::file_size(dir / "packed.png") < fs::file_size(dir / "stored.png") / 2);
    auto exr = OIIO::ImageInput::open((dir / "piz.exr").string());
    REQUIRE(exr);
    CHECK(exr->spec().get_string_attribute("compression") == "piz");

    // Bad values are refused at validation with the allowed words.
    const std::string bad =
        "{\"renders\": [{\"scene\": \"" + kDuck +
        "\", \"output\": \"x.png\", \"png_compression\": 10, \"exr_compression\": \"lzw\"}]}";
    try {
        clr::batch::parse_job(bad, (dir / "bad.json").string(), dir.path.string());
        FAIL("the job was accepted");
    } catch (const clr::batch::JobError& e) {
        CHECK_THAT(e.what(), Catch::Matchers::Contains("png_compression"));
        CHECK_THAT(e.what(), Catch::Matchers::Contains("'zip'"));
    }
}

TEST_CASE("batch output: frames read back while the next renders give the blocking readback's images",
          "[batch][output][readback]") {
    TempDir dir;
    const std::string box = std::string(CLRASTER_SOURCE_DIR) + "/scenes/Box/Box.gltf";
    // Two scenes at two sizes (the second colour buffer follows the size), frames of each differing
    // (five turns of the cube: a quarter turn would look the same).
    auto job_text = [&](const std::string& folder) {
        return "{\"defaults\": {\"output\": \"" + folder + "/{scene}_{frame:03}.png\"},\n \"renders\": [" +
               "{\"scene\": \"" + kDuck + "\", \"width\": 96, \"height\": 64, \"camera\": {\"orbit\": " +
               "{\"frames\": 6}}},\n  {\"scene\": \"" + box + "\", \"width\": 64, \"height\": 48, " +
               "\"camera\": {\"orbit\": {\"frames\": 5, \"elevation_degrees\": 30}}}]}\n";
    };
    const clr::batch::Job overlapped =
        clr::batch::parse_job(job_text("out"), (dir / "job.json").string(), dir.path.string());
    const clr::batch::Job blocking =
        clr::batch::parse_job(job_text("ref"), (dir / "ref.json").string(), dir.path.string());
    Recorder overlapped_recorder, blocking_recorder;
    clr::batch::RunOptions options;
    const clr::batch::RunSummary summary = clr::batch::run_job(overlapped, options, overlapped_recorder);
    options.overlap_readback = false;
    const clr::batch::RunSummary reference = clr::batch::run_job(blocking, options, blocking_recorder);
    REQUIRE(summary.rendered == 11);
    REQUIRE(reference.rendered == 11);
    CHECK(overlapped_recorder.done.size() == 11);  // every frame reported once
    for (const auto& r : summary.results) {
        CHECK(r.status == clr::batch::FrameStatus::Ok);
        CHECK(r.write_ms > 0.0);
    }
    for (size_t i = 0; i < overlapped.frames.size(); ++i) {
        INFO(overlapped.frames[i].output);
        const std::vector<uint8_t> got = pixels_of(overlapped.frames[i].output);
        CHECK(got == pixels_of(blocking.frames[i].output));
        // Each frame differs from the one before it, so a read of the other buffer would show.
        if (i > 0 && overlapped.frames[i].render == overlapped.frames[i - 1].render)
            CHECK(got != pixels_of(overlapped.frames[i - 1].output));
    }
}

TEST_CASE("batch output: frames read into written frames' buffers are those read into new buffers",
          "[batch][output][readback]") {
    TempDir dir;
    const int frames = 16, width = 96, height = 64;
    auto job_in = [&](const std::string& folder) {
        std::string text = orbit_job(frames, width, height);
        text.replace(text.find("out/"), 4, folder + "/");
        return clr::batch::parse_job(text, (dir / (folder + ".json")).string(), dir.path.string());
    };
    const clr::batch::Job reusing = job_in("reused"), reusing_sync = job_in("reused_sync"),
                          fresh = job_in("fresh");
    clr::batch::RunOptions options;
    // Room for two frames waiting: the writers must hand buffers back for the job to go on.
    options.max_pending_image_bytes = 2 * size_t(width) * size_t(height) * 4;
    Recorder reusing_recorder, sync_recorder, fresh_recorder;
    const clr::batch::RunSummary summary = clr::batch::run_job(reusing, options, reusing_recorder);
    options.overlap_readback = false;  // each frame read back at once, into a pooled buffer too
    const clr::batch::RunSummary sync_summary = clr::batch::run_job(reusing_sync, options, sync_recorder);
    options.overlap_readback = true;
    options.reuse_frame_buffers = false;
    const clr::batch::RunSummary reference = clr::batch::run_job(fresh, options, fresh_recorder);
    REQUIRE(summary.rendered == size_t(frames));
    REQUIRE(sync_summary.rendered == size_t(frames));
    REQUIRE(reference.rendered == size_t(frames));
    // Two frames waiting, one being read back, one being taken: about four buffers in all.
    CHECK(summary.frame_buffers_allocated < size_t(frames) / 2);
    CHECK(sync_summary.frame_buffers_allocated < size_t(frames) / 2);
    CHECK(reference.frame_buffers_allocated == size_t(frames));
    for (size_t i = 0; i < reusing.frames.size(); ++i) {
        INFO(reusing.frames[i].output);
        const std::vector<uint8_t> got = pixels_of(reusing.frames[i].output);
        CHECK(got == pixels_of(fresh.frames[i].output));
        CHECK(pixels_of(reusing_sync.frames[i].output) == got);
        // Each frame differs from the ones before it that its buffer may have held, so a pixel
        // left from one would show.
        for (size_t before = i >= 4 ? i - 4 : 0; before < i; ++before)
            CHECK(got != pixels_of(reusing.frames[before].output));
    }
}

TEST_CASE("batch output: killed with SIGKILL mid-job, --resume gives the uninterrupted run's images",
          "[batch][output]") {
    TempDir dir;
    const int frames = 60;
    std::ofstream(dir / "job.json") << orbit_job(frames, 320, 240);
    std::ofstream(dir / "reference.json")
        << orbit_job(frames, 320, 240).replace(orbit_job(frames, 320, 240).find("out/"), 4, "ref/");
    // The reference reads every frame back before the next renders; the killed and resumed runs
    // overlap the two.
    const test_support::CliRun reference =
        test_support::run_cli("batch '" + (dir / "reference.json").string() + "' --quiet --sync-readback");
    REQUIRE(reference.status == 0);

    const pid_t child = fork();
    REQUIRE(child >= 0);
    if (child == 0) {
        ::execl(CLRASTER_BINARY, CLRASTER_BINARY, "batch", (dir / "job.json").c_str(), "--quiet",
                (char*)nullptr);
        ::_exit(127);
    }
    // Kill it once a few frames are on disk (or give up waiting and kill it anyway).
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < deadline) {
        std::error_code ec;
        if (fs::is_directory(dir / "out", ec) && files_named_like(dir / "out", "f0") >= 3) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ::kill(child, SIGKILL);
    int status = 0;
    ::waitpid(child, &status, 0);
    REQUIRE(WIFSIGNALED(status));
    size_t done_before = 0;
    for (int f = 0; f < frames; ++f) {
        char name[16];
        std::snprintf(name, sizeof name, "f%03d.png", f);
        if (fs::exists(dir / "out" / name)) ++done_before;
    }
    INFO("frames on disk when killed: " << done_before);
    CHECK(done_before < size_t(frames));

    const test_support::CliRun resumed =
        test_support::run_cli("batch '" + (dir / "job.json").string() + "' --resume --quiet");
    REQUIRE(resumed.status == 0);
    for (int f = 0; f < frames; ++f) {
        char name[16];
        std::snprintf(name, sizeof name, "f%03d.png", f);
        INFO(name);
        CHECK(pixels_of(dir / "out" / name) == pixels_of(dir / "ref" / name));
    }
}
