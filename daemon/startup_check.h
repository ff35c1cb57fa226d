// saccaded --check-config beyond the configuration's own parse: what start-up would refuse before
// it opens a device. With every driver simulated the engine is built and dropped
// (checkEngine()); where the cameras are simulated next to real drivers, or sim.mock_hardware
// puts the real drivers over the simulated world, the scene is loaded as start-up loads it, so a
// missing or unreadable scene image is named here and not only by start-up's exit 69.
#pragma once

#include <string>

#include "common/error.h"
#include "config/config.h"

namespace saccade::daemon {

// Ok, or the error start-up would report.
Status checkStartup(const Config& config);

}  // namespace saccade::daemon
