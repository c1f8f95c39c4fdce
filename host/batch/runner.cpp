// runner.cpp: a job's frames grouped by scene and settings, each group loaded once and rendered.
#include "batch/runner.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <optional>
#include <thread>

#include "batch/output_pattern.h"
#include "batch/program_warmer.h"
#include "output/aov.h"
#include "output/frame_writer.h"
#include "output/image_output.h"
#include "pipeline/opencl_device.h"
#include "pipeline/program_cache.h"
#include "pipeline/renderer.h"
#include "scene/animation.h"
#include "scene/gltf_loader.h"
#include "scene/synthetic_scenes.h"

namespace clr::batch {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// The loaded scene's identity: a synthetic scene depends on the viewport (quads fill it).
std::string scene_key(const RenderSpec& r) {
    if (r.synthetic.empty()) return "file:" + r.scene_path;
    return "synthetic:" + r.synthetic + "@" + std::to_string(r.settings.width) + "x" +
           std::to_string(r.settings.height);
}

// Frames sharing a scene and settings: one load and upload.
struct Group {
    std::string scene, settings;
    std::vector<size_t> frames;  // indices into Job::frames
};

// The result of job frame `job_frame`: results are in ascending job order, one per frame of the
// shard.
FrameResult& result_of(RunSummary& summary, size_t job_frame) {
    return *std::lower_bound(
        summary.results.begin(), summary.results.end(), job_frame,
        [](const FrameResult& result, size_t frame) { return result.job_frame < frame; });
}

// One result per frame of the shard; with --resume, frames whose files all exist are skipped.
// Returns the frames left to render.
std::vector<size_t> start_results(const Job& job, const RunOptions& options, RunSummary& summary) {
    std::vector<size_t> to_render;
    for (size_t i : shard_frames(job.frames.size(), options.shard, options.order)) {
        FrameResult r;
        r.job_frame = i;
        if (options.resume && all_exist(job.frames[i].files))
            r.status = FrameStatus::Skipped;
        else
            to_render.push_back(i);
        summary.results.push_back(r);
    }
    return to_render;
}

// Groups in order of first appearance, groups of the same scene next to each other, so each
// scene is read from disk once.
std::vector<Group> group_frames(const Job& job, const std::vector<size_t>& to_render) {
    std::vector<Group> groups;
    for (size_t i : to_render) {
        const RenderSpec& spec = job.renders[size_t(job.frames[i].render)];
        const std::string scene = scene_key(spec), settings = settings_key(spec.settings);
        auto g = std::find_if(groups.begin(), groups.end(),
                              [&](const Group& x) { return x.scene == scene && x.settings == settings; });
        if (g == groups.end()) {
            groups.push_back({scene, settings, {}});
            g = groups.end() - 1;
        }
        g->frames.push_back(i);
    }
    std::vector<std::string> scene_order;
    for (const Group& g : groups)
        if (std::find(scene_order.begin(), scene_order.end(), g.scene) == scene_order.end())
            scene_order.push_back(g.scene);
    std::stable_sort(groups.begin(), groups.end(), [&](const Group& a, const Group& b) {
        return std::find(scene_order.begin(), scene_order.end(), a.scene) <
               std::find(scene_order.begin(), scene_order.end(), b.scene);
    });
    return groups;
}

// The scene of the current group: read again only when the group's scene differs.
struct LoadedScene {
    std::string key, error;
    Scene scene;
    // How `scene` is posed now (what the renderer holds once it is uploaded or re-posed).
    int animation = kRestPose;
    double time = 0.0;
};

void read_scene(const Group& group, const RenderSpec& first, LoadedScene& loaded, SceneLoad& load,
                Observer& observer) {
    if (group.scene == loaded.key) return;
    loaded.key = group.scene;
    loaded.scene = Scene{};
    loaded.animation = kRestPose;
    loaded.time = 0.0;
    loaded.error.clear();
    const auto start = Clock::now();
    try {
        loaded.scene = first.synthetic.empty() ? load_gltf(first.scene_path)
                                               : make_synthetic_scene(first.synthetic, first.settings.width,
                                                                      first.settings.height);
        for (const std::string& w : loaded.scene.warnings) observer.message("warning: " + w);
    } catch (const std::exception& e) {
        loaded.error = e.what();
    }
    load.load_ms = ms_since(start);
}

// Uploads the scene with the group's settings; returns why it failed, or "".
std::string upload_scene(Renderer& renderer, const LoadedScene& loaded, const RenderSpec& first,
                         const DeviceInfo& device, SceneLoad& load, std::optional<SceneAovTables>& tables) {
    if (!loaded.error.empty()) return loaded.error;
    try {
        renderer.load(loaded.scene, first.settings);
        load.upload_ms = renderer.upload_ms();
        load.compile_ms = renderer.compile_ms();
        load.program_from_cache = renderer.program_from_cache();
        load.general_program = renderer.general_program();
        tables.emplace(loaded.scene);
    } catch (const cl::Error& e) {
        return load.scene + ": " + describe_cl_error(e, device);
    } catch (const std::exception& e) {
        return e.what();
    }
    return "";
}

// Where a rendered frame's images go: to the writer threads, or nowhere with --no-output.
struct FrameSink {
    const RunOptions& options;
    FrameWriter* writer;  // null with --no-output
};

// Finishes the results of frames whose files the writers have written (or failed to write).
void frames_written(const std::vector<FrameWriter::Done>& done, RunSummary& summary, Observer& observer) {
    for (const FrameWriter::Done& d : done) {
        FrameResult& r = result_of(summary, d.frame);
        r.write_ms = d.write_ms;
        if (d.error.empty()) {
            r.status = FrameStatus::Ok;
            ++summary.rendered;
        } else {
            r.status = FrameStatus::Failed;
            r.error = d.error;
            ++summary.failed;
        }
        observer.frame_done(r);
    }
}

ImageWriteOptions image_options_for(const RenderSpec& spec, const RunOptions& options) {
    ImageWriteOptions image = spec.image_options;
    if (options.png_compression) image.png_compression = *options.png_compression;
    if (options.exr_compression) image.exr_compression = *options.exr_compression;
    return image;
}

// A frame whose colour is still on its way back from the device (overlapped readback): its
// images go to a writer once the read completes, after the next frame is queued.
struct PendingReadback {
    size_t job_frame = 0;
    FrameImages images;
    cl::Event read;
};

// Hands a read-back frame to a writer (creating its directory). Returns whether the frame is
// finished (nothing to write) rather than queued.
bool hand_to_writer(const Job& job, size_t job_frame, FrameImages images, const FrameSink& sink,
                    FrameResult& r) {
    if (!sink.writer) return true;
    const FrameTask& task = job.frames[job_frame];
    const fs::path dir = fs::path(task.output).parent_path();
    std::error_code ec;
    if (!dir.empty()) fs::create_directories(dir, ec);
    if (ec) throw Error(task.output + ": cannot create directory '" + dir.string() + "': " + ec.message());
    r.write_wait_ms = sink.writer->submit(job_frame, std::move(images),
                                          image_options_for(job.renders[size_t(task.render)], sink.options));
    return false;
}

// Renders one frame, then either reads it back and hands its images to a writer (returning
// whether the frame is finished rather than queued), or, for an 8-bit colour-only frame when
// readback overlaps, only starts its read into `started` (and returns false).
bool render_frame(const Job& job, size_t job_frame, Renderer& renderer, LoadedScene& loaded,
                  const SceneAovTables& tables, const FrameSink& sink, FrameResult& r,
                  std::optional<PendingReadback>& started) {
    const FrameTask& task = job.frames[job_frame];
    const RenderSpec& spec = job.renders[size_t(task.render)];
    Scene& scene = loaded.scene;
    // Frames of one group may differ in pose (an animation's frames, or a render at rest after
    // an animated one): re-pose only what changed.
    const int animation = task.animated ? spec.animation.index : kRestPose;
    const double time = task.animated ? task.time : 0.0;
    if (animation != loaded.animation || time != loaded.time) {
        const auto pose_start = Clock::now();
        pose_scene(scene, animation, float(time));
        renderer.set_pose(scene);
        r.pose_ms = ms_since(pose_start);
        loaded.animation = animation;
        loaded.time = time;
    }
    const View view =
        make_frame_view(scene, spec.camera, task.frame, spec.settings.width, spec.settings.height);
    // EXR reads linear colour: shaded once, not 8-bit colour first.
    renderer.set_linear_readback(encoding_for_path(task.output) == ImageEncoding::LinearFloat);
    r.times = renderer.render(view);
    r.program = renderer.general_program() ? "general" : "specialised";
    const auto readback_start = Clock::now();
    const bool eight_bit = encoding_for_path(task.output) == ImageEncoding::Srgb8;
    // 8-bit colour goes into a written frame's buffer when the writers have one: its pages are
    // already mapped.
    auto rgba8_buffer = [&] {
        const size_t bytes = size_t(renderer.output_width()) * size_t(renderer.output_height()) * 4;
        return sink.writer && eight_bit ? sink.writer->take_rgba8_buffer(bytes) : std::vector<uint8_t>{};
    };
    if (sink.options.overlap_readback && spec.aovs.empty() && eight_bit) {
        started.emplace();
        started->job_frame = job_frame;
        FrameImages& images = started->images;
        images.output = task.output;
        images.width = renderer.output_width();
        images.height = renderer.output_height();
        images.far_plane = view.zfar;
        images.rgba8 = rgba8_buffer();
        started->read = renderer.start_read_rgba8(images.rgba8);
        r.readback_ms = ms_since(readback_start);
        return false;
    }
    FrameImages images = read_frame_images(renderer, view, tables, spec.aovs, task.output, rgba8_buffer());
    r.readback_ms = ms_since(readback_start);
    return hand_to_writer(job, job_frame, std::move(images), sink, r);
}

// The group's specialisation, once the warmer has it ready: every later frame of the group runs it.
struct WarmState {
    const ProgramWarmer* warmer;  // null: no warming
    size_t task;
};

// Every frame of a group, each failure recorded in its own result.
void render_group(const Job& job, const Group& group, const std::string& group_error, Renderer& renderer,
                  LoadedScene& loaded, const std::optional<SceneAovTables>& tables, const DeviceInfo& device,
                  const FrameSink& sink, const WarmState& warm, RunSummary& summary, Observer& observer) {
    // A frame's end: counted and reported now when nothing is left to write, else when its
    // writer is done.
    auto frame_end = [&](FrameResult& r, bool finished) {
        if (finished || r.status == FrameStatus::Failed) {
            ++(r.status == FrameStatus::Failed ? summary.failed : summary.rendered);
            observer.frame_done(r);
        }
    };
    auto failed = [&](FrameResult& r, std::string error) {
        r.status = FrameStatus::Failed;
        r.error = std::move(error);
    };
    // The frame before, whose read ran while this one rendered: waited for, then written.
    std::optional<PendingReadback> pending;
    auto finish_pending = [&] {
        if (!pending) return;
        FrameResult& r = result_of(summary, pending->job_frame);
        const auto start = Clock::now();
        bool finished = true;
        try {
            pending->read.wait();
            r.readback_ms += ms_since(start);
            finished = hand_to_writer(job, pending->job_frame, std::move(pending->images), sink, r);
        } catch (const cl::Error& e) {
            failed(r, "readback: " + describe_cl_error(e, device));
        } catch (const std::exception& e) {
            failed(r, e.what());
        }
        pending.reset();
        r.total_ms += ms_since(start);
        frame_end(r, finished);
    };
    for (size_t i : group.frames) {
        FrameResult& r = result_of(summary, i);
        const auto start = Clock::now();
        bool finished = true;
        std::optional<PendingReadback> started;
        try {
            if (!group_error.empty()) throw Error(group_error);
            if (warm.warmer && renderer.general_program() && warm.warmer->ready(warm.task))
                renderer.use_ready_specialisation();
            finished = render_frame(job, i, renderer, loaded, *tables, sink, r, started);
            r.status = FrameStatus::Ok;
        } catch (const cl::Error& e) {
            failed(r, describe_cl_error(e, device));
        } catch (const std::exception& e) {
            failed(r, e.what());
        }
        r.total_ms = ms_since(start);
        // This frame's kernels have run: the previous frame's read ran beside them.
        finish_pending();
        if (started && r.status != FrameStatus::Failed)
            pending = std::move(started);
        else
            frame_end(r, finished);
        if (sink.writer) frames_written(sink.writer->take_done(), summary, observer);
    }
    finish_pending();
    if (sink.writer) frames_written(sink.writer->take_done(), summary, observer);
}

}  // namespace

const char* status_name(FrameStatus status) {
    static const char* const names[] = {"ok", "skipped", "failed"};
    static_assert(sizeof names / sizeof names[0] == size_t(FrameStatus::Failed) + 1, "a name per status");
    return names[size_t(status)];
}

RunSummary run_job(const Job& job, const RunOptions& options, Observer& observer) {
    const auto run_start = Clock::now();
    RunSummary summary;
    summary.shard = options.shard;
    summary.order = options.order;
    const DeviceInfo device = select_device(options.device);
    summary.device = device.label();

    const std::vector<size_t> to_render = start_results(job, options, summary);
    summary.first_frame = summary.results.empty() ? 0 : summary.results.front().job_frame;
    summary.last_frame = summary.results.empty() ? 0 : summary.results.back().job_frame + 1;
    observer.started(summary.results.size(), to_render.size());
    for (const FrameResult& r : summary.results)
        if (r.status == FrameStatus::Skipped) {
            ++summary.skipped;
            observer.frame_done(r);
        }

    const std::vector<Group> groups = group_frames(job, to_render);
    std::optional<FrameWriter> writer;
    if (options.write_outputs && !groups.empty())
        writer.emplace(options.writer_threads ? options.writer_threads : FrameWriter::default_threads(),
                       options.max_pending_image_bytes, options.reuse_frame_buffers);
    const FrameSink sink{options, writer ? &*writer : nullptr};
    std::optional<Renderer> renderer;
    if (!groups.empty()) renderer.emplace(device);
    // Each group's specialisation compiled on threads of their own while frames render with the
    // cached general program; switched to as soon as it is ready.
    std::optional<ProgramWarmer> warmer;
    if (options.warm_programs && !groups.empty() && !program_cache_directory().empty()) {
        std::vector<WarmTask> tasks;
        for (const Group& group : groups) {
            const RenderSpec& spec = job.renders[size_t(job.frames[group.frames.front()].render)];
            tasks.push_back({[spec] {
                                 return spec.synthetic.empty()
                                            ? load_gltf(spec.scene_path)
                                            : make_synthetic_scene(spec.synthetic, spec.settings.width,
                                                                   spec.settings.height);
                             },
                             spec.settings});
        }
        const unsigned threads = std::max(1u, std::min(4u, std::thread::hardware_concurrency()));
        warmer.emplace(options.device, std::move(tasks), threads);
        renderer->set_program_policy(ProgramPolicy::PreferCached);
    }
    LoadedScene loaded;
    for (size_t g = 0; g < groups.size(); ++g) {
        const Group& group = groups[g];
        const RenderSpec& first = job.renders[size_t(job.frames[group.frames.front()].render)];
        SceneLoad load;
        load.scene = first.scene_name();
        load.width = first.settings.width;
        load.height = first.settings.height;
        load.frames = group.frames.size();
        read_scene(group, first, loaded, load, observer);
        // Without a cached general program to start on, the warmer's compile is awaited rather
        // than repeated here.
        if (warmer && !renderer->general_program_cached(first.settings)) warmer->wait(g);
        std::optional<SceneAovTables> tables;
        load.error = upload_scene(*renderer, loaded, first, device, load, tables);
        summary.scene_loads.push_back(load);
        render_group(job, group, load.error, *renderer, loaded, tables, device, sink,
                     WarmState{warmer ? &*warmer : nullptr, g}, summary, observer);
    }
    if (writer) {
        frames_written(writer->finish(), summary, observer);
        summary.frame_buffers_allocated = writer->rgba8_buffers_allocated();
    }
    summary.total_ms = ms_since(run_start);
    return summary;
}

}  // namespace clr::batch
