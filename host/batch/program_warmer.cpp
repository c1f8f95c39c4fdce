// program_warmer.cpp: warm renders of a job's specialisations on threads beside the renderer.
#include "batch/program_warmer.h"

#include <algorithm>

#include "pipeline/opencl_device.h"
#include "pipeline/program_cache.h"
#include "pipeline/renderer.h"
#include "scene/camera.h"

namespace clr::batch {

namespace {

// Only the programs matter; the device compiler's kernels do not depend on the frame size.
constexpr int kWarmSize = 64;

}  // namespace

ProgramWarmer::ProgramWarmer(std::string device, std::vector<WarmTask> tasks, unsigned threads)
    : device_(std::move(device)), tasks_(std::move(tasks)), done_(tasks_.size(), false) {
    const size_t count = std::min<size_t>(std::max(threads, 1u), tasks_.size());
    for (size_t i = 0; i < count; ++i) threads_.emplace_back([this] { work(); });
}

ProgramWarmer::~ProgramWarmer() {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        stop_ = true;
    }
    for (std::thread& t : threads_) t.join();
}

bool ProgramWarmer::ready(size_t task) const {
    std::lock_guard<std::mutex> lock(mutex_);
    return done_[task];
}

void ProgramWarmer::wait(size_t task) const {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] { return done_[task]; });
}

size_t ProgramWarmer::compiled() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return compiled_;
}

void ProgramWarmer::work() {
    for (;;) {
        size_t i;
        {
            std::lock_guard<std::mutex> lock(mutex_);
            if (stop_ || next_ == tasks_.size()) return;
            i = next_++;
        }
        bool compiled = false;
        // A scene or program that fails here fails again, reported, when the renderer loads it.
        try {
            const Scene scene = tasks_[i].load_scene();
            RenderSettings settings = tasks_[i].settings;
            settings.width = settings.height = kWarmSize;
            Renderer renderer(select_device(device_));
            renderer.load(scene, settings);
            compiled = !renderer.program_from_cache();
            if (compiled) renderer.render(make_view(scene, kAutoCamera, kWarmSize, kWarmSize));
        } catch (const std::exception&) {
        }
        {
            std::lock_guard<std::mutex> lock(mutex_);
            done_[i] = true;
            compiled_ += compiled ? 1 : 0;
        }
        changed_.notify_all();
    }
}

}  // namespace clr::batch
