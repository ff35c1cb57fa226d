// The PTU's pose as a simulated or virtual telephoto sees it (sim/sim_sources.h, camera/webcam.h):
// written by the ptu thread (from the simulated drive's model, ringing included), read by the
// tele-grab thread.
#pragma once

#include "common/mutex.h"
#include "sim/ptu_model.h"

namespace saccade::hal {

struct PoseSlot {
  mutable saccade::Mutex mutex;
  sim::PtuSample sample SACCADE_GUARDED_BY(mutex){0, 0, 0, 0, false, false};
  double heading_deg SACCADE_GUARDED_BY(mutex) = 0;
};

}  // namespace saccade::hal
