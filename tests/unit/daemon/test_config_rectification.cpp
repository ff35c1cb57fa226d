// camera.rectification in the daemon's configuration: config/robot.yaml with the block that
// `saccade-calib stereo` writes; head.wide follows it, and contradicting it is refused.
#include <cmath>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "calib/stereo_calib.h"
#include "camera/camera_yaml.h"
#include "config/config.h"

namespace saccade::daemon {
namespace {

std::string robotYaml() {
  std::ifstream in(std::string(SACCADE_SOURCE_DIR) + "/config/robot.yaml");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

calib::StereoCalibration calibration() {
  calib::StereoCalibration c;
  c.image_size = {640, 480};
  c.K1 = c.K2 = cv::Matx33d(530, 0, 320, 0, 530, 240, 0, 0, 1);
  c.D1 = c.D2 = {-0.2, 0.05, 0, 0, 0};
  cv::Rodrigues(cv::Vec3d(0, 0.01, 0), c.R);
  c.T = {-0.09, 0, 0};
  calib::rectify(c);
  return c;
}

// robot.yaml with the rectification block in its camera: section and its head.wide block replaced.
std::string withRectification(const std::string& wide) {
  std::string text = robotYaml();
  const auto cam = text.find("\ncamera:\n");
  EXPECT_NE(cam, std::string::npos);
  text.insert(cam + 9, camera::rectificationYaml(calibration(), 2));
  const std::string from =
      "  wide:\n"
      "    hfov_deg: 90                      # horizontal field of view of both wide cameras\n"
      "    baseline_m: 0.12                  # left-to-right optical centre distance\n";
  const auto w = text.find(from);
  EXPECT_NE(w, std::string::npos) << "robot.yaml's head.wide lines changed";
  text.replace(w, from.size(), wide);
  return text;
}

TEST(ConfigRectification, HeadWideFollowsTheCalibration) {
  const Config c = parseConfig(withRectification(""), "robot.yaml", SACCADE_SOURCE_DIR "/config");
  ASSERT_TRUE(c.camera.rig.rectification);
  EXPECT_NEAR(c.head.baseline_m, 0.09, 1e-9);
  const auto& r = *c.camera.rig.rectification;
  EXPECT_NEAR(c.head.wide_hfov_deg, 2 * std::atan(320.0 / r.P1(0, 0)) * 180 / M_PI, 1e-9);
  EXPECT_EQ(c.camera.rig.left.rectification, c.camera.rig.rectification);
}

TEST(ConfigRectification, ContradictingHeadWideIsRefused) {
  try {
    parseConfig(withRectification("  wide:\n    baseline_m: 0.12\n"), "robot.yaml", SACCADE_SOURCE_DIR "/config");
    FAIL() << "accepted a baseline that contradicts the calibration";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("head.wide.baseline_m: 0.120000 disagrees with camera.rectification's baseline"),
              std::string::npos)
        << m;
  }
  // Agreeing values may stay.
  EXPECT_NO_THROW(
      parseConfig(withRectification("  wide:\n    baseline_m: 0.0901\n"), "robot.yaml", SACCADE_SOURCE_DIR "/config"));
}

}  // namespace
}  // namespace saccade::daemon
