#include "geometry/pan_tilt.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/angles.h"

namespace saccade::geometry {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

// Newton steps on (pan, tilt) until cam(pt), a camera-frame vector, lies on the optical axis
// (x/z = y/z = 0). nullopt when it falls behind the camera or does not converge.
template <class CamVector>
std::optional<PanTilt> refineOntoAxis(PanTilt pt, CamVector cam) {
  auto residual = [&](const PanTilt& q, Eigen::Vector2d& r) {
    const Eigen::Vector3d c = cam(q);
    if (!(c.z() > 1e-9)) return false;
    r = {c.x() / c.z(), c.y() / c.z()};
    return true;
  };
  constexpr double kStepDeg = 1e-4;
  for (int it = 0; it < 20; ++it) {
    Eigen::Vector2d r, rp, rt;
    if (!residual(pt, r)) return std::nullopt;
    if (r.norm() < 1e-13) return pt;
    if (!residual({pt.pan_deg + kStepDeg, pt.tilt_deg}, rp) || !residual({pt.pan_deg, pt.tilt_deg + kStepDeg}, rt))
      return std::nullopt;
    Eigen::Matrix2d j;
    j.col(0) = (rp - r) / kStepDeg;
    j.col(1) = (rt - r) / kStepDeg;
    if (std::abs(j.determinant()) < 1e-30) return std::nullopt;
    const Eigen::Vector2d step = j.inverse() * r;
    pt.pan_deg -= step.x();
    pt.tilt_deg -= step.y();
    if (step.norm() < 1e-11) return pt;
  }
  Eigen::Vector2d r;
  if (residual(pt, r) && r.norm() < 1e-9) return pt;
  return std::nullopt;
}

}  // namespace

Pose PanTiltKinematics::forward(const PanTilt& pt) const {
  Pose t = base_in_head;
  t.rotate(rotationYaw((pt.pan_deg - zero.pan_deg) * kDeg));
  t.rotate(rotationPitch((pt.tilt_deg - zero.tilt_deg) * kDeg));
  t.translate(camera_offset);
  if (!unrotatedCamera()) t.rotate(camera_rotation);
  return t;
}

bool PanTiltKinematics::unrotatedCamera() const {
  return (camera_rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-12;
}

std::optional<PanTilt> PanTiltKinematics::inverse(const Eigen::Vector3d& p_head) const {
  const auto closed = inverseAxes(p_head);
  if (!closed) return std::nullopt;
  PanTilt pt = *closed;
  if (zero.pan_deg != 0 || zero.tilt_deg != 0)  // (re-wrapping would round the default's angles)
    pt = {wrap180(pt.pan_deg + zero.pan_deg), wrap180(pt.tilt_deg + zero.tilt_deg)};
  if (unrotatedCamera()) return pt;
  const auto refined =
      refineOntoAxis(pt, [&](const PanTilt& q) { return Eigen::Vector3d(forward(q).inverse() * p_head); });
  if (!refined) return std::nullopt;
  return PanTilt{wrap180(refined->pan_deg), wrap180(refined->tilt_deg)};
}

std::optional<PanTilt> PanTiltKinematics::inverseAxes(const Eigen::Vector3d& p_head) const {
  // In the PTU base frame we need q = Ry(pan) Rx(tilt) (o + s z) with s > 0 (o = camera_offset).
  // Rx leaves x alone, so the x component of Ry(-pan) q must equal o.x: that fixes pan. Then the
  // y component of Rx(-tilt) Ry(-pan) q must equal o.y: that fixes tilt.
  const Eigen::Vector3d q = base_in_head.inverse() * p_head;
  const Eigen::Vector3d& o = camera_offset;
  const double r = std::hypot(q.x(), q.z());
  if (r <= std::abs(o.x()) + 1e-9) return std::nullopt;
  const double phi = std::atan2(q.x(), q.z());
  const double pan = phi - std::asin(o.x() / r);
  const Eigen::Vector3d qp = rotationYaw(-pan) * q;
  // qp.y cos t + qp.z sin t = o.y  <=>  rho cos(t - beta) = o.y
  const double rho = std::hypot(qp.y(), qp.z());
  if (rho <= std::abs(o.y()) + 1e-9) return std::nullopt;
  const double beta = std::atan2(qp.z(), qp.y());
  const double gamma = std::acos(o.y() / rho);
  std::optional<PanTilt> best;
  double best_abs = 1e9;
  for (const double t : {beta + gamma, beta - gamma}) {
    const Eigen::Vector3d in_tilt = rotationPitch(-t) * qp;
    const double s = in_tilt.z() - o.z();
    if (s <= 0) continue;  // the point would be behind the camera
    const double tilt_deg = wrap180(t / kDeg);
    if (std::abs(tilt_deg) < best_abs) {
      best_abs = std::abs(tilt_deg);
      best = PanTilt{wrap180(pan / kDeg), tilt_deg};
    }
  }
  return best;
}

PanTilt PanTiltKinematics::inverseDirection(const Eigen::Vector3d& dir_head) const {
  const Eigen::Vector3d d = base_in_head.rotation().transpose() * dir_head;
  const AzEl ae = azElFromDirection(d);
  const PanTilt pt{ae.azimuth_deg + zero.pan_deg, ae.elevation_deg + zero.tilt_deg};
  if (unrotatedCamera()) return pt;
  const auto refined = refineOntoAxis(
      pt, [&](const PanTilt& q) { return Eigen::Vector3d(forward(q).rotation().transpose() * dir_head); });
  return refined ? *refined : pt;
}

Eigen::Matrix3d rotationFromVectorDeg(const Eigen::Vector3d& v_deg) {
  const double a = v_deg.norm() * kDeg;
  if (a < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(a, v_deg.normalized()).toRotationMatrix();
}

Eigen::Vector3d rotationVectorDeg(const Eigen::Matrix3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.axis() * (aa.angle() / kDeg);
}

PanTilt PanTiltKinematics::clamp(const PanTilt& pt) const {
  return {std::clamp(pt.pan_deg, limits.pan_min_deg, limits.pan_max_deg),
          std::clamp(pt.tilt_deg, limits.tilt_min_deg, limits.tilt_max_deg)};
}

bool PanTiltKinematics::withinLimits(const PanTilt& pt, double tol) const {
  return pt.pan_deg >= limits.pan_min_deg - tol && pt.pan_deg <= limits.pan_max_deg + tol &&
         pt.tilt_deg >= limits.tilt_min_deg - tol && pt.tilt_deg <= limits.tilt_max_deg + tol;
}

std::optional<Eigen::Vector2d> PanTiltKinematics::projectToTelephoto(const PanTilt& pt,
                                                                     const Eigen::Vector3d& p_head) const {
  return telephoto.project(forward(pt).inverse() * p_head);
}

Eigen::Vector3d headToWorld(const Eigen::Vector3d& p_head, double heading_deg) {
  return rotationYaw(heading_deg * kDeg) * p_head;
}

Eigen::Vector3d worldToHead(const Eigen::Vector3d& p_world, double heading_deg) {
  return rotationYaw(-heading_deg * kDeg) * p_world;
}

AzEl worldDirectionOfTelephotoPixel(const PanTiltKinematics& k, const PanTilt& pt, const Eigen::Vector2d& px,
                                    double heading_deg) {
  const Eigen::Vector3d ray_head = k.forward(pt).rotation() * k.telephoto.pixelToRay(px);
  return azElFromDirection(headToWorld(ray_head, heading_deg));
}

AzEl worldDirectionOfWidePixel(const StereoRig& rig, const Eigen::Vector2d& left_px, double heading_deg) {
  const Eigen::Vector3d ray_head = rig.left_in_head.rotation() * rig.intrinsics.pixelToRay(left_px);
  return azElFromDirection(headToWorld(ray_head, heading_deg));
}

AzEl worldDirectionOfPoint(const Eigen::Vector3d& p_head, double heading_deg) {
  return azElFromDirection(headToWorld(p_head, heading_deg));
}

double angularDistanceDeg(const AzEl& a, const AzEl& b) {
  const Eigen::Vector3d u = directionFromAzEl(a.azimuth_deg, a.elevation_deg);
  const Eigen::Vector3d v = directionFromAzEl(b.azimuth_deg, b.elevation_deg);
  return std::atan2(u.cross(v).norm(), u.dot(v)) / kDeg;
}

}  // namespace saccade::geometry
