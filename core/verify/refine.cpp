#include "verify/refine.h"

#include <algorithm>
#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace saccade::verify {
namespace {

constexpr int kRadius = 8;          // template 17 x 17 frame pixels
constexpr double kMinScore = 0.8;   // normalised cross-correlation to accept a lock
constexpr double kMinStdDev = 6.0;  // grey levels: flatter patches cannot be located
constexpr double kRefitPx = 1.5;    // RANSAC distance of the re-fit, frame pixels

cv::Point2d apply(const cv::Matx33d& h, cv::Point2d p) {
  const cv::Vec3d q = h * cv::Vec3d(p.x, p.y, 1.0);
  return {q[0] / q[2], q[1] / q[2]};
}

// Vertex of the parabola through (-1, a), (0, b), (1, c).
double peakOffset(float a, float b, float c) {
  const double d = static_cast<double>(a) - 2.0 * b + c;
  return std::abs(d) < 1e-9 ? 0.0 : std::clamp(0.5 * (a - c) / d, -0.5, 0.5);
}

}  // namespace

bool refineHomography(const cv::Mat& sample, const cv::Mat& frame, const std::vector<cv::Point2f>& sample_pts,
                      int search_px, int max_points, cv::Matx33d& h) {
  if (sample_pts.empty() || max_points < 1) return false;
  const cv::Matx33d h_inv = h.inv();
  const cv::Rect sample_rect(0, 0, sample.cols, sample.rows);
  const cv::Rect frame_rect(0, 0, frame.cols, frame.rows);
  const int side = 2 * kRadius + 1;
  const std::size_t step = std::max<std::size_t>(1, sample_pts.size() / static_cast<std::size_t>(max_points));
  std::vector<cv::Point2f> src, dst;
  cv::Mat tmpl, score;
  for (std::size_t i = 0; i < sample_pts.size(); i += step) {
    const cv::Point2d f = apply(h, sample_pts[i]);
    const cv::Point fc(static_cast<int>(std::lround(f.x)), static_cast<int>(std::lround(f.y)));
    const cv::Rect search(fc.x - kRadius - search_px, fc.y - kRadius - search_px, side + 2 * search_px,
                          side + 2 * search_px);
    if ((search & frame_rect) != search) continue;
    // The template must come from inside the sample: check its four corners mapped back.
    bool inside = true;
    for (const cv::Point2d c :
         {cv::Point2d(fc.x - kRadius, fc.y - kRadius), cv::Point2d(fc.x + kRadius, fc.y - kRadius),
          cv::Point2d(fc.x + kRadius, fc.y + kRadius), cv::Point2d(fc.x - kRadius, fc.y + kRadius)}) {
      const cv::Point2d s = apply(h_inv, c);
      inside = inside && s.x >= 0 && s.y >= 0 && s.x <= sample.cols - 1 && s.y <= sample.rows - 1;
    }
    if (!inside) continue;
    // Template pixel (j, k) shows what h predicts at frame pixel (fc.x - r + j, fc.y - r + k).
    const cv::Matx33d shift(1, 0, -(fc.x - kRadius), 0, 1, -(fc.y - kRadius), 0, 0, 1);
    cv::warpPerspective(sample, tmpl, cv::Mat(shift * h), cv::Size(side, side), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    cv::Scalar mean, sd;
    cv::meanStdDev(tmpl, mean, sd);
    if (sd[0] < kMinStdDev) continue;
    cv::matchTemplate(frame(search), tmpl, score, cv::TM_CCOEFF_NORMED);
    double best = 0;
    cv::Point at;
    cv::minMaxLoc(score, nullptr, &best, nullptr, &at);
    // A peak on the border may lie outside the window: not a lock.
    if (best < kMinScore || at.x == 0 || at.y == 0 || at.x == score.cols - 1 || at.y == score.rows - 1) continue;
    const double dx =
        peakOffset(score.at<float>(at.y, at.x - 1), score.at<float>(at.y, at.x), score.at<float>(at.y, at.x + 1));
    const double dy =
        peakOffset(score.at<float>(at.y - 1, at.x), score.at<float>(at.y, at.x), score.at<float>(at.y + 1, at.x));
    const cv::Point2d s = apply(h_inv, cv::Point2d(fc.x, fc.y));
    src.emplace_back(static_cast<float>(s.x), static_cast<float>(s.y));
    dst.emplace_back(static_cast<float>(fc.x + (at.x - search_px) + dx),
                     static_cast<float>(fc.y + (at.y - search_px) + dy));
  }
  if (src.size() < 8) return false;
  cv::Mat mask;
  const cv::Mat refined = cv::findHomography(src, dst, cv::RANSAC, kRefitPx, mask);
  if (refined.empty() || cv::countNonZero(mask) < 8) return false;
  h = cv::Matx33d(refined);
  return true;
}

}  // namespace saccade::verify
