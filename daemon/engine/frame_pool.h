// A preallocated pool of image frames: queues carry FrameHandle (an index), never pixels, so the
// steady state allocates nothing. acquire/release are thread-safe (a lock-free free list); a frame
// belongs to whoever holds its handle and is released exactly once by its last user.
#pragma once

#include <atomic>
#include <cstdint>
#include <vector>

#include <atomic_queue/atomic_queue.h>
#include <opencv2/core/mat.hpp>

namespace saccade::daemon {

struct FrameHandle {
  static constexpr std::uint32_t kNone = 0xffffffffu;
  std::uint32_t index = kNone;
  std::uint64_t sequence = 0;  // grab sequence number
  std::int64_t stamp_ns = 0;   // capture time, steady clock
  bool valid() const { return index != kNone; }
};

class FramePool {
 public:
  FramePool(int count, int width, int height, int type) : free_(static_cast<unsigned>(count)) {
    frames_.reserve(static_cast<std::size_t>(count));
    for (int i = 0; i < count; ++i) {
      frames_.emplace_back(height, width, type, cv::Scalar::all(0));
      free_.try_push(static_cast<std::uint32_t>(i));
    }
  }

  // A free frame, or an invalid handle when all are in flight (the caller counts a drop).
  FrameHandle acquire() {
    FrameHandle h;
    std::uint32_t i = 0;
    if (free_.try_pop(i)) {
      h.index = i;
      inUse_.fetch_add(1, std::memory_order_relaxed);
    }
    return h;
  }
  void release(FrameHandle h) {
    if (!h.valid()) return;
    inUse_.fetch_sub(1, std::memory_order_relaxed);
    free_.try_push(h.index);
  }
  cv::Mat& at(FrameHandle h) { return frames_[h.index]; }
  int size() const { return static_cast<int>(frames_.size()); }
  int inUse() const { return inUse_.load(std::memory_order_relaxed); }

 private:
  std::vector<cv::Mat> frames_;
  atomic_queue::AtomicQueueB<std::uint32_t, std::allocator<std::uint32_t>, 0xfffffffeu> free_;
  std::atomic<int> inUse_{0};
};

}  // namespace saccade::daemon
