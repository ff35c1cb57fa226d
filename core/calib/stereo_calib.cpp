#include "calib/stereo_calib.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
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

std::string px(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f px", v);
  return b;
}

// Median and 1.4826 MAD (the standard deviation, for normal data) of v; v not empty.
std::pair<double, double> robustCentre(std::vector<double> v) {
  auto median = [](std::vector<double>& x) {
    std::nth_element(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(x.size() / 2), x.end());
    return x[x.size() / 2];
  };
  const double m = median(v);
  for (double& x : v) x = std::abs(x - m);
  return {m, 1.4826 * median(v)};
}

// Which pairs and corners take part: keep[v][i] for corner i of pair v, active[v] for the pair.
struct Selection {
  std::vector<bool> active;
  std::vector<std::vector<bool>> keep;

  std::vector<CornerPair> kept(const std::vector<CornerPair>& views) const {
    std::vector<CornerPair> out;
    for (std::size_t v = 0; v < views.size(); ++v) {
      if (!active[v]) continue;
      CornerPair p;
      for (std::size_t i = 0; i < views[v].left.size(); ++i)
        if (keep[v][i]) {
          p.left.push_back(views[v].left[i]);
          p.right.push_back(views[v].right[i]);
        }
      out.push_back(std::move(p));
    }
    return out;
  }
};

// One calibration of the selected corners; per_view_rms_px for the active pairs, in order.
StereoCalibResult calibrateOnce(const std::vector<CornerPair>& views, const Selection& sel, const BoardSpec& board,
                                cv::Size image_size, const StereoCalibOptions& options) {
  const int flags = modelFlags(options.distortion_coefficients);
  const std::vector<cv::Point3f> points = boardPoints(board);
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> left, right;
  for (std::size_t v = 0; v < views.size(); ++v) {
    if (!sel.active[v]) continue;
    object.emplace_back();
    left.emplace_back();
    right.emplace_back();
    for (std::size_t i = 0; i < points.size(); ++i)
      if (sel.keep[v][i]) {
        object.back().push_back(points[i]);
        left.back().push_back(views[v].left[i]);
        right.back().push_back(views[v].right[i]);
      }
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
  return res;
}

// Marks new outliers (corners, then pairs) against the calibration res of the selection sel;
// false when there is none.
bool markOutliers(const std::vector<CornerPair>& views, const StereoCalibResult& res, const StereoCalibOptions& o,
                  Selection& sel, Rejection& rej) {
  std::vector<std::vector<double>> dy(views.size());
  std::vector<double> kept_dy;
  for (std::size_t v = 0; v < views.size(); ++v) {
    if (!sel.active[v]) continue;
    const auto l = rectifyPoints(res.calibration, 0, views[v].left),
               r = rectifyPoints(res.calibration, 1, views[v].right);
    for (std::size_t i = 0; i < l.size(); ++i) {
      dy[v].push_back(static_cast<double>(l[i].y) - r[i].y);
      if (sel.keep[v][i]) kept_dy.push_back(dy[v].back());
    }
  }
  const auto [median, sd] = robustCentre(kept_dy);
  rej.dy_median_px = median;
  rej.dy_limit_px = std::max(o.reject_k * sd, o.reject_min_px);
  bool changed = false;
  std::vector<std::size_t> drop;
  std::vector<std::string> why;
  for (std::size_t v = 0; v < views.size(); ++v) {
    if (!sel.active[v]) continue;
    int out = 0;
    for (std::size_t i = 0; i < dy[v].size(); ++i) {
      if (std::abs(dy[v][i] - median) <= rej.dy_limit_px) continue;
      ++out;
      if (!sel.keep[v][i]) continue;
      sel.keep[v][i] = false;
      rej.corners.push_back({v, static_cast<int>(i), dy[v][i]});
      changed = true;
    }
    if (2 * out > static_cast<int>(dy[v].size())) {
      drop.push_back(v);
      why.push_back(std::to_string(out) + " of " + std::to_string(dy[v].size()) +
                    " corners' rectified vertical disparity off the median by more than " + px(rej.dy_limit_px));
    }
  }
  std::vector<std::size_t> active;
  for (std::size_t v = 0; v < views.size(); ++v)
    if (sel.active[v]) active.push_back(v);
  const auto [rms_median, rms_sd] = robustCentre(res.per_view_rms_px);
  rej.rms_limit_px = rms_median + std::max(o.reject_k * rms_sd, o.reject_min_px);
  for (std::size_t a = 0; a < active.size(); ++a)
    if (res.per_view_rms_px[a] > rej.rms_limit_px && std::find(drop.begin(), drop.end(), active[a]) == drop.end()) {
      drop.push_back(active[a]);
      why.push_back("RMS " + px(res.per_view_rms_px[a]) + ", above the pairs' limit of " + px(rej.rms_limit_px));
    }
  if (!drop.empty() && active.size() - drop.size() >= 3) {
    for (std::size_t d = 0; d < drop.size(); ++d) {
      sel.active[drop[d]] = false;
      rej.views.push_back({drop[d], why[d]});
    }
    changed = true;
  }
  return changed;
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
  modelFlags(options.distortion_coefficients);  // throws on a bad model before any work
  const std::size_t n = static_cast<std::size_t>(board.inner.area());
  for (const auto& v : views)
    if (v.left.size() != n || v.right.size() != n)
      throw std::invalid_argument("a view lacks some of the board's corners");
  Selection sel{std::vector<bool>(views.size(), true),
                std::vector<std::vector<bool>>(views.size(), std::vector<bool>(n, true))};
  constexpr int kMaxRounds = 5;
  Rejection rej;
  StereoCalibResult res = calibrateOnce(views, sel, board, image_size, options);
  const std::vector<double> first_rms = res.per_view_rms_px;
  while (options.reject_k > 0 && rej.rounds < kMaxRounds && markOutliers(views, res, options, sel, rej)) {
    res = calibrateOnce(views, sel, board, image_size, options);
    ++rej.rounds;
  }
  // The corners of pairs left out whole are not listed one by one.
  std::erase_if(rej.corners, [&](const RejectedCorner& c) { return !sel.active[c.view]; });
  std::vector<double> per_view;
  for (std::size_t v = 0, a = 0; v < views.size(); ++v)
    per_view.push_back(sel.active[v] ? res.per_view_rms_px[a++] : first_rms[v]);
  res.per_view_rms_px = per_view;
  const std::vector<CornerPair> kept = sel.kept(views);
  res.epipolar = epipolarError(res.calibration, kept);
  res.rectified = verticalDisparity(res.calibration, kept);
  res.rectified_all = verticalDisparity(res.calibration, views);
  res.rejected = std::move(rej);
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
