// The PTU (issue 28): the contract is pantilt::Ptu (pantilt/ptu.h: lifecycle, limits, faults),
// named here so that every device interface has its header in hal/. Adapters: CanOpenPtu and
// ModbusPtu (pantilt/), SimPtu (sim/sim_ptu.h), the replayed PTU (daemon/recording/replay.h);
// fault injection: hal/faults.h.
#pragma once

#include "pantilt/ptu.h"

namespace saccade::hal {

using Ptu = pantilt::Ptu;
using PtuLimits = pantilt::PtuLimits;
using PtuError = pantilt::PtuError;

}  // namespace saccade::hal
