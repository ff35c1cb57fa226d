// The robot base (issue 28): the contract is pantilt::RobotBase (pantilt/robot_base.h), named here
// so that every device interface has its header in hal/. Adapters: ExternalBase (pantilt/),
// SimulatedBase (sim/sim_base.h), the replayed base (daemon/recording/replay.h).
#pragma once

#include "pantilt/robot_base.h"

namespace saccade::hal {

using RobotBase = pantilt::RobotBase;
using ExternalBase = pantilt::ExternalBase;
using RotateRequest = pantilt::RotateRequest;

}  // namespace saccade::hal
