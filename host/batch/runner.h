// runner.h: rendering a batch job's frames on one device.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "batch/job.h"
#include "batch/shard.h"
#include "batch/slurm_shard.h"
#include "pipeline/frame_times.h"

namespace clr::batch {

enum class FrameStatus { Ok, Skipped, Failed };
const char* status_name(FrameStatus status);  // "ok", "skipped", "failed"

struct FrameResult {
    size_t job_frame = 0;  // index into Job::frames
    FrameStatus status = FrameStatus::Ok;
    std::string error;  // why it failed
    FrameTimes times;   // device stages and the frame's wall time
    double readback_ms = 0.0;
    double pose_ms = 0.0;   // posing the scene at the frame's time and Renderer::set_pose (0: not re-posed)
    double write_ms = 0.0;  // encoding and writing its files, on a writer thread
    double write_wait_ms = 0.0;  // how long the renderer waited for room in the writer queue
    double total_ms = 0.0;       // view, render, readback and handing it to a writer (or writing it)
    // The shading program the frame ran: "specialised", or "general" while its specialisation
    // was still compiling (the same image); empty when it did not render.
    std::string program;
};

// One scene load and upload, shared by the frames rendered after it.
struct SceneLoad {
    std::string scene;  // path or synthetic spec
    int width = 0, height = 0;
    size_t frames = 0;  // frames rendered (or attempted) with it
    double load_ms = 0.0, upload_ms = 0.0, compile_ms = 0.0;
    bool program_from_cache = false;
    bool general_program = false;  // the load took the general shading program
    std::string error;             // why the scene could not be loaded or uploaded
};

struct RunOptions {
    Shard shard;
    ShardOrder order = ShardOrder::Contiguous;
    bool resume = false;          // skip frames whose files all exist
    bool write_outputs = true;    // false (--no-output): render and read back every frame, write nothing
    unsigned writer_threads = 0;  // image writer threads; 0: FrameWriter::default_threads()
    // Override every render's "png_compression" / "exr_compression" (--png-compression, ...).
    std::optional<int> png_compression;
    std::optional<std::string> exr_compression;
    std::string device;  // as --device
    // Compile the job's specialisations on threads of their own while the first frames render
    // with the cached general program (needs the disk cache; off: each load compiles what it
    // needs first).
    bool warm_programs = true;
    // Read each 8-bit colour-only frame back while the next one renders (two colour buffers on
    // the device); off: every frame is read back before the next is queued. The same images.
    bool overlap_readback = true;
    // Read frames back into the buffers of frames already written (FrameWriter's pool); off:
    // a new buffer each frame. The same images.
    bool reuse_frame_buffers = true;
    // Frames waiting for a writer are bounded in bytes: a job that renders faster than it can
    // encode waits for the writers instead of holding every frame.
    size_t max_pending_image_bytes = size_t(256) << 20;
};

// What the runner reports while it works (the CLI draws its progress from this).
class Observer {
  public:
    virtual ~Observer() = default;
    virtual void started(size_t frames_in_shard, size_t frames_to_render) = 0;
    virtual void message(const std::string& line) = 0;  // scene warnings
    virtual void frame_done(const FrameResult& result) = 0;
};

struct RunSummary {
    std::string device;
    Shard shard;
    ShardOrder order = ShardOrder::Contiguous;
    size_t first_frame = 0, last_frame = 0;  // the shard's first and last + 1 frames in Job::frames
    std::vector<FrameResult> results;        // the shard's frames, in job order
    std::vector<SceneLoad> scene_loads;      // in the order they happened
    size_t rendered = 0, skipped = 0, failed = 0;
    // 8-bit colour buffers allocated for the frames read back; the others reused written
    // frames' (RunOptions::reuse_frame_buffers).
    size_t frame_buffers_allocated = 0;
    double total_ms = 0.0;
};

// Renders the shard's frames: grouped by scene and settings so each scene is loaded and uploaded
// once per group and every frame of a group reuses the device buffers; kernels are built once
// per specialisation, up front on threads beside the renderer (RunOptions::warm_programs). A frame that fails
// is recorded and the rest go on. Throws clr::Error only for what stops everything (no such device).
RunSummary run_job(const Job& job, const RunOptions& options, Observer& observer);

}  // namespace clr::batch
