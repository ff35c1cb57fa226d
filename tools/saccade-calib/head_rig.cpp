#include "head_rig.h"

#include <chrono>
#include <mutex>
#include <thread>

#include "sim/world.h"

namespace saccade::calib_tool {

HeadRig::HeadRig(const daemon::Config& config) {
  const auto& d = config.drivers;
  virtual_ = d.camera == "sim" && d.ptu == "sim" && d.base == "sim" && !config.sim.mock_hardware;
  if (auto e = daemon::makeDevices(config, devices_, {}, virtual_); !e.empty()) {
    error_ = "devices: " + e;
    return;
  }
  if (!devices_.wide || !devices_.tele || !devices_.ptu) {
    error_ = "devices: the configuration gives no wide pair, telephoto or PTU";
    return;
  }
  if (auto e = devices_.wide->open(); !e.empty()) {
    error_ = "wide cameras: " + e;
    return;
  }
  if (auto e = devices_.tele->open(); !e.empty()) {
    error_ = "telephoto: " + e;
    return;
  }
  if (auto r = devices_.ptu->configure(); !r) {
    error_ = "PTU configure: " + r.error().message();
    return;
  }
  if (auto r = devices_.ptu->activate(); !r) error_ = "PTU activate: " + r.error().message();
}

HeadRig::~HeadRig() {
  if (devices_.ptu) {
    devices_.ptu->deactivate();
    devices_.ptu->cleanup();
  }
}

void HeadRig::wait(double world_s) {
  if (virtual_)
    devices_.clock->advance(world_s);
  else
    std::this_thread::sleep_for(devices_.clock->real(world_s));
}

// The simulated telephoto renders the pose the ptu thread publishes; here that is this thread.
void HeadRig::publishPose() {
  if (!devices_.pose || !devices_.sim_pose) return;
  const auto s = devices_.sim_pose();
  MutexLock lock(devices_.pose->mutex);
  devices_.pose->sample = s;
}

bool HeadRig::grabWide(cv::Mat& left, cv::Mat& right) {
  std::int64_t stamp = 0;
  const double heading = devices_.base ? devices_.base->headingDeg() : 0.0;
  // A live stream's first frames may be stale: take the third.
  const int n = devices_.wide->continuous() ? 3 : 1;
  for (int i = 0; i < n; ++i)
    if (devices_.wide->grab(left, right, stamp, heading, daemon::Ms(3000)) != camera::GrabResult::Ok) {
      error_ = "wide cameras: " + devices_.wide->lastError();
      return false;
    }
  return true;
}

bool HeadRig::moveTo(const geometry::PanTilt& pt, double settle_s) {
  if (auto r = devices_.ptu->moveTo(pt.pan_deg, pt.tilt_deg); !r) {
    error_ = "PTU move: " + r.error().message();
    return false;
  }
  constexpr double kStep = 0.01, kTimeout = 20;
  for (double t = 0; t < kTimeout; t += kStep) {
    const auto reached = devices_.ptu->targetReached();
    if (!reached) {
      error_ = "PTU: " + reached.error().message();
      return false;
    }
    if (reached.value()) {
      wait(settle_s);
      publishPose();
      return true;
    }
    wait(kStep);
  }
  error_ = "PTU: the target was not reached in 20 s";
  return false;
}

bool HeadRig::position(geometry::PanTilt& pt) {
  const auto p = devices_.ptu->position();
  if (!p) {
    error_ = "PTU position: " + p.error().message();
    return false;
  }
  pt = {p->pan_deg, p->tilt_deg};
  return true;
}

geometry::PanTiltLimits HeadRig::limits() const {
  const auto& l = devices_.ptu->limits();
  return {l.pan.min_deg, l.pan.max_deg, l.tilt.min_deg, l.tilt.max_deg};
}

bool HeadRig::grabTele(cv::Mat& out) {
  std::int64_t stamp = 0;
  publishPose();
  const int n = devices_.tele->continuous() ? 3 : 1;
  for (int i = 0; i < n; ++i)
    if (devices_.tele->grab(out, stamp, daemon::Ms(3000)) != camera::GrabResult::Ok) {
      error_ = "telephoto: " + devices_.tele->lastError();
      return false;
    }
  return true;
}

}  // namespace saccade::calib_tool
