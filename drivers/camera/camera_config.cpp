#include "camera/camera_config.h"

#include <linux/videodev2.h>

#include <cmath>

namespace saccade::camera {

const char* toString(PixelFormat f) { return f == PixelFormat::Mjpeg ? "MJPEG" : "YUYV"; }

std::uint32_t fourcc(PixelFormat f) { return f == PixelFormat::Mjpeg ? V4L2_PIX_FMT_MJPEG : V4L2_PIX_FMT_YUYV; }

std::vector<std::string> CameraConfig::validate() const {
  std::vector<std::string> problems;
  const std::string who = "camera '" + name + "': ";
  auto bad = [&](const std::string& field, const std::string& what) { problems.push_back(who + field + ": " + what); };
  if (device.empty()) bad("device", "empty (give /dev/v4l/by-id/... or /dev/v4l/by-path/...)");
  if (width == 0 || width > 16384) bad("width", std::to_string(width) + " is not in [1, 16384]");
  if (height == 0 || height > 16384) bad("height", std::to_string(height) + " is not in [1, 16384]");
  if (format == PixelFormat::Yuyv && width % 2 != 0) bad("width", "YUYV needs an even width, got " + std::to_string(width));
  if (!std::isfinite(fps) || fps <= 0 || fps > 1000) bad("fps", std::to_string(fps) + " is not in (0, 1000]");
  if (buffers < 2 || buffers > 32) bad("buffers", std::to_string(buffers) + " is not in [2, 32]");
  if (white_balance && (*white_balance < 1000 || *white_balance > 20000)) {
    bad("white_balance", std::to_string(*white_balance) + " K is not in [1000, 20000]");
  }
  if (exposure && *exposure <= 0) bad("exposure", std::to_string(*exposure) + " must be > 0 (100 us units)");
  if (gain && *gain < 0) bad("gain", std::to_string(*gain) + " must be >= 0");
  // The watchdog must outlast several frame periods, or a healthy camera looks frozen.
  if (std::isfinite(fps) && fps > 0 && watchdog_ms < 3 * 1000.0 / fps) {
    bad("watchdog_ms", std::to_string(watchdog_ms) + " is shorter than 3 frame periods");
  }
  if (reopen_backoff_ms == 0) bad("reopen_backoff_ms", "must be > 0");
  if (reopen_backoff_max_ms < reopen_backoff_ms) bad("reopen_backoff_max_ms", "is below reopen_backoff_ms");
  if (max_timestamp_age_ms == 0) bad("max_timestamp_age_ms", "must be > 0");
  return problems;
}

}  // namespace saccade::camera
