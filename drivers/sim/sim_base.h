// The simulated robot base: pantilt::RobotBase over the rotation model sim::RobotBase (a turn
// takes a configured time, then settles). Thread-bound.
#pragma once

#include "pantilt/clock.h"
#include "pantilt/robot_base.h"
#include "sim/robot_base.h"

namespace saccade::sim {

class SimulatedBase : public pantilt::RobotBase {
 public:
  SimulatedBase(pantilt::SimulatedBaseConfig config, const pantilt::Clock& clock);
  pantilt::PtuStatus rotateBy(double delta_deg) override;
  Result<bool, pantilt::PtuError> done() override;
  bool busy() const override { return model_.moving(clock_.now()); }
  double headingDeg() const override { return model_.headingAt(clock_.now()); }
  double arrivalTime() const { return model_.arrivalTime(); }

 private:
  const pantilt::Clock& clock_;
  sim::RobotBase model_;
};

}  // namespace saccade::sim
