// The engine's devices: V4L2 and simulated cameras, the PTU and base drivers, fault wrappers.
#include "devices/devices.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <optional>
#include <thread>

#include <nlohmann/json.hpp>

#include "camera/stereo_grabber.h"
#include "camera/syscalls.h"
#include "camera/v4l2_camera.h"
#include "config/config.h"
#include "devices/mock_hardware.h"
#include "devices/webcam.h"
#include "engine/faults.h"
#include "pantilt/ptu_config.h"
#include "recording/replay.h"
#include "sim/sim_base.h"
#include "sim/sim_ptu.h"
#include "sim/world.h"
#include "usb/usb_reset.h"

namespace saccade::daemon {

using nlohmann::json;
using SteadyClk = std::chrono::steady_clock;

namespace {

json cameraCounters(const camera::CameraCounters& c) {
  return {{"frames", c.frames},
          {"dropped", c.dropped},
          {"error_buffers", c.error_buffers},
          {"decode_errors", c.decode_errors},
          {"timestamp_fallbacks", c.timestamp_fallbacks},
          {"disconnects", c.disconnects},
          {"frozen", c.frozen},
          {"reopens", c.reopens},
          {"failed_reopens", c.failed_reopens},
          {"usb_resets", c.usb_resets}};
}

// ---------------------------------------------------------------- V4L2

class V4L2Wide final : public WideSource {
 public:
  V4L2Wide(const camera::CameraRigConfig& rig, camera::Syscalls& sys, bool usb_reset)
      : rig_(rig), sys_(sys), usb_reset_(usb_reset) {}

  std::string open() override {
    left_ = std::make_unique<camera::V4L2Camera>(rig_.left, sys_, usb_reset_ ? &usb_left_ : nullptr);
    if (auto e = openOne(*left_); !e.empty()) return e;
    const auto& nl = left_->negotiated();
    if (rig_.side_by_side) {
      if (nl.width % 2) return "camera left: the side-by-side device gives an odd width " + std::to_string(nl.width);
      size_ = {static_cast<int>(nl.width / 2), static_cast<int>(nl.height)};
      grabber_ = std::make_unique<camera::StereoGrabber>(*left_);
      return "";
    }
    right_ = std::make_unique<camera::V4L2Camera>(*rig_.right, sys_, usb_reset_ ? &usb_right_ : nullptr);
    if (auto e = openOne(*right_); !e.empty()) return e;
    const auto& nr = right_->negotiated();
    if (nl.width != nr.width || nl.height != nr.height)
      return "cameras left and right deliver different sizes (" + std::to_string(nl.width) + "x" +
             std::to_string(nl.height) + " and " + std::to_string(nr.width) + "x" + std::to_string(nr.height) +
             "): the stereo pair must match";
    size_ = {static_cast<int>(nl.width), static_cast<int>(nl.height)};
    grabber_ = std::make_unique<camera::StereoGrabber>(*left_, *right_);
    return "";
  }
  cv::Size size() const override { return size_; }
  bool continuous() const override { return true; }
  camera::GrabResult grab(cv::Mat& left, cv::Mat& right, std::int64_t& stamp_ns, double, Ms timeout) override {
    frame_.left.image = left;  // the grabber copies into these buffers (same size: no allocation)
    frame_.right.image = right;
    const auto r = grabber_->grab(frame_, timeout);
    if (r == camera::GrabResult::Ok) {
      stamp_ns = frame_.left.timestamp_ns;
      if (frame_.left.image.data != left.data) frame_.left.image.copyTo(left);
      if (frame_.right.image.data != right.data) frame_.right.image.copyTo(right);
    }
    return r;
  }
  void requestStop() override {
    if (grabber_) grabber_->requestStop();
  }
  std::string lastError() const override { return grabber_ ? grabber_->lastError() : std::string(); }
  json counters() const override {
    json j = {{"left", cameraCounters(left_->counters())}, {"left_state", camera::toString(left_->state())}};
    if (right_) {
      j["right"] = cameraCounters(right_->counters());
      j["right_state"] = camera::toString(right_->state());
    }
    const auto s = grabber_->counters();
    j["pairs"] = s.pairs;
    j["unpaired_left"] = s.unpaired_left;
    j["unpaired_right"] = s.unpaired_right;
    j["max_skew_ms"] = static_cast<double>(s.max_skew_ns) / 1e6;
    return j;
  }

 private:
  static std::string openOne(camera::V4L2Camera& cam) {
    if (cam.open() < 0 || cam.start() < 0) return cam.lastError();  // it names the camera and the device
    return "";
  }
  camera::CameraRigConfig rig_;
  camera::Syscalls& sys_;
  bool usb_reset_;
  usb::LibusbResetter usb_left_, usb_right_;
  std::unique_ptr<camera::V4L2Camera> left_, right_;
  std::unique_ptr<camera::StereoGrabber> grabber_;
  camera::StereoFrame frame_;
  cv::Size size_;
};

class V4L2Tele final : public TeleSource {
 public:
  V4L2Tele(const camera::CameraConfig& c, camera::Syscalls& sys, bool usb_reset)
      : config_(c), sys_(sys), usb_reset_(usb_reset) {}
  std::string open() override {
    cam_ = std::make_unique<camera::V4L2Camera>(config_, sys_, usb_reset_ ? &usb_ : nullptr);
    if (cam_->open() < 0 || cam_->start() < 0) return cam_->lastError();
    return "";
  }
  bool continuous() const override { return true; }
  camera::GrabResult grab(cv::Mat& out, std::int64_t& stamp_ns, Ms timeout) override {
    frame_.image = out;
    const auto r = cam_->grab(frame_, timeout);
    if (r == camera::GrabResult::Ok) {
      out = frame_.image;
      stamp_ns = frame_.timestamp_ns;
    }
    return r;
  }
  void requestStop() override {
    if (cam_) cam_->requestStop();
  }
  std::string lastError() const override { return cam_ ? cam_->lastError() : std::string(); }
  json counters() const override {
    json j = cameraCounters(cam_->counters());
    j["state"] = camera::toString(cam_->state());
    return j;
  }

 private:
  camera::CameraConfig config_;
  camera::Syscalls& sys_;
  bool usb_reset_;
  usb::LibusbResetter usb_;
  std::unique_ptr<camera::V4L2Camera> cam_;
  camera::Frame frame_;
};

// ---------------------------------------------------------------- the simulated world

// Renders the stereo pair on demand at the base's heading; every pair is a new exposure.
class SimWide final : public WideSource {
 public:
  explicit SimWide(const sim::World& world) : world_(world) {}
  std::string open() override { return ""; }
  cv::Size size() const override { return {world_.stereoRig().intrinsics.width, world_.stereoRig().intrinsics.height}; }
  bool continuous() const override { return false; }
  camera::GrabResult grab(cv::Mat& left, cv::Mat& right, std::int64_t& stamp_ns, double heading_deg, Ms) override {
    world_.renderStereo(heading_deg, ++frame_, left, right);
    stamp_ns = steadyNowNs();
    ++frames_;
    return camera::GrabResult::Ok;
  }
  void requestStop() override {}
  std::string lastError() const override { return ""; }
  json counters() const override { return {{"frames", frames_.load()}}; }

 private:
  const sim::World& world_;
  std::uint64_t frame_ = 0;
  std::atomic<std::uint64_t> frames_{0};
};

// Renders the telephoto view at the PTU's pose (PoseSlot), paced like a 30 fps camera in world
// time.
class SimTele final : public TeleSource {
 public:
  SimTele(const sim::World& world, const PoseSlot& pose, const WorldClock& clock)
      : world_(world), pose_(pose), period_(clock.real(1.0 / 30)) {}
  std::string open() override { return ""; }
  bool continuous() const override { return false; }
  camera::GrabResult grab(cv::Mat& out, std::int64_t& stamp_ns, Ms) override {
    const auto now = SteadyClk::now();
    if (now < next_) std::this_thread::sleep_until(next_);
    next_ = std::max(now, next_) + period_;
    sim::PtuSample s;
    double heading = 0;
    {
      MutexLock lock(pose_.mutex);
      s = pose_.sample;
      heading = pose_.heading_deg;
    }
    world_.renderTelephoto(s, heading, ++frame_, out);
    stamp_ns = steadyNowNs();
    ++frames_;
    return camera::GrabResult::Ok;
  }
  void requestStop() override {}
  std::string lastError() const override { return ""; }
  json counters() const override { return {{"frames", frames_.load()}}; }

 private:
  const sim::World& world_;
  const PoseSlot& pose_;
  SteadyClk::duration period_;
  SteadyClk::time_point next_ = SteadyClk::now();
  std::uint64_t frame_ = 0;
  std::atomic<std::uint64_t> frames_{0};
};

pantilt::PtuLimits fromModelLimits(const sim::PtuLimits& m) {
  pantilt::PtuLimits l;
  l.pan = {m.pan_min_deg, m.pan_max_deg, m.max_velocity_dps, m.max_accel_dps2};
  l.tilt = {m.tilt_min_deg, m.tilt_max_deg, m.max_velocity_dps, m.max_accel_dps2};
  return l;
}

// ---------------------------------------------------------------- fault wrappers

// camera_disconnect: the grab fails as a vanished device does (Disconnected, ENODEV);
// camera_frozen: the stream re-delivers its last pair (the stamp does not advance).
class FaultyWide final : public WideSource {
 public:
  FaultyWide(std::unique_ptr<WideSource> inner, std::function<bool(FaultKind)> fire)
      : inner_(std::move(inner)), fire_(std::move(fire)) {}
  std::string open() override { return inner_->open(); }
  cv::Size size() const override { return inner_->size(); }
  bool continuous() const override { return inner_->continuous(); }
  camera::GrabResult grab(cv::Mat& left, cv::Mat& right, std::int64_t& stamp_ns, double heading_deg,
                          Ms timeout) override {
    // Every kind gets its opportunity on every grab (a kind's `at:` counts grabs), then the first
    // that fired applies.
    const bool disconnect = fire_(FaultKind::CameraDisconnect);
    const bool frozen = fire_(FaultKind::CameraFrozen);
    injected_ = disconnect;
    if (disconnect) return camera::GrabResult::Disconnected;
    if (frozen && !last_left_.empty()) {
      last_left_.copyTo(left);
      last_right_.copyTo(right);
      stamp_ns = last_stamp_;
      return camera::GrabResult::Ok;
    }
    const auto r = inner_->grab(left, right, stamp_ns, heading_deg, timeout);
    if (r == camera::GrabResult::Ok) {
      // Frozen from the first grab: this pair is the one that repeats, its stamp never advances.
      if (!frozen) last_stamp_ = stamp_ns;
      stamp_ns = frozen ? last_stamp_ : stamp_ns;
      left.copyTo(last_left_);
      right.copyTo(last_right_);
    }
    return r;
  }
  void requestStop() override { inner_->requestStop(); }
  std::string lastError() const override {
    return injected_ ? std::string("stereo grab failed: ") + std::strerror(ENODEV) + " (camera disconnected)"
                     : inner_->lastError();
  }
  json counters() const override { return inner_->counters(); }

 private:
  std::unique_ptr<WideSource> inner_;
  std::function<bool(FaultKind)> fire_;
  bool injected_ = false;
  cv::Mat last_left_, last_right_;
  std::int64_t last_stamp_ = 0;
};

// ptu_node_reset: the drive reboots as the move is sent (reset_drive); ptu_refused: moveTo is refused (Protocol, as a
// NACK or an SDO abort); ptu_timeout: the move is never acknowledged (never reached); ptu_heartbeat_lost: the drive
// goes silent, and after heartbeat_loss_s the move ends in HeartbeatLost and the PTU is at fault until recover().
class FaultyPtu final : public pantilt::Ptu {
 public:
  FaultyPtu(std::unique_ptr<pantilt::Ptu> inner, std::function<bool(FaultKind)> fire, const pantilt::Clock& clock,
            double heartbeat_loss_s, std::function<void()> reset_drive)
      : inner_(std::move(inner)),
        fire_(std::move(fire)),
        clock_(clock),
        loss_s_(heartbeat_loss_s),
        reset_drive_(std::move(reset_drive)) {}

  pantilt::PtuStatus configure() override { return inner_->configure(); }
  pantilt::PtuStatus activate() override { return inner_->activate(); }
  pantilt::PtuStatus deactivate() override {
    mode_ = Mode::None;
    return inner_->deactivate();
  }
  pantilt::PtuStatus cleanup() override {
    mode_ = Mode::None;
    fault_.reset();
    return inner_->cleanup();
  }
  pantilt::PtuStatus recover() override {
    if (fault_ && inner_->state() != pantilt::PtuState::Fault) {
      fault_.reset();
      mode_ = Mode::None;
      return pantilt::Done{};
    }
    return inner_->recover();
  }
  Result<pantilt::PtuPose, pantilt::PtuError> moveTo(double pan_deg, double tilt_deg) override {
    using R = Result<pantilt::PtuPose, pantilt::PtuError>;
    if (fault_) return R::failure({pantilt::PtuErrorCode::WrongState, "moveTo in state Fault"});
    mode_ = Mode::None;
    // Every kind gets its opportunity on every move (a kind's `at:` counts moves), then the first
    // that fired applies.
    const bool reset = reset_drive_ && fire_(FaultKind::PtuNodeReset);
    const bool silent = fire_(FaultKind::PtuHeartbeatLost);
    const bool refused = fire_(FaultKind::PtuRefused);
    const bool never = fire_(FaultKind::PtuTimeout);
    // The drive itself reboots; the driver below has to notice (boot-up) and recover.
    if (reset) reset_drive_();
    if (silent) {
      mode_ = Mode::Silent;
      silent_since_ = clock_.now();
      return commanded(pan_deg, tilt_deg);
    }
    if (refused) return R::failure({pantilt::PtuErrorCode::Protocol, "the drive refused the move (NACK)"});
    if (never) {
      mode_ = Mode::NeverAcknowledged;
      return commanded(pan_deg, tilt_deg);
    }
    return inner_->moveTo(pan_deg, tilt_deg);
  }
  pantilt::PtuStatus stop() override {
    if (mode_ != Mode::Silent) mode_ = Mode::None;
    return inner_->stop();
  }
  Result<pantilt::PtuPose, pantilt::PtuError> position() override { return inner_->position(); }
  Result<bool, pantilt::PtuError> targetReached() override {
    if (mode_ == Mode::NeverAcknowledged) return false;
    if (mode_ == Mode::Silent) {
      if (clock_.now() - silent_since_ < loss_s_) return false;
      char what[128];
      std::snprintf(what, sizeof(what), "heartbeat lost: the drive was silent for %.2f s during a move", loss_s_);
      mode_ = Mode::None;
      fault_ = pantilt::PtuError{pantilt::PtuErrorCode::HeartbeatLost, what};
      return Result<bool, pantilt::PtuError>::failure(*fault_);
    }
    return inner_->targetReached();
  }
  pantilt::PtuStatus update() override { return inner_->update(); }
  pantilt::PtuState state() const override {
    if (fault_) return pantilt::PtuState::Fault;
    if (mode_ != Mode::None) return pantilt::PtuState::Moving;
    return inner_->state();
  }
  const pantilt::PtuLimits& limits() const override { return inner_->limits(); }
  const pantilt::PtuCounters& counters() const override { return inner_->counters(); }
  std::optional<pantilt::PtuError> lastFault() const override { return fault_ ? fault_ : inner_->lastFault(); }

 private:
  enum class Mode { None, NeverAcknowledged, Silent };
  Result<pantilt::PtuPose, pantilt::PtuError> commanded(double pan_deg, double tilt_deg) {
    bool clamped = false;
    return pantilt::applyLimits(inner_->limits(), {pan_deg, tilt_deg}, &clamped);
  }

  std::unique_ptr<pantilt::Ptu> inner_;
  std::function<bool(FaultKind)> fire_;
  const pantilt::Clock& clock_;
  double loss_s_;
  std::function<void()> reset_drive_;
  Mode mode_ = Mode::None;
  double silent_since_ = 0;
  std::optional<pantilt::PtuError> fault_;
};

// The scene of sim.scene; sim.seed, when not 0, replaces the scene's noise seed.
std::string loadWorld(const Config& config, Devices& out) {
  try {
    sim::Scene scene = sim::loadScene(config.sim.scene);
    if (config.sim.seed != 0) scene.seed = static_cast<std::uint64_t>(config.sim.seed);
    out.world = std::make_unique<sim::World>(std::move(scene));
  } catch (const sim::SceneError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return "scene " + config.sim.scene + ": " + e.what();
  }
  return "";
}

}  // namespace

std::unique_ptr<WideSource> makeV4L2Wide(const Config& config, camera::Syscalls& sys, bool usb_reset) {
  return std::make_unique<V4L2Wide>(config.camera.rig, sys, usb_reset);
}

std::unique_ptr<TeleSource> makeV4L2Tele(const Config& config, camera::Syscalls& sys, bool usb_reset) {
  return std::make_unique<V4L2Tele>(*config.camera.rig.tele, sys, usb_reset);
}

std::string makeWebcam(const Config& config, camera::Syscalls& sys, bool usb_reset, Devices& out) {
  const camera::CameraConfig& left = config.camera.rig.left;
  const cv::Size size(static_cast<int>(left.width), static_cast<int>(left.height));
  auto shared = std::make_shared<WebcamFrame>();
  if (!out.pose) out.pose = std::make_unique<PoseSlot>();
  out.wide = makeWebcamWide(std::make_unique<V4L2Tele>(left, sys, usb_reset), size, shared);
  out.tele = makeWebcamTele(webcamGeometry(config, size), shared, *out.pose);
  return "";
}

std::unique_ptr<WideSource> withFaults(std::unique_ptr<WideSource> inner, std::function<bool(FaultKind)> fire) {
  return std::make_unique<FaultyWide>(std::move(inner), std::move(fire));
}

std::unique_ptr<pantilt::Ptu> withFaults(std::unique_ptr<pantilt::Ptu> inner, std::function<bool(FaultKind)> fire,
                                         const pantilt::Clock& clock, double heartbeat_loss_s,
                                         std::function<void()> reset_drive) {
  return std::make_unique<FaultyPtu>(std::move(inner), std::move(fire), clock, heartbeat_loss_s,
                                     std::move(reset_drive));
}

geometry::PanTiltKinematics configuredKinematics(const HeadConfig& h, int width, int height) {
  geometry::PanTiltKinematics k;
  k.base_in_head = geometry::Pose(Eigen::Translation3d(h.ptu_origin_m[0], h.ptu_origin_m[1], h.ptu_origin_m[2]));
  if (h.ptu_rotation_deg != std::array<double, 3>{0, 0, 0})
    k.base_in_head.linear() =
        geometry::rotationFromVectorDeg({h.ptu_rotation_deg[0], h.ptu_rotation_deg[1], h.ptu_rotation_deg[2]});
  k.zero = {h.ptu_zero_deg[0], h.ptu_zero_deg[1]};
  k.camera_offset = {h.tele_offset_m[0], h.tele_offset_m[1], h.tele_offset_m[2]};
  if (h.tele_rotation_deg != std::array<double, 3>{0, 0, 0})
    k.camera_rotation =
        geometry::rotationFromVectorDeg({h.tele_rotation_deg[0], h.tele_rotation_deg[1], h.tele_rotation_deg[2]});
  k.telephoto = geometry::Intrinsics::fromHorizontalFov(width, height, h.tele_hfov_deg);
  return k;
}

std::string makeDevices(const Config& config, Devices& out, std::function<void(const pantilt::RotateRequest&)> rotate,
                        bool virtual_time) {
  const auto& d = config.drivers;
  if (d.camera == "replay") {
    // The whole head is the recording's: drivers.ptu and drivers.base are not used.
    if (auto e = Replay::load(config.replay.file, out.replay); !e.empty()) return e;
    out.clock = virtual_time ? WorldClock::virtualTime() : std::make_unique<WorldClock>(1.0);
    out.wide = makeReplayWide(out.replay);
    out.tele = makeReplayTele(out.replay);
    out.ptu = makeReplayPtu(out.replay, *out.clock);
    out.base = makeReplayBase(out.replay);
    return "";
  }
  const bool all_sim = d.camera == "sim" && d.ptu == "sim" && d.base == "sim";
  if (virtual_time && (!all_sim || config.sim.mock_hardware))
    return "a virtual clock needs every driver simulated (drivers.camera, ptu and base: sim; no sim.mock_hardware)";
  out.clock =
      virtual_time ? WorldClock::virtualTime() : std::make_unique<WorldClock>(all_sim ? config.sim.time_scale : 1.0);
  if (d.camera == "sim") {
    if (auto e = loadWorld(config, out); !e.empty()) return e;
    out.pose = std::make_unique<PoseSlot>();
    out.wide = std::make_unique<SimWide>(*out.world);
    out.tele = std::make_unique<SimTele>(*out.world, *out.pose, *out.clock);
  } else if (d.camera == "webcam") {
    // The world, when mocked, is loaded here; its kernel (and the webcam over it) comes with the
    // mock hardware below.
    if (config.sim.mock_hardware) {
      if (auto e = loadWorld(config, out); !e.empty()) return e;
      out.pose = std::make_unique<PoseSlot>();
    } else if (auto e = makeWebcam(config, camera::linuxSyscalls(), true, out); !e.empty()) {
      return e;
    }
  } else {
    if (!config.camera.has_rig || !config.camera.rig.tele)
      return "drivers.camera: v4l2 needs camera.left, camera.right (or side_by_side) and camera.tele";
    if (config.sim.mock_hardware) {
      if (auto e = loadWorld(config, out); !e.empty()) return e;
      out.pose = std::make_unique<PoseSlot>();
    } else {
      out.wide = makeV4L2Wide(config, camera::linuxSyscalls(), true);
      out.tele = makeV4L2Tele(config, camera::linuxSyscalls(), true);
    }
  }

  const sim::HeadConfig* head = all_sim ? &out.world->scene().head : nullptr;
  if (head) {
    // The scene's head gives the simulated drive its limits, speed and ringing.
    out.ptu = std::make_unique<sim::SimPtu>(fromModelLimits(head->ptu_limits), *out.clock, head->ptu_ringing);
  } else if (d.ptu == "sim") {
    out.ptu = std::make_unique<sim::SimPtu>(config.ptu.driver.limits, *out.clock);
  } else if (!(config.sim.mock_hardware && d.ptu == "canopen")) {
    out.ptu = pantilt::makePtu(config.ptu.driver, *out.clock);
  }
  if (config.sim.mock_hardware)
    if (auto e = makeMockHardware(config, out); !e.empty()) return e;
  if (auto* sim_ptu = dynamic_cast<sim::SimPtu*>(out.ptu.get())) out.sim_pose = [sim_ptu] { return sim_ptu->sample(); };

  const auto& b = config.base;
  if (b.driver == "sim") {
    pantilt::SimulatedBaseConfig sc = b.sim;
    if (head) {
      sc.seconds_per_90_deg = 90.0 / head->base_rotation_dps;
      sc.settle_s = head->base_settle_s;
      sc.start_heading_deg = 0;
    }
    out.base = std::make_unique<sim::SimulatedBase>(sc, *out.clock);
  } else if (b.driver == "external") {
    auto ext = std::make_unique<pantilt::ExternalBase>(b.external_timeout_s, std::move(rotate), *out.clock,
                                                       b.sim.start_heading_deg);
    out.external = ext.get();
    out.base = std::move(ext);
  }
  return "";
}

}  // namespace saccade::daemon
