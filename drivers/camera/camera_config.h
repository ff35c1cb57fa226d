// CameraConfig: what one V4L2 camera should deliver and how hard to try when it misbehaves.
// A plain value; validate() names every field that is out of range. Thread-safety: a value.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "calib/stereo_calibration.h"

namespace saccade::camera {

enum class PixelFormat { Mjpeg, Yuyv };

const char* toString(PixelFormat f);
std::uint32_t fourcc(PixelFormat f);  // V4L2_PIX_FMT_MJPEG / V4L2_PIX_FMT_YUYV

struct CameraConfig {
  std::string name = "camera";  // in every error message ("left", "tele")
  // Prefer a stable name: /dev/v4l/by-id/usb-<vendor>_<model>_<serial>-video-index0 (follows the
  // camera to any port) or /dev/v4l/by-path/... (follows the port). /dev/videoN works but its
  // number changes with enumeration order.
  std::string device;
  std::uint32_t width = 640;
  std::uint32_t height = 480;
  double fps = 30;
  PixelFormat format = PixelFormat::Mjpeg;
  // The driver may pick the nearest size it supports: true adapts (and reports the size it got),
  // false makes open() fail naming both sizes.
  bool accept_other_size = true;
  std::uint32_t buffers = 4;  // mmap buffers requested (the driver may grant fewer; >= 2 needed)

  // Controls; unset leaves the camera's own (usually automatic) setting. Setting exposure or
  // white balance also turns the matching automatic mode off. Values outside the range the
  // driver reports make open() fail: the camera is never commanded outside its limits.
  std::optional<std::int32_t> exposure;       // V4L2_CID_EXPOSURE_ABSOLUTE, units of 100 us
  std::optional<std::int32_t> gain;           // V4L2_CID_GAIN
  std::optional<std::int32_t> white_balance;  // V4L2_CID_WHITE_BALANCE_TEMPERATURE, kelvin

  // Faults. A stream without a good frame for watchdog_ms counts as frozen and is reopened.
  std::uint32_t watchdog_ms = 2000;
  std::uint32_t reopen_backoff_ms = 100;       // first wait before a reopen; doubles per failure
  std::uint32_t reopen_backoff_max_ms = 5000;  // cap of that wait
  std::uint32_t usb_reset_after = 3;           // K failed reopens -> USB reset; 0 never resets
  std::uint32_t max_recovery_attempts = 0;     // reopens before Failed; 0 tries forever
  // A buffer timestamp older than this (or in the future, or not CLOCK_MONOTONIC) is replaced by
  // the dequeue time and counted as timestamp_fallbacks.
  std::uint32_t max_timestamp_age_ms = 2000;
  // MJPEG with libjpeg warnings (e.g. premature end of data: a truncated frame, half grey) is
  // rejected as a decode error; false accepts such frames.
  bool mjpeg_strict = true;

  // The wide pair's calibration (camera.rectification), shared by the left and right blocks (or
  // the side-by-side one); null: the images are passed on as the cameras deliver them. A
  // StereoGrabber over cameras that carry one rectifies every pair.
  std::shared_ptr<const calib::StereoCalibration> rectification;

  // Every problem, each naming its field ("camera 'left': fps: 0 is not in (0, 1000]"); empty
  // when the configuration is usable.
  std::vector<std::string> validate() const;
};

}  // namespace saccade::camera
