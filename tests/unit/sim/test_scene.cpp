#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "sim/scene.h"

namespace saccade::sim {
namespace {

const std::filesystem::path kVirtual = std::filesystem::path(SACCADE_DATA_DIR) / "virtual_scene.yaml";

// A valid scene; images resolve against tests/data because the "file" lives there.
std::string good(const std::string& extra_target_line = "", const std::string& tail = "") {
  return "name: test\n"                                                            // 1
         "room:\n"                                                                 // 2
         "  panorama: pmndrs_hall.exr\n"                                           // 3
         "sample: box.png\n"                                                       // 4
         "targets:\n"                                                              // 5
         "  - {image: box.png, width_m: 0.5, azimuth_deg: 10, distance_m: 3.0}\n"  // 6
         + extra_target_line +                                                     // 7
         "distractors:\n"
         "  - {color: [0, 0, 255], width_m: 0.4, height_m: 0.3, azimuth_deg: -20, distance_m: 2.5}\n" +
         tail;
}

SceneError expectError(const std::string& text) {
  try {
    parseScene(text, kVirtual);
  } catch (const SceneError& e) {
    return e;
  }
  ADD_FAILURE() << "scene accepted:\n" << text;
  return SceneError("", 0, "", "");
}

TEST(Scene, BuiltInScenesLoad) {
  for (const char* name : {"default", "office", "lobby", "warehouse"}) {
    const auto path = std::filesystem::path(SACCADE_SOURCE_DIR) / "config/scenes" / (std::string(name) + ".yaml");
    const Scene s = loadScene(path);
    EXPECT_FALSE(s.name.empty());
    EXPECT_FALSE(s.sample.empty()) << name;
    EXPECT_GE(s.targets.size(), 2u) << name;
    EXPECT_EQ(s.lighting.size(), s.views.size());
    for (const Plate& p : s.targets) EXPECT_EQ(p.image.type(), CV_8UC3);
  }
  const Scene d = loadScene(std::filesystem::path(SACCADE_SOURCE_DIR) / "config/scenes/default.yaml");
  EXPECT_EQ(d.targets.size(), 4u);  // one per wall, like the paper's 4 posters
  EXPECT_TRUE(d.hasPanorama());
  EXPECT_EQ(d.panorama.type(), CV_8UC3);  // the EXR was tone-mapped
}

TEST(Scene, ParsesKeysAndDefaults) {
  const Scene s = parseScene(good("", "noise_sigma: 1.5\nseed: 42\nviews: [0, 120, 240]\n"), kVirtual);
  EXPECT_EQ(s.name, "test");
  ASSERT_EQ(s.targets.size(), 1u);
  EXPECT_DOUBLE_EQ(s.targets[0].width_m, 0.5);
  EXPECT_NEAR(s.targets[0].height_m, 0.5 * 223 / 324, 1e-12);  // from the image's aspect
  EXPECT_EQ(s.targets[0].line, 6);
  EXPECT_EQ(s.distractors[0].image.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(s.views.size(), 3u);
  EXPECT_EQ(s.lighting.size(), 3u);
  EXPECT_DOUBLE_EQ(s.noise_sigma, 1.5);
  EXPECT_EQ(s.seed, 42u);
  EXPECT_EQ(s.head.wide.intrinsics.width, 640);
}

TEST(Scene, HeadBlockOverridesCameras) {
  const Scene s = parseScene(good("",
                                  "head:\n  wide: {width: 320, height: 240, hfov_deg: 80, baseline_m: 0.2}\n"
                                  "  telephoto: {hfov_deg: 8, offset_m: [0, -0.05, 0.06]}\n"
                                  "  ptu: {max_velocity_dps: 90, pan_max_deg: 120}\n"),
                             kVirtual);
  EXPECT_EQ(s.head.wide.intrinsics.width, 320);
  EXPECT_NEAR(s.head.wide.intrinsics.horizontalFovDeg(), 80, 1e-9);
  EXPECT_DOUBLE_EQ(s.head.wide.baseline_m, 0.2);
  EXPECT_NEAR(s.head.ptu.telephoto.horizontalFovDeg(), 8, 1e-9);
  EXPECT_DOUBLE_EQ(s.head.ptu.camera_offset.z(), 0.06);
  EXPECT_DOUBLE_EQ(s.head.ptu_limits.max_velocity_dps, 90);
  EXPECT_DOUBLE_EQ(s.head.ptu.limits.pan_max_deg, 120);  // mirrored into the kinematics
}

// The calibrated chain's keys (issue 17): rotation vectors in degrees and the PTU zero; the
// origin keeps the rotation given beside it.
TEST(Scene, HeadBlockCarriesTheCalibratedChain) {
  const Scene s = parseScene(good("",
                                  "head:\n  telephoto: {rotation_deg: [0, 0.8, 0]}\n"
                                  "  ptu: {rotation_deg: [0.5, 0, 0], origin_m: [0.01, -0.1, 0.02], "
                                  "zero_deg: [1.5, -2]}\n"),
                             kVirtual);
  const auto& k = s.head.ptu;
  EXPECT_NEAR(Eigen::AngleAxisd(k.camera_rotation).angle() * 180 / M_PI, 0.8, 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(k.base_in_head.rotation()).angle() * 180 / M_PI, 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(k.base_in_head.translation().z(), 0.02);
  EXPECT_DOUBLE_EQ(k.zero.pan_deg, 1.5);
  EXPECT_DOUBLE_EQ(k.zero.tilt_deg, -2);
  EXPECT_THROW(parseScene(good("", "head:\n  ptu: {zero_deg: [1, 2, 3]}\n"), kVirtual), SceneError);
  EXPECT_THROW(parseScene(good("", "head:\n  telephoto: {rotation_deg: [40, 0, 0]}\n"), kVirtual), SceneError);
  // Without them, the chain is the default one.
  const Scene d = parseScene(good("", ""), kVirtual);
  EXPECT_TRUE(d.head.ptu.unrotatedCamera());
  EXPECT_EQ(d.head.ptu.zero.pan_deg, 0);
}

TEST(Scene, MissingImageNamesFileKeyAndLine) {
  const SceneError e =
      expectError(good("  - {image: no_such_poster.png, width_m: 0.5, azimuth_deg: 0, distance_m: 3}\n"));
  EXPECT_EQ(e.file(), kVirtual.string());
  EXPECT_EQ(e.key(), "targets[1].image");
  EXPECT_EQ(e.line(), 7);
  EXPECT_NE(std::string(e.what()).find("virtual_scene.yaml:7: targets[1].image: image not found"), std::string::npos)
      << e.what();
}

TEST(Scene, UnknownKeyIsRefused) {
  const SceneError e = expectError(good("  - {image: box.png, width_m: 0.5, azimut_deg: 5, distance_m: 3}\n"));
  EXPECT_EQ(e.key(), "targets[1].azimut_deg");
  EXPECT_EQ(e.line(), 7);
  EXPECT_NE(std::string(e.what()).find("unknown key"), std::string::npos);
  const SceneError top = expectError(good("", "lightning: []\n"));
  EXPECT_EQ(top.key(), "lightning");
  EXPECT_EQ(top.line(), 9);
}

TEST(Scene, OutOfRangeValuesAreRefused) {
  const SceneError angle =
      expectError(good("  - {image: box.png, width_m: 0.5, azimuth_deg: 5, elevation_deg: 95, distance_m: 3}\n"));
  EXPECT_EQ(angle.key(), "targets[1].elevation_deg");
  EXPECT_EQ(angle.line(), 7);
  EXPECT_NE(std::string(angle.what()).find("out of range"), std::string::npos);
  const SceneError size = expectError(good("  - {image: box.png, width_m: -0.5, azimuth_deg: 5, distance_m: 3}\n"));
  EXPECT_EQ(size.key(), "targets[1].width_m");
  const SceneError close = expectError(good("  - {image: box.png, width_m: 2, azimuth_deg: 5, distance_m: 0.5}\n"));
  EXPECT_EQ(close.key(), "targets[1].distance_m");
  const SceneError noise = expectError(good("", "noise_sigma: 500\n"));
  EXPECT_EQ(noise.key(), "noise_sigma");
  EXPECT_EQ(noise.line(), 9);
  const SceneError colour = expectError(
      good("", "") + "  - {color: [0, 300, 0], width_m: 0.4, height_m: 0.3, azimuth_deg: 0, distance_m: 2}\n");
  EXPECT_EQ(colour.key(), "distractors[1].color[1]");
}

TEST(Scene, WrongTypesAndStructure) {
  const SceneError num = expectError(good("  - {image: box.png, width_m: wide, azimuth_deg: 5, distance_m: 3}\n"));
  EXPECT_EQ(num.key(), "targets[1].width_m");
  EXPECT_NE(std::string(num.what()).find("must be a number"), std::string::npos);
  const SceneError missing = expectError(good("  - {image: box.png, azimuth_deg: 5, distance_m: 3}\n"));
  EXPECT_EQ(missing.key(), "targets[1].width_m");
  EXPECT_EQ(missing.line(), 7);
  const SceneError target_colour =
      expectError(good("  - {color: [1, 2, 3], width_m: 0.4, height_m: 0.4, azimuth_deg: 5, distance_m: 3}\n"));
  EXPECT_EQ(target_colour.key(), "targets[1].color");
  const SceneError light = expectError(good("", "lighting: [{gain: 1}]\n"));
  EXPECT_EQ(light.key(), "lighting");
  EXPECT_EQ(expectError("name: x\nroom: {}\n").key(), "room");
  EXPECT_EQ(expectError("name: x\nroom:\n  panorama: box.png\n").key(), "room.panorama");  // not 2:1
}

TEST(Scene, SyntaxErrorAndMissingFile) {
  const SceneError syntax = expectError("name: test\nroom: [unclosed\n");
  EXPECT_GE(syntax.line(), 2);
  EXPECT_NE(std::string(syntax.what()).find("YAML syntax error"), std::string::npos);
  try {
    loadScene("/nonexistent/scene.yaml");
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/scene.yaml");
  }
}

TEST(Scene, WallsRoomChecksPlatesAreInside) {
  const std::string walls =
      "name: w\nroom:\n  walls: {front: aloeL.jpg, right: home.jpg, back: leuvenA.jpg, left: building.jpg}\n"
      "  size_m: [4, 4, 2.5]\nsample: box.png\ntargets:\n"
      "  - {image: box.png, width_m: 0.5, azimuth_deg: 0, distance_m: 1.8}\n";
  const Scene s = parseScene(walls, kVirtual);
  EXPECT_FALSE(s.hasPanorama());
  EXPECT_DOUBLE_EQ(s.camera_height_m, 1.25);
  const SceneError out = expectError(walls + "  - {image: box.png, width_m: 0.5, azimuth_deg: 90, distance_m: 3}\n");
  EXPECT_EQ(out.key(), "targets[1]");
  EXPECT_EQ(out.line(), 8);
  EXPECT_EQ(expectError("name: w\nroom:\n  walls: {front: aloeL.jpg}\n  size_m: [4, 4, 2.5]\n").key(),
            "room.walls.right");
}

TEST(Scene, ToneMapsHdrPanoramas) {
  const cv::Mat m = loadSceneImage(std::filesystem::path(SACCADE_DATA_DIR) / "blender_interior.exr");
  ASSERT_FALSE(m.empty());
  EXPECT_EQ(m.type(), CV_8UC3);
  const cv::Scalar mean = cv::mean(m);
  EXPECT_GT(mean[1], 40);  // neither black nor blown out
  EXPECT_LT(mean[1], 220);
  EXPECT_TRUE(loadSceneImage("/nonexistent.exr").empty());
}

}  // namespace
}  // namespace saccade::sim

namespace saccade::sim {
namespace {

bool isGrey(const cv::Mat& bgr) {
  std::vector<cv::Mat> ch;
  cv::split(bgr, ch);
  return cv::norm(ch[0], ch[1], cv::NORM_INF) == 0 && cv::norm(ch[1], ch[2], cv::NORM_INF) == 0;
}

}  // namespace

TEST(Scene, GreySampleAndGreyPlates) {
  // fruits.jpg has colour; grey: true renders its luminance, for a plate and for the sample.
  const std::string grey_target =
      "  - {image: fruits.jpg, grey: true, width_m: 0.5, azimuth_deg: 100, distance_m: 3.0}\n";
  Scene s = parseScene(good(grey_target, "sample_grey: true\n"), kVirtual);
  ASSERT_EQ(s.targets.size(), 2u);
  EXPECT_TRUE(isGrey(s.targets[1].image));
  EXPECT_TRUE(isGrey(s.sample));
  s = parseScene(good("  - {image: fruits.jpg, width_m: 0.5, azimuth_deg: 100, distance_m: 3.0}\n"), kVirtual);
  EXPECT_FALSE(isGrey(s.targets[1].image));
  EXPECT_EQ(s.sample.channels(), 3);
  // Only for image plates, and only true or false.
  SceneError e = expectError(good("", "sample_grey: maybe\n"));
  EXPECT_EQ(e.key(), "sample_grey");
  e = expectError(good("  - {image: box.png, grey: 3, width_m: 0.5, azimuth_deg: 100, distance_m: 3.0}\n"));
  EXPECT_EQ(e.key(), "targets[1].grey");
}

}  // namespace saccade::sim
