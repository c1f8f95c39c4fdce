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

FrameWriter::FrameWriter(unsigned threads, size_t max_pending_bytes) : max_pending_bytes_(max_pending_bytes) {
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
        job.images = FrameImages{};  // free the pixels before making room
        {
            std::lock_guard<std::mutex> lock(mutex_);
            pending_bytes_ -= job.bytes;
            done_.push_back(std::move(done));
        }
        space_free_.notify_all();
    }
}

}  // namespace clr
