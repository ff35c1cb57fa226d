// The head as saccade-calib head drives it: saccaded's own devices (daemon/devices/devices.h) built from a
// daemon configuration, so that the same code runs against the simulated world and a real head.
// With every driver simulated the world runs on a virtual clock (waits cost no real time).
// Thread-bound: one thread owns a HeadRig.
#pragma once

#include <string>

#include <opencv2/core/mat.hpp>

#include "config/config.h"
#include "devices/devices.h"
#include "geometry/pan_tilt.h"

namespace saccade::calib_tool {

class HeadRig {
 public:
  // Builds and opens the configured devices; error() says what failed.
  explicit HeadRig(const daemon::Config& config);
  ~HeadRig();
  const std::string& error() const { return error_; }
  bool simulated() const { return devices_.world != nullptr; }
  const sim::World* world() const { return devices_.world.get(); }

  // A wide pair (BGR); false on a camera error (error()).
  bool grabWide(cv::Mat& left, cv::Mat& right);
  // Moves the PTU, waits until it arrives and then settle_s more; false on a fault or timeout.
  bool moveTo(const geometry::PanTilt& pt, double settle_s);
  // The pose the PTU reports now.
  bool position(geometry::PanTilt& pt);
  // A telephoto frame (BGR) at the current pose.
  bool grabTele(cv::Mat& out);
  // The PTU's own limits (a move outside them is refused).
  geometry::PanTiltLimits limits() const;

 private:
  void wait(double world_s);
  void publishPose();

  daemon::Devices devices_;
  std::string error_;
  bool virtual_ = false;
};

}  // namespace saccade::calib_tool
