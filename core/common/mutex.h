// A mutex the compiler checks (issue 28): saccade::Mutex is std::mutex with clang's thread-safety
// attributes, so that a member marked SACCADE_GUARDED_BY(mutex_) touched without the lock, or a
// function marked SACCADE_REQUIRES(mutex_) called without it, is a compile error under
// `clang++ -Wthread-safety` (tools/check-thread-safety; ctest thread_safety_analysis). GCC ignores
// the attributes. MutexLock is the one way to hold it: a scoped lock that a condition variable
// can wait on (cv.wait(lock.native(), ...)). Thread-safe, as std::mutex is.
#pragma once

#include <mutex>

#if defined(__clang__)
#define SACCADE_THREAD_ATTRIBUTE(x) __attribute__((x))
#else
#define SACCADE_THREAD_ATTRIBUTE(x)
#endif

#define SACCADE_CAPABILITY(x) SACCADE_THREAD_ATTRIBUTE(capability(x))
#define SACCADE_SCOPED_CAPABILITY SACCADE_THREAD_ATTRIBUTE(scoped_lockable)
#define SACCADE_GUARDED_BY(x) SACCADE_THREAD_ATTRIBUTE(guarded_by(x))
#define SACCADE_PT_GUARDED_BY(x) SACCADE_THREAD_ATTRIBUTE(pt_guarded_by(x))
#define SACCADE_REQUIRES(...) SACCADE_THREAD_ATTRIBUTE(requires_capability(__VA_ARGS__))
#define SACCADE_ACQUIRE(...) SACCADE_THREAD_ATTRIBUTE(acquire_capability(__VA_ARGS__))
#define SACCADE_RELEASE(...) SACCADE_THREAD_ATTRIBUTE(release_capability(__VA_ARGS__))
#define SACCADE_TRY_ACQUIRE(...) SACCADE_THREAD_ATTRIBUTE(try_acquire_capability(__VA_ARGS__))
#define SACCADE_EXCLUDES(...) SACCADE_THREAD_ATTRIBUTE(locks_excluded(__VA_ARGS__))
#define SACCADE_NO_THREAD_SAFETY_ANALYSIS SACCADE_THREAD_ATTRIBUTE(no_thread_safety_analysis)

namespace saccade {

class SACCADE_CAPABILITY("mutex") Mutex {
 public:
  Mutex() = default;
  Mutex(const Mutex&) = delete;
  Mutex& operator=(const Mutex&) = delete;

  void lock() SACCADE_ACQUIRE() { m_.lock(); }
  void unlock() SACCADE_RELEASE() { m_.unlock(); }
  bool try_lock() SACCADE_TRY_ACQUIRE(true) { return m_.try_lock(); }

 private:
  friend class MutexLock;
  std::mutex m_;
};

// Holds a Mutex for its scope. native() is the std::unique_lock a std::condition_variable waits
// on: the wait releases and retakes the same mutex, so the analysis's view (held throughout the
// scope) stays true at every line the caller runs.
class SACCADE_SCOPED_CAPABILITY MutexLock {
 public:
  explicit MutexLock(Mutex& m) SACCADE_ACQUIRE(m) : lock_(m.m_) {}
  ~MutexLock() SACCADE_RELEASE() = default;
  MutexLock(const MutexLock&) = delete;
  MutexLock& operator=(const MutexLock&) = delete;

  std::unique_lock<std::mutex>& native() { return lock_; }

 private:
  std::unique_lock<std::mutex> lock_;
};

}  // namespace saccade
