// Pan-tilt kinematics of the telephoto camera: forward and inverse kinematics with the camera's
// offset from the PTU axes, clamping to the limits, and which direction a telephoto pixel sees.
// Value types and const functions: reentrant, safe to share read-only between threads.
#pragma once

#include <optional>

#include <Eigen/Core>

#include "geometry/camera.h"

namespace saccade::geometry {

struct PanTiltLimits {
  double pan_min_deg = -170;
  double pan_max_deg = 170;
  double tilt_min_deg = -45;
  double tilt_max_deg = 60;
};

struct PanTilt {
  double pan_deg = 0;   // positive turns the camera to the right (like azimuth)
  double tilt_deg = 0;  // positive turns the camera up (like elevation)
};

// The PTU chain in the head frame, for the pose (pan, tilt) the PTU reports and is commanded to:
//   T_H,tele(pan, tilt) = base_in_head * Ry(pan - zero.pan) * Rx(tilt - zero.tilt)
//                         * Translation(camera_offset) * camera_rotation
// base_in_head: where the pan axis (its y) and the tilt axis (its x, which intersects the pan axis)
// are, from calibration (its rotation: the pan axis's tilt against the wide cameras' frame).
// zero: the PTU's reading when the axes are at their kinematic zero. camera_offset: the telephoto
// optical centre relative to the axes' intersection, in the tilted frame (e.g. 5 cm forward, 4 cm
// above); camera_rotation: the telephoto's mounting rotation in the tilted frame. With the
// defaults (no rotation, zero 0) the telephoto optical axis at pan = tilt = 0 is the base frame's
// +z.
struct PanTiltKinematics {
  Pose base_in_head = Pose(Eigen::Translation3d(0, -0.10, 0));
  Eigen::Vector3d camera_offset = Eigen::Vector3d(0, -0.04, 0.05);
  Eigen::Matrix3d camera_rotation = Eigen::Matrix3d::Identity();
  PanTilt zero;
  PanTiltLimits limits;
  Intrinsics telephoto = Intrinsics::fromHorizontalFov(1280, 960, 12);

  // Pose of the telephoto camera in the head frame.
  Pose forward(const PanTilt& pt) const;
  // Pan and tilt that put p_head on the telephoto optical axis (image centre), exactly, despite the
  // offset (closed form; with a camera_rotation refined by Newton steps from there). nullopt when
  // no solution exists (the point is inside the offset radius of the axes or behind the tilt
  // axis). Not clamped: see clamp() and withinLimits().
  std::optional<PanTilt> inverse(const Eigen::Vector3d& p_head) const;
  // Inverse kinematics for a direction at infinity (offset ignored: parallax vanishes).
  PanTilt inverseDirection(const Eigen::Vector3d& dir_head) const;
  // True when camera_rotation is the identity (within 1e-12).
  bool unrotatedCamera() const;
  // The closed-form inverse for the axes alone: kinematic angles (zero not added), camera_rotation
  // ignored.
  std::optional<PanTilt> inverseAxes(const Eigen::Vector3d& p_head) const;

  PanTilt clamp(const PanTilt& pt) const;
  bool withinLimits(const PanTilt& pt, double tolerance_deg = 1e-9) const;

  // Where p_head appears in the telephoto image at pose pt (nullopt if behind the camera).
  std::optional<Eigen::Vector2d> projectToTelephoto(const PanTilt& pt, const Eigen::Vector3d& p_head) const;
};

// Rotation from a rotation vector (axis times angle, degrees; cv::Rodrigues' convention) and back:
// the form of the head.*.rotation_deg configuration keys.
Eigen::Matrix3d rotationFromVectorDeg(const Eigen::Vector3d& v_deg);
Eigen::Vector3d rotationVectorDeg(const Eigen::Matrix3d& r);

// ---- Directions in the world, for target regions and inhibition of return across rotations ----

// Head -> world at robot heading psi (degrees, positive to the right).
Eigen::Vector3d headToWorld(const Eigen::Vector3d& p_head, double heading_deg);
Eigen::Vector3d worldToHead(const Eigen::Vector3d& p_world, double heading_deg);

// The world direction (azimuth/elevation in W, seen from the camera) of the ray through a
// telephoto pixel at PTU pose pt and robot heading. For an object far compared with the camera's
// offset this equals its direction from the robot origin.
AzEl worldDirectionOfTelephotoPixel(const PanTiltKinematics& k, const PanTilt& pt, const Eigen::Vector2d& px,
                                    double heading_deg);
// The same for a pixel of the LEFT wide camera.
AzEl worldDirectionOfWidePixel(const StereoRig& rig, const Eigen::Vector2d& left_px, double heading_deg);
// The world direction of a point from the robot origin (use with a triangulated point: exact
// across rotations, since the robot turns about its origin).
AzEl worldDirectionOfPoint(const Eigen::Vector3d& p_head, double heading_deg);

// Angle in degrees between two directions (great-circle distance), for inhibition-of-return radii.
double angularDistanceDeg(const AzEl& a, const AzEl& b);

}  // namespace saccade::geometry
