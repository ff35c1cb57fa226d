// The wiring of the engine's devices (makeDevices): the adapters are drivers/'s (camera/v4l2_sources.h,
// camera/webcam.h, sim/sim_sources.h, the PTU and base drivers, hal/faults.h), built here from the
// configuration.
#include "devices/devices.h"

#include <utility>

#include <nlohmann/json.hpp>

#include "camera/syscalls.h"
#include "camera/v4l2_sources.h"
#include "camera/webcam.h"
#include "config/config.h"
#include "devices/mock_hardware.h"
#include "engine/faults.h"
#include "hal/faults.h"
#include "pantilt/ptu_config.h"
#include "recording/replay.h"
#include "sim/sim_base.h"
#include "sim/sim_ptu.h"
#include "sim/sim_sources.h"
#include "sim/world.h"

namespace saccade::daemon {

namespace {

// head.wide.hfov_deg, head.wide.baseline_m, head.telephoto.hfov_deg, for the webcam's geometry.
camera::WebcamOptics webcamOptics(const HeadConfig& head) {
  return {head.wide_hfov_deg, head.baseline_m, head.tele_hfov_deg};
}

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
  return camera::makeV4L2Wide(config.camera.rig, sys, usb_reset);
}

std::unique_ptr<TeleSource> makeV4L2Tele(const Config& config, camera::Syscalls& sys, bool usb_reset) {
  return camera::makeV4L2Tele(*config.camera.rig.tele, sys, usb_reset);
}

std::string makeWebcam(const Config& config, camera::Syscalls& sys, bool usb_reset, Devices& out) {
  const camera::CameraConfig& left = config.camera.rig.left;
  const cv::Size size(static_cast<int>(left.width), static_cast<int>(left.height));
  auto shared = std::make_shared<camera::WebcamFrame>();
  if (!out.pose) out.pose = std::make_unique<PoseSlot>();
  out.wide = camera::makeWebcamWide(camera::makeV4L2Tele(left, sys, usb_reset), size, shared);
  out.tele = camera::makeWebcamTele(camera::webcamGeometry(webcamOptics(config.head), size), shared, *out.pose);
  return "";
}

std::unique_ptr<WideSource> withFaults(std::unique_ptr<WideSource> inner, std::function<bool(FaultKind)> fire) {
  auto kind = [fire](FaultKind k) { return [fire, k] { return fire(k); }; };
  return hal::withFaults(std::move(inner), {kind(FaultKind::CameraDisconnect), kind(FaultKind::CameraFrozen)});
}

std::unique_ptr<pantilt::Ptu> withFaults(std::unique_ptr<pantilt::Ptu> inner, std::function<bool(FaultKind)> fire,
                                         const pantilt::Clock& clock, double heartbeat_loss_s,
                                         std::function<void()> reset_drive) {
  auto kind = [fire](FaultKind k) { return [fire, k] { return fire(k); }; };
  return hal::withFaults(std::move(inner),
                         {kind(FaultKind::PtuNodeReset), kind(FaultKind::PtuHeartbeatLost), kind(FaultKind::PtuRefused),
                          kind(FaultKind::PtuTimeout)},
                         clock, heartbeat_loss_s, std::move(reset_drive));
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

namespace {

// The head: section's rig at the size the cameras negotiated, and its PTU chain for a telephoto of
// tele pixels.
hal::HeadGeometry configuredGeometry(const HeadConfig& head, cv::Size tele) {
  return {[head](cv::Size s) {
            geometry::StereoRig rig;
            rig.intrinsics = geometry::Intrinsics::fromHorizontalFov(s.width, s.height, head.wide_hfov_deg);
            rig.baseline_m = head.baseline_m;
            rig.left_in_head = geometry::Pose(Eigen::Translation3d(-0.5 * rig.baseline_m, 0, 0));
            return rig;
          },
          [head, tele](cv::Size) { return configuredKinematics(head, tele.width, tele.height); }};
}

// The head model (hal/head_model.h): the webcam's geometry; the scene's, unless
// sim.head_from_config; the recording's; or the head: section's (for the simulated telephoto's
// size where the world is simulated, the configured one's otherwise). The world's truth scores the
// search where a simulated telephoto sees it (not behind a webcam); the scene's or the
// recording's task stands in for what a request leaves out.
void makeHead(const Config& config, Devices& out) {
  const sim::World* world = out.world.get();
  const bool webcam = config.drivers.camera == "webcam";
  hal::HeadGeometry g;
  if (webcam) {
    g = camera::webcamHeadGeometry(webcamOptics(config.head));
  } else if (world && !config.sim.head_from_config) {
    g = sim::sceneGeometry(*world);
  } else if (out.replay) {
    std::shared_ptr<const Replay> r = out.replay;
    g = {[r](cv::Size) { return r->rig(); }, [r](cv::Size) { return r->kinematics(); }};
  } else if (world) {
    const auto& t = world->ptuKinematics().telephoto;
    g = configuredGeometry(config.head, {t.width, t.height});
  } else {
    const auto& t = *config.camera.rig.tele;
    g = configuredGeometry(config.head, {static_cast<int>(t.width), static_cast<int>(t.height)});
  }
  hal::WorldFacts facts;
  if (world) {
    facts.truth = webcam ? nullptr : world;
    facts.task = sim::sceneTask(*world);
  } else if (out.replay) {
    // The recorded search's own request: its sample (a memfd), count and views.
    hal::SceneTask t;
    t.sample = out.replay->samplePath();
    t.sample_grey = out.replay->sampleGrey();
    t.targets = out.replay->count();
    t.views = out.replay->views();
    facts.task = std::move(t);
  }
  out.head = hal::makeHeadModel(std::move(g), std::move(facts));
}

// For messages: the cameras and the PTU as configured.
std::string describeCameras(const Config& config) {
  return config.drivers.camera + (config.sim.mock_hardware            ? " (mock hardware)"
                                  : config.drivers.camera == "replay" ? " (" + config.replay.file + ")"
                                                                      : "");
}

std::string describePtu(const Config& config) {
  const auto& d = config.ptu.driver;
  if (config.drivers.camera == "replay") return "ptu (replay)";
  if (config.drivers.ptu == "canopen") return "ptu (canopen on " + d.canopen.interface + ")";
  if (config.drivers.ptu == "modbus") {
    const auto& l = d.modbus.link;
    return l.kind == pantilt::ModbusLinkConfig::Kind::Tcp
               ? "ptu (modbus tcp " + l.host + ":" + std::to_string(l.port) + ")"
               : "ptu (modbus rtu " + l.device + ")";
  }
  return "ptu (sim)";
}

}  // namespace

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
    makeHead(config, out);
    out.camera_name = describeCameras(config);
    out.ptu_name = describePtu(config);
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
    out.wide = sim::makeSimWide(*out.world);
    out.tele = sim::makeSimTele(*out.world, *out.pose, *out.clock);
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
    out.ptu = std::make_unique<sim::SimPtu>(sim::fromModelLimits(head->ptu_limits), *out.clock, head->ptu_ringing);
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
  makeHead(config, out);
  out.camera_name = describeCameras(config);
  out.ptu_name = describePtu(config);
  return "";
}

}  // namespace saccade::daemon
