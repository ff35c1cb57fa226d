// Named threads, scheduling and heartbeats.
#include "runtime/workers.h"

#include <cerrno>
#include <cstring>
#include <exception>
#include <string_view>

#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <spdlog/spdlog.h>

#include "runtime/threads.h"

namespace saccade::daemon {

void releaseFreeMemory() { ::malloc_trim(0); }

void Worker::beat() {
  const auto now = SteadyClock::now();
  if (now >= hang_at_) {
    hang_at_ = SteadyClock::time_point::max();  // once: after the stop it beats (and drains) as before
    spdlog::warn("debug.hang_thread: thread {} hangs now (heartbeat stops)", name_);
    while (!stopping()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    return;
  }
  last_.store(now.time_since_epoch().count(), std::memory_order_release);
}

ThreadGroup::ThreadGroup(Options options) : options_(std::move(options)) {}

ThreadGroup::~ThreadGroup() {
  requestStop();
  join();
}

namespace {

void applyScheduling(const Worker& w, const ThreadGroup::Options& o) {
  pthread_setname_np(pthread_self(), w.name().substr(0, 15).c_str());
  if (!o.cpus.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    for (int cpu : o.cpus) CPU_SET(cpu, &set);
    if (int rc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set); rc != 0)
      spdlog::warn("thread {}: CPU affinity denied ({}); running unpinned", w.name(), std::strerror(rc));
  }
  const std::string_view table_name = w.name().rfind("saliency-", 0) == 0 ? "saliency" : std::string_view(w.name());
  if (!o.realtime && o.compute_nice > 0 && threadSpec(table_name).compute) {
    // Raising one's own nice value needs no privilege; it is per thread on Linux, and the
    // threads OpenCV starts from this one inherit it.
    if (::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), o.compute_nice) != 0)
      spdlog::warn("thread {}: nice {} denied ({})", w.name(), o.compute_nice, std::strerror(errno));
  }
  if (o.realtime) {
    sched_param sp{};
    sp.sched_priority = w.priority();
    if (int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp); rc != 0)
      spdlog::warn("thread {}: SCHED_FIFO priority {} denied ({}); running SCHED_OTHER", w.name(), w.priority(),
                   std::strerror(rc));
  }
}

}  // namespace

Worker& ThreadGroup::start(const std::string& name, int priority, std::function<void(Worker& w)> fn) {
  auto w = std::make_unique<Worker>(name, priority);
  w->stop_ = &stop_;
  if (!options_.hang_thread.empty() && options_.hang_thread == name)
    w->hang_at_ = started_ + std::chrono::duration_cast<SteadyClock::duration>(
                                 std::chrono::duration<double>(options_.hang_after_s));
  const std::string_view table_name = name.rfind("saliency-", 0) == 0 ? "saliency" : std::string_view(name);
  w->max_silence_ = std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::duration<double>(threadSpec(table_name).max_silence_s));
  Worker* raw = w.get();
  auto done = std::make_shared<std::promise<void>>();
  raw->done_ = done->get_future().share();
  const Options& opts = options_;
  MutexLock lock(mutex_);
  // Listed before it runs: a thread that answers status (the control server) lists itself from
  // its first request on (its heartbeat is the constructor's until it beats). Under the lock, so
  // that joinOne() never sees the Worker before its thread_ is set.
  workers_.push_back(std::move(w));
  try {
    raw->thread_ = std::thread([raw, &opts, done, fn = std::move(fn)] {
      applyScheduling(*raw, opts);
      raw->beat();
      // No exception ends the process (issue 18): the thread ends, its heartbeat stops, and the
      // supervisor reports it stale and withholds WATCHDOG=1, so systemd restarts the daemon.
      try {
        fn(*raw);
      } catch (const std::exception& e) {
        spdlog::error("fault: thread {} ended by an exception: {}; its heartbeat stops", raw->name(), e.what());
      } catch (...) {
        spdlog::error("fault: thread {} ended by an exception of unknown type; its heartbeat stops", raw->name());
      }
      done->set_value();
    });
  } catch (...) {
    workers_.pop_back();
    throw;
  }
  return *raw;
}

void ThreadGroup::joinOne(Worker& w) {
  std::thread t;
  {
    MutexLock lock(mutex_);
    t = std::move(w.thread_);
  }
  // Whoever took the thread joins it; the other caller (finish() beside join()) waits for fn to
  // have returned, so that neither goes on while the thread still runs its task.
  if (t.joinable()) {
    t.join();
  } else if (w.done_.valid()) {
    w.done_.wait();
  }
}

void ThreadGroup::finish(Worker& w) {
  joinOne(w);
  MutexLock lock(mutex_);
  for (auto it = workers_.begin(); it != workers_.end(); ++it) {
    if (it->get() == &w) {
      if (joining_) finished_.push_back(std::move(*it));
      workers_.erase(it);  // frees w when no join() holds it
      return;
    }
  }
}

void ThreadGroup::join() {
  // Joined without the lock: a thread being joined may still be in ages() (a last status).
  std::vector<Worker*> started;
  {
    MutexLock lock(mutex_);
    joining_ = true;
    for (const auto& w : workers_) started.push_back(w.get());
  }
  for (auto it = started.rbegin(); it != started.rend(); ++it) joinOne(**it);
}

std::vector<std::string> ThreadGroup::stale(std::chrono::nanoseconds timeout) const {
  std::vector<std::string> out;
  const auto now = SteadyClock::now();
  MutexLock lock(mutex_);
  for (const auto& w : workers_) {
    if (w->age(now) > timeout + w->max_silence_) out.push_back(w->name());
  }
  return out;
}

std::vector<std::pair<std::string, double>> ThreadGroup::ages() const {
  std::vector<std::pair<std::string, double>> out;
  const auto now = SteadyClock::now();
  MutexLock lock(mutex_);
  for (const auto& w : workers_)
    out.emplace_back(w->name(), std::chrono::duration<double, std::milli>(w->age(now)).count());
  return out;
}

std::vector<std::string> ThreadGroup::names() const {
  std::vector<std::string> out;
  MutexLock lock(mutex_);
  for (const auto& w : workers_) out.push_back(w->name());
  return out;
}

}  // namespace saccade::daemon
