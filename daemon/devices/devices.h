// The engine's devices (issue 15): one interface per device, a real and a simulated
// implementation of each, fault injection as a wrapper around any of them, and the clock they
// share. The PTU and the robot base have their interfaces in drivers/pantilt (pantilt::Ptu,
// pantilt::RobotBase); the cameras have theirs here. The engine (engine.cpp) sees only these
// interfaces: whether the world behind them is simulated is decided once, in makeDevices().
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

#include "camera/frame_source.h"
#include "common/mutex.h"
#include "geometry/pan_tilt.h"
#include "pantilt/clock.h"
#include "pantilt/ptu.h"
#include "pantilt/robot_base.h"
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

// The devices' clock: real time for real devices; for the simulated world, real time times
// sim.time_scale (world seconds), so that tests run the world faster than real time. Every
// device, the stabiliser and the modelled times read it; frame stamps (steady-clock ns) are
// turned into it with fromSteadyNs(). Thread-safe (immutable).
//
// A virtual clock (virtualTime()) moves only when advance() is called: the engine's lockstep run
// (saccade-bench search) advances it by each device's modelled duration, so that the world's
// dynamics, and so every decision, do not depend on how fast the machine computes.
class WorldClock final : public pantilt::Clock {
 public:
  explicit WorldClock(double scale = 1.0);
  static std::unique_ptr<WorldClock> virtualTime();
  double now() const override;
  double fromSteadyNs(std::int64_t ns) const;  // virtual: now()
  // Real time for world seconds (for sleeps and real-time deadlines); zero for a virtual clock.
  std::chrono::steady_clock::duration real(double world_s) const;
  double scale() const { return scale_; }
  bool isVirtual() const { return virtual_; }
  void advance(double world_s);  // virtual only

 private:
  double scale_;
  std::int64_t t0_ns_;
  bool virtual_ = false;
  pantilt::ManualClock manual_;
};

std::int64_t steadyNowNs();

// The wide stereo pair. open() runs before the threads start; grab() is bound to the grab thread;
// counters() and requestStop() are thread-safe.
class WideSource {
 public:
  virtual ~WideSource() = default;
  virtual std::string open() = 0;  // "" or what failed
  virtual cv::Size size() const = 0;
  // True for a real stream, which must be read all the time (the driver's queue stays fresh and
  // its watchdog fed); false: frames are made on demand.
  virtual bool continuous() const = 0;
  // A pair into left and right (pooled BGR frames of size()); heading_deg is where the base is.
  // stamp_ns: the exposure, steady-clock ns; a repeated stamp is a repeated (frozen) frame.
  virtual camera::GrabResult grab(cv::Mat& left, cv::Mat& right, std::int64_t& stamp_ns, double heading_deg,
                                  Ms timeout) = 0;
  virtual void requestStop() = 0;
  virtual std::string lastError() const = 0;
  virtual nlohmann::json counters() const = 0;
};

// The telephoto camera. Same threading as WideSource, on the tele-grab thread.
class TeleSource {
 public:
  virtual ~TeleSource() = default;
  virtual std::string open() = 0;
  virtual bool continuous() const = 0;
  virtual camera::GrabResult grab(cv::Mat& out, std::int64_t& stamp_ns, Ms timeout) = 0;
  virtual void requestStop() = 0;
  virtual std::string lastError() const = 0;
  virtual nlohmann::json counters() const = 0;
};

// The PTU's pose as the simulated telephoto camera sees it: written by the ptu thread (from the
// simulated drive's model, ringing included), read by the tele-grab thread.
struct PoseSlot {
  mutable saccade::Mutex mutex;
  sim::PtuSample sample SACCADE_GUARDED_BY(mutex){0, 0, 0, 0, false, false};
  double heading_deg SACCADE_GUARDED_BY(mutex) = 0;
};

// Every device of one head. The simulated ones share the world, the clock and the pose slot.
struct Devices {
  std::shared_ptr<MockHardware> mock;  // sim.mock_hardware: outlives the drivers over it
  std::unique_ptr<WorldClock> clock;
  // Set: the cameras (and maybe the PTU and base) are simulated. The engine reads its ground
  // truth beside the devices, never through them.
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

// Fault injection (the faults: section) as wrappers around any device: fire(kind) is one
// opportunity of that kind (FaultInjector::fire, counted). heartbeat_loss_s: how long a silent
// drive stays silent before its heartbeat is missed (world seconds).
std::unique_ptr<WideSource> withFaults(std::unique_ptr<WideSource> inner, std::function<bool(FaultKind)> fire);
// reset_drive: how ptu_node_reset reboots the drive (Devices::reset_drive), or empty.
std::unique_ptr<pantilt::Ptu> withFaults(std::unique_ptr<pantilt::Ptu> inner, std::function<bool(FaultKind)> fire,
                                         const pantilt::Clock& clock, double heartbeat_loss_s,
                                         std::function<void()> reset_drive = {});

}  // namespace saccade::daemon
