// The wide stereo source (issue 28): the head's wide-angle pair, whatever is behind it (V4L2
// cameras, the simulated world, one webcam, a recording). Adapters: camera/v4l2_sources.h,
// camera/webcam.h, sim/sim_sources.h, daemon/recording/replay.h; fault injection wraps any of
// them (hal/faults.h).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

#include <nlohmann/json_fwd.hpp>
#include <opencv2/core.hpp>

#include "camera/frame_source.h"

namespace saccade::hal {

using Ms = std::chrono::milliseconds;

// open() runs before the threads start; grab() is bound to the grab thread; counters() and
// requestStop() are thread-safe.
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

}  // namespace saccade::hal
