// batch_command.cpp: clraster batch JOB.json: every frame of a job file (host/batch/batch_job.h), with a
// progress bar on a terminal (one line per frame otherwise), a summary and --report.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "batch/batch_job.h"
#include "batch/slurm_shard.h"
#include "batch/stop_request.h"
#include "cli/cli_common.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "common/json_reader.h"

namespace cli {

using clr::Error;
namespace batch = clr::batch;
namespace fs = std::filesystem;

namespace {

const char* kBatchHelp =
    "The whole job is checked before anything is rendered: every problem is listed, one per line,\n"
    "and the exit status is 1. A frame that fails at run time (a missing glTF camera, an unreadable\n"
    "scene) is reported and the rest are rendered; the exit status is then 1, with the failures\n"
    "listed at the end. Images are written to a temporary name and renamed, so an interrupted batch\n"
    "leaves no partial file and --resume continues it. SIGTERM or SIGINT (a cancelled Slurm task)\n"
    "stops the batch after the frame being written; the exit status is then 128 + the signal.\n"
    "\n"
    "job file (scene and output paths relative to it):\n"
    "  {\"defaults\": {SETTINGS},\n"
    "   \"renders\": [{\"scene\": \"Duck/Duck.gltf\" | \"synthetic\": \"sphere:64\",\n"
    "                \"camera\": \"auto\" | N | {\"eye\": [x,y,z], \"target\": [x,y,z], \"up\": [x,y,z],\n"
    "                                       \"fov_degrees\": F, \"near\": N, \"far\": F}\n"
    "                          | {\"orbit\": {\"frames\": N, \"elevation_degrees\": E,\n"
    "                                       \"distance_scale\": S}},\n"
    "                \"animation\": {\"index\": N | \"name\": S, \"fps\": F,\n"
    "                              \"start\": S0, \"end\": S1 | \"frames\": K},\n"
    "                SETTINGS}, ...]}\n"
    "  animation: frames fps apart from start (default: the animation's first key) to end (default:\n"
    "  its last key, included when it falls on a frame), or K frames; index or name may be left out\n"
    "  when the scene has one animation. The auto camera fits each frame's pose; an orbit camera\n"
    "  turns once every N frames of the animation.\n"
    "  SETTINGS: every render option ('clraster render --help') by its name, aov, and output, a\n"
    "  pattern with {scene} {camera} {frame} {frame:04} {render} {time} (animation time in seconds,\n"
    "  3 decimals: 1.250)";

// Everything `batch` reads from the command line.
struct BatchArgs {
    std::string job;
    TextOption shard, shard_order, report, device, png_compression, exr_compression, writers;
    bool resume = false, quiet = false, no_output = false, sync_readback = false;
};

std::string clock_text(double seconds) {
    long s = long(seconds + 0.5);
    char buffer[32];
    if (s >= 3600)
        std::snprintf(buffer, sizeof buffer, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
    else
        std::snprintf(buffer, sizeof buffer, "%ld:%02ld", s / 60, s % 60);
    return buffer;
}

std::string describe_frame(const batch::Job& job, size_t job_frame) {
    const batch::FrameTask& task = job.frames[job_frame];
    const batch::RenderSpec& spec = job.renders[size_t(task.render)];
    return "renders[" + std::to_string(task.render) + "] " + spec.scene_label + " " + spec.camera.label() +
           " frame " + std::to_string(task.frame) +
           (task.animated ? " t=" + batch::format_time(task.time) + " s" : std::string()) + " -> " +
           task.output;
}

// Thrown out of the batch when a stop signal arrived (batch/stop_request.h).
struct Stopped {
    int signal;
};

// Progress on stderr: a bar redrawn in place on a terminal, one line per frame otherwise.
class Progress : public batch::Observer {
  public:
    Progress(const batch::Job& job, bool quiet, bool terminal)
        : job_(job), quiet_(quiet), terminal_(terminal) {}

    void started(size_t frames_in_shard, size_t frames_to_render) override {
        total_ = frames_in_shard;
        to_render_ = frames_to_render;
        start_ = Clock::now();
        draw_bar(true);
    }

    void message(const std::string& line) override {
        clear_bar();
        std::cerr << line << "\n";
        draw_bar(true);
    }

    void frame_done(const batch::FrameResult& r) override {
        ++done_;
        // Between frames: the one just done is complete on disk, none has started. Said now, not
        // after the unwinding: that waits for a specialisation being compiled beside the frames
        // (seconds), and a scheduler's kill after its grace period must not lose the line.
        if (const int signal = batch::stop_signal()) {
            finish();
            std::cerr << "clraster: batch " << job_.path << ": stopped by signal " << signal << " after "
                      << done_ << " frames; --resume continues it\n";
            throw Stopped{signal};
        }
        if (r.status != batch::FrameStatus::Skipped) ++attempted_;
        if (r.status == batch::FrameStatus::Failed) ++failed_;
        if (quiet_) return;
        if (terminal_) {
            draw_bar(done_ == total_);
            return;
        }
        char head[64];
        std::snprintf(head, sizeof head, "[%zu/%zu] ", done_, total_);
        std::string line = head;
        if (r.status == batch::FrameStatus::Ok) {
            char ms[32];
            std::snprintf(ms, sizeof ms, "ok %.1f ms  ", r.total_ms);
            line += ms + describe_frame(job_, r.job_frame);
        } else if (r.status == batch::FrameStatus::Skipped) {
            line += "skipped (exists)  " + describe_frame(job_, r.job_frame);
        } else {
            line += "FAILED  " + describe_frame(job_, r.job_frame) + ": " + r.error;
        }
        std::cerr << line << "\n";
    }

    // Ends the bar's line so what follows starts on its own.
    void finish() {
        if (bar_shown_) std::cerr << "\n";
        bar_shown_ = false;
    }

  private:
    using Clock = std::chrono::steady_clock;

    void clear_bar() {
        if (bar_shown_) std::cerr << "\r\x1b[K";
    }

    // "[#####-----] 37/120 frames  4.2 fps  ETA 0:21" (and "  2 failed" once any has), at most
    // ten times a second unless forced.
    void draw_bar(bool force) {
        if (quiet_ || !terminal_) return;
        const auto now = Clock::now();
        if (!force && bar_shown_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
        last_draw_ = now;
        constexpr size_t kWidth = 30;
        const size_t filled = total_ ? done_ * kWidth / total_ : kWidth;
        const double seconds = std::chrono::duration<double>(now - start_).count();
        const double fps = seconds > 0.0 ? double(attempted_) / seconds : 0.0;
        const size_t remaining = to_render_ > attempted_ ? to_render_ - attempted_ : 0;
        char tail[96];
        if (attempted_ == 0 && remaining > 0)
            std::snprintf(tail, sizeof tail, " %zu/%zu frames  -- fps  ETA --:--", done_, total_);
        else
            std::snprintf(tail, sizeof tail, " %zu/%zu frames  %.1f fps  ETA %s", done_, total_, fps,
                          clock_text(fps > 0.0 ? double(remaining) / fps : 0.0).c_str());
        std::cerr << "\r[" << std::string(filled, '#') << std::string(kWidth - filled, '-') << "]" << tail
                  << (failed_ ? "  " + std::to_string(failed_) + " failed" : std::string()) << "\x1b[K"
                  << std::flush;
        bar_shown_ = true;
    }

    const batch::Job& job_;
    bool quiet_, terminal_;
    size_t total_ = 0, to_render_ = 0, done_ = 0, attempted_ = 0, failed_ = 0;
    Clock::time_point start_, last_draw_;
    bool bar_shown_ = false;
};

// The failures, one line per render when all of its failed frames failed the same way.
void print_failures(const batch::Job& job, const batch::RunSummary& summary) {
    std::vector<const batch::FrameResult*> failed;
    for (const batch::FrameResult& r : summary.results)
        if (r.status == batch::FrameStatus::Failed) failed.push_back(&r);
    if (failed.empty()) return;
    std::cerr << "clraster: " << failed.size() << (failed.size() == 1 ? " frame" : " frames") << " failed:\n";
    for (size_t i = 0; i < failed.size();) {
        const int render = job.frames[failed[i]->job_frame].render;
        size_t j = i + 1;
        while (j < failed.size() && job.frames[failed[j]->job_frame].render == render &&
               failed[j]->error == failed[i]->error)
            ++j;
        if (j - i == 1) {
            std::cerr << "  " << describe_frame(job, failed[i]->job_frame) << ": " << failed[i]->error
                      << "\n";
        } else {
            const batch::FrameTask& first = job.frames[failed[i]->job_frame];
            const batch::FrameTask& last = job.frames[failed[j - 1]->job_frame];
            std::cerr << "  renders[" << render << "] " << job.renders[size_t(render)].scene_label
                      << " frames " << first.frame << "-" << last.frame << " (" << (j - i)
                      << " frames): " << failed[i]->error << "\n";
        }
        i = j;
    }
}

// Checked before rendering, so a long batch does not end unable to write its report.
void check_report_path(const std::string& path) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) throw Error("--report " + path + ": is a directory");
    fs::path dir = fs::path(path).parent_path();
    if (dir.empty()) dir = ".";
    if (!fs::is_directory(dir, ec))
        throw Error("--report " + path + ": directory '" + dir.string() + "' does not exist");
    if (access(dir.c_str(), W_OK) != 0)
        throw Error("--report " + path + ": directory '" + dir.string() + "' is not writable");
}

// Write then rename, like the images: a reader never sees half a report.
void write_report(const std::string& path, const std::string& text) {
    clr::write_text_atomically(path, text, "--report ");
}

int run_batch(const BatchArgs& args) {
    if (args.job.empty()) throw Error("batch: expected one JOB.json file (see --help)");
    batch::RunOptions options;
    options.resume = args.resume;
    options.write_outputs = !args.no_output;
    options.overlap_readback = !args.sync_readback;
    if (args.shard.given())
        options.shard = args.shard.text == "slurm" ? batch::shard_from_slurm_environment()
                                                   : batch::parse_shard(args.shard.text);
    if (args.shard_order.given()) options.order = batch::parse_shard_order(args.shard_order.text);
    if (args.device.given()) options.device = args.device.text;
    if (args.png_compression.given())
        options.png_compression = parse_int(args.png_compression.text, "--png-compression", 0, 9);
    if (args.exr_compression.given()) options.exr_compression = exr_compression(args.exr_compression.text);
    if (args.writers.given())
        options.writer_threads = unsigned(parse_int(args.writers.text, "--writers", 1, 256));
    const bool quiet = args.quiet;
    const std::string report_path = args.report.given() ? args.report.text : "";
    if (!report_path.empty()) check_report_path(report_path);

    batch::Job job;
    try {
        job = batch::load_job(args.job);
    } catch (const batch::JobError& e) {
        for (const std::string& problem : e.problems) std::cerr << "clraster: " << problem << "\n";
        return 1;
    }

    Progress progress(job, quiet, isatty(STDERR_FILENO) == 1);
    batch::install_stop_handlers();
    batch::RunSummary summary;
    try {
        summary = batch::run_job(job, options, progress);
    } catch (const Stopped& stopped) {
        return 128 + stopped.signal;
    }
    progress.finish();

    if (!report_path.empty())
        write_report(report_path, clr::json::dump(batch::make_report(job, summary)) + "\n");
    if (!quiet) {
        const double seconds = summary.total_ms / 1000.0;
        const std::string shard = options.shard.count > 1 ? " shard " + std::to_string(options.shard.index) +
                                                                "/" + std::to_string(options.shard.count)
                                                          : "";
        std::printf(
            "batch %s%s: %zu frames: %zu rendered, %zu skipped, %zu failed in %.1f s (%.1f fps) on %s\n",
            job.path.c_str(), shard.c_str(), summary.results.size(), summary.rendered, summary.skipped,
            summary.failed, seconds, seconds > 0.0 ? double(summary.rendered) / seconds : 0.0,
            summary.device.c_str());
        if (!report_path.empty()) std::printf("report %s\n", report_path.c_str());
    }
    print_failures(job, summary);
    return summary.failed > 0 ? 1 : 0;
}

}  // namespace

CommandRun define_batch(CLI::App& command) {
    auto args = std::make_shared<BatchArgs>();
    add_positional(command, "JOB.json", args->job,
                   "the renders: scenes, cameras, image sizes, shading, passes and output file patterns "
                   "(see README.md, 'Batch rendering', and scenes/batch-example.json)");
    add_text_option(
        command, args->shard, "--shard", "I/N|slurm",
        "render only the I-th of N equal shares of the job's frames, so any scheduler can split a "
        "job across machines; 'slurm': the share of this Slurm array task (SLURM_ARRAY_TASK_ID of "
        "the array's range: --array=0-7, 1-8 and 0-14:2 all work)");
    add_text_option(
        command, args->shard_order, "--shard-order", "contiguous|interleaved",
        "contiguous (default): runs of consecutive frames in job order; interleaved: frame i goes "
        "to share (i mod N) + 1, so a share that never ran leaves no long gap");
    command.add_flag("--resume", args->resume, "skip frames whose output files all exist");
    add_text_option(command, args->report, "--report", "FILE.json",
                    "write what happened to every frame: scene, camera, outputs, per-stage times, total time "
                    "and status (ok, skipped, failed with the error)");
    command.add_flag("--quiet", args->quiet,
                     "no progress and no summary (failures and scene warnings are still printed)");
    add_text_option(command, args->device, "--device", "D",
                    "OpenCL device: index or part of its name (see 'clraster devices')");
    command.add_flag("--no-output", args->no_output,
                     "render and read back every frame but write no file (measures the render alone)");
    command.add_flag("--sync-readback", args->sync_readback,
                     "read each frame back before the next is queued, instead of while it renders (the "
                     "same images; for comparison)");
    add_text_option(
        command, args->writers, "--writers", "N",
        "threads encoding and writing images beside the renderer (default: chosen from the cores)");
    add_compression_options(command, args->png_compression, args->exr_compression,
                            ", overriding the job's png_compression",
                            ", overriding the job's exr_compression");
    command.footer(kBatchHelp);
    return [args] { return run_batch(*args); };
}

}  // namespace cli
