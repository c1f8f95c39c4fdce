// frame_writer.h: image output off the render path. Writer threads encode and write frames
// (write_frame_images) while the caller renders the next ones; the frames waiting for a writer
// are bounded in bytes, so a job whose encoding is slower than its rendering waits instead of
// growing without limit. Results come back on the caller's thread (take_done, finish), so
// progress and reports need no locking.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "output/aov.h"

namespace clr {

class FrameWriter {
  public:
    struct Done {
        size_t frame = 0;       // the caller's id of the frame
        double write_ms = 0.0;  // encoding and writing its files
        std::string error;      // empty when every file was written
    };

    // threads >= 1; max_pending_bytes: frames queued beyond this make submit wait (at least one
    // frame is always accepted).
    FrameWriter(unsigned threads, size_t max_pending_bytes);
    ~FrameWriter();  // finishes the queue
    FrameWriter(const FrameWriter&) = delete;
    FrameWriter& operator=(const FrameWriter&) = delete;

    // Queues a frame's images, waiting while the queue is full; returns the milliseconds waited.
    double submit(size_t frame, FrameImages images, const ImageWriteOptions& options = {});
    // Frames finished since the last call, in the order they finished.
    std::vector<Done> take_done();
    // Waits for every queued frame and stops the threads; returns what take_done has not.
    std::vector<Done> finish();

    // The default: one writer per two hardware threads (the device shares the cores).
    static unsigned default_threads();

  private:
    void run();

    struct Pending {
        size_t frame;
        FrameImages images;
        ImageWriteOptions options;
        size_t bytes;
    };
    size_t max_pending_bytes_;
    std::mutex mutex_;
    std::condition_variable work_ready_, space_free_;
    std::deque<Pending> queue_;
    size_t pending_bytes_ = 0;  // queued and being written
    std::vector<Done> done_;
    bool stopping_ = false;
    std::vector<std::thread> threads_;
};

}  // namespace clr
