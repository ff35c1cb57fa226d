// CameraConfig::validate names every bad field.
#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>

#include "camera/camera_config.h"
#include "camera/camera_yaml.h"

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

TEST(CameraYaml, RobotTemplateParses) {
  const YAML::Node root = YAML::LoadFile(std::string(SACCADE_SOURCE_DIR) + "/config/robot.yaml");
  const CameraRigConfig rig = parseCameraRig(root["camera"], "robot.yaml");
  EXPECT_FALSE(rig.side_by_side);
  EXPECT_NE(rig.left.device.find("/dev/v4l/by-id/"), std::string::npos);
  EXPECT_EQ(rig.left.name, "left");
  ASSERT_TRUE(rig.right);
  ASSERT_TRUE(rig.tele);
  EXPECT_EQ(rig.tele->name, "tele");
  EXPECT_TRUE(rig.left.validate().empty());
}

TEST(CameraYaml, EveryKeyAndSideBySide) {
  const YAML::Node n = YAML::Load(R"(
side_by_side: true
frame_pool: 8
left:
  device: /dev/v4l/by-path/pci-0000:00:14.0-usb-0:2:1.0-video-index0
  width: 1280
  height: 480
  fps: 15
  format: yuyv
  buffers: 6
  accept_other_size: false
  exposure: 100
  gain: 4
  white_balance: 5000
  watchdog_ms: 1500
  reopen_backoff_ms: 50
  reopen_backoff_max_ms: 2000
  usb_reset_after: 5
  max_recovery_attempts: 20
  max_timestamp_age_ms: 1000
  mjpeg_strict: false
)");
  const CameraRigConfig rig = parseCameraRig(n, "t.yaml");
  EXPECT_TRUE(rig.side_by_side);
  EXPECT_FALSE(rig.right);
  EXPECT_EQ(rig.left.width, 1280u);
  EXPECT_EQ(rig.left.format, PixelFormat::Yuyv);
  EXPECT_EQ(rig.left.buffers, 6u);
  EXPECT_FALSE(rig.left.accept_other_size);
  EXPECT_EQ(rig.left.exposure, 100);
  EXPECT_EQ(rig.left.white_balance, 5000);
  EXPECT_EQ(rig.left.usb_reset_after, 5u);
  EXPECT_EQ(rig.left.max_recovery_attempts, 20u);
  EXPECT_FALSE(rig.left.mjpeg_strict);
}

std::string errorOf(const char* yaml) {
  try {
    parseCameraRig(YAML::Load(yaml), "t.yaml");
  } catch (const CameraConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(CameraYaml, ErrorsNamePositionAndKey) {
  EXPECT_EQ(errorOf("left: {device: /dev/video0}\nright: {device: /dev/video1, fsp: 30}"),
            "t.yaml:2:30: camera.right.fsp: unknown key");
  EXPECT_NE(errorOf("left: {device: /dev/video0, format: h264}\nright: {device: /dev/video1}")
                .find("camera.left.format: 'h264' is not one of mjpeg, yuyv"),
            std::string::npos);
  EXPECT_NE(errorOf("left: {device: /dev/video0, width: -4}\nright: {device: /dev/video1}").find("camera.left.width"),
            std::string::npos);
  EXPECT_NE(errorOf("left: {device: /dev/video0, fps: 0}\nright: {device: /dev/video1}").find("fps: 0"),
            std::string::npos);
  EXPECT_NE(errorOf("left: {device: /dev/video0}").find("camera.right: missing"), std::string::npos);
  EXPECT_NE(errorOf("side_by_side: true\nleft: {device: /dev/video0, width: 641}").find("even width"),
            std::string::npos);
}

}  // namespace
}  // namespace saccade::camera
