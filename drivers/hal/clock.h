// The devices' clock (issue 28): pantilt::Clock is the seam every driver reads; WorldClock is the
// one the devices of one head share.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>

#include "pantilt/clock.h"

namespace saccade::hal {

using Clock = pantilt::Clock;

// Real time for real devices; for the simulated world, real time times sim.time_scale (world
// seconds), so that tests run the world faster than real time. Every device, the stabiliser and
// the modelled times read it; frame stamps (steady-clock ns) are turned into it with
// fromSteadyNs(). Thread-safe (immutable).
//
// A virtual clock (virtualTime()) moves only when advance() is called: the engine's lockstep run
// (saccade-bench search) advances it by each device's modelled duration, so that the world's
// dynamics, and so every decision, do not depend on how fast the machine computes.
class WorldClock final : public pantilt::Clock {
 public:
  explicit WorldClock(double scale = 1.0);
  static std::unique_ptr<WorldClock> virtualTime();
  double now() const override;
  double fromSteadyNs(std::int64_t ns) const;  // virtual: now()
  // Real time for world seconds (for sleeps and real-time deadlines); zero for a virtual clock.
  std::chrono::steady_clock::duration real(double world_s) const;
  double scale() const { return scale_; }
  bool isVirtual() const { return virtual_; }
  void advance(double world_s);  // virtual only

 private:
  double scale_;
  std::int64_t t0_ns_;
  bool virtual_ = false;
  pantilt::ManualClock manual_;
};

std::int64_t steadyNowNs();

}  // namespace saccade::hal
