#include "calib/stereo_calib.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/calib3d.hpp>

namespace saccade::calib {
namespace {

const cv::TermCriteria kFine(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-7);
const cv::TermCriteria kUndistort(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 50, 1e-9);

int modelFlags(int n) {
  switch (n) {
    case 4:
      return cv::CALIB_FIX_K3;
    case 5:
      return 0;
    case 8:
      return cv::CALIB_RATIONAL_MODEL;
    default:
      throw std::invalid_argument("distortion_coefficients must be 4, 5 or 8, not " + std::to_string(n));
  }
}

std::vector<double> toVector(const cv::Mat& d, int n) {
  std::vector<double> out(d.begin<double>(), d.end<double>());
  out.resize(static_cast<std::size_t>(n), 0.0);
  return out;
}

}  // namespace

void rectify(StereoCalibration& c, double alpha) {
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(c.K1, c.D1, c.K2, c.D2, c.image_size, c.R, c.T, R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, alpha,
                    c.image_size);
  c.R1 = cv::Matx33d(R1);
  c.R2 = cv::Matx33d(R2);
  c.P1 = cv::Matx34d(P1);
  c.P2 = cv::Matx34d(P2);
  c.Q = cv::Matx44d(Q);
  // saccade's pinhole model (core/geometry/camera.h) puts the principal point at the image centre;
  // moving it equally in both rectified images keeps rows aligned and disparity unchanged.
  const double cx = 0.5 * (c.image_size.width - 1), cy = 0.5 * (c.image_size.height - 1);
  for (cv::Matx34d* P : {&c.P1, &c.P2}) {
    (*P)(0, 2) = cx;
    (*P)(1, 2) = cy;
  }
  c.Q(0, 3) = -cx;
  c.Q(1, 3) = -cy;
  c.Q(3, 3) = 0;
}

StereoCalibResult calibrateStereo(const std::vector<CornerPair>& views, const BoardSpec& board, cv::Size image_size,
                                  const StereoCalibOptions& options) {
  if (views.size() < 3)
    throw std::invalid_argument("stereo calibration needs at least 3 pairs with the board, got " +
                                std::to_string(views.size()));
  const int flags = modelFlags(options.distortion_coefficients);
  std::vector<std::vector<cv::Point3f>> object(views.size(), boardPoints(board));
  std::vector<std::vector<cv::Point2f>> left, right;
  for (const auto& v : views) {
    if (v.left.size() != object[0].size() || v.right.size() != object[0].size())
      throw std::invalid_argument("a view lacks some of the board's corners");
    left.push_back(v.left);
    right.push_back(v.right);
  }
  StereoCalibResult res;
  StereoCalibration& c = res.calibration;
  c.image_size = image_size;
  cv::Mat K1, D1, K2, D2, rv, tv;
  res.rms_left_px = cv::calibrateCamera(object, left, image_size, K1, D1, rv, tv, flags, kFine);
  res.rms_right_px = cv::calibrateCamera(object, right, image_size, K2, D2, rv, tv, flags, kFine);
  cv::Mat R, T, E, F, per_view;
  res.rms_stereo_px = cv::stereoCalibrate(object, left, right, K1, D1, K2, D2, image_size, R, T, E, F, per_view,
                                          flags | cv::CALIB_USE_INTRINSIC_GUESS, kFine);
  c.K1 = cv::Matx33d(K1);
  c.K2 = cv::Matx33d(K2);
  c.D1 = toVector(D1, options.distortion_coefficients);
  c.D2 = toVector(D2, options.distortion_coefficients);
  c.R = cv::Matx33d(R);
  c.T = cv::Vec3d(T.at<double>(0), T.at<double>(1), T.at<double>(2));
  for (int i = 0; i < per_view.rows; ++i)
    res.per_view_rms_px.push_back(std::max(per_view.at<double>(i, 0), per_view.at<double>(i, 1)));
  rectify(c, options.alpha);
  res.epipolar = epipolarError(c, views);
  res.rectified = verticalDisparity(c, views);
  return res;
}

EpipolarError epipolarError(const StereoCalibration& c, const std::vector<CornerPair>& views) {
  // F for undistorted pixel coordinates: F = K2^-T [T]x R K1^-1.
  const cv::Vec3d& t = c.T;
  const cv::Matx33d tx(0, -t[2], t[1], t[2], 0, -t[0], -t[1], t[0], 0);
  const cv::Matx33d F = c.K2.inv().t() * tx * c.R * c.K1.inv();
  EpipolarError e;
  double sum = 0;
  std::size_t n = 0;
  for (const auto& v : views) {
    std::vector<cv::Point2f> l, r;
    cv::undistortPoints(v.left, l, c.K1, c.D1, cv::noArray(), c.K1, kUndistort);
    cv::undistortPoints(v.right, r, c.K2, c.D2, cv::noArray(), c.K2, kUndistort);
    for (std::size_t i = 0; i < l.size(); ++i) {
      const cv::Vec3d xl(l[i].x, l[i].y, 1), xr(r[i].x, r[i].y, 1);
      const cv::Vec3d line_r = F * xl;      // in the right image
      const cv::Vec3d line_l = F.t() * xr;  // in the left image
      const double dr = std::abs(xr.dot(line_r)) / std::hypot(line_r[0], line_r[1]);
      const double dl = std::abs(xl.dot(line_l)) / std::hypot(line_l[0], line_l[1]);
      sum += dr + dl;
      n += 2;
      e.max_px = std::max({e.max_px, dr, dl});
    }
  }
  e.mean_px = n ? sum / static_cast<double>(n) : 0;
  return e;
}

std::vector<cv::Point2f> rectifyPoints(const StereoCalibration& c, int k, const std::vector<cv::Point2f>& pts) {
  std::vector<cv::Point2f> out;
  if (k == 0)
    cv::undistortPoints(pts, out, c.K1, c.D1, c.R1, c.P1, kUndistort);
  else
    cv::undistortPoints(pts, out, c.K2, c.D2, c.R2, c.P2, kUndistort);
  return out;
}

VerticalDisparity verticalDisparity(const StereoCalibration& c, const std::vector<CornerPair>& views) {
  VerticalDisparity d;
  double sum = 0;
  std::size_t n = 0;
  for (const auto& v : views) {
    const auto l = rectifyPoints(c, 0, v.left);
    const auto r = rectifyPoints(c, 1, v.right);
    for (std::size_t i = 0; i < l.size() && i < r.size(); ++i) {
      const double dy = std::abs(static_cast<double>(l[i].y) - r[i].y);
      sum += dy;
      ++n;
      d.max_px = std::max(d.max_px, dy);
    }
  }
  d.mean_px = n ? sum / static_cast<double>(n) : 0;
  return d;
}

double rectifiedHfovDeg(const StereoCalibration& c) {
  return 2.0 * std::atan(0.5 * c.image_size.width / c.rectifiedFocal()) * 180.0 / M_PI;
}

}  // namespace saccade::calib
