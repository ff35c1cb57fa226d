// Named threads with heartbeats: ThreadGroup starts each thread of threads.h, applies the optional
// SCHED_FIFO priority and CPU affinity (warning where denied) and lets the supervisor ask which
// heartbeats are stale. ThreadGroup is started and joined from the main thread; stale(), names()
// and ages() are thread-safe (the controller's status calls ages() while the main thread may still
// be starting threads). Worker is thread-bound to its thread except age reads (atomics).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "common/mutex.h"

namespace saccade::daemon {

using SteadyClock = std::chrono::steady_clock;

// Hands the heap's free pages back to the kernel (glibc malloc_trim). SIFT on a wide image or a
// closer look at a telephoto frame allocates tens of MB of scratch for a moment; each worker's
// malloc arena would otherwise keep its high-water mark for the life of the daemon. Called after
// such a job, at most a few times a second. Thread-safe.
void releaseFreeMemory();

class Worker {
 public:
  Worker(std::string name, int priority) : name_(std::move(name)), priority_(priority) { beat(); }
  // A worker outside any ThreadGroup (the engine's lockstep run on its caller's thread), stopped
  // by stop.
  Worker(std::string name, const std::atomic<bool>& stop) : Worker(std::move(name), 0) { stop_ = &stop; }

  // Records that the thread is alive. When the debug knob names this thread and its time has come,
  // the thread hangs here (still honouring stop, so shutdown stays prompt).
  void beat();
  bool stopping() const { return stop_->load(std::memory_order_acquire); }
  const std::string& name() const { return name_; }
  int priority() const { return priority_; }
  std::chrono::nanoseconds age(SteadyClock::time_point now) const {
    return now - SteadyClock::time_point(SteadyClock::duration(last_.load(std::memory_order_acquire)));
  }

 private:
  friend class ThreadGroup;
  std::string name_;
  int priority_;
  std::atomic<SteadyClock::rep> last_{0};
  const std::atomic<bool>* stop_ = nullptr;
  SteadyClock::time_point hang_at_ = SteadyClock::time_point::max();
  std::chrono::nanoseconds max_silence_{0};  // threads.h max_silence_s
  std::thread thread_;                       // taken (under the group's lock) by whoever joins
  std::shared_future<void> done_;            // ready when fn has returned
};

class ThreadGroup {
 public:
  struct Options {
    bool realtime = false;
    std::vector<int> cpus;
    std::string hang_thread;  // debug fault knob
    double hang_after_s = 0;
    // Without realtime: the nice value of the CPU-bound threads (threads.h `compute`), so that
    // the controller, PTU, grab and control threads run as soon as they wake (0: all alike).
    int compute_nice = 0;
  };
  explicit ThreadGroup(Options options);
  ~ThreadGroup();  // stops and joins
  ThreadGroup(const ThreadGroup&) = delete;
  ThreadGroup& operator=(const ThreadGroup&) = delete;

  // Starts fn on a new thread named name (a name of threads.h, or saliency-N). fn must call
  // w.beat() at least every heartbeat timeout (plus the table's max_silence_s) and return soon
  // after w.stopping() turns true. Throws std::system_error when no thread can be had (TasksMax).
  // The Worker stays valid until finish() (or the end of the group).
  Worker& start(const std::string& name, int priority, std::function<void(Worker& w)> fn);
  // A thread started for one task (threads.h: recorder, pictures, sample-prep): waits until fn
  // has returned, joins it and drops it from the list (stale(), names(), ages()). fn must be
  // about to return (its task told to end); safe beside join() on another thread.
  void finish(Worker& w);
  void requestStop() { stop_.store(true, std::memory_order_release); }
  // Joins in reverse start order.
  void join();

  // Names of threads whose last heartbeat is older than timeout.
  std::vector<std::string> stale(std::chrono::nanoseconds timeout) const;
  std::vector<std::string> names() const;
  // (name, heartbeat age in ms) for every thread, in start order.
  std::vector<std::pair<std::string, double>> ages() const;

 private:
  Options options_;
  std::atomic<bool> stop_{false};
  // Guards the vector, not the Workers (which never move: unique_ptr). start() appends while the
  // first threads already run and may call ages() (TSan found the unguarded push_back).
  mutable saccade::Mutex mutex_;
  std::vector<std::unique_ptr<Worker>> workers_ SACCADE_GUARDED_BY(mutex_);
  // Finished workers are freed at once, except once join() has begun (it holds pointers to them):
  // then they are kept here until the group goes, so that a daemon running for years holds none.
  std::vector<std::unique_ptr<Worker>> finished_ SACCADE_GUARDED_BY(mutex_);
  bool joining_ SACCADE_GUARDED_BY(mutex_) = false;
  SteadyClock::time_point started_ = SteadyClock::now();
  // Waits for w's fn to return and joins its thread if this caller took it.
  void joinOne(Worker& w);
};

}  // namespace saccade::daemon
