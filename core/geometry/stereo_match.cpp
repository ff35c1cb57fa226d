#include "geometry/stereo_match.h"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace saccade::geometry {

const char* toString(MatchError e) {
  switch (e) {
    case MatchError::kEmptyImage: return "empty image";
    case MatchError::kSizeMismatch: return "left and right images differ in size";
    case MatchError::kBadType: return "images must be 8-bit single-channel";
    case MatchError::kOutsideImage: return "candidate patch lies outside the image";
    case MatchError::kTextureless: return "candidate patch has too little texture to match";
    case MatchError::kNoRange: return "no disparity in the search range fits inside the image";
  }
  return "unknown";
}

Result<DisparityMatch, MatchError> matchDisparity(const cv::Mat& left, const cv::Mat& right,
                                                  const cv::Rect& region, const MatchParams& p) {
  using R = Result<DisparityMatch, MatchError>;
  if (left.empty() || right.empty()) return R::failure(MatchError::kEmptyImage);
  if (left.size() != right.size()) return R::failure(MatchError::kSizeMismatch);
  if (left.type() != CV_8UC1 || right.type() != CV_8UC1) return R::failure(MatchError::kBadType);

  // The patch: the region clamped to [min_side, max_side] around the region's centre.
  const int w = std::clamp(region.width, p.min_patch_side, p.max_patch_side);
  const int h = std::clamp(region.height, p.min_patch_side, p.max_patch_side);
  const double cx = region.x + 0.5 * (region.width - 1);
  const double cy = region.y + 0.5 * (region.height - 1);
  cv::Rect patch(static_cast<int>(std::lround(cx - 0.5 * (w - 1))),
                 static_cast<int>(std::lround(cy - 0.5 * (h - 1))), w, h);
  patch &= cv::Rect(0, 0, left.cols, left.rows);
  if (patch.width < p.min_patch_side || patch.height < p.min_patch_side)
    return R::failure(MatchError::kOutsideImage);

  const cv::Mat tmpl = left(patch);
  cv::Scalar mean, stddev;
  cv::meanStdDev(tmpl, mean, stddev);
  if (stddev[0] < p.min_texture) return R::failure(MatchError::kTextureless);

  // Right-image candidates start at x - d; keep them inside the image.
  const int d_lo = std::max(0, static_cast<int>(std::ceil(p.min_disparity)));
  const int d_hi = std::min(static_cast<int>(std::floor(p.max_disparity)), patch.x);
  if (d_hi < d_lo || patch.x - d_lo + patch.width > right.cols) return R::failure(MatchError::kNoRange);
  const cv::Rect strip(patch.x - d_hi, patch.y, patch.width + (d_hi - d_lo), patch.height);
  cv::Mat scores;  // 1 x n, index i <-> d = d_hi - i
  cv::matchTemplate(right(strip), tmpl, scores, cv::TM_CCOEFF_NORMED);
  const int n = scores.cols;
  const float* s = scores.ptr<float>(0);
  int best = 0;
  for (int i = 1; i < n; ++i)
    if (s[i] > s[best]) best = i;
  // Second peak: the best local maximum at least 2 samples from the best.
  double second = -1;
  for (int i = 0; i < n; ++i) {
    if (std::abs(i - best) < 2) continue;
    const bool peak = (i == 0 || s[i] >= s[i - 1]) && (i == n - 1 || s[i] >= s[i + 1]);
    if (peak) second = std::max(second, static_cast<double>(s[i]));
  }
  double offset = 0;  // sub-pixel, in index units
  if (best > 0 && best < n - 1) {
    const double a = s[best - 1], b = s[best], c = s[best + 1];
    const double den = a - 2 * b + c;
    if (den < 0) offset = std::clamp(0.5 * (a - c) / den, -0.5, 0.5);
  }
  DisparityMatch m;
  m.patch = patch;
  m.disparity = d_hi - (best + offset);
  m.ncc = s[best];
  m.second_ncc = second;
  const double uniqueness = std::clamp((m.ncc - std::max(second, 0.0)) / 0.2, 0.0, 1.0);
  const double texture = std::clamp(stddev[0] / (4.0 * p.min_texture), 0.0, 1.0);
  m.confidence = std::max(0.0, m.ncc) * uniqueness * texture;
  m.ok = m.confidence >= p.min_confidence;
  return m;
}

}  // namespace saccade::geometry
