#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "geometry/pan_tilt.h"

namespace saccade::geometry {
namespace {

PanTiltKinematics offsetKinematics() {
  PanTiltKinematics k;  // defaults: PTU 10 cm above the head origin, camera 5 cm forward, 4 cm up
  Pose base = Pose::Identity();
  base.translate(Eigen::Vector3d(0.02, -0.10, 0.01));
  base.rotate(rotationYaw(0.01));  // a small calibrated misalignment
  k.base_in_head = base;
  k.camera_offset = {0.015, -0.04, 0.05};
  return k;
}

TEST(PanTilt, ZeroPoseLooksAlongBaseZ) {
  const PanTiltKinematics k;
  const Pose t = k.forward({0, 0});
  EXPECT_NEAR((t.rotation() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm(), 0, 1e-12);
  EXPECT_NEAR((t.translation() - Eigen::Vector3d(0, -0.14, 0.05)).norm(), 0, 1e-12);
  // Pan right turns the axis to +x; tilt up turns it to -y.
  EXPECT_GT((k.forward({30, 0}).rotation() * Eigen::Vector3d::UnitZ()).x(), 0.49);
  EXPECT_LT((k.forward({0, 20}).rotation() * Eigen::Vector3d::UnitZ()).y(), -0.34);
}

TEST(PanTilt, InverseCentresThePointDespiteTheOffset) {
  const PanTiltKinematics k = offsetKinematics();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> az(-160, 160), el(-40, 55), dist(0.8, 8);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d p = dist(rng) * directionFromAzEl(az(rng), el(rng));
    const auto pt = k.inverse(p);
    ASSERT_TRUE(pt) << i;
    const auto px = k.projectToTelephoto(*pt, p);
    ASSERT_TRUE(px);
    EXPECT_NEAR(px->x(), k.telephoto.cx, 1e-6) << i;
    EXPECT_NEAR(px->y(), k.telephoto.cy, 1e-6) << i;
  }
}

TEST(PanTilt, OffsetMattersUpClose) {
  // Ignoring the offset would miss a near point by many pixels: the IK must differ from the
  // plain direction of the point.
  const PanTiltKinematics k = offsetKinematics();
  const Eigen::Vector3d p(0.3, 0.0, 1.0);
  const PanTilt naive = k.inverseDirection(p);
  const PanTilt exact = *k.inverse(p);
  EXPECT_GT(std::hypot(naive.pan_deg - exact.pan_deg, naive.tilt_deg - exact.tilt_deg), 1.0);
  const auto miss = k.projectToTelephoto(naive, p);
  ASSERT_TRUE(miss);
  EXPECT_GT((*miss - Eigen::Vector2d(k.telephoto.cx, k.telephoto.cy)).norm(), 100);
}

TEST(PanTilt, TriangulateInverseForwardRoundTrip) {
  const StereoRig rig{Intrinsics::fromHorizontalFov(640, 480, 90), 0.12};
  const PanTiltKinematics k = offsetKinematics();
  for (const Eigen::Vector2d& px : {Eigen::Vector2d(320, 240), Eigen::Vector2d(50.5, 400.25), Eigen::Vector2d(600, 30)})
    for (double disparity : {4.0, 12.8, 30.0}) {
      const auto p = triangulate(rig, px, disparity);
      ASSERT_TRUE(p);
      const auto pt = k.inverse(*p);
      ASSERT_TRUE(pt);
      const Pose cam = k.forward(*pt);
      // The point lies on the telephoto optical axis, in front of it...
      const Eigen::Vector3d in_cam = cam.inverse() * *p;
      EXPECT_NEAR(in_cam.x(), 0, 1e-9);
      EXPECT_NEAR(in_cam.y(), 0, 1e-9);
      EXPECT_GT(in_cam.z(), 0);
      // ...and projects back into the left image where it was found.
      const auto sp = projectStereo(rig, cam * in_cam);
      ASSERT_TRUE(sp);
      EXPECT_NEAR((sp->left - px).norm(), 0, 1e-6);
      EXPECT_NEAR(sp->disparity(), disparity, 1e-6);
    }
}

TEST(PanTilt, LimitsAndClamping) {
  PanTiltKinematics k;
  k.limits = {-170, 170, -45, 60};
  EXPECT_TRUE(k.withinLimits({0, 0}));
  EXPECT_TRUE(k.withinLimits({170, 60}));
  EXPECT_FALSE(k.withinLimits({175, 0}));
  EXPECT_FALSE(k.withinLimits({0, -50}));
  const PanTilt c = k.clamp({-200, 80});
  EXPECT_EQ(c.pan_deg, -170);
  EXPECT_EQ(c.tilt_deg, 60);
  // A point straight behind needs pan 180: outside the limits, so it must be clamped.
  const auto behind = k.inverse({0, 0, -3});
  ASSERT_TRUE(behind);
  EXPECT_NEAR(std::abs(behind->pan_deg), 180, 1e-6);
  EXPECT_FALSE(k.withinLimits(*behind));
  // A point high above needs a tilt beyond the limit.
  const auto up = k.inverse({0, -3, 0.5});
  ASSERT_TRUE(up);
  EXPECT_GT(up->tilt_deg, 60);
  EXPECT_EQ(k.clamp(*up).tilt_deg, 60);
}

TEST(PanTilt, NoSolutionInsideTheOffset) {
  PanTiltKinematics k;
  k.camera_offset = {0.1, 0, 0.05};
  // On the pan axis, closer than the sideways offset: no pan puts it on the optical axis.
  EXPECT_FALSE(k.inverse(k.base_in_head * Eigen::Vector3d(0.02, 0.5, 0.03)));
}

TEST(WorldDirections, SurviveRobotRotation) {
  const StereoRig rig{Intrinsics::fromHorizontalFov(640, 480, 90), 0.12};
  const PanTiltKinematics k;
  // A world point seen at heading 0 and again at heading 90 has the same world direction.
  const Eigen::Vector3d p_world = 3.0 * directionFromAzEl(40, 5);
  for (double heading : {0.0, 90.0}) {
    const Eigen::Vector3d p_head = worldToHead(p_world, heading);
    const AzEl d = worldDirectionOfPoint(p_head, heading);
    EXPECT_NEAR(d.azimuth_deg, 40, 1e-9);
    EXPECT_NEAR(d.elevation_deg, 5, 1e-9);
    // The wide pixel that sees it points (almost: 6 cm baseline offset at 3 m) the same way.
    const auto sp = projectStereo(rig, p_head);
    ASSERT_TRUE(sp);
    const AzEl w = worldDirectionOfWidePixel(rig, sp->left, heading);
    EXPECT_LT(angularDistanceDeg(w, {40, 5}), 1.5);
  }
  // Telephoto centre pixel at (pan, tilt) and heading h looks at azimuth pan + h (tilt = elevation).
  const AzEl c = worldDirectionOfTelephotoPixel(k, {25, 10}, {k.telephoto.cx, k.telephoto.cy}, 90);
  EXPECT_NEAR(c.azimuth_deg, 115, 1e-9);
  EXPECT_NEAR(c.elevation_deg, 10, 1e-9);
  // A telephoto pixel off-centre by half the width is half the field of view away.
  const AzEl e = worldDirectionOfTelephotoPixel(k, {0, 0}, {k.telephoto.width - 0.5, k.telephoto.cy}, 0);
  EXPECT_NEAR(e.azimuth_deg, 6.0, 1e-6);
  EXPECT_NEAR(angularDistanceDeg({10, 0}, {-10, 0}), 20, 1e-9);
  EXPECT_NEAR(angularDistanceDeg({170, 0}, {-170, 0}), 20, 1e-9);
}

// The calibrated chain's extra parameters (head.ptu.zero_deg, head.ptu.rotation_deg,
// head.telephoto.rotation_deg): the inverse still centres the point, exactly.
TEST(PanTilt, InverseCentresThePointWithZeroOffsetsAndRotations) {
  PanTiltKinematics k;
  k.zero = {1.5, -2.0};
  k.base_in_head.linear() = rotationFromVectorDeg({0.6, 0.2, -0.4});
  k.camera_rotation = rotationFromVectorDeg({0.3, 0.8, -0.3});
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.4, -0.3, 2.0), Eigen::Vector3d(-1.5, 0.5, 1.2),
                                   Eigen::Vector3d(0.05, 0.02, 0.8), Eigen::Vector3d(2.5, -1.0, -0.5)}) {
    const auto pt = k.inverse(p);
    ASSERT_TRUE(pt);
    const auto px = k.projectToTelephoto(*pt, p);
    ASSERT_TRUE(px);
    EXPECT_NEAR(px->x(), k.telephoto.cx, 1e-6);
    EXPECT_NEAR(px->y(), k.telephoto.cy, 1e-6);
    // A direction at infinity comes out along the optical axis.
    const PanTilt d = k.inverseDirection(p);
    const Eigen::Vector3d axis = k.forward(d).rotation() * Eigen::Vector3d::UnitZ();
    EXPECT_LT(axis.cross(p.normalized()).norm(), 1e-9);
    EXPECT_GT(axis.dot(p), 0);
  }
  // The zero is what the PTU reads at the kinematic zero: the axis along the base's +z.
  PanTiltKinematics z;
  z.zero = {1.5, -2.0};
  const Eigen::Vector3d axis = z.forward({1.5, -2.0}).rotation() * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(axis.x(), 0, 1e-12);
  EXPECT_NEAR(axis.y(), 0, 1e-12);
  const auto at = z.inverse({0, -0.14, 3.0});  // straight ahead of the telephoto at zero
  ASSERT_TRUE(at);
  EXPECT_NEAR(at->pan_deg, 1.5, 1e-9);
  EXPECT_NEAR(at->tilt_deg, -2.0, 1e-9);
  EXPECT_NEAR(rotationVectorDeg(rotationFromVectorDeg({0.6, 0.2, -0.4})).x(), 0.6, 1e-12);
}

}  // namespace
}  // namespace saccade::geometry
