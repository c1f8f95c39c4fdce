// frame_writer.h: image output off the render path. Writer threads encode and write frames
// (write_frame_images) while the caller renders the next ones; the frames waiting for a writer
// are bounded in bytes, so a job whose encoding is slower than its rendering waits instead of
// growing without limit. Results come back on the caller's thread (take_done, finish), so
// progress and reports need no locking. Written frames' 8-bit colour buffers go back to a pool
// the caller reads the next frames into (take_rgba8_buffer), so a job does not fault in a fresh
// frame of pages each frame; the pool holds at most the queue's bound in bytes.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <cstdint>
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
    // frame is always accepted). reuse_buffers false: no pool, every buffer freed once written.
    FrameWriter(unsigned threads, size_t max_pending_bytes, bool reuse_buffers = true);
    ~FrameWriter();  // finishes the queue
    FrameWriter(const FrameWriter&) = delete;
    FrameWriter& operator=(const FrameWriter&) = delete;

    // Queues a frame's images, waiting while the queue is full; returns the milliseconds waited.
    double submit(size_t frame, FrameImages images, const ImageWriteOptions& options = {});
    // Frames finished since the last call, in the order they finished.
    std::vector<Done> take_done();
    // Waits for every queued frame and stops the threads; returns what take_done has not.
    std::vector<Done> finish();

    // A buffer of `bytes` bytes for a frame's 8-bit colour: a written frame's of that size when
    // the pool has one (holding that frame's pixels), else a new one.
    std::vector<uint8_t> take_rgba8_buffer(size_t bytes);
    // The pool's contents now: bytes held and buffers allocated by take_rgba8_buffer so far.
    size_t pooled_bytes();
    size_t rgba8_buffers_allocated();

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
    // Written frames' rgba8 buffers, kept while pooled_bytes_ stays within max_pending_bytes_.
    bool reuse_buffers_;
    std::vector<std::vector<uint8_t>> pool_;
    size_t pooled_bytes_ = 0;
    size_t rgba8_buffers_allocated_ = 0;
    std::vector<Done> done_;
    bool stopping_ = false;
    std::vector<std::thread> threads_;
};

}  // namespace clr
