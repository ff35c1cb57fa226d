// drivers.camera: webcam (drivers/camera/webcam.h): the virtual telephoto is the webcam's frame seen from
// its optical centre at the PTU's pose, pointed by the same kinematics the search uses.
#include <cmath>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "camera/webcam.h"
#include "config/config.h"
#include "verify/verifier.h"

namespace saccade::daemon {
namespace {

std::string data(const std::string& name) { return std::string(SACCADE_DATA_DIR) + "/" + name; }

using camera::makeWebcamTele;
using camera::teleToWide;
using camera::WebcamFrame;
using camera::webcamGeometry;
using camera::WebcamGeometry;

camera::WebcamOptics webcamConfig(double wide_hfov, double tele_hfov) {
  camera::WebcamOptics o;
  o.wide_hfov_deg = wide_hfov;
  o.tele_hfov_deg = tele_hfov;
  return o;
}

// Where the search would point the PTU for a wide pixel (at 3 m; any distance gives the same).
geometry::PanTilt pointAt(const WebcamGeometry& g, const Eigen::Vector2d& px, double distance_m = 3.0) {
  const Eigen::Vector3d ray = g.rig.intrinsics.pixelToRay(px).normalized() * distance_m;
  const auto pt = g.kinematics.inverse(g.rig.left_in_head * ray);
  EXPECT_TRUE(pt.has_value());
  return pt.value_or(geometry::PanTilt{});
}

Eigen::Vector2d apply(const cv::Matx33d& h, double u, double v) {
  const cv::Vec3d p = h * cv::Vec3d(u, v, 1);
  return {p[0] / p[2], p[1] / p[2]};
}

TEST(Webcam, TheTelephotoCentreIsWhereTheSearchPointsIt) {
  const WebcamGeometry g = webcamGeometry(webcamConfig(70, 20), {640, 480});
  const auto& t = g.kinematics.telephoto;
  for (const Eigen::Vector2d& px :
       {Eigen::Vector2d(319.5, 239.5), Eigen::Vector2d(100, 60), Eigen::Vector2d(600, 400)}) {
    const geometry::PanTilt pt = pointAt(g, px);
    const Eigen::Vector2d centre = apply(teleToWide(g, pt), t.cx, t.cy);
    EXPECT_NEAR(centre.x(), px.x(), 1e-6) << px.transpose();
    EXPECT_NEAR(centre.y(), px.y(), 1e-6) << px.transpose();
    // The distance does not matter: the virtual telephoto turns about the webcam's centre.
    const geometry::PanTilt far = pointAt(g, px, 30.0);
    EXPECT_NEAR(far.pan_deg, pt.pan_deg, 1e-9);
    EXPECT_NEAR(far.tilt_deg, pt.tilt_deg, 1e-9);
  }
  // Up in the image is up for the PTU, right is right.
  EXPECT_GT(pointAt(g, {600, 240}).pan_deg, 10);
  EXPECT_GT(pointAt(g, {320, 20}).tilt_deg, 10);
  // The telephoto's field: its frame spans tan(10 deg) / tan(35 deg) of the webcam's width.
  const cv::Matx33d h = teleToWide(g, {0, 0});
  const double span = apply(h, t.width - 1, t.cy).x() - apply(h, 0, t.cy).x();
  EXPECT_NEAR(span, 639.0 * std::tan(10 * M_PI / 180) / std::tan(35 * M_PI / 180), 0.5);
}

// On a real photo: pointed at the box the verifier found in the whole frame, the virtual
// telephoto shows it, enlarged, near its centre; pointed 25 degrees away it does not.
TEST(Webcam, TheVirtualTelephotoVerifiesWhatItIsPointedAt) {
  cv::Mat wide = cv::imread(data("box_in_scene.png"), cv::IMREAD_COLOR);
  ASSERT_FALSE(wide.empty());
  auto made = verify::Verifier::fromFile(data("box.png"));
  ASSERT_TRUE(made.ok()) << made.error();
  verify::Verifier verifier = std::move(made).value();
  const verify::Verdict whole = verifier.verify(wide);
  ASSERT_TRUE(whole.is_target);
  const cv::Point2f c = (whole.quad[0] + whole.quad[1] + whole.quad[2] + whole.quad[3]) * 0.25f;

  const WebcamGeometry g = webcamGeometry(webcamConfig(60, 30), wide.size());
  auto shared = std::make_shared<WebcamFrame>();
  hal::PoseSlot pose;
  auto tele = makeWebcamTele(g, shared, pose);
  auto view = [&](const geometry::PanTilt& pt) {
    {
      std::lock_guard lock(pose.mutex);
      pose.sample.pan_deg = pt.pan_deg;
      pose.sample.tilt_deg = pt.tilt_deg;
    }
    {
      std::lock_guard lock(shared->mutex);
      wide.copyTo(shared->bgr);
      ++shared->stamp_ns;  // a new webcam frame
    }
    cv::Mat out;
    std::int64_t stamp = 0;
    EXPECT_EQ(tele->grab(out, stamp, hal::Ms(100)), camera::GrabResult::Ok);
    EXPECT_EQ(stamp, shared->stamp_ns);
    return out;
  };

  const geometry::PanTilt at = pointAt(g, {c.x, c.y});
  const cv::Mat close = view(at);
  ASSERT_EQ(close.size(), wide.size());
  const verify::Verdict v = verifier.verify(close);
  EXPECT_TRUE(v.is_target) << verify::toString(v.reason) << ", " << v.inliers << " inliers";
  const cv::Point2f vc = (v.quad[0] + v.quad[1] + v.quad[2] + v.quad[3]) * 0.25f;
  EXPECT_NEAR(vc.x, 0.5f * close.cols, 0.1f * close.cols);
  EXPECT_NEAR(vc.y, 0.5f * close.rows, 0.1f * close.rows);
  // Enlarged: the box spans about twice as many pixels (tan 30 / tan 15 = 2.15).
  EXPECT_GT(cv::norm(v.quad[1] - v.quad[0]), 1.8 * cv::norm(whole.quad[1] - whole.quad[0]));

  const cv::Mat away = view({at.pan_deg + 25, at.tilt_deg});
  EXPECT_FALSE(verifier.verify(away).is_target);

  // No newer frame: the grab waits, then times out; a stop ends a wait at once.
  cv::Mat out;
  std::int64_t stamp = 0;
  EXPECT_EQ(tele->grab(out, stamp, hal::Ms(20)), camera::GrabResult::Timeout);
  tele->requestStop();
  EXPECT_EQ(tele->grab(out, stamp, hal::Ms(1000)), camera::GrabResult::Stopped);
}

TEST(Webcam, TheConfigurationNamesWhatWebcamModeNeeds) {
  auto refusal = [](const std::string& y) {
    try {
      parseConfig(y, "w.yaml", ".");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const std::string cam = "camera:\n  left: {device: /dev/video0, width: 640, height: 480}\n";
  EXPECT_EQ(refusal("drivers: {camera: webcam, ptu: sim, base: none}\n" + cam), "accepted");
  EXPECT_NE(refusal("drivers: {camera: webcam, ptu: sim, base: none}\n").find("camera.left"), std::string::npos);
  EXPECT_NE(refusal("drivers: {camera: webcam, ptu: canopen, base: none}\n" + cam).find("drivers.ptu"),
            std::string::npos);
  EXPECT_NE(refusal("drivers: {camera: webcam, ptu: sim, base: sim}\n" + cam).find("drivers.base"), std::string::npos);
  EXPECT_NE(refusal("drivers: {camera: webcam, ptu: sim, base: none}\n" + cam +
                    "  tele: {device: /dev/video2, width: 640, height: 480}\n")
                .find("camera.tele: not used with drivers.camera: webcam"),
            std::string::npos);
}

}  // namespace
}  // namespace saccade::daemon
