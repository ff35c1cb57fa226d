// The telephoto source (issue 28): the camera on the PTU. Same threading as hal::WideSource, on
// the tele-grab thread. Adapters: camera/v4l2_sources.h, camera/webcam.h (a virtual telephoto),
// sim/sim_sources.h, daemon/recording/replay.h.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json_fwd.hpp>
#include <opencv2/core.hpp>

#include "hal/wide_source.h"

namespace saccade::hal {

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

}  // namespace saccade::hal
