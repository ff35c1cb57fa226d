#include "geometry/camera.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace saccade::geometry {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
}

Eigen::Matrix3d rotationYaw(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d r;
  r << c, 0, s, 0, 1, 0, -s, 0, c;
  return r;
}

Eigen::Matrix3d rotationPitch(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, c, -s, 0, s, c;
  return r;
}

Eigen::Vector3d directionFromAzEl(double azimuth_deg, double elevation_deg) {
  const double az = azimuth_deg * kDeg, el = elevation_deg * kDeg;
  return {std::cos(el) * std::sin(az), -std::sin(el), std::cos(el) * std::cos(az)};
}

AzEl azElFromDirection(const Eigen::Vector3d& d) {
  const double horiz = std::hypot(d.x(), d.z());
  return {std::atan2(d.x(), d.z()) / kDeg, std::atan2(-d.y(), horiz) / kDeg};
}

Intrinsics Intrinsics::fromHorizontalFov(int width, int height, double hfov_deg) {
  Intrinsics k;
  k.width = width;
  k.height = height;
  k.fx = 0.5 * width / std::tan(0.5 * hfov_deg * kDeg);
  k.fy = k.fx;
  k.cx = 0.5 * (width - 1);
  k.cy = 0.5 * (height - 1);
  return k;
}

double Intrinsics::horizontalFovDeg() const { return 2.0 * std::atan(0.5 * width / fx) / kDeg; }
double Intrinsics::verticalFovDeg() const { return 2.0 * std::atan(0.5 * height / fy) / kDeg; }

Eigen::Vector3d Intrinsics::pixelToRay(const Eigen::Vector2d& px) const {
  return {(px.x() - cx) / fx, (px.y() - cy) / fy, 1.0};
}

std::optional<Eigen::Vector2d> Intrinsics::project(const Eigen::Vector3d& p) const {
  if (!(p.z() > 1e-9)) return std::nullopt;
  return Eigen::Vector2d(fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy);
}

bool Intrinsics::contains(const Eigen::Vector2d& px, double margin) const {
  return px.x() >= -0.5 + margin && px.y() >= -0.5 + margin && px.x() <= width - 0.5 - margin &&
         px.y() <= height - 0.5 - margin;
}

Pose StereoRig::rightInHead() const { return left_in_head * Eigen::Translation3d(baseline_m, 0, 0); }

std::optional<double> StereoRig::depthFromDisparity(double d) const {
  if (!(d > 0)) return std::nullopt;
  return intrinsics.fx * baseline_m / d;
}

double StereoRig::disparityFromDepth(double depth_m) const {
  return intrinsics.fx * baseline_m / depth_m;
}

std::optional<Eigen::Vector3d> triangulate(const StereoRig& rig, const Eigen::Vector2d& left_px,
                                           double disparity_px) {
  const auto z = rig.depthFromDisparity(disparity_px);
  if (!z) return std::nullopt;
  const Eigen::Vector3d p_left = rig.intrinsics.pixelToRay(left_px) * *z;
  return rig.left_in_head * p_left;
}

std::optional<StereoProjection> projectStereo(const StereoRig& rig, const Eigen::Vector3d& p_head) {
  const auto l = rig.intrinsics.project(rig.left_in_head.inverse() * p_head);
  const auto r = rig.intrinsics.project(rig.rightInHead().inverse() * p_head);
  if (!l || !r) return std::nullopt;
  return StereoProjection{*l, *r};
}

}  // namespace saccade::geometry
