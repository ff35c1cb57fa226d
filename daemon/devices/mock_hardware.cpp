#include "devices/mock_hardware.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <mutex>

#include <linux/videodev2.h>

#include <opencv2/core.hpp>

#include "camera/fake_kernel.h"
#include "can/socketpair_transport.h"
#include "config/config.h"
#include "pantilt/canopen_ptu.h"
#include "pantilt/cia402_node_sim.h"
#include "sim/world.h"

namespace saccade::daemon {

struct MockHardware {
  std::unique_ptr<camera::fake::FakeKernel> kernel;
  std::unique_ptr<pantilt::canopen::Cia402NodeSimulator> drives;
  // The wide sensors expose together: the first of the pair to deliver a frame renders both eyes,
  // the other takes its half if its exposure is within half a period.
  saccade::Mutex pair_mutex;
  std::int64_t pair_ns = -1'000'000'000'000;
  cv::Mat left, right;
  std::uint64_t frames = 0;
  ~MockHardware() {
    if (drives) drives->stop();
  }
};

namespace {

camera::fake::FakeDeviceSpec spec(const camera::CameraConfig& c) {
  camera::fake::FakeDeviceSpec s;
  s.node = c.device;
  s.card = "saccade mock " + c.name;
  s.sizes = {{c.width, c.height}};
  s.fps = {c.fps};
  return s;
}

std::string checkSize(const camera::CameraConfig& c, int width, int height, const char* what) {
  if (static_cast<int>(c.width) == width && static_cast<int>(c.height) == height) return "";
  return "sim.mock_hardware: camera." + c.name + " is " + std::to_string(c.width) + "x" + std::to_string(c.height) +
         " but the scene's " + what + " camera is " + std::to_string(width) + "x" + std::to_string(height);
}

double heading(const PoseSlot& pose) {
  MutexLock lock(pose.mutex);
  return pose.heading_deg;
}

std::string mockCameras(const Config& config, Devices& out, MockHardware& mock) {
  const auto& rig = config.camera.rig;
  const sim::World& world = *out.world;
  const auto& wide = world.stereoRig().intrinsics;
  const auto& tele = world.ptuKinematics().telephoto;
  if (rig.side_by_side) {
    if (static_cast<int>(rig.left.width) != 2 * wide.width || static_cast<int>(rig.left.height) != wide.height)
      return "sim.mock_hardware: the side-by-side camera is " + std::to_string(rig.left.width) + "x" +
             std::to_string(rig.left.height) + " but the scene's wide pair is 2 x " + std::to_string(wide.width) + "x" +
             std::to_string(wide.height);
  } else {
    if (auto e = checkSize(rig.left, wide.width, wide.height, "wide"); !e.empty()) return e;
    if (auto e = checkSize(*rig.right, wide.width, wide.height, "wide"); !e.empty()) return e;
  }
  if (auto e = checkSize(*rig.tele, tele.width, tele.height, "telephoto"); !e.empty()) return e;

  mock.kernel = std::make_unique<camera::fake::FakeKernel>(camera::fake::FakeKernel::Time::Real);
  const PoseSlot& pose = *out.pose;
  const auto half_period_ns = static_cast<std::int64_t>(0.5e9 / std::max(1.0, rig.left.fps));
  // Renders the pair exposed at t (or takes the one just rendered); pair_mutex held.
  auto pairAt = [&world, &pose, &mock, half_period_ns](std::int64_t t) {
    if (std::llabs(t - mock.pair_ns) <= half_period_ns) return;
    world.renderStereo(heading(pose), ++mock.frames, mock.left, mock.right);
    mock.pair_ns = t;
  };
  auto left = spec(rig.left);
  if (rig.side_by_side) {
    left.render = [pairAt, &mock](std::int64_t t, cv::Mat& bgr) {
      MutexLock lock(mock.pair_mutex);
      pairAt(t);
      cv::hconcat(mock.left, mock.right, bgr);
    };
    mock.kernel->addDevice(std::move(left));
  } else {
    left.render = [pairAt, &mock](std::int64_t t, cv::Mat& bgr) {
      MutexLock lock(mock.pair_mutex);
      pairAt(t);
      bgr = mock.left.clone();
    };
    auto right = spec(*rig.right);
    right.render = [pairAt, &mock](std::int64_t t, cv::Mat& bgr) {
      MutexLock lock(mock.pair_mutex);
      pairAt(t);
      bgr = mock.right.clone();
    };
    mock.kernel->addDevice(std::move(left));
    mock.kernel->addDevice(std::move(right));
  }
  auto tele_spec = spec(*rig.tele);
  auto tele_frames = std::make_shared<std::uint64_t>(0);
  tele_spec.render = [&world, &pose, tele_frames](std::int64_t, cv::Mat& bgr) {
    sim::PtuSample s;
    double h = 0;
    {
      MutexLock lock(pose.mutex);
      s = pose.sample;
      h = pose.heading_deg;
    }
    world.renderTelephoto(s, h, ++*tele_frames, bgr);
  };
  mock.kernel->addDevice(std::move(tele_spec));
  out.wide = makeV4L2Wide(config, *mock.kernel, false);
  out.tele = makeV4L2Tele(config, *mock.kernel, false);
  return "";
}

// drivers.camera: webcam over the simulated kernel: one camera, camera.left, that sees the left
// wide view of the scene at the base's heading.
std::string mockWebcam(const Config& config, Devices& out, MockHardware& mock) {
  const auto& rig = config.camera.rig;
  const sim::World& world = *out.world;
  const auto& wide = world.stereoRig().intrinsics;
  if (auto e = checkSize(rig.left, wide.width, wide.height, "wide"); !e.empty()) return e;
  mock.kernel = std::make_unique<camera::fake::FakeKernel>(camera::fake::FakeKernel::Time::Real);
  const PoseSlot& pose = *out.pose;
  auto left = spec(rig.left);
  left.render = [&world, &pose, &mock](std::int64_t, cv::Mat& bgr) {
    MutexLock lock(mock.pair_mutex);
    world.renderStereo(heading(pose), ++mock.frames, mock.left, mock.right);
    bgr = mock.left.clone();
  };
  mock.kernel->addDevice(std::move(left));
  return makeWebcam(config, *mock.kernel, false, out);
}

// The drive's position range in counts for an axis' limits (a negative scale flips it).
pantilt::canopen::SimNodeConfig drive(const pantilt::CanOpenAxisConfig& a, const pantilt::AxisLimits& l) {
  pantilt::canopen::SimNodeConfig n;
  n.node_id = a.node_id;
  const double c1 = l.min_deg * a.counts_per_degree + a.zero_offset_counts;
  const double c2 = l.max_deg * a.counts_per_degree + a.zero_offset_counts;
  n.min_position = static_cast<std::int32_t>(std::floor(std::min(c1, c2)));
  n.max_position = static_cast<std::int32_t>(std::ceil(std::max(c1, c2)));
  n.start_position = a.zero_offset_counts;
  return n;
}

std::string mockCanopen(const Config& config, Devices& out, MockHardware& mock) {
  auto bus = can::makeSocketPairBus();
  if (!bus) return std::string("sim.mock_hardware: socketpair CAN bus: ") + std::strerror(-bus.error());
  const auto& cc = config.ptu.driver.canopen;
  const auto& lim = config.ptu.driver.limits;
  mock.drives = std::make_unique<pantilt::canopen::Cia402NodeSimulator>(
      std::move(bus.value().nodes), std::vector{drive(cc.pan, lim.pan), drive(cc.tilt, lim.tilt)});
  mock.drives->start();
  auto master = std::make_shared<std::unique_ptr<can::FrameTransport>>(std::move(bus.value().master));
  pantilt::BusOpener opener = [master]() -> Result<std::unique_ptr<can::FrameTransport>, int> {
    if (!*master) return Result<std::unique_ptr<can::FrameTransport>, int>::failure(-EBUSY);
    return std::move(*master);
  };
  out.ptu = std::make_unique<pantilt::CanOpenPtu>(cc, lim, std::move(opener), *out.clock);
  auto* drives = mock.drives.get();
  const std::uint8_t pan = cc.pan.node_id;
  out.reset_drive = [drives, pan] { drives->reset(pan); };
  return "";
}

}  // namespace

std::string makeMockHardware(const Config& config, Devices& out) {
  if (!out.world || !out.pose) return "sim.mock_hardware: no scene loaded";
  auto mock = std::make_shared<MockHardware>();
  out.mock = mock;
  if (config.drivers.camera == "v4l2")
    if (auto e = mockCameras(config, out, *mock); !e.empty()) return e;
  if (config.drivers.camera == "webcam")
    if (auto e = mockWebcam(config, out, *mock); !e.empty()) return e;
  if (config.drivers.ptu == "canopen")
    if (auto e = mockCanopen(config, out, *mock); !e.empty()) return e;
  return "";
}

}  // namespace saccade::daemon
