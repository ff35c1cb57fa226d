// CameraConfig::validate names every bad field.
#include <gtest/gtest.h>

#include "camera/camera_config.h"

namespace saccade::camera {
namespace {

bool mentions(const std::vector<std::string>& problems, const std::string& field) {
  for (const auto& p : problems) {
    if (p.find(field + ":") != std::string::npos) return true;
  }
  return false;
}

TEST(CameraConfig, DefaultsWithADeviceAreValid) {
  CameraConfig c;
  c.device = "/dev/v4l/by-id/x";
  EXPECT_TRUE(c.validate().empty());
}

TEST(CameraConfig, EachBadFieldIsNamed) {
  CameraConfig c;
  c.name = "tele";
  EXPECT_TRUE(mentions(c.validate(), "device"));
  c.device = "/dev/video0";
  c.width = 0;
  c.fps = -1;
  c.buffers = 64;
  c.white_balance = 100;
  c.exposure = 0;
  c.reopen_backoff_max_ms = 10;
  const auto p = c.validate();
  for (const char* f : {"width", "fps", "buffers", "white_balance", "exposure", "reopen_backoff_max_ms"}) {
    EXPECT_TRUE(mentions(p, f)) << f;
  }
  EXPECT_NE(p.front().find("camera 'tele'"), std::string::npos);
}

TEST(CameraConfig, WatchdogMustOutlastFrames) {
  CameraConfig c;
  c.device = "/dev/video0";
  c.fps = 5;
  c.watchdog_ms = 500;  // 2.5 frame periods
  EXPECT_TRUE(mentions(c.validate(), "watchdog_ms"));
  c.watchdog_ms = 600;
  EXPECT_TRUE(c.validate().empty());
}

TEST(CameraConfig, YuyvNeedsEvenWidth) {
  CameraConfig c;
  c.device = "/dev/video0";
  c.format = PixelFormat::Yuyv;
  c.width = 641;
  EXPECT_TRUE(mentions(c.validate(), "width"));
}

}  // namespace
}  // namespace saccade::camera
