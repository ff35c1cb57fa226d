// Pinhole cameras, the rectified wide stereo rig and triangulation; the frame conventions of saccade.
// Plain value types and pure functions: reentrant, safe to use from any thread.
#pragma once

#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace saccade::geometry {

// Frames. Every frame in saccade uses the camera convention: x right, y DOWN, z forward.
//  - World W: the robot's head frame at heading 0; origin at the centre of the head (the robot's
//    vertical rotation axis passes through it). Azimuth is measured from +z, positive to the right
//    (towards +x, clockwise seen from above); elevation is positive up (towards -y).
//  - Head H: W rotated by the robot heading psi about the vertical axis: p_W = Ry(psi) p_H.
//  - Camera C: a camera's optical frame; its pose in H is an Isometry3d T_HC (p_H = T_HC p_C).
using Pose = Eigen::Isometry3d;

// Rotation about the vertical (y) axis by angle_rad, positive turning +z towards +x (to the right).
Eigen::Matrix3d rotationYaw(double angle_rad);
// Rotation about the x axis by angle_rad, positive turning +z towards -y (up).
Eigen::Matrix3d rotationPitch(double angle_rad);

// Unit direction for (azimuth, elevation) in degrees, in whichever frame they are measured.
Eigen::Vector3d directionFromAzEl(double azimuth_deg, double elevation_deg);
struct AzEl {
  double azimuth_deg = 0;    // (-180, 180], positive right
  double elevation_deg = 0;  // [-90, 90], positive up
};
AzEl azElFromDirection(const Eigen::Vector3d& d);  // d need not be unit; d != 0

// Pinhole intrinsics without distortion (the simulator renders ideal images; real cameras are
// undistorted and rectified before they reach core).
struct Intrinsics {
  int width = 640;
  int height = 480;
  double fx = 320;
  double fy = 320;
  double cx = 319.5;  // pixel centres are at integer coordinates; the image centre is (w-1)/2
  double cy = 239.5;

  // Square pixels, principal point at the image centre, fx from the horizontal field of view.
  static Intrinsics fromHorizontalFov(int width, int height, double hfov_deg);
  double horizontalFovDeg() const;
  double verticalFovDeg() const;

  // Ray through pixel (u, v) in the camera frame, with z = 1 (not normalised).
  Eigen::Vector3d pixelToRay(const Eigen::Vector2d& px) const;
  // Projection of a camera-frame point; nullopt when it is not in front (z <= 1e-9). The pixel may
  // lie outside the image: check with contains().
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_cam) const;
  bool contains(const Eigen::Vector2d& px, double margin = 0) const;
};

// A rectified horizontal stereo pair: both cameras share the intrinsics and the orientation; the
// right camera sits baseline_m along the left camera's +x. Disparity d = u_left - u_right > 0.
struct StereoRig {
  Intrinsics intrinsics;
  double baseline_m = 0.12;
  // Pose of the LEFT camera in the head frame. The default puts the baseline's midpoint at the
  // head origin.
  Pose left_in_head = Pose(Eigen::Translation3d(-0.06, 0, 0));

  Pose rightInHead() const;
  // Depth (left camera z) of a disparity; nullopt when disparity <= 0 (at or beyond infinity).
  std::optional<double> depthFromDisparity(double disparity_px) const;
  double disparityFromDepth(double depth_m) const;
};

// Triangulates a left-image pixel with its disparity into a point in the HEAD frame.
// nullopt when disparity <= 0 (the point is at infinity: use the ray instead).
std::optional<Eigen::Vector3d> triangulate(const StereoRig& rig, const Eigen::Vector2d& left_px,
                                           double disparity_px);

// Projects a head-frame point into the left and right images (nullopt if behind either camera).
struct StereoProjection {
  Eigen::Vector2d left;
  Eigen::Vector2d right;
  double disparity() const { return left.x() - right.x(); }
};
std::optional<StereoProjection> projectStereo(const StereoRig& rig, const Eigen::Vector3d& p_head);

}  // namespace saccade::geometry
