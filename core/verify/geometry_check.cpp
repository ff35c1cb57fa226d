#include "verify/geometry_check.h"

#include <algorithm>
#include <cmath>

#include <opencv2/calib3d.hpp>

namespace saccade::verify {
namespace {

double cross(const cv::Point2d& a, const cv::Point2d& b) { return a.x * b.y - a.y * b.x; }

}  // namespace

Reason checkHomography(const cv::Matx33d& h_in, cv::Size sample_size, const VerifierParams& params,
                       std::array<cv::Point2f, 4>* quad) {
  for (int i = 0; i < 9; ++i) {
    if (!std::isfinite(h_in.val[i])) return Reason::kDegenerate;
  }
  if (std::abs(h_in(2, 2)) < 1e-12) return Reason::kDegenerate;
  const cv::Matx33d h = h_in * (1.0 / h_in(2, 2));
  if (std::abs(cv::determinant(h)) < 1e-12) return Reason::kDegenerate;

  const double w = sample_size.width, ht = sample_size.height;
  const std::array<cv::Point2d, 4> corners{{{0, 0}, {w, 0}, {w, ht}, {0, ht}}};
  std::array<cv::Point2d, 4> q;
  for (std::size_t i = 0; i < 4; ++i) {
    const cv::Vec3d p = h * cv::Vec3d(corners[i].x, corners[i].y, 1.0);
    // A corner mapped through the horizon (w <= 0) means the plane folds over: not a view of it.
    if (p[2] <= 1e-9) return Reason::kDegenerate;
    q[i] = {p[0] / p[2], p[1] / p[2]};
  }
  if (quad != nullptr) {  // only a complete outline, also for a rejected verdict (for logs)
    for (std::size_t i = 0; i < 4; ++i)
      (*quad)[i] = cv::Point2f(static_cast<float>(q[i].x), static_cast<float>(q[i].y));
  }

  // Convexity and orientation: every turn has the sign of the sample's own outline (positive
  // with y down for tl, tr, br, bl); a negative one is a mirror image or a self-crossing quad.
  int positive = 0, negative = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    const cv::Point2d e1 = q[(i + 1) % 4] - q[i];
    const cv::Point2d e2 = q[(i + 2) % 4] - q[(i + 1) % 4];
    const double c = cross(e1, e2);
    if (c > 0) ++positive;
    if (c < 0) ++negative;
  }
  if (negative == 4) return Reason::kDegenerate;  // mirrored
  if (positive != 4) return Reason::kNotConvex;

  double area = 0.0;  // shoelace
  for (std::size_t i = 0; i < 4; ++i) area += cross(q[i], q[(i + 1) % 4]);
  area = 0.5 * std::abs(area);
  const double scale = std::sqrt(area / (w * ht));
  if (!(scale >= params.min_scale && scale <= params.max_scale)) return Reason::kImplausibleScale;

  auto len = [&](std::size_t a, std::size_t b) { return std::hypot(q[b].x - q[a].x, q[b].y - q[a].y); };
  const double top = len(0, 1), right = len(1, 2), bottom = len(2, 3), left = len(3, 0);
  const double lim = params.max_aspect_change;
  auto within = [lim](double r) { return r <= lim && r >= 1.0 / lim; };
  if (!within(top / bottom) || !within(left / right)) return Reason::kImplausibleScale;
  const double aspect_change = ((top + bottom) / (left + right)) / (w / ht);
  if (!within(aspect_change)) return Reason::kImplausibleScale;
  return Reason::kTarget;
}

Verdict decide(const std::vector<cv::Point2f>& sample_pts, const std::vector<cv::Point2f>& work_pts,
               cv::Size sample_size, const cv::Matx33d& work_to_frame, const VerifierParams& params,
               std::vector<unsigned char>* inlier_mask) {
  Verdict v;
  v.good_matches = static_cast<int>(sample_pts.size());
  if (sample_pts.size() < 4) {
    v.reason = Reason::kTooFewMatches;
    return v;
  }
  cv::Mat mask;
  const cv::Mat h = cv::findHomography(sample_pts, work_pts, cv::RANSAC, params.ransac_reproj_px, mask);
  if (h.empty()) {
    v.reason = Reason::kNoHomography;
    return v;
  }
  v.inliers = cv::countNonZero(mask);
  if (inlier_mask != nullptr) mask.reshape(1, 1).copyTo(*inlier_mask);
  v.homography = work_to_frame * cv::Matx33d(h);
  if (v.homography(2, 2) != 0.0) v.homography *= 1.0 / v.homography(2, 2);
  v.reason = checkHomography(v.homography, sample_size, params, &v.quad);
  if (v.reason == Reason::kTarget && v.inliers < params.min_inliers) v.reason = Reason::kTooFewInliers;
  v.is_target = v.reason == Reason::kTarget;
  return v;
}

}  // namespace saccade::verify
