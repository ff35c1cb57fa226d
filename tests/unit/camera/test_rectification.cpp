// camera.rectification: parsing and its errors, and the StereoGrabber rectifying with
// precomputed maps (two cameras, one side-by-side device, the V4L2 path from configuration).
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <yaml-cpp/yaml.h>

#include "../calib/calib_test_util.h"
#include "calib/board.h"
#include "calib/stereo_calib.h"
#include "camera/camera_yaml.h"
#include "camera/stereo_grabber.h"
#include "camera_test_util.h"

namespace saccade::camera {
namespace {

using namespace std::chrono_literals;

// The rendered rig's true calibration, rectified.
calib::StereoCalibration trueCalibration() {
  const auto& rig = calib::test::renderedRig();
  calib::StereoCalibration c;
  c.image_size = rig.left.size;
  c.K1 = rig.left.K;
  c.D1 = rig.left.D;
  c.K2 = rig.right.K;
  c.D2 = rig.right.D;
  c.R = rig.R;
  c.T = rig.T;
  calib::rectify(c);
  return c;
}

std::string rigYaml(const calib::StereoCalibration& c, int width = 640, int height = 480) {
  std::string y =
      "left: {device: /dev/video0, width: " + std::to_string(width) + ", height: " + std::to_string(height) +
      "}\nright: {device: /dev/video2, width: " + std::to_string(width) + ", height: " + std::to_string(height) + "}\n";
  return y + rectificationYaml(c, 0);
}

std::string parseError(const std::string& yaml) {
  try {
    parseCameraRig(YAML::Load(yaml), "robot.yaml");
  } catch (const CameraConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(RectificationYaml, WrittenBlockParsesBackExactly) {
  const auto c = trueCalibration();
  const CameraRigConfig rig = parseCameraRig(YAML::Load(rigYaml(c)), "robot.yaml");
  ASSERT_TRUE(rig.rectification);
  ASSERT_EQ(rig.left.rectification, rig.rectification);
  ASSERT_EQ(rig.right->rectification, rig.rectification);
  const auto& p = *rig.rectification;
  EXPECT_EQ(p.image_size, c.image_size);
  EXPECT_EQ(cv::norm(p.K1 - c.K1), 0);
  EXPECT_EQ(cv::norm(p.K2 - c.K2), 0);
  EXPECT_EQ(p.D1, c.D1);
  EXPECT_EQ(p.D2, c.D2);
  EXPECT_EQ(cv::norm(p.R - c.R), 0);
  EXPECT_EQ(cv::norm(p.T - c.T), 0);
  EXPECT_EQ(cv::norm(p.R1 - c.R1), 0);
  EXPECT_EQ(cv::norm(p.P2 - c.P2), 0);
  EXPECT_LT(cv::norm(p.Q - c.Q), 1e-9 * cv::norm(c.Q));  // derived from the projections
}

TEST(RectificationYaml, ErrorsNameTheKeyAndWhere) {
  const auto c = trueCalibration();
  // The size the cameras run at.
  std::string e = parseError(rigYaml(c, 1280, 720));
  EXPECT_NE(e.find("camera.rectification.image_size: 640x480 but the wide cameras are 1280x720"), std::string::npos)
      << e;
  EXPECT_EQ(e.rfind("robot.yaml:", 0), 0u) << e;
  // Not a rotation.
  auto bad = c;
  bad.R1(0, 0) = 1.5;
  e = parseError(rigYaml(bad));
  EXPECT_NE(e.find("camera.rectification.left.rectification: not a rotation"), std::string::npos) << e;
  // A negative focal length.
  bad = c;
  bad.K2(0, 0) = -500;
  e = parseError(rigYaml(bad));
  EXPECT_NE(e.find("camera.rectification.right.camera_matrix: fx and fy must be positive"), std::string::npos) << e;
  // A vertical pair.
  bad = c;
  bad.P2(1, 3) = bad.P2(0, 3);
  bad.P2(0, 3) = 0;
  e = parseError(rigYaml(bad));
  EXPECT_NE(e.find("not a horizontal pair"), std::string::npos) << e;
  // A principal point off the centre, where saccade's pinhole model does not look for it.
  bad = c;
  bad.P1(0, 2) += 10;
  bad.P2(0, 2) += 10;
  e = parseError(rigYaml(bad));
  EXPECT_NE(e.find("camera.rectification.left.projection: the rectified principal point must be the image centre"),
            std::string::npos)
      << e;
  // Distortion of a length OpenCV does not know.
  bad = c;
  bad.D1.resize(6);
  e = parseError(rigYaml(bad));
  EXPECT_NE(e.find("camera.rectification.left.distortion: expected 4 or 5 or 8 or 12 or 14 numbers"), std::string::npos)
      << e;
  // Unknown and missing keys.
  e = parseError(rigYaml(c) + "  baseline: 3\n");
  EXPECT_NE(e.find("camera.rectification.baseline: unknown key"), std::string::npos) << e;
  std::string y = rigYaml(c);
  y.erase(y.find("  translation_m:"));
  e = parseError(y);
  EXPECT_NE(e.find("camera.rectification.translation_m: missing"), std::string::npos) << e;
}

// A camera that always delivers the same image, one frame period apart.
class StillSource final : public FrameSource {
 public:
  StillSource(cv::Mat image, const calib::StereoCalibration* rect = nullptr) : image_(std::move(image)), rect_(rect) {}
  GrabResult grab(Frame& f, std::chrono::milliseconds) override {
    image_.copyTo(f.image);
    f.timestamp_ns = (t_ += 33'333'333);
    f.sequence = seq_++;
    return GrabResult::Ok;
  }
  void requestStop() override {}
  const std::string& lastError() const override { return error_; }
  std::int64_t framePeriodNs() const override { return 33'333'333; }
  const calib::StereoCalibration* rectification() const override { return rect_; }

 private:
  cv::Mat image_;
  const calib::StereoCalibration* rect_;
  std::int64_t t_ = 0;
  std::uint64_t seq_ = 0;
  std::string error_;
};

std::int64_t fixedClock() { return 0; }

cv::Mat bgr(const cv::Mat& grey) {
  cv::Mat out;
  cv::cvtColor(grey, out, cv::COLOR_GRAY2BGR);
  return out;
}

TEST(RectifyingGrabber, EqualsRemapWithFloatMaps) {
  const auto c = trueCalibration();
  const cv::Mat l = test::resized(test::stuff(), 640, 480), r = l.clone();
  StillSource left(l), right(r);
  StereoGrabber stereo(left, right, fixedClock);
  EXPECT_FALSE(stereo.rectifying());
  stereo.setRectification(c);
  EXPECT_TRUE(stereo.rectifying());
  StereoFrame sf;
  ASSERT_EQ(stereo.grab(sf, 1s), GrabResult::Ok) << stereo.lastError();
  const uchar* buffer = sf.left.image.data;
  cv::Mat m1, m2, want;
  cv::initUndistortRectifyMap(c.K1, c.D1, c.R1, c.P1, c.image_size, CV_32FC1, m1, m2);
  cv::remap(l, want, m1, m2, cv::INTER_LINEAR);
  EXPECT_LT(test::meanAbsDiff(sf.left.image, want), 1.0);
  cv::initUndistortRectifyMap(c.K2, c.D2, c.R2, c.P2, c.image_size, CV_32FC1, m1, m2);
  cv::remap(r, want, m1, m2, cv::INTER_LINEAR);
  EXPECT_LT(test::meanAbsDiff(sf.right.image, want), 1.0);
  EXPECT_GT(test::meanAbsDiff(sf.left.image, l), 5.0);  // it did change the image
  ASSERT_EQ(stereo.grab(sf, 1s), GrabResult::Ok);
  EXPECT_EQ(sf.left.image.data, buffer) << "the second pair reuses the output buffers";
}

// A rendered board through the distorted cameras: after the grabber, matching corners share a row.
TEST(RectifyingGrabber, RenderedBoardCornersShareRows) {
  const auto& rig = calib::test::renderedRig();
  const auto c = trueCalibration();
  double raw_mean = 0, mean = 0, max = 0;
  int n = 0, views = 0;
  for (const auto& pose : calib::test::RenderedRig::poses()) {
    if (views == 4) break;
    const auto [l, r] = rig.render(pose, 50 + static_cast<unsigned>(views));
    StillSource left(bgr(l)), right(bgr(r));
    StereoGrabber stereo(left, right, fixedClock);
    stereo.setRectification(c);
    StereoFrame sf;
    ASSERT_EQ(stereo.grab(sf, 1s), GrabResult::Ok) << stereo.lastError();
    const auto d = calib::Detector::Classic;  // fast; cornerSubPix is accurate enough here
    auto cl = calib::findBoard(sf.left.image, rig.board, d), cr = calib::findBoard(sf.right.image, rig.board, d);
    auto rl = calib::findBoard(l, rig.board, d), rr = calib::findBoard(r, rig.board, d);
    ASSERT_TRUE(cl && cr && rl && rr);
    calib::alignCornerOrder(*cl, *cr);
    calib::alignCornerOrder(*rl, *rr);
    for (std::size_t i = 0; i < cl->size(); ++i) {
      const double dy = std::abs((*cl)[i].y - (*cr)[i].y);
      mean += dy;
      max = std::max(max, dy);
      raw_mean += std::abs((*rl)[i].y - (*rr)[i].y);
      ++n;
    }
    ++views;
  }
  mean /= n;
  raw_mean /= n;
  std::printf("grabber: vertical disparity of matched corners, raw mean %.3f px; rectified mean %.3f max %.3f px\n",
              raw_mean, mean, max);
  EXPECT_GT(raw_mean, 2.0) << "the unrectified pair is visibly off";
  EXPECT_LT(mean, 0.2);
  EXPECT_LT(max, 0.5);
}

TEST(RectifyingGrabber, SideBySideDeviceFromItsSource) {
  const auto c = trueCalibration();
  const cv::Mat half = test::resized(test::stuff(), 640, 480);
  cv::Mat both;
  cv::hconcat(half, half, both);
  StillSource sbs(both, &c);
  StereoGrabber stereo(sbs, fixedClock);
  EXPECT_TRUE(stereo.rectifying()) << "the source's calibration is used";
  StereoFrame sf;
  ASSERT_EQ(stereo.grab(sf, 1s), GrabResult::Ok) << stereo.lastError();
  cv::Mat m1, m2, want;
  cv::initUndistortRectifyMap(c.K2, c.D2, c.R2, c.P2, c.image_size, CV_32FC1, m1, m2);
  cv::remap(half, want, m1, m2, cv::INTER_LINEAR);
  EXPECT_LT(test::meanAbsDiff(sf.right.image, want), 1.0);
}

TEST(RectifyingGrabber, SizeMismatchFailsNamingBothSizes) {
  auto c = trueCalibration();
  StillSource left(test::resized(test::stuff(), 320, 240)), right(test::resized(test::stuff(), 320, 240));
  StereoGrabber stereo(left, right, fixedClock);
  stereo.setRectification(c);
  StereoFrame sf;
  EXPECT_EQ(stereo.grab(sf, 1s), GrabResult::Failed);
  EXPECT_NE(stereo.lastError().find("calibrated at 640x480 but the left image is 320x240"), std::string::npos)
      << stereo.lastError();
}

// The daemon's path: V4L2 cameras built from a configuration with camera.rectification.
TEST(RectifyingGrabber, V4L2CamerasFromConfigurationRectify) {
  const auto c = trueCalibration();
  const CameraRigConfig rig = parseCameraRig(YAML::Load(rigYaml(c)), "robot.yaml");
  fake::FakeKernel kernel;
  kernel.addDevice(test::spec("/dev/video0"));
  kernel.addDevice(test::spec("/dev/video2"));
  V4L2Camera left(rig.left, kernel), right(*rig.right, kernel);
  for (V4L2Camera* cam : {&left, &right}) {
    ASSERT_EQ(cam->open(), 0) << cam->lastError();
    ASSERT_EQ(cam->start(), 0);
  }
  StereoGrabber stereo(left, right, [&] { return kernel.monotonicNs(); });
  EXPECT_TRUE(stereo.rectifying());
  StereoFrame sf;
  ASSERT_EQ(stereo.grab(sf, 1s), GrabResult::Ok) << stereo.lastError();
  EXPECT_EQ(sf.left.image.size(), cv::Size(640, 480));
  cv::Mat m1, m2, want;
  cv::initUndistortRectifyMap(c.K1, c.D1, c.R1, c.P1, c.image_size, CV_32FC1, m1, m2);
  const cv::Mat scene = test::resized(test::stuff(), 640, 480);
  cv::remap(scene, want, m1, m2, cv::INTER_LINEAR);
  EXPECT_LT(test::meanAbsDiff(sf.left.image, want), 6.0) << "the fake camera's MJPEG frame of its scene, rectified";
}

}  // namespace
}  // namespace saccade::camera
