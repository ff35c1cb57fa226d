#include "sim/sim_base.h"

#include <cmath>

#include "common/angles.h"

namespace saccade::sim {

SimulatedBase::SimulatedBase(pantilt::SimulatedBaseConfig config, const pantilt::Clock& clock)
    : clock_(clock),
      model_(90.0 / (config.seconds_per_90_deg > 0 ? config.seconds_per_90_deg : 1e-9), config.settle_s,
             wrap360(config.start_heading_deg)) {}

pantilt::PtuStatus SimulatedBase::rotateBy(double delta_deg) {
  const double now = clock_.now();
  if (model_.moving(now)) {
    return pantilt::PtuStatus::failure({pantilt::PtuErrorCode::WrongState, "robot base: still rotating", 0});
  }
  if (!std::isfinite(delta_deg)) {
    return pantilt::PtuStatus::failure({pantilt::PtuErrorCode::OutOfLimits, "robot base: rotation is not finite", 0});
  }
  // rotateTo() takes the short way round; positive turns of 180 degrees or more go positive.
  const double target = wrap360(model_.headingAt(now) + delta_deg);
  model_.rotateTo(target, now, delta_deg < 0 ? false : std::fabs(delta_deg) >= 180.0);
  return pantilt::Done{};
}

Result<bool, pantilt::PtuError> SimulatedBase::done() { return !model_.moving(clock_.now()); }

}  // namespace saccade::sim
