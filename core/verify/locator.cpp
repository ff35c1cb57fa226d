#include "verify/locator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "verify/appearance.h"
#include "verify/image_decode.h"
#include "verify/image_prep.h"

namespace saccade::verify {

Status LocatorParams::validate() const {
  if (!(ratio > 0 && ratio < 1)) return invalidArgument("locate.ratio: must be in (0, 1)");
  if (max_sample_features < 0) return invalidArgument("locate.max_sample_features: must be >= 0");
  if (max_frame_features < 0) return invalidArgument("locate.max_frame_features: must be >= 0");
  if (!(contrast_threshold > 0 && contrast_threshold < 1))
    return invalidArgument("locate.contrast_threshold: must be in (0, 1)");
  if (!(min_width_px >= 1)) return invalidArgument("locate.min_width_px: must be >= 1");
  if (!(max_width_frac > 0 && max_width_frac <= 4)) return invalidArgument("locate.max_width_frac: must be in (0, 4]");
  if (!(max_angle_deg > 0 && max_angle_deg <= 180)) return invalidArgument("locate.max_angle_deg: must be in (0, 180]");
  if (!(scale_bin_octaves >= 0.1 && scale_bin_octaves <= 4))
    return invalidArgument("locate.scale_bin_octaves: must be in [0.1, 4]");
  if (!(appearance_min_px >= 6 && appearance_min_px <= 1024))
    return invalidArgument("locate.appearance_min_px: must be in [6, 1024]");
  if (!(appearance_max_px >= appearance_min_px && appearance_max_px <= 2048))
    return invalidArgument("locate.appearance_max_px: must be in [appearance_min_px, 2048]");
  if (!(appearance_ratio >= 1.05 && appearance_ratio <= 2))
    return invalidArgument("locate.appearance_ratio: must be in [1.05, 2]");
  return Ok{};
}

struct Locator::Impl {
  LocatorParams params;
  cv::Size sample_size;
  cv::Point2f sample_centre;
  std::vector<cv::KeyPoint> sample_kp;
  cv::Mat sample_desc;
  cv::Mat sample_grey;             // for the appearance cue, at most 4 x appearance_max_px wide
  cv::Ptr<cv::BFMatcher> matcher;  // knnMatch is const on a matcher without a train index
};

Locator::Locator() = default;
Locator::Locator(Locator&&) noexcept = default;
Locator& Locator::operator=(Locator&&) noexcept = default;
Locator::~Locator() = default;

Result<Locator, std::string> Locator::create(const cv::Mat& sample, const LocatorParams& params) {
  using R = Result<Locator, std::string>;
  if (Status valid = params.validate(); !valid) return R::failure(valid.error().message);
  cv::Mat grey;
  if (!detail::toGrey(sample, grey)) return R::failure("locate: the sample must be an 8-bit grey or colour image");
  grey = grey.clone();
  detail::stretchContrast(grey);
  Locator loc;
  loc.impl_ = std::make_unique<Impl>();
  Impl& m = *loc.impl_;
  m.params = params;
  m.sample_size = grey.size();
  m.sample_centre = {grey.cols / 2.0f, grey.rows / 2.0f};
  try {
    auto sift = cv::SIFT::create(params.max_sample_features);
    sift->detectAndCompute(grey, cv::noArray(), m.sample_kp, m.sample_desc);
  } catch (const cv::Exception& e) {
    return R::failure(std::string("locate: SIFT failed on the sample image: ") + e.what());
  }
  if (m.sample_kp.size() < 10) {
    return R::failure("locate: the sample has only " + std::to_string(m.sample_kp.size()) +
                      " SIFT keypoints (a flat or tiny image cannot be located)");
  }
  m.matcher = cv::BFMatcher::create(cv::NORM_L2);
  const double limit = 4 * params.appearance_max_px;
  if (grey.cols > limit) {
    cv::resize(grey, m.sample_grey, cv::Size(), limit / grey.cols, limit / grey.cols, cv::INTER_AREA);
  } else {
    m.sample_grey = grey;
  }
  return loc;
}

Result<Locator, std::string> Locator::fromFile(const std::string& path, const LocatorParams& params) {
  const auto img = readImageFile(path, kDefaultMaxSamplePixels);
  if (!img) return Result<Locator, std::string>::failure("locate: cannot read " + img.error());
  return create(img.value(), params);
}

int Locator::sampleFeatures() const { return static_cast<int>(impl_->sample_kp.size()); }
const LocatorParams& Locator::params() const { return impl_->params; }

namespace {

// Adds weight w at the fractional cell (cx, cy) of a, shared bilinearly among its four cells.
void splat(cv::Mat& a, double cx, double cy, double w) {
  const int x0 = static_cast<int>(std::floor(cx));
  const int y0 = static_cast<int>(std::floor(cy));
  const double fx = cx - x0, fy = cy - y0;
  const int xs[2] = {x0, x0 + 1};
  const int ys[2] = {y0, y0 + 1};
  const double wx[2] = {1 - fx, fx};
  const double wy[2] = {1 - fy, fy};
  for (int j = 0; j < 2; ++j) {
    if (ys[j] < 0 || ys[j] >= a.rows) continue;
    for (int i = 0; i < 2; ++i) {
      if (xs[i] < 0 || xs[i] >= a.cols) continue;
      a.at<float>(ys[j], xs[i]) += static_cast<float>(w * wx[i] * wy[j]);
    }
  }
}

// The votes of every scale bin (blurred in place), as the per-cell maximum over the bins.
void mergeScaleBins(std::vector<cv::Mat>& acc, cv::Mat& votes) {
  for (auto& a : acc) {
    cv::GaussianBlur(a, a, cv::Size(5, 5), 0.8, 0.8, cv::BORDER_CONSTANT);
    // The blur keeps the sum: a vote spread over about one cell still counts about once at its
    // peak after the 3x3 box below (a target's votes scatter by a cell or so).
    cv::Mat box;
    cv::boxFilter(a, box, -1, cv::Size(3, 3), cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
    cv::max(votes, box, votes);
  }
}

}  // namespace

Evidence Locator::locate(const cv::Mat& frame, cv::Size out_size) const {
  const auto t0 = std::chrono::steady_clock::now();
  Evidence ev;
  if (out_size.width <= 0 || out_size.height <= 0) return ev;
  ev.votes = cv::Mat::zeros(out_size, CV_32F);
  cv::Mat grey;
  if (!detail::toGrey(frame, grey) || grey.cols < 16 || grey.rows < 16) return ev;
  const Impl& m = *impl_;
  const LocatorParams& p = m.params;
  cv::Mat work = grey.clone();
  detail::stretchContrast(work);
  if (p.appearance) {
    ev.appearance = templateScoreMap(
        work, m.sample_grey, widthsBetween(p.appearance_min_px, p.appearance_max_px, p.appearance_ratio), out_size);
  }

  std::vector<cv::KeyPoint> kp;
  cv::Mat desc;
  auto sift = cv::SIFT::create(p.max_frame_features, 3, p.contrast_threshold);
  sift->detectAndCompute(work, cv::noArray(), kp, desc);
  ev.frame_keypoints = static_cast<int>(kp.size());
  if (kp.empty()) return ev;

  // k = 3: the second-best match must be a different place of the sample (SIFT gives one place
  // several keypoints, one per dominant orientation, which would fail a plain ratio test).
  std::vector<std::vector<cv::DMatch>> knn;
  m.matcher->knnMatch(desc, m.sample_desc, knn, 3);

  // Hough accumulator over (scale bin, cell y, cell x): each match predicts where the sample's
  // centre is and how large the sample appears.
  const double cell_x = static_cast<double>(grey.cols) / out_size.width;
  const double cell_y = static_cast<double>(grey.rows) / out_size.height;
  const double min_r = p.min_width_px / m.sample_size.width;
  const double max_r = p.max_width_frac * grey.cols / m.sample_size.width;
  const double log_min = std::log2(min_r);
  const int bins = std::max(1, static_cast<int>(std::ceil((std::log2(max_r) - log_min) / p.scale_bin_octaves)) + 1);
  std::vector<cv::Mat> acc(static_cast<std::size_t>(bins));
  for (auto& a : acc) a = cv::Mat::zeros(out_size, CV_32F);

  for (const auto& k : knn) {
    if (k.size() < 2) continue;
    const cv::KeyPoint& s = m.sample_kp[static_cast<std::size_t>(k[0].trainIdx)];
    const cv::DMatch* second = nullptr;
    for (std::size_t j = 1; j < k.size(); ++j) {
      const cv::KeyPoint& o = m.sample_kp[static_cast<std::size_t>(k[j].trainIdx)];
      if (cv::norm(o.pt - s.pt) > std::max(2.0f, 0.5f * s.size)) {
        second = &k[j];
        break;
      }
    }
    if (second != nullptr && !(k[0].distance < p.ratio * second->distance)) continue;
    const cv::KeyPoint& f = kp[static_cast<std::size_t>(k[0].queryIdx)];
    double dangle = std::fmod(f.angle - s.angle + 540.0, 360.0) - 180.0;
    if (std::abs(dangle) > p.max_angle_deg) continue;
    const double r = f.size / s.size;
    if (!(r >= min_r && r <= max_r)) continue;
    // The rotation is small (gated above); the prediction uses the scale only.
    const double px = f.pt.x + r * (m.sample_centre.x - s.pt.x);
    const double py = f.pt.y + r * (m.sample_centre.y - s.pt.y);
    // Map cells have their centres at integers (as the saliency map's pixels).
    const double cx = (px + 0.5) / cell_x - 0.5;
    const double cy = (py + 0.5) / cell_y - 0.5;
    if (cx < -1 || cy < -1 || cx > out_size.width || cy > out_size.height) continue;
    const double b = (std::log2(r) - log_min) / p.scale_bin_octaves;
    const int b0 = std::clamp(static_cast<int>(std::floor(b)), 0, bins - 1);
    const int b1 = std::min(b0 + 1, bins - 1);
    const double fb = std::clamp(b - b0, 0.0, 1.0);
    splat(acc[static_cast<std::size_t>(b0)], cx, cy, 1 - fb);
    if (b1 != b0) splat(acc[static_cast<std::size_t>(b1)], cx, cy, fb);
    ++ev.matches;
  }

  mergeScaleBins(acc, ev.votes);
  double peak = 0;
  cv::minMaxLoc(ev.votes, nullptr, &peak);
  ev.peak = peak;
  ev.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return ev;
}

}  // namespace saccade::verify
