#include <cmath>

#include <gtest/gtest.h>

#include "geometry/camera.h"

namespace saccade::geometry {
namespace {

TEST(Intrinsics, FromHorizontalFovRoundTrips) {
  const auto k = Intrinsics::fromHorizontalFov(640, 480, 90);
  EXPECT_NEAR(k.fx, 320, 1e-9);
  EXPECT_NEAR(k.fy, 320, 1e-9);
  EXPECT_NEAR(k.cx, 319.5, 1e-12);
  EXPECT_NEAR(k.horizontalFovDeg(), 90, 1e-9);
  const auto t = Intrinsics::fromHorizontalFov(1280, 960, 12);
  EXPECT_NEAR(t.horizontalFovDeg(), 12, 1e-9);
  EXPECT_GT(t.fx, 6000);
}

TEST(Intrinsics, PixelRayProjectionRoundTrip) {
  const auto k = Intrinsics::fromHorizontalFov(640, 480, 90);
  for (double u : {0.0, 100.25, 319.5, 639.0})
    for (double v : {0.0, 240.75, 479.0}) {
      const Eigen::Vector3d ray = k.pixelToRay({u, v});
      const auto px = k.project(ray * 3.7);
      ASSERT_TRUE(px);
      EXPECT_NEAR(px->x(), u, 1e-9);
      EXPECT_NEAR(px->y(), v, 1e-9);
    }
  EXPECT_FALSE(k.project({0, 0, -1}));
  EXPECT_FALSE(k.project({1, 0, 0}));
  EXPECT_TRUE(k.contains({0, 0}));
  EXPECT_FALSE(k.contains({640, 10}));
}

TEST(Directions, AzimuthIsPositiveRightElevationPositiveUp) {
  const Eigen::Vector3d right = directionFromAzEl(90, 0);
  EXPECT_NEAR(right.x(), 1, 1e-12);
  const Eigen::Vector3d up = directionFromAzEl(0, 90);
  EXPECT_NEAR(up.y(), -1, 1e-12);
  const AzEl ae = azElFromDirection(directionFromAzEl(-135, 20));
  EXPECT_NEAR(ae.azimuth_deg, -135, 1e-9);
  EXPECT_NEAR(ae.elevation_deg, 20, 1e-9);
  // Yaw turns +z to the right, pitch turns it up.
  EXPECT_NEAR((rotationYaw(M_PI / 2) * Eigen::Vector3d(0, 0, 1)).x(), 1, 1e-12);
  EXPECT_NEAR((rotationPitch(M_PI / 2) * Eigen::Vector3d(0, 0, 1)).y(), -1, 1e-12);
}

TEST(Stereo, TriangulateInvertsProjection) {
  StereoRig rig{Intrinsics::fromHorizontalFov(640, 480, 90), 0.12};
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0, 0, 3), Eigen::Vector3d(-1.2, 0.4, 2.5),
                                  Eigen::Vector3d(0.8, -0.6, 6.0)}) {
    const auto sp = projectStereo(rig, p);
    ASSERT_TRUE(sp);
    EXPECT_NEAR(sp->left.y(), sp->right.y(), 1e-9);  // rectified: same row
    const double depth_left = p.z();
    EXPECT_NEAR(sp->disparity(), rig.intrinsics.fx * 0.12 / depth_left, 1e-9);
    const auto q = triangulate(rig, sp->left, sp->disparity());
    ASSERT_TRUE(q);
    EXPECT_NEAR((*q - p).norm(), 0, 1e-9);
  }
  EXPECT_FALSE(triangulate(rig, {320, 240}, 0));
  EXPECT_FALSE(triangulate(rig, {320, 240}, -2));
  EXPECT_NEAR(*rig.depthFromDisparity(rig.disparityFromDepth(4.2)), 4.2, 1e-12);
}

}  // namespace
}  // namespace saccade::geometry
