#include "calib/head_calib.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>

namespace saccade::calib {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Eigen::VectorXd;

constexpr double kDeg = M_PI / 180.0;
// The parameter vector: the chain's 13, then 6 per board (rotation vector, translation; head frame).
constexpr int kOrigin = 0, kBaseRz = 3, kBaseRx = 4, kZeroPan = 5, kZeroTilt = 6, kOffset = 7, kCamRy = 10, kCamRz = 11,
              kFocal = 12, kChain = 13;

Matrix3d axisRotation(double a, const Vector3d& axis) { return Eigen::AngleAxisd(a, axis).toRotationMatrix(); }

Matrix3d fromRotationVector(const Vector3d& v) {
  const double a = v.norm();
  return a < 1e-15 ? Matrix3d::Identity() : axisRotation(a, v / a);
}

Vector3d toRotationVector(const Matrix3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.axis() * aa.angle();
}

struct Problem {
  const BoardSpec& board;
  const geometry::StereoRig& wide;
  const geometry::PanTiltKinematics& initial;
  const std::vector<BoardStation>& stations;
  const std::vector<TeleView>& views;
  bool fit_focal;
  std::vector<Vector3d> points;  // the board's corners in its frame

  geometry::PanTiltKinematics chain(const VectorXd& p) const {
    geometry::PanTiltKinematics k = initial;
    k.base_in_head = geometry::Pose::Identity();
    k.base_in_head.translation() = p.segment<3>(kOrigin);
    k.base_in_head.linear() = initial.base_in_head.rotation() * axisRotation(p[kBaseRz], Vector3d::UnitZ()) *
                              axisRotation(p[kBaseRx], Vector3d::UnitX());
    k.zero = {p[kZeroPan] / kDeg, p[kZeroTilt] / kDeg};
    k.camera_offset = p.segment<3>(kOffset);
    k.camera_rotation = axisRotation(p[kCamRy], Vector3d::UnitY()) * axisRotation(p[kCamRz], Vector3d::UnitZ()) *
                        initial.camera_rotation;
    const double f = initial.telephoto.fx * std::exp(p[kFocal]);
    k.telephoto.fx = f;
    k.telephoto.fy = f * initial.telephoto.fy / initial.telephoto.fx;
    return k;
  }

  geometry::Pose boardPose(const VectorXd& p, std::size_t s) const {
    const int o = kChain + 6 * static_cast<int>(s);
    geometry::Pose t = geometry::Pose::Identity();
    t.linear() = fromRotationVector(p.segment<3>(o));
    t.translation() = p.segment<3>(o + 3);
    return t;
  }

  static void add(VectorXd& r, int& i, const geometry::Intrinsics& k, const Vector3d& pc, const cv::Point2f& seen) {
    const double z = std::max(pc.z(), 1e-6);
    r[i++] = k.fx * pc.x() / z + k.cx - seen.x;
    r[i++] = k.fy * pc.y() / z + k.cy - seen.y;
  }

  int wideRows() const {
    int n = 0;
    for (const auto& s : stations) n += 2 * static_cast<int>(s.left.size() + s.right.size());
    return n;
  }
  int rows() const {
    int n = wideRows();
    for (const auto& v : views) n += 2 * static_cast<int>(v.corners.size());
    return n;
  }

  VectorXd residuals(const VectorXd& p) const {
    VectorXd r(rows());
    int i = 0;
    const geometry::Pose left_inv = wide.left_in_head.inverse(), right_inv = wide.rightInHead().inverse();
    for (std::size_t s = 0; s < stations.size(); ++s) {
      const geometry::Pose hb = boardPose(p, s);
      for (std::size_t c = 0; c < stations[s].left.size(); ++c)
        add(r, i, wide.intrinsics, left_inv * (hb * points[c]), stations[s].left[c]);
      for (std::size_t c = 0; c < stations[s].right.size(); ++c)
        add(r, i, wide.intrinsics, right_inv * (hb * points[c]), stations[s].right[c]);
    }
    const geometry::PanTiltKinematics k = chain(p);
    for (const auto& v : views) {
      const geometry::Pose cam_from_board =
          k.forward(v.reading).inverse() * boardPose(p, static_cast<std::size_t>(v.station));
      for (std::size_t c = 0; c < v.corners.size(); ++c)
        add(r, i, k.telephoto, cam_from_board * points[c], v.corners[c]);
    }
    return r;
  }

  Eigen::MatrixXd jacobian(const VectorXd& p, const VectorXd& r0) const {
    Eigen::MatrixXd j(r0.size(), p.size());
    for (int c = 0; c < p.size(); ++c) {
      if (c == kFocal && !fit_focal) {
        j.col(c).setZero();
        continue;
      }
      VectorXd q = p;
      const double h = 1e-7;
      q[c] += h;
      j.col(c) = (residuals(q) - r0) / h;
    }
    return j;
  }
};

VectorXd initialParameters(const Problem& pb) {
  VectorXd p = VectorXd::Zero(kChain + 6 * static_cast<int>(pb.stations.size()));
  p.segment<3>(kOrigin) = pb.initial.base_in_head.translation();
  p[kZeroPan] = pb.initial.zero.pan_deg * kDeg;
  p[kZeroTilt] = pb.initial.zero.tilt_deg * kDeg;
  p.segment<3>(kOffset) = pb.initial.camera_offset;
  for (std::size_t s = 0; s < pb.stations.size(); ++s) {
    const geometry::Pose hb =
        pb.wide.left_in_head * boardPoseInCamera(pb.board, pb.wide.intrinsics, pb.stations[s].left);
    const int o = kChain + 6 * static_cast<int>(s);
    p.segment<3>(o) = toRotationVector(hb.rotation());
    p.segment<3>(o + 3) = hb.translation();
  }
  return p;
}

// Levenberg-Marquardt with Marquardt's diagonal scaling; returns the iterations run. jtj_out, when
// given, gets J^T J at the optimum.
int minimise(const Problem& pb, VectorXd& p, int max_iterations, Eigen::MatrixXd* jtj_out) {
  VectorXd r = pb.residuals(p);
  double cost = r.squaredNorm();
  double lambda = 1e-3;
  int it = 0;
  bool converged = false;
  for (; it < max_iterations && !converged; ++it) {
    const Eigen::MatrixXd j = pb.jacobian(p, r);
    const Eigen::MatrixXd a = j.transpose() * j;
    const VectorXd g = j.transpose() * r;
    bool improved = false;
    while (lambda < 1e12) {
      Eigen::MatrixXd damped = a;
      for (int d = 0; d < a.rows(); ++d) damped(d, d) += lambda * a(d, d) + 1e-12;
      const VectorXd step = damped.ldlt().solve(-g);
      const VectorXd q = p + step;
      const VectorXd rq = pb.residuals(q);
      const double cq = rq.squaredNorm();
      if (std::isfinite(cq) && cq < cost) {
        const double gain = (cost - cq) / std::max(cost, 1e-300);
        p = q;
        r = rq;
        cost = cq;
        lambda = std::max(lambda / 10, 1e-12);
        improved = true;
        converged = gain < 1e-12 || step.norm() < 1e-13;
        break;
      }
      lambda *= 10;
    }
    if (!improved) break;
  }
  if (jtj_out) {
    const Eigen::MatrixXd j = pb.jacobian(p, r);
    *jtj_out = j.transpose() * j;
  }
  return it;
}

// The values a HeadSd describes, in its units: origin 3, offset 3, zero pan and tilt, hfov.
using Reported = Eigen::Matrix<double, 9, 1>;

Reported reported(const Problem& pb, const VectorXd& p) {
  const geometry::PanTiltKinematics k = pb.chain(p);
  Reported v;
  v << k.base_in_head.translation(), k.camera_offset, k.zero.pan_deg, k.zero.tilt_deg, k.telephoto.horizontalFovDeg();
  return v;
}

HeadSd toSd(const Reported& v) {
  HeadSd sd;
  sd.origin_m = v.segment<3>(0);
  sd.offset_m = v.segment<3>(3);
  sd.zero_pan_deg = v[6];
  sd.zero_tilt_deg = v[7];
  sd.tele_hfov_deg = v[8];
  return sd;
}

// At least 2 stations and 6 telephoto views, of at least 2 stations.
bool enoughObservations(const std::vector<BoardStation>& stations, const std::vector<TeleView>& views) {
  std::vector<bool> seen(stations.size(), false);
  for (const auto& v : views) seen[static_cast<std::size_t>(v.station)] = true;
  return stations.size() >= 2 && views.size() >= 6 && std::count(seen.begin(), seen.end(), true) >= 2;
}

// Leave-one-board-out: each board with telephoto views left out in turn, with its views, and the
// rest refitted from the full optimum p without that board's pose. Empty when fewer than 3 boards
// have views or a refit would lack the observations calibrateHead needs.
std::vector<Reported> jackknife(const Problem& pb, const VectorXd& p, int max_iterations) {
  std::vector<int> views_of(pb.stations.size(), 0);
  for (const auto& v : pb.views) ++views_of[static_cast<std::size_t>(v.station)];
  if (std::count_if(views_of.begin(), views_of.end(), [](int n) { return n > 0; }) < 3) return {};
  std::vector<Reported> out;
  for (int s = 0; s < static_cast<int>(pb.stations.size()); ++s) {
    if (views_of[static_cast<std::size_t>(s)] == 0) continue;  // it informs no chain value
    std::vector<BoardStation> stations = pb.stations;
    stations.erase(stations.begin() + s);
    std::vector<TeleView> views;
    for (TeleView v : pb.views) {
      if (v.station == s) continue;
      if (v.station > s) --v.station;
      views.push_back(std::move(v));
    }
    if (!enoughObservations(stations, views)) return {};
    const Problem sub{pb.board, pb.wide, pb.initial, stations, views, pb.fit_focal, pb.points};
    const int at = kChain + 6 * s, rest = static_cast<int>(p.size()) - at - 6;
    VectorXd q(p.size() - 6);
    q << p.head(at), p.tail(rest);
    minimise(sub, q, max_iterations, nullptr);
    out.push_back(reported(sub, q));
  }
  return out;
}

double rmsOf(const VectorXd& r, int from, int to) {
  if (to <= from) return 0;
  return std::sqrt(r.segment(from, to - from).squaredNorm() / ((to - from) / 2));
}

}  // namespace

geometry::Pose boardPoseInCamera(const BoardSpec& board, const geometry::Intrinsics& k,
                                 const std::vector<cv::Point2f>& corners) {
  const cv::Matx33d K(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  cv::Vec3d rvec, tvec;
  cv::solvePnP(boardPoints(board), corners, K, cv::noArray(), rvec, tvec);
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  geometry::Pose t = geometry::Pose::Identity();
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) t.linear()(a, b) = R(a, b);
    t.translation()[a] = tvec[a];
  }
  return t;
}

HeadCalibResult calibrateHead(const BoardSpec& board, const geometry::StereoRig& wide,
                              const geometry::PanTiltKinematics& initial, const std::vector<BoardStation>& stations,
                              const std::vector<TeleView>& views, const HeadCalibOptions& options) {
  const std::size_t n = static_cast<std::size_t>(board.inner.area());
  for (const auto& s : stations)
    if (s.left.size() != n || (!s.right.empty() && s.right.size() != n))
      throw std::invalid_argument("a station's wide corners are not the whole board");
  for (const auto& v : views)
    if (v.station < 0 || static_cast<std::size_t>(v.station) >= stations.size() || v.corners.size() != n)
      throw std::invalid_argument("a telephoto view names no station or lacks corners");
  if (!enoughObservations(stations, views))
    throw std::invalid_argument(
        "head calibration needs at least 2 board stations and 6 telephoto views of 2 of them (" +
        std::to_string(stations.size()) + " stations, " + std::to_string(views.size()) + " views)");
  Problem pb{board, wide, initial, stations, views, options.fit_tele_focal, {}};
  for (const auto& q : boardPoints(board)) pb.points.emplace_back(q.x, q.y, q.z);
  VectorXd p = initialParameters(pb);
  Eigen::MatrixXd jtj;
  HeadCalibResult res;
  res.iterations = minimise(pb, p, options.max_iterations, &jtj);
  res.kinematics = pb.chain(p);
  for (std::size_t s = 0; s < stations.size(); ++s) res.boards_in_head.push_back(pb.boardPose(p, s));
  const VectorXd r = pb.residuals(p);
  const int wide_rows = pb.wideRows();
  res.rms_wide_px = rmsOf(r, 0, wide_rows);
  res.rms_tele_px = rmsOf(r, wide_rows, static_cast<int>(r.size()));
  for (int at = 0, s = 0; s < static_cast<int>(stations.size()); ++s) {
    const int m = 2 * static_cast<int>(stations[static_cast<std::size_t>(s)].left.size() +
                                       stations[static_cast<std::size_t>(s)].right.size());
    res.per_station_rms_px.push_back(rmsOf(r, at, at + m));
    at += m;
  }
  int at = wide_rows;
  for (const auto& v : views) {
    const int m = 2 * static_cast<int>(v.corners.size());
    res.per_view_rms_px.push_back(rmsOf(r, at, at + m));
    at += m;
  }
  // Covariance sigma^2 (J^T J)^-1, the focal's column left out when it was not fitted.
  const double dof = std::max(1.0, static_cast<double>(r.size() - p.size()));
  const double var = r.squaredNorm() / dof;
  if (!options.fit_tele_focal) jtj(kFocal, kFocal) = 1;
  const Eigen::MatrixXd cov = jtj.ldlt().solve(Eigen::MatrixXd::Identity(jtj.rows(), jtj.cols())) * var;
  auto sd = [&](int i) { return std::sqrt(std::max(0.0, cov(i, i))); };
  Reported cov_sd;
  cov_sd << sd(kOrigin), sd(kOrigin + 1), sd(kOrigin + 2), sd(kOffset), sd(kOffset + 1), sd(kOffset + 2),
      sd(kZeroPan) / kDeg, sd(kZeroTilt) / kDeg, 0;
  // hfov = 2 atan(w / 2f), f = f0 e^s: d hfov / ds = -2 u / (1 + u^2) with u = w / 2f.
  const double u = 0.5 * res.kinematics.telephoto.width / res.kinematics.telephoto.fx;
  if (options.fit_tele_focal) cov_sd[8] = sd(kFocal) * 2 * u / (1 + u * u) / kDeg;
  Reported jack_sd = Reported::Zero();
  const std::vector<Reported> loo =
      options.jackknife ? jackknife(pb, p, options.max_iterations) : std::vector<Reported>{};
  if (!loo.empty()) {
    Reported mean = Reported::Zero();
    for (const auto& v : loo) mean += v;
    mean /= static_cast<double>(loo.size());
    for (const auto& v : loo) jack_sd += (v - mean).cwiseAbs2();
    const double m = static_cast<double>(loo.size());
    jack_sd = (jack_sd * (m - 1) / m).cwiseSqrt();
    res.jackknife_boards = static_cast<int>(loo.size());
  }
  res.sd_covariance = toSd(cov_sd);
  res.sd_jackknife = toSd(jack_sd);
  res.sd = toSd(cov_sd.cwiseMax(jack_sd));
  return res;
}

}  // namespace saccade::calib
