// FrameSource: what the daemon grabs images from. V4L2Camera implements it over a real device;
// the simulated world implements it over rendered views. grab() is thread-bound (one grabbing
// thread per source); requestStop() may be called from any thread.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

#include <opencv2/core/mat.hpp>

#include "calib/stereo_calibration.h"

namespace saccade::camera {

// One captured image. image is BGR (CV_8UC3). A grab reuses image's buffer when it already has
// the source's size and type, so a caller that hands in a pooled frame allocates nothing.
struct Frame {
  cv::Mat image;
  std::int64_t timestamp_ns = 0;  // CLOCK_MONOTONIC, when the sensor finished the frame
  std::uint64_t sequence = 0;     // increasing per source; a jump of k means k - 1 frames lost
};

enum class GrabResult {
  Ok,            // frame holds a new image
  Timeout,       // no frame within the timeout; the source is still streaming
  Disconnected,  // the device is gone or frozen and the source is recovering; grab again
  Stopped,       // requestStop() was called
  Failed,        // the source gave up (or was never started); lastError() says why
};

const char* toString(GrabResult r);

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Waits at most timeout for the next frame and decodes it into frame.
  [[nodiscard]] virtual GrabResult grab(Frame& frame, std::chrono::milliseconds timeout) = 0;
  // Makes a blocked or later grab() return Stopped promptly. Thread-safe.
  virtual void requestStop() = 0;
  // A human-readable reason for the last non-Ok grab (names the device). Thread-bound.
  virtual const std::string& lastError() const = 0;
  // Nominal frame period, for pairing (StereoGrabber) and watchdogs.
  virtual std::int64_t framePeriodNs() const = 0;
  // The stereo calibration configured for the pair this source belongs to (camera.rectification),
  // null when none: the StereoGrabber rectifies with it.
  virtual const calib::StereoCalibration* rectification() const { return nullptr; }
};

}  // namespace saccade::camera
