#include "verify/affine_look.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <tuple>

#include <opencv2/imgproc.hpp>

namespace saccade::verify::detail {

void buildAffineSample(const cv::Mat& sample_grey, const VerifierParams& p, AffineSample& out) {
  const int long_side = std::max(sample_grey.cols, sample_grey.rows);
  const double f = std::min(1.0, static_cast<double>(p.affine_sample_side) / long_side);
  cv::Mat small;
  if (f < 1.0) {
    cv::resize(sample_grey, small, cv::Size(), f, f, cv::INTER_AREA);
  } else {
    small = sample_grey;
  }
  std::vector<float> tilts{1.0f}, rolls{0.0f};
  for (int k = 1; k <= p.affine_max_tilt_index; ++k) {
    const double t = std::pow(std::sqrt(2.0), k);
    const double step = 72.0 / t;
    for (double r = 0.0; r < 180.0 - 1e-6; r += step) {
      tilts.push_back(static_cast<float>(t));
      rolls.push_back(static_cast<float>(r));
    }
  }
  auto asift = cv::AffineFeature::create(cv::SIFT::create(p.affine_view_features, p.octave_layers));
  asift->setViewParams(tilts, rolls);
  std::vector<cv::KeyPoint> kp;
  asift->detectAndCompute(small, cv::noArray(), kp, out.desc);
  if (out.desc.type() != CV_32F) out.desc.convertTo(out.desc, CV_32F);
  const double sx = static_cast<double>(sample_grey.cols) / small.cols;
  const double sy = static_cast<double>(sample_grey.rows) / small.rows;
  out.pts.clear();
  out.pts.reserve(kp.size());
  for (const auto& k : kp) {
    // Pixel centres: small x maps to (x + 0.5) * sx - 0.5.
    out.pts.emplace_back(static_cast<float>((k.pt.x + 0.5) * sx - 0.5), static_cast<float>((k.pt.y + 0.5) * sy - 0.5));
  }
  out.same_radius = std::max(4.0f, 0.02f * static_cast<float>(long_side));
  out.views = static_cast<int>(tilts.size());
  out.matcher = cv::BFMatcher::create(cv::NORM_L2);
  if (!out.desc.empty()) {
    out.matcher->add(std::vector<cv::Mat>{out.desc});
    out.matcher->train();
  }
}

void matchAffine(AffineSample& s, const std::vector<cv::KeyPoint>& frame_kp, const cv::Mat& frame_desc, double ratio,
                 std::vector<cv::Point2f>& sample_pts, std::vector<cv::Point2f>& work_pts) {
  if (frame_kp.empty() || s.desc.empty() || frame_desc.rows != static_cast<int>(frame_kp.size())) return;
  // Enough neighbours to step over one sample point seen in several neighbouring views.
  constexpr int kNeighbours = 8;
  s.knn.clear();
  s.matcher->knnMatch(frame_desc, s.knn, kNeighbours);
  const float r2 = s.same_radius * s.same_radius;
  std::set<std::tuple<int, int, int, int>> seen;
  for (const auto& k : s.knn) {
    if (k.size() < 2) continue;
    const cv::Point2f best = s.pts[static_cast<std::size_t>(k[0].trainIdx)];
    float rival = -1.0f;
    for (std::size_t j = 1; j < k.size(); ++j) {
      const cv::Point2f d = s.pts[static_cast<std::size_t>(k[j].trainIdx)] - best;
      if (d.x * d.x + d.y * d.y > r2) {
        rival = k[j].distance;
        break;
      }
    }
    // Every neighbour is the same point: the farthest of them bounds the rival from below.
    if (rival < 0.0f) rival = k.back().distance;
    if (!(k[0].distance < static_cast<float>(ratio) * rival)) continue;
    const cv::Point2f w = frame_kp[static_cast<std::size_t>(k[0].queryIdx)].pt;
    const auto key = std::make_tuple(static_cast<int>(std::lround(w.x)), static_cast<int>(std::lround(w.y)),
                                     static_cast<int>(std::lround(best.x)), static_cast<int>(std::lround(best.y)));
    if (!seen.insert(key).second) continue;  // SIFT's duplicate orientations, or two views alike
    sample_pts.push_back(best);
    work_pts.push_back(w);
  }
}

double inlierSpread(const std::vector<cv::Point2f>& sample_pts, const std::vector<unsigned char>& mask,
                    cv::Size sample_size) {
  std::vector<cv::Point2f> in;
  for (std::size_t i = 0; i < sample_pts.size() && i < mask.size(); ++i) {
    if (mask[i] != 0) in.push_back(sample_pts[i]);
  }
  if (in.size() < 3) return 0.0;
  std::vector<cv::Point2f> hull;
  cv::convexHull(in, hull);
  const double a = cv::contourArea(hull);
  return std::clamp(a / (static_cast<double>(sample_size.width) * sample_size.height), 0.0, 1.0);
}

}  // namespace saccade::verify::detail
