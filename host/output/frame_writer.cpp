// frame_writer.cpp: a bounded queue in front of writer threads.
#include "output/frame_writer.h"

#include <algorithm>
#include <chrono>

namespace clr {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace

unsigned FrameWriter::default_threads() {
    return std::max(1u, std::thread::hardware_concurrency() / 2);
}

FrameWriter::FrameWriter(unsigned threads, size_t max_pending_bytes, bool reuse_buffers)
    : max_pending_bytes_(max_pending_bytes), reuse_buffers_(reuse_buffers) {
    for (unsigned t = 0; t < std::max(threads, 1u); ++t) threads_.emplace_back([this] { run(); });
}

FrameWriter::~FrameWriter() {
    finish();
}

double FrameWriter::submit(size_t frame, FrameImages images, const ImageWriteOptions& options) {
    const size_t bytes = images.bytes();
    const auto start = Clock::now();
    std::unique_lock<std::mutex> lock(mutex_);
    space_free_.wait(lock,
                     [&] { return pending_bytes_ == 0 || pending_bytes_ + bytes <= max_pending_bytes_; });
    const double waited = ms_since(start);
    pending_bytes_ += bytes;
    queue_.push_back({frame, std::move(images), options, bytes});
    work_ready_.notify_one();
    return waited;
}

std::vector<FrameWriter::Done> FrameWriter::take_done() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<Done> out;
    out.swap(done_);
    return out;
}

std::vector<FrameWriter::Done> FrameWriter::finish() {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        stopping_ = true;
    }
    work_ready_.notify_all();
    for (std::thread& t : threads_)
        if (t.joinable()) t.join();
    threads_.clear();
    return take_done();
}

std::vector<uint8_t> FrameWriter::take_rgba8_buffer(size_t bytes) {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        auto same = std::find_if(pool_.begin(), pool_.end(),
                                 [&](const std::vector<uint8_t>& b) { return b.size() == bytes; });
        if (same != pool_.end()) {
            std::vector<uint8_t> buffer = std::move(*same);
            pool_.erase(same);
            pooled_bytes_ -= bytes;
            return buffer;
        }
        // Buffers of another frame size (an earlier render's) are not kept for it.
        pool_.clear();
        pooled_bytes_ = 0;
        ++rgba8_buffers_allocated_;
    }
    return std::vector<uint8_t>(bytes);
}

size_t FrameWriter::pooled_bytes() {
    std::lock_guard<std::mutex> lock(mutex_);
    return pooled_bytes_;
}

size_t FrameWriter::rgba8_buffers_allocated() {
    std::lock_guard<std::mutex> lock(mutex_);
    return rgba8_buffers_allocated_;
}

void FrameWriter::run() {
    for (;;) {
        Pending job;
        {
            std::unique_lock<std::mutex> lock(mutex_);
            work_ready_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
            if (queue_.empty()) return;  // stopping, and nothing left to write
            job = std::move(queue_.front());
            queue_.pop_front();
        }
        Done done;
        done.frame = job.frame;
        const auto start = Clock::now();
        try {
            write_frame_images(job.images, job.options);
        } catch (const std::exception& e) {
            done.error = e.what();
        }
        done.write_ms = ms_since(start);
        std::vector<uint8_t> rgba8 = std::move(job.images.rgba8);
        job.images = FrameImages{};  // free the other pixels before making room
        {
            std::lock_guard<std::mutex> lock(mutex_);
            pending_bytes_ -= job.bytes;
            // The pool within the queue's bound. Buffers reach it only from the queue, and a new
            // one is made only when it is empty, so the queue, the pool and the caller's frames
            // together never hold more than the queue and the caller's frames could without it.
            if (reuse_buffers_ && !rgba8.empty() && pooled_bytes_ + rgba8.size() <= max_pending_bytes_) {
                pooled_bytes_ += rgba8.size();
                pool_.push_back(std::move(rgba8));
            }
            done_.push_back(std::move(done));
        }
        space_free_.notify_all();
    }
}

}  // namespace clr
