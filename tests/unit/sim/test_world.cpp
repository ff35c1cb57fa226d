#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "geometry/stereo_match.h"
#include "sim/world.h"

namespace saccade::sim {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

const std::filesystem::path kVirtual = std::filesystem::path(SACCADE_DATA_DIR) / "virtual_scene.yaml";
const std::filesystem::path kScenes = std::filesystem::path(SACCADE_SOURCE_DIR) / "config/scenes";

std::string plateScene(const std::string& targets, double noise = 0, const std::string& extra = "") {
  return "name: t\nroom:\n  panorama: pmndrs_hall.exr\nsample: box.png\ntargets:\n" + targets +
         "noise_sigma: " + std::to_string(noise) + "\n" + extra;
}

// Pixels where two renders differ (the plate that one of them lacks).
cv::Mat diffMask(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d, g, m;
  cv::absdiff(a, b, d);
  cv::cvtColor(d, g, cv::COLOR_BGR2GRAY);
  cv::threshold(g, m, 25, 255, cv::THRESH_BINARY);
  return m;
}

Vector2d centroid(const cv::Mat& mask) {
  const cv::Moments mo = cv::moments(mask, true);
  return {mo.m10 / mo.m00, mo.m01 / mo.m00};
}

// Centroid weighted by how much of each pixel a plate of colour p covers over background bg.
Vector2d coverageCentroid(const cv::Mat& img, const cv::Mat& bg, const cv::Vec3d& p) {
  double sw = 0, sx = 0, sy = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3d i(img.at<cv::Vec3b>(y, x)), b(bg.at<cv::Vec3b>(y, x));
      const cv::Vec3d pb = p - b;
      const double den = pb.dot(pb);
      if (den < 900) continue;  // background too close to the plate colour to tell
      const double a = std::clamp((i - b).dot(pb) / den, 0.0, 1.0);
      if (a < 0.02) continue;
      sw += a;
      sx += a * x;
      sy += a * y;
    }
  return {sx / sw, sy / sw};
}

// Area centroid of the first distractor's projected corners.
Vector2d quadCentroid(const World& w, double heading, bool right) {
  const auto& rig = w.stereoRig();
  const geometry::Pose cam = right ? rig.rightInHead() : rig.left_in_head;
  std::vector<cv::Point2f> poly;
  for (const Vector3d& c : w.scene().distractors[0].cornersWorld()) {
    const auto px = rig.intrinsics.project(cam.inverse() * geometry::worldToHead(c, heading));
    poly.emplace_back(static_cast<float>(px->x()), static_cast<float>(px->y()));
  }
  const cv::Moments m = cv::moments(poly);
  return {m.m10 / m.m00, m.m01 / m.m00};
}

PtuSample rest(const geometry::PanTilt& pt) { return {pt.pan_deg, pt.tilt_deg, 0, 0, false, false}; }

double sharpness(const cv::Mat& bgr) {
  cv::Mat g, lap;
  cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  cv::Laplacian(g, lap, CV_32F);
  cv::Scalar mean, sd;
  cv::meanStdDev(lap, mean, sd);
  return sd[0] * sd[0];
}

struct Case {
  double az, el, dist, heading;
};

TEST(WorldRender, PlateAppearsAtThePredictedPixelInBothImages) {
  const World empty(parseScene(plateScene("  []\n"), kVirtual));
  for (const Case& c :
       {Case{0, 0, 3, 0}, Case{20, 10, 2.5, 0}, Case{-30, -15, 4, 0}, Case{100, 5, 3, 90}, Case{-100, 12, 2.2, 270}}) {
    const std::string yaml =
        plateScene("  []\ndistractors:\n  - {color: [255, 0, 255], width_m: 0.3, height_m: 0.3, azimuth_deg: " +
                   std::to_string(c.az) + ", elevation_deg: " + std::to_string(c.el) +
                   ", distance_m: " + std::to_string(c.dist) + "}\n");
    const World w(parseScene(yaml, kVirtual));
    cv::Mat l0, r0, l1, r1;
    empty.renderStereo(c.heading, 0, l0, r0);
    w.renderStereo(c.heading, 0, l1, r1);
    const Vector3d p_head = geometry::worldToHead(w.scene().distractors[0].centreWorld(), c.heading);
    const auto predicted = geometry::projectStereo(w.stereoRig(), p_head);
    ASSERT_TRUE(predicted);
    const Vector2d ml = centroid(diffMask(l0, l1)), mr = centroid(diffMask(r0, r1));
    EXPECT_NEAR(ml.x(), predicted->left.x(), 1.0) << c.az;
    EXPECT_NEAR(ml.y(), predicted->left.y(), 1.0) << c.az;
    EXPECT_NEAR(mr.x(), predicted->right.x(), 1.0) << c.az;
    EXPECT_NEAR(mr.y(), predicted->right.y(), 1.0) << c.az;
    // Disparity: f b / Z in the left camera; the binary centroids are good to a pixel, the
    // sub-pixel epipolar match of the plate's patch to a fraction of one.
    const double z = (w.stereoRig().left_in_head.inverse() * p_head).z();
    const double expected_d = w.stereoRig().intrinsics.fx * 0.12 / z;
    EXPECT_NEAR(predicted->disparity(), expected_d, 1e-9);
    EXPECT_NEAR(ml.x() - mr.x(), expected_d, 1.0) << c.az;
    // Sub-pixel: the anti-aliased coverage of the plate, recovered from the colour mix.
    const Vector2d cl = coverageCentroid(l1, l0, cv::Vec3d(255, 0, 255));
    const Vector2d cr = coverageCentroid(r1, r0, cv::Vec3d(255, 0, 255));
    // Against the area centroid of the projected corners (which perspective moves off the projected
    // centre by up to 0.7 px here: a wide-angle lens stretches off-axis plates).
    EXPECT_NEAR((cl - quadCentroid(w, c.heading, false)).norm(), 0, 0.25) << c.az;
    EXPECT_NEAR((cr - quadCentroid(w, c.heading, true)).norm(), 0, 0.25) << c.az;
    EXPECT_NEAR(cl.x() - cr.x(), expected_d, 0.25) << c.az;
    // Ground truth agrees with what was drawn.
    const auto plates = w.platesInWide(c.heading);
    ASSERT_EQ(plates.size(), 1u);
    EXPECT_NEAR((plates[0].centre - predicted->left).norm(), 0, 1e-9);
    EXPECT_NEAR(plates[0].visible_fraction, 1.0, 1e-6);
  }
}

TEST(WorldRender, PanoramaIsAtInfinity) {
  const World w(parseScene(plateScene("  []\n", 0), kVirtual));
  cv::Mat l, r;
  w.renderStereo(0, 0, l, r);
  cv::Mat diff;
  cv::absdiff(l, r, diff);
  EXPECT_EQ(cv::countNonZero(diff.reshape(1)), 0);  // no parallax without plates
}

TEST(WorldRender, TelephotoAimedByStereoAndInverseKinematicsIsCentred) {
  const std::string target =
      "  - {image: box.png, width_m: 0.45, azimuth_deg: 15, elevation_deg: -5, distance_m: 2.8}\n";
  const World w(parseScene(plateScene(target, 2.0), kVirtual));
  const World empty(parseScene(plateScene("  []\n", 2.0), kVirtual));
  cv::Mat left, right, lg, rg;
  w.renderStereo(0, 0, left, right);
  cv::cvtColor(left, lg, cv::COLOR_BGR2GRAY);
  cv::cvtColor(right, rg, cv::COLOR_BGR2GRAY);
  // The candidate region: the plate's footprint in the left image.
  const auto plates = w.platesInWide(0);
  ASSERT_EQ(plates.size(), 1u);
  const cv::Rect region(plates[0].bbox);
  const auto match = geometry::matchDisparity(lg, rg, region);
  ASSERT_TRUE(match) << geometry::toString(match.error());
  const double expected_d = w.stereoRig().disparityFromDepth(plates[0].depth_m);
  EXPECT_NEAR(match->disparity, expected_d, 0.5);
  EXPECT_TRUE(match->ok);
  const Vector2d centre(region.x + 0.5 * (region.width - 1), region.y + 0.5 * (region.height - 1));
  const auto p = geometry::triangulate(w.stereoRig(), centre, match->disparity);
  ASSERT_TRUE(p);
  EXPECT_LT((*p - w.scene().targets[0].centreWorld()).norm(), 0.08);
  const auto pt = w.ptuKinematics().inverse(*p);
  ASSERT_TRUE(pt);
  cv::Mat tele, tele0;
  w.renderTelephoto(rest(*pt), 0, 0, tele);
  empty.renderTelephoto(rest(*pt), 0, 0, tele0);
  const cv::Mat mask = diffMask(tele, tele0);
  const cv::Rect box = cv::boundingRect(mask);
  const Vector2d c(box.x + 0.5 * box.width, box.y + 0.5 * box.height);
  const double width = tele.cols;
  EXPECT_NEAR(c.x(), 0.5 * width, 0.02 * width);
  EXPECT_NEAR(c.y(), 0.5 * tele.rows, 0.02 * width);
  EXPECT_GT(box.width, 0.5 * width);  // the plate is large in the frame (about 0.45 m at 2.8 m)
  EXPECT_EQ(w.telephotoSees(*pt, 0).target, 0);
}

TEST(WorldRender, BlurDecaysAfterTheStop) {
  SimHead head(parseScene(
      plateScene("  - {image: box.png, width_m: 0.45, azimuth_deg: 25, elevation_deg: 5, distance_m: 3}\n", 0),
      kVirtual));
  const auto pt = head.world().pointAt(head.world().scene().targets[0].centreWorld(), 0);
  ASSERT_TRUE(pt);
  head.ptu().commandTarget(pt->pan_deg, pt->tilt_deg, 0);
  const double t_end = head.ptu().arrivalTime();
  cv::Mat img;
  std::vector<double> blur, sharp;
  for (double dt : {-0.1, 0.02, 0.15, 0.4, 1.0}) {
    const RenderStats st = head.grabTelephoto(t_end + dt, img);
    blur.push_back(st.blur_px);
    sharp.push_back(sharpness(img));
    std::printf("t_end %+.2f s: blur %.1f px, sharpness %.1f\n", dt, st.blur_px, sharp.back());
  }
  cv::Mat settled;
  head.world().renderTelephoto(rest(*pt), 0, 99, settled);
  const double sharp_rest = sharpness(settled);
  EXPECT_GT(blur[0], 50);  // slewing: heavily blurred
  EXPECT_GT(blur[1], 5);   // ringing right after the stop
  for (std::size_t i = 2; i < blur.size(); ++i) {
    EXPECT_LT(blur[i], blur[i - 1]) << i;
    EXPECT_GT(sharp[i], sharp[i - 1]) << i;
  }
  EXPECT_LT(blur.back(), 0.5);  // after the paper's 1 s it is sharp
  EXPECT_NEAR(sharp.back(), sharp_rest, 0.1 * sharp_rest);
  EXPECT_LT(sharp[1], 0.7 * sharp_rest);
  EXPECT_EQ(head.telephotoSees(t_end + 1.0).target, 0);
}

TEST(WorldGroundTruth, DefaultSceneTargetsDistractorsAndEmptySpace) {
  const World w(loadScene(kScenes / "default.yaml"));
  for (std::size_t i = 0; i < w.scene().targets.size(); ++i) {
    const Plate& p = w.scene().targets[i];
    const double h = w.bestViewFor(p);
    const auto pt = w.pointAt(p.centreWorld(), h);
    ASSERT_TRUE(pt);
    const Sighting s = w.telephotoSees(*pt, h);
    EXPECT_EQ(s.target, static_cast<int>(i));
    EXPECT_EQ(s.distractor, -1);
    bool listed = false;
    for (const auto& pi : s.plates)
      if (pi.kind == PlateKind::kTarget && pi.index == static_cast<int>(i)) listed = pi.visible_fraction > 0.95;
    EXPECT_TRUE(listed) << i;
    // Every target is in its view's wide image.
    bool in_wide = false;
    for (const auto& pi : w.platesInWide(h))
      in_wide |= pi.kind == PlateKind::kTarget && pi.index == static_cast<int>(i);
    EXPECT_TRUE(in_wide);
  }
  const Plate& d = w.scene().distractors[2];
  const auto pd = w.pointAt(d.centreWorld(), w.bestViewFor(d));
  ASSERT_TRUE(pd);
  const Sighting sd = w.telephotoSees(*pd, w.bestViewFor(d));
  EXPECT_EQ(sd.target, -1);
  EXPECT_EQ(sd.distractor, 2);
  const Sighting none = w.telephotoSees({0, 55}, 0);  // the ceiling
  EXPECT_EQ(none.target, -1);
  EXPECT_EQ(none.distractor, -1);
}

TEST(WorldGroundTruth, AVerifiedPartialViewCountsAsTheTargetItsOutlineCentreIsOn) {
  // The telephoto aimed beyond a corner of target 0: its axis misses the plate and less than half
  // of the plate is in the frame, so an unverified look saw no target; a verified outline whose
  // centre lies on the plate's visible corner counts as target 0 (issue 14).
  const World w(loadScene(kScenes / "default.yaml"));
  const Plate& p = w.scene().targets[0];
  const double h = w.bestViewFor(p);
  const auto corners = p.cornersWorld();
  const Eigen::Vector3d c = p.centreWorld();
  const Eigen::Vector3d aim = corners[0] + (corners[0] - c) * 0.45;
  const auto pt = w.pointAt(aim, h);
  ASSERT_TRUE(pt);
  EXPECT_EQ(w.telephotoSees(*pt, h).target, -1);
  EXPECT_EQ(w.targetSeen(*pt, h), -1);
  const Eigen::Vector3d on_plate = corners[0] * 0.85 + c * 0.15;
  const auto px = w.scene().head.ptu.projectToTelephoto(*pt, geometry::worldToHead(on_plate, h));
  ASSERT_TRUE(px);
  ASSERT_GT(px->x(), 0);
  ASSERT_LT(px->x(), w.scene().head.ptu.telephoto.width);
  ASSERT_GT(px->y(), 0);
  ASSERT_LT(px->y(), w.scene().head.ptu.telephoto.height);
  EXPECT_EQ(w.judgeVerified(*pt, h, cv::Point2f(static_cast<float>(px->x()), static_cast<float>(px->y()))), 0);
  // An outline centred off every plate is judged as before.
  EXPECT_EQ(w.judgeVerified(*pt, h, cv::Point2f(640, 480)), -1);
}

TEST(WorldRender, DeterministicFromSeedAndFrame) {
  const World a(loadScene(kScenes / "default.yaml"));
  const World b(loadScene(kScenes / "default.yaml"));
  cv::Mat l1, r1, l2, r2, l3, r3;
  a.renderStereo(90, 5, l1, r1);
  b.renderStereo(90, 5, l2, r2);
  EXPECT_EQ(cv::norm(l1, l2, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(r1, r2, cv::NORM_INF), 0);
  a.renderStereo(90, 6, l3, r3);
  cv::Mat d;
  l1.convertTo(d, CV_32F);
  cv::Mat d3;
  l3.convertTo(d3, CV_32F);
  cv::Scalar mean, sd;
  const cv::Mat frame_diff = d - d3;
  cv::meanStdDev(frame_diff.reshape(1), mean, sd);
  // Independent noise of sigma 2 in both frames: the difference has sigma 2 sqrt 2 (a little less
  // where pixels saturate).
  EXPECT_NEAR(sd[0], 2.0 * std::sqrt(2.0), 0.4);
  EXPECT_NEAR(mean[0], 0, 0.1);
}

TEST(WorldRender, LightingPerView) {
  const std::string base = "views: [0, 180]\n";
  const World bright(parseScene(plateScene("  []\n", 0, base + "lighting: [{gain: 1}, {gain: 1}]\n"), kVirtual));
  const World dim(
      parseScene(plateScene("  []\n", 0, base + "lighting: [{gain: 1}, {gain: 0.5, offset: 4}]\n"), kVirtual));
  cv::Mat l1, r1, l2, r2;
  bright.renderStereo(180, 0, l1, r1);
  dim.renderStereo(180, 0, l2, r2);
  EXPECT_NEAR(cv::mean(l2)[1], 0.5 * cv::mean(l1)[1] + 4, 1.0);
  dim.renderStereo(0, 0, l2, r2);
  bright.renderStereo(0, 0, l1, r1);
  EXPECT_EQ(cv::norm(l1, l2, cv::NORM_INF), 0);
}

TEST(WorldRender, WallsRoomHasParallax) {
  const World w(loadScene(kScenes / "office.yaml"));
  cv::Mat l, r, lg, rg;
  w.renderStereo(0, 0, l, r);
  cv::cvtColor(l, lg, cv::COLOR_BGR2GRAY);
  cv::cvtColor(r, rg, cv::COLOR_BGR2GRAY);
  // The front wall is 3.5 m ahead (size_m depth 7): disparity f b / 3.5 = 11 px.
  geometry::MatchParams mp;
  mp.max_disparity = 30;
  const auto m = geometry::matchDisparity(lg, rg, cv::Rect(330, 280, 41, 41), mp);
  ASSERT_TRUE(m) << geometry::toString(m.error());
  const Vector3d ray = w.stereoRig().intrinsics.pixelToRay({350, 300});
  (void)ray;
  EXPECT_NEAR(m->disparity, 320 * 0.12 / 3.5, 0.5);
}

TEST(WorldRender, OffViewHeadingsAndAllScenesRender) {
  for (const char* name : {"default", "office", "lobby", "warehouse"}) {
    const World w(loadScene(kScenes / (std::string(name) + ".yaml")));
    cv::Mat l, r, t;
    const RenderStats st = w.renderStereo(45, 0, l, r);  // between views: maps computed on the fly
    EXPECT_EQ(l.size(), cv::Size(640, 480));
    EXPECT_GT(cv::mean(l)[1], 10) << name;
    (void)st;
    for (std::size_t i = 0; i < w.scene().targets.size(); ++i) {
      const Plate& p = w.scene().targets[i];
      const auto pt = w.pointAt(p.centreWorld(), w.bestViewFor(p));
      ASSERT_TRUE(pt);
      w.renderTelephoto(rest(*pt), w.bestViewFor(p), i, t);
      EXPECT_EQ(t.size(), cv::Size(1280, 960));
      EXPECT_EQ(w.telephotoSees(*pt, w.bestViewFor(p)).target, static_cast<int>(i)) << name << " " << i;
    }
  }
}

}  // namespace
}  // namespace saccade::sim
