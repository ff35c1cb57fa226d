// The search engine over the real drivers: core/search's SearchMachine on the controller thread,
// as in the simulated engine, over V4L2 cameras (camera::V4L2Camera, camera::StereoGrabber) or the
// simulated world's cameras (drivers.camera: sim), a pantilt::Ptu (CANopen, Modbus or simulated)
// with the Stabiliser, and a robot base (simulated, external with confirmation, or none). Threads
// of threads.h: grab, saliency-N, tele-grab, ptu, verifier. Public methods are
// controller-thread-bound (SearchEngine), baseConfirm() included.
#pragma once

#include <memory>
#include <string>

#include "config.h"
#include "counters.h"
#include "search_engine.h"

namespace saccade::daemon {

// Opens the cameras, then configures and powers the PTU (so READY=1 means the devices answer);
// nullptr and an error naming the device and the step when one of them fails.
std::unique_ptr<SearchEngine> makeHwEngine(const Config& config, Counters& counters, std::string& error);

}  // namespace saccade::daemon
