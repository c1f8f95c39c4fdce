// program_warmer.h: a batch job's specialised programs compiled up front, in threads of their own,
// while the first frames render with what is ready (the cached general program).
#pragma once

#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "scene/scene.h"
#include "settings/render_settings.h"

namespace clr::batch {

// One scene and settings of the job (a group of its frames) whose programs should be ready.
struct WarmTask {
    std::function<Scene()> load_scene;
    RenderSettings settings;
};

class ProgramWarmer {
  public:
    // Starts `threads` threads (at least 1) that take the tasks in order: each loads its scene,
    // and unless the disk cache already holds its specialised shading program, renders one small
    // frame with it on `device`, so both clraster's cache and the device compiler's per-size cache
    // hold what a full-size render needs. Tasks of the same scene and settings are not repeated
    // by the caller.
    ProgramWarmer(std::string device, std::vector<WarmTask> tasks, unsigned threads);
    ~ProgramWarmer();  // skips the tasks not started and joins the threads
    ProgramWarmer(const ProgramWarmer&) = delete;
    ProgramWarmer& operator=(const ProgramWarmer&) = delete;

    // Whether task i is finished (warmed, found cached, or failed: then the renderer compiles).
    bool ready(size_t task) const;
    void wait(size_t task) const;
    size_t compiled() const;  // tasks that compiled a specialisation

  private:
    void work();

    std::string device_;
    std::vector<WarmTask> tasks_;
    std::vector<bool> done_;
    size_t next_ = 0, compiled_ = 0;
    bool stop_ = false;
    mutable std::mutex mutex_;
    mutable std::condition_variable changed_;
    std::vector<std::thread> threads_;
};

}  // namespace clr::batch
