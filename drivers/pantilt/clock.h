// A monotonic clock seam (seconds as double) so PTU drivers, the stabiliser and the robot base run
// on real time in the daemon and on virtual time in tests. SteadyClock and ManualClock are
// thread-safe.
#pragma once

#include <atomic>
#include <chrono>

namespace saccade::pantilt {

class Clock {
 public:
  virtual ~Clock() = default;
  virtual double now() const = 0;  // seconds, monotonic, arbitrary epoch
};

class SteadyClock : public Clock {
 public:
  double now() const override {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  }
};

// Virtual time: only advance() moves it.
class ManualClock : public Clock {
 public:
  explicit ManualClock(double start_s = 0.0) : now_(start_s) {}
  double now() const override { return now_.load(); }
  void advance(double dt_s) {
    double t = now_.load();
    while (!now_.compare_exchange_weak(t, t + dt_s)) {
    }
  }
  void set(double t_s) { now_.store(t_s); }

 private:
  std::atomic<double> now_;
};

}  // namespace saccade::pantilt
