#include "hal/clock.h"

namespace saccade::hal {

using SteadyClk = std::chrono::steady_clock;

std::int64_t steadyNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(SteadyClk::now().time_since_epoch()).count();
}

WorldClock::WorldClock(double scale) : scale_(scale > 0 ? scale : 1.0), t0_ns_(steadyNowNs()) {}

std::unique_ptr<WorldClock> WorldClock::virtualTime() {
  auto c = std::make_unique<WorldClock>(1.0);
  c->virtual_ = true;
  return c;
}

double WorldClock::now() const { return virtual_ ? manual_.now() : fromSteadyNs(steadyNowNs()); }

double WorldClock::fromSteadyNs(std::int64_t ns) const {
  if (virtual_) return manual_.now();
  return scale_ * static_cast<double>(ns - t0_ns_) * 1e-9;
}

SteadyClk::duration WorldClock::real(double world_s) const {
  if (virtual_) return SteadyClk::duration::zero();
  return std::chrono::duration_cast<SteadyClk::duration>(std::chrono::duration<double>(world_s / scale_));
}

void WorldClock::advance(double world_s) {
  if (virtual_ && world_s > 0) manual_.advance(world_s);
}

}  // namespace saccade::hal
