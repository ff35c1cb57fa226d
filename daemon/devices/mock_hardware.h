// The simulated world as mock hardware behind the real drivers (issue 15, "the robot path in
// CI"; ros2_control's mock hardware is the model). With sim.mock_hardware:
// - drivers.camera: v4l2 runs saccaded's own V4L2 driver (V4L2Camera, StereoGrabber) over a
//   simulated kernel (drivers/camera/fake_kernel.h) with one capture device per configured camera
//   node; the wide sensors render the scene at the base's heading, the telephoto sensor at the
//   PTU's measured pose;
// - drivers.ptu: canopen runs the CiA 402 master (CanOpenPtu) over a socketpair CAN bus to two
//   simulated drives (drivers/pantilt/cia402_node_sim.h) with the configured node ids, counts per
//   degree and limits; the pose the master reads back from them moves the telephoto camera.
// What CI tests this way is the robot's code path down to the ioctls and the CAN frames.
#pragma once

#include <string>

#include "devices/devices.h"

namespace saccade::daemon {

struct MockHardware;

// Fills out.wide/out.tele (drivers.camera: v4l2) and out.ptu (drivers.ptu: canopen) with the real
// drivers over mock hardware that sees out.world; out.mock keeps the mock alive. "" or what failed.
std::string makeMockHardware(const Config& config, Devices& out);

}  // namespace saccade::daemon
