// The queue types of saccaded's edges. SpscQueue (moodycamel) for a single producer and consumer;
// MpscInbox (atomic_queue + a semaphore to sleep on) where several threads feed one consumer, or
// several workers take from one queue. Both are bounded and lock-free on the data path; every
// method is thread-safe within the stated producer/consumer roles.
#pragma once

#include <chrono>
#include <cstddef>
#include <semaphore>

#include <atomic_queue/atomic_queue.h>
#include <readerwriterqueue/readerwritercircularbuffer.h>

namespace saccade::daemon {

template <typename T>
using SpscQueue = moodycamel::BlockingReaderWriterCircularBuffer<T>;

// Many producers, one or many consumers, bounded; push never blocks (returns false when full, the
// caller counts the drop). T must be default-constructible and movable.
template <typename T>
class MpscInbox {
 public:
  explicit MpscInbox(unsigned capacity) : queue_(capacity), capacity_(capacity) {}

  bool push(T&& item) {
    // atomic_queue rounds capacity up; keep the configured bound exact.
    if (queue_.was_size() >= capacity_) return false;
    if (!queue_.try_push(std::move(item))) return false;
    ready_.release();
    return true;
  }

  // Waits up to timeout for an item.
  template <typename Rep, typename Period>
  bool pop(T& out, std::chrono::duration<Rep, Period> timeout) {
    if (!ready_.try_acquire_for(timeout)) return false;
    // A release always follows a successful push, so the element is there or about to be.
    while (!queue_.try_pop(out)) {
    }
    return true;
  }

  unsigned sizeApprox() const { return queue_.was_size(); }
  unsigned capacity() const { return capacity_; }

 private:
  atomic_queue::AtomicQueueB2<T> queue_;
  unsigned capacity_;
  std::counting_semaphore<> ready_{0};
};

}  // namespace saccade::daemon
