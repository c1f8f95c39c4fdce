// report.cpp: the run's report as JSON.
#include "batch/report.h"

#include <cmath>
#include <string>

namespace clr::batch {

namespace {

using json::Json;
using json::round_ms;

Json scene_load_entry(const SceneLoad& l) {
    Json entry = Json::object();
    entry["scene"] = l.scene;
    entry["width"] = l.width;
    entry["height"] = l.height;
    entry["frames"] = l.frames;
    entry["load_ms"] = round_ms(l.load_ms);
    entry["compile_ms"] = round_ms(l.compile_ms);
    entry["program_from_cache"] = l.program_from_cache;
    entry["program"] = l.general_program ? "general" : "specialised";
    entry["upload_ms"] = round_ms(l.upload_ms);
    if (!l.error.empty()) entry["error"] = l.error;
    return entry;
}

Json frame_entry(const Job& job, const FrameResult& r) {
    const FrameTask& task = job.frames[r.job_frame];
    const RenderSpec& spec = job.renders[size_t(task.render)];
    Json entry = Json::object();
    entry["index"] = r.job_frame;
    entry["render"] = task.render;
    entry["scene"] = spec.scene_name();
    entry["camera"] = spec.camera.label();
    entry["frame"] = task.frame;
    if (task.animated) {
        entry["animation"] = spec.animation.index;
        entry["time"] = task.time;
    }
    entry["output"] = task.output;
    entry["files"] = task.files;
    entry["status"] = status_name(r.status);
    if (r.status == FrameStatus::Failed) entry["error"] = r.error;
    if (!r.program.empty()) entry["program"] = r.program;
    Json stages = Json::object();
    for (const StageTime& s : r.times.stages) stages[s.stage] = round_ms(s.ms);
    entry["stages"] = stages;
    entry["frame_ms"] = round_ms(r.times.frame_ms);
    entry["readback_ms"] = round_ms(r.readback_ms);
    entry["write_ms"] = round_ms(r.write_ms);
    entry["write_wait_ms"] = round_ms(r.write_wait_ms);
    entry["total_ms"] = round_ms(r.total_ms);
    return entry;
}

}  // namespace

Json make_report(const Job& job, const RunSummary& summary) {
    Json report = Json::object();
    report["job"] = job.path;
    report["device"] = summary.device;
    report["shard"] = std::to_string(summary.shard.index) + "/" + std::to_string(summary.shard.count);
    report["job_frames"] = job.frames.size();
    report["shard_order"] = shard_order_name(summary.order);
    report["shard_frames"] = summary.results.size();
    report["rendered"] = summary.rendered;
    report["skipped"] = summary.skipped;
    report["failed"] = summary.failed;
    report["total_ms"] = round_ms(summary.total_ms);
    const double seconds = summary.total_ms / 1000.0;
    report["fps"] = seconds > 0.0 ? std::round(double(summary.rendered) / seconds * 1000.0) / 1000.0 : 0.0;
    Json loads = Json::array();
    for (const SceneLoad& l : summary.scene_loads) loads.push_back(scene_load_entry(l));
    report["scene_loads"] = loads;
    Json frames = Json::array();
    for (const FrameResult& r : summary.results) frames.push_back(frame_entry(job, r));
    report["frames"] = frames;
    return report;
}

}  // namespace clr::batch
