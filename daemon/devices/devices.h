// The engine's devices (issues 15, 28): one interface per device in drivers/hal (hal::WideSource,
// hal::TeleSource, hal::Ptu, hal::RobotBase, hal::Clock), a real and a simulated implementation of
// each, fault injection as a wrapper around any of them, and the clock they share. The engine
// (engine.cpp) sees only these interfaces: whether the world behind them is simulated is decided
// once, in makeDevices().
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include <nlohmann/json_fwd.hpp>
#include <opencv2/core.hpp>

#include "geometry/pan_tilt.h"
#include "hal/clock.h"
#include "hal/head_model.h"
#include "hal/pose_slot.h"
#include "hal/ptu.h"
#include "hal/robot_base.h"
#include "hal/tele_source.h"
#include "hal/wide_source.h"
#include "sim/ptu_model.h"

namespace saccade::sim {
class World;
}
namespace saccade::camera {
class Syscalls;
}

namespace saccade::daemon {

struct Config;
struct HeadConfig;
struct MockHardware;
class Replay;
enum class FaultKind;
using Ms = std::chrono::milliseconds;

// The device interfaces are drivers/hal's (issue 28); the daemon names them here.
using hal::PoseSlot;
using hal::steadyNowNs;
using hal::TeleSource;
using hal::WideSource;
using hal::WorldClock;

// Every device of one head. The simulated ones share the world, the clock and the pose slot.
struct Devices {
  std::shared_ptr<MockHardware> mock;  // sim.mock_hardware: outlives the drivers over it
  std::unique_ptr<WorldClock> clock;
  // Set: the cameras (and maybe the PTU and base) are simulated. The engine reads its ground
  // truth through head->truth(), never through the devices.
  std::unique_ptr<sim::World> world;
  std::unique_ptr<PoseSlot> pose;  // the simulated PTU pose the telephoto renders
  // drivers.camera: replay: the recording behind every device (replay.h); its request, sample,
  // views and geometry stand in for a scene's.
  std::shared_ptr<Replay> replay;
  std::unique_ptr<WideSource> wide;
  std::unique_ptr<TeleSource> tele;
  std::unique_ptr<pantilt::Ptu> ptu;
  std::unique_ptr<pantilt::RobotBase> base;   // null: drivers.base: none
  pantilt::ExternalBase* external = nullptr;  // base, when drivers.base: external
  // What the engine aims with and scores against (hal/head_model.h): the rig, the PTU chain, the
  // task and the ground truth of whatever is behind the devices.
  std::unique_ptr<hal::HeadModel> head;
  std::string camera_name, ptu_name;  // for messages: "sim (mock hardware)", "ptu (canopen on can0)"
  // The simulated drive's model sample now (ringing included), when the PTU is simulated; the
  // ptu thread calls it.
  std::function<sim::PtuSample()> sim_pose;
  // Reboots the PTU's (pan) drive, as a CANopen node reset does; set by the mock CAN drives.
  std::function<void()> reset_drive;
};

// The PTU chain the head: section describes (docs/model.md, "PTU kinematics"), for a telephoto of
// width x height pixels; the limits are left at their defaults (the PTU's own apply).
geometry::PanTiltKinematics configuredKinematics(const HeadConfig& head, int width, int height);

// Builds the configured devices (not yet opened): the simulated world's when drivers.camera is
// sim (the scene's head gives the simulated PTU and base their dynamics when every driver is sim,
// and sim.time_scale applies only then), the V4L2 cameras, CANopen or Modbus PTU and external base
// otherwise. rotate: where an external base asks for a turn. "" or what failed.
// virtual_time: the devices run on a virtual clock (WorldClock::virtualTime(); drivers all sim).
std::string makeDevices(const Config& config, Devices& out, std::function<void(const pantilt::RotateRequest&)> rotate,
                        bool virtual_time = false);

// The V4L2 cameras of the camera: section over a kernel (the real one: camera::linuxSyscalls();
// a simulated one: mock_hardware.h). usb_reset: a frozen camera may be reset through libusb.
std::unique_ptr<WideSource> makeV4L2Wide(const Config& config, camera::Syscalls& sys, bool usb_reset);
std::unique_ptr<TeleSource> makeV4L2Tele(const Config& config, camera::Syscalls& sys, bool usb_reset);
// drivers.camera: webcam (webcam.h): out.wide from camera.left over sys, out.tele the virtual
// telephoto at the pose in out.pose (made when missing). "" or what failed.
std::string makeWebcam(const Config& config, camera::Syscalls& sys, bool usb_reset, Devices& out);

// Fault injection (the faults: section) as the decorators of hal/faults.h around any device:
// fire(kind) is one opportunity of that kind (FaultInjector::fire, counted). heartbeat_loss_s: how long a silent
// drive stays silent before its heartbeat is missed (world seconds).
std::unique_ptr<WideSource> withFaults(std::unique_ptr<WideSource> inner, std::function<bool(FaultKind)> fire);
// reset_drive: how ptu_node_reset reboots the drive (Devices::reset_drive), or empty.
std::unique_ptr<pantilt::Ptu> withFaults(std::unique_ptr<pantilt::Ptu> inner, std::function<bool(FaultKind)> fire,
                                         const pantilt::Clock& clock, double heartbeat_loss_s,
                                         std::function<void()> reset_drive = {});

}  // namespace saccade::daemon
