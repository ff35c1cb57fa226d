#include "verify/verifier.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include <opencv2/features2d.hpp>
#include <opencv2/flann.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "verify/affine_look.h"
#include "verify/geometry_check.h"
#include "verify/image_decode.h"
#include "verify/image_prep.h"
#include "verify/refine.h"

namespace saccade::verify {

Status VerifierParams::validate() const {
  if (min_inliers < 4) return invalidArgument("verify.min_inliers: must be >= 4 (a homography needs 4 points)");
  if (max_attempts < 1) return invalidArgument("verify.max_attempts: must be >= 1");
  if (early_negative_matches < 0) return invalidArgument("verify.early_negative_matches: must be >= 0 (0: never)");
  // The ranges of the configuration's keys (daemon/config/schema_search.cpp; ConfigSchema tests).
  if (!(ratio >= 0.1 && ratio <= 1.0)) return invalidArgument("verify.ratio: must be in [0.1, 1]");
  if (!(ransac_reproj_px >= 0.1 && ransac_reproj_px <= 100))
    return invalidArgument("verify.ransac_reproj_px: must be in [0.1, 100]");
  if (work_long_side < 64) return invalidArgument("verify.work_long_side: must be >= 64 pixels");
  if (second_look_min_inliers < 0)
    return invalidArgument("verify.second_look_min_inliers: must be >= 0 (0: no second look)");
  if (second_look_long_side < 64) return invalidArgument("verify.second_look_long_side: must be >= 64 pixels");
  if (!(hint_margin >= 0.0 && hint_margin <= 4.0)) return invalidArgument("verify.hint_margin: must be in [0, 4]");
  if (max_frame_features < 0) return invalidArgument("verify.max_frame_features: must be >= 0 (0: no cap)");
  if (max_sample_features < 0) return invalidArgument("verify.max_sample_features: must be >= 0 (0: no cap)");
  if (min_sample_features < min_inliers)
    return invalidArgument("verify.min_sample_features: must be >= min_inliers, or no frame could ever pass");
  if (octave_layers < 1 || octave_layers > 8) return invalidArgument("verify.octave_layers: must be in [1, 8]");
  if (refine_max_points < 8) return invalidArgument("verify.refine_max_points: must be >= 8");
  if (flann_checks < 1) return invalidArgument("verify.flann_checks: must be >= 1");
  if (!(min_scale > 0.0 && min_scale < max_scale))
    return invalidArgument("verify.min_scale: must be > 0 and < max_scale");
  if (!(max_aspect_change >= 1.0)) return invalidArgument("verify.max_aspect_change: must be >= 1");
  if (near_miss_min_inliers < 0)
    return invalidArgument("verify.near_miss_min_inliers: must be >= 0 (0: never a near miss)");
  if (affine_min_inliers < 4)
    return invalidArgument("verify.affine_min_inliers: must be >= 4 (a homography needs 4 points)");
  if (affine_long_side < 64) return invalidArgument("verify.affine_long_side: must be >= 64 pixels");
  if (affine_sample_side < 64) return invalidArgument("verify.affine_sample_side: must be >= 64 pixels");
  if (affine_max_tilt_index < 0 || affine_max_tilt_index > 6)
    return invalidArgument("verify.affine_max_tilt_index: must be in [0, 6] (tilt sqrt(2)^6 = 8, 83 degrees)");
  if (affine_view_features < 0) return invalidArgument("verify.affine_view_features: must be >= 0 (0: no cap)");
  if (!(affine_min_spread >= 0.0 && affine_min_spread <= 1.0))
    return invalidArgument("verify.affine_min_spread: must be in [0, 1]");
  return Ok{};
}

const char* toString(Reason r) {
  switch (r) {
    case Reason::kTarget:
      return "target";
    case Reason::kTooFewMatches:
      return "too few matches";
    case Reason::kNoHomography:
      return "no homography";
    case Reason::kDegenerate:
      return "degenerate homography";
    case Reason::kImplausibleScale:
      return "implausible scale or shape";
    case Reason::kNotConvex:
      return "quadrilateral not convex";
    case Reason::kTooFewInliers:
      return "too few inliers";
    case Reason::kNoFrame:
      return "no frame";
    case Reason::kBadFrame:
      return "bad frame";
  }
  return "?";
}

using detail::stretchContrast;
using detail::toGrey;

struct Verifier::Impl {
  VerifierParams params;
  cv::Size sample_size;
  cv::Mat sample_grey;  // for the refinement's templates
  std::vector<cv::KeyPoint> sample_kp;
  cv::Mat sample_desc;  // CV_32F, one row per sample keypoint; the index points into it
  cv::Ptr<cv::SIFT> sift;
  std::unique_ptr<cv::flann::Index> index;  // exact_matching = false
  cv::Ptr<cv::BFMatcher> bf;                // exact_matching = true
  std::vector<std::vector<cv::DMatch>> knn;
  // Scratch reused between frames (no allocation once the sizes settle).
  cv::Mat grey, work, frame_desc, knn_idx, knn_dist;
  std::vector<cv::KeyPoint> frame_kp;
  std::vector<cv::Point2f> sample_pts, work_pts, inlier_pts;
  std::vector<unsigned char> inlier_mask;
  std::unique_ptr<detail::AffineSample> affine;  // the affine look's sample side, built on first use
};

Verifier::Verifier() = default;
Verifier::Verifier(Verifier&&) noexcept = default;
Verifier& Verifier::operator=(Verifier&&) noexcept = default;
Verifier::~Verifier() = default;

Result<Verifier, std::string> Verifier::create(const cv::Mat& sample, const VerifierParams& params) {
  using R = Result<Verifier, std::string>;
  if (Status valid = params.validate(); !valid) return R::failure(valid.error().message);
  if (sample.empty()) return R::failure("verify: the sample image is empty");
  auto impl = std::make_unique<Impl>();
  cv::Mat grey;
  if (!toGrey(sample, grey))
    return R::failure("verify: the sample image must be 8-bit grey, BGR or BGRA (got type " +
                      std::to_string(sample.type()) + ")");
  impl->params = params;
  impl->sample_size = grey.size();
  impl->sample_grey = grey.clone();  // owned: the caller's image may change after create()
  if (params.stretch_contrast) stretchContrast(impl->sample_grey);
  try {
    // The sample keeps its own resolution: its features then span every scale the frame may show.
    auto sample_sift = cv::SIFT::create(params.max_sample_features, params.octave_layers);
    sample_sift->detectAndCompute(impl->sample_grey, cv::noArray(), impl->sample_kp, impl->sample_desc);
  } catch (const cv::Exception& e) {
    return R::failure(std::string("verify: SIFT failed on the sample image: ") + e.what());
  }
  const int n = static_cast<int>(impl->sample_kp.size());
  if (n < params.min_sample_features)
    return R::failure("verify: the sample image has too few features (" + std::to_string(n) + " < " +
                      std::to_string(params.min_sample_features) +
                      " SIFT keypoints; a flat or tiny image cannot be verified)");
  impl->sift = cv::SIFT::create(params.max_frame_features, params.octave_layers);
  if (params.exact_matching) {
    impl->bf = cv::BFMatcher::create(cv::NORM_L2);
    impl->bf->add(std::vector<cv::Mat>{impl->sample_desc});
    impl->bf->train();
  } else {
    // Same index as FlannBasedMatcher's default (4 randomised KD-trees), built once.
    impl->index = std::make_unique<cv::flann::Index>(impl->sample_desc, cv::flann::KDTreeIndexParams(4));
  }
  Verifier v;
  v.impl_ = std::move(impl);
  return v;
}

Result<Verifier, std::string> Verifier::fromFile(const std::string& path, const VerifierParams& params) {
  const auto img = readImageFile(path, kDefaultMaxSamplePixels);
  if (!img) return Result<Verifier, std::string>::failure("verify: cannot read the sample image: " + img.error());
  auto r = create(img.value(), params);
  if (!r) return Result<Verifier, std::string>::failure(r.error() + " ('" + path + "')");
  return r;
}

const VerifierParams& Verifier::params() const { return impl_->params; }
cv::Size Verifier::sampleSize() const { return impl_->sample_size; }
int Verifier::sampleFeatures() const { return static_cast<int>(impl_->sample_kp.size()); }
int Verifier::affineSampleViews() const { return impl_->affine ? impl_->affine->views : 0; }
int Verifier::affineSampleFeatures() const { return impl_->affine ? impl_->affine->desc.rows : 0; }

Verdict Verifier::verify(const cv::Mat& frame, std::optional<cv::Rect> hint) {
  // OpenCV reports impossible inputs by exception; the runtime path turns them into a verdict.
  try {
    const VerifierParams& p = impl_->params;
    // A near miss: a sane outline (the reason would differ otherwise), short of min_inliers by
    // no more than the evidence near_miss_min_inliers asks for, whose centre lies in the frame.
    auto mark = [&](Verdict v) {
      if (!v.is_target && p.near_miss_min_inliers > 0 && v.reason == Reason::kTooFewInliers &&
          v.inliers >= p.near_miss_min_inliers) {
        cv::Point2f c(0, 0);
        for (const auto& q : v.quad) c += 0.25f * q;
        v.near_miss =
            c.x >= 0 && c.y >= 0 && c.x < static_cast<float>(frame.cols) && c.y < static_cast<float>(frame.rows);
      }
      return v;
    };
    Verdict v = verifyImpl(frame, hint, p.work_long_side);
    if (v.is_target || p.second_look_min_inliers <= 0 || v.reason != Reason::kTooFewInliers ||
        v.inliers < p.second_look_min_inliers) {
      return mark(v);
    }
    // The outline the coarse homography found (sane, or the reason would differ).
    cv::Rect2f box = cv::boundingRect(std::vector<cv::Point2f>(v.quad.begin(), v.quad.end()));
    const cv::Rect region = cv::Rect(box) & cv::Rect(0, 0, frame.cols, frame.rows);
    if (region.width < 16 || region.height < 16) return mark(v);
    Verdict closer = verifyImpl(frame, region, p.second_look_long_side);
    closer.ms += v.ms;
    if (closer.is_target || closer.inliers > v.inliers) return mark(closer);
    v.ms = closer.ms;
    return mark(v);
  } catch (const cv::Exception&) {
    Verdict v;
    v.reason = Reason::kBadFrame;
    return v;
  }
}

bool Verifier::prepareWork(const cv::Mat& frame, std::optional<cv::Rect> hint, int work_long_side, double& scale,
                           cv::Matx33d& work_to_frame) {
  Impl& m = *impl_;
  const VerifierParams& p = m.params;
  if (!toGrey(frame, m.grey)) return false;

  // Region of interest: the hint grown by its margin, else the whole frame.
  const cv::Rect full(0, 0, m.grey.cols, m.grey.rows);
  cv::Rect roi = full;
  if (hint && hint->area() > 0) {
    const int mx = static_cast<int>(std::lround(hint->width * p.hint_margin));
    const int my = static_cast<int>(std::lround(hint->height * p.hint_margin));
    const cv::Rect grown = cv::Rect(hint->x - mx, hint->y - my, hint->width + 2 * mx, hint->height + 2 * my) & full;
    if (grown.width >= 16 && grown.height >= 16) roi = grown;
  }

  // SIFT doubles its input before the first octave, so a frame downscaled to work_long_side
  // still keeps features down to about half the frame's own finest scale. The target fills much
  // of a telephoto frame, so its features lie well above that.
  scale = std::min(1.0, static_cast<double>(work_long_side) / std::max(roi.width, roi.height));
  if (scale < 1.0) {
    cv::resize(m.grey(roi), m.work, cv::Size(), scale, scale, cv::INTER_AREA);
  } else if (p.stretch_contrast) {
    m.grey(roi).copyTo(m.work);  // the stretch below must not write into the caller's frame
  } else {
    m.work = m.grey(roi);
  }
  if (p.stretch_contrast) stretchContrast(m.work);
  const double sx = static_cast<double>(roi.width) / m.work.cols;  // exact per-axis factors
  const double sy = static_cast<double>(roi.height) / m.work.rows;
  // Pixel centres: work x maps to frame (x + 0.5) * sx - 0.5 + roi.x.
  work_to_frame = cv::Matx33d(sx, 0, 0.5 * sx - 0.5 + roi.x, 0, sy, 0.5 * sy - 0.5 + roi.y, 0, 0, 1);

  return true;
}

Verdict Verifier::verifyImpl(const cv::Mat& frame, std::optional<cv::Rect> hint, int work_long_side) {
  const auto t0 = std::chrono::steady_clock::now();
  Impl& m = *impl_;
  const VerifierParams& p = m.params;
  auto finish = [&](Verdict v) {
    v.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return v;
  };
  double scale = 1.0;
  cv::Matx33d work_to_frame;
  if (!prepareWork(frame, hint, work_long_side, scale, work_to_frame)) {
    Verdict v;
    v.reason = Reason::kBadFrame;
    return finish(v);
  }
  const double sx = work_to_frame(0, 0), sy = work_to_frame(1, 1);

  m.frame_kp.clear();
  m.sift->detectAndCompute(m.work, cv::noArray(), m.frame_kp, m.frame_desc);
  m.sample_pts.clear();
  m.work_pts.clear();
  // With no keypoints SIFT leaves the descriptor matrix as it was: the previous frame's rows.
  const bool have = !m.frame_kp.empty() && m.frame_desc.rows == static_cast<int>(m.frame_kp.size());
  if (have && p.exact_matching) {
    // Frame -> sample against the stored sample descriptors.
    m.knn.clear();  // knnMatch appends to what the vector holds
    m.bf->knnMatch(m.frame_desc, m.knn, 2);
    for (const auto& k : m.knn) {
      if (k.size() == 2 && k[0].distance < static_cast<float>(p.ratio) * k[1].distance) {
        m.sample_pts.push_back(m.sample_kp[static_cast<std::size_t>(k[0].trainIdx)].pt);
        m.work_pts.push_back(m.frame_kp[static_cast<std::size_t>(k[0].queryIdx)].pt);
      }
    }
  } else if (have) {
    // Frame -> sample: the sample's index is built once; FLANN returns squared L2 distances.
    m.index->knnSearch(m.frame_desc, m.knn_idx, m.knn_dist, 2, cv::flann::SearchParams(p.flann_checks));
    const float r2 = static_cast<float>(p.ratio * p.ratio);
    for (int i = 0; i < m.knn_idx.rows; ++i) {
      const int best = m.knn_idx.at<int>(i, 0);
      if (best < 0 || m.knn_idx.at<int>(i, 1) < 0) continue;
      if (m.knn_dist.at<float>(i, 0) < r2 * m.knn_dist.at<float>(i, 1)) {
        m.sample_pts.push_back(m.sample_kp[static_cast<std::size_t>(best)].pt);
        m.work_pts.push_back(m.frame_kp[static_cast<std::size_t>(i)].pt);
      }
    }
  }
  Verdict v = decide(m.sample_pts, m.work_pts, m.sample_size, work_to_frame, p, &m.inlier_mask);
  if (v.is_target && p.refine_homography && scale < 1.0) {
    m.inlier_pts.clear();
    for (std::size_t i = 0; i < m.inlier_mask.size(); ++i) {
      if (m.inlier_mask[i] != 0) m.inlier_pts.push_back(m.sample_pts[i]);
    }
    // Search a little beyond one work pixel, the precision of the coarse estimate.
    const int search = static_cast<int>(std::ceil(1.5 * std::max(sx, sy))) + 1;
    cv::Matx33d h = v.homography;
    std::array<cv::Point2f, 4> quad{};
    if (refineHomography(m.sample_grey, m.grey, m.inlier_pts, search, p.refine_max_points, h) &&
        checkHomography(h, m.sample_size, p, &quad) == Reason::kTarget) {
      v.homography = h * (1.0 / h(2, 2));
      v.quad = quad;
    }
  }
  return finish(v);
}

AttemptsVerdict Verifier::verifyAttempts(const FrameSource& source, int n, std::optional<cv::Rect> hint) {
  if (n <= 0) n = impl_->params.max_attempts;
  AttemptsVerdict out;
  out.verdict.reason = Reason::kNoFrame;
  cv::Mat frame;
  bool have_best = false;
  for (int i = 0; i < n; ++i) {
    if (!source(frame)) break;
    ++out.attempts;
    Verdict v = verify(frame, hint);
    if (v.is_target) {
      out.verdict = v;
      return out;
    }
    const bool clear_negative =
        impl_->params.early_negative_matches > 0 && v.good_matches < impl_->params.early_negative_matches;
    if (!have_best || v.inliers > out.verdict.inliers) {
      out.verdict = v;
      have_best = true;
    }
    if (clear_negative) break;
  }
  return out;
}

bool Verifier::prepareAffine() {
  if (impl_->affine) return true;
  try {
    auto a = std::make_unique<detail::AffineSample>();
    detail::buildAffineSample(impl_->sample_grey, impl_->params, *a);
    impl_->affine = std::move(a);
    return true;
  } catch (const cv::Exception&) {
    return false;
  }
}

Verdict Verifier::verifyAffine(const cv::Mat& frame, std::optional<cv::Rect> roi) {
  const auto t0 = std::chrono::steady_clock::now();
  Impl& m = *impl_;
  const VerifierParams& p = m.params;
  auto finish = [&](Verdict v) {
    v.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return v;
  };
  Verdict v;
  try {
    if (!p.affine_look) return finish(v);
    if (!prepareAffine()) {
      v.reason = Reason::kBadFrame;  // the sample's views failed: no second look possible
      return finish(v);
    }
    double scale = 1.0;
    cv::Matx33d work_to_frame;
    if (!prepareWork(frame, roi, p.affine_long_side, scale, work_to_frame)) {
      v.reason = Reason::kBadFrame;
      return finish(v);
    }
    m.frame_kp.clear();
    m.sift->detectAndCompute(m.work, cv::noArray(), m.frame_kp, m.frame_desc);
    m.sample_pts.clear();
    m.work_pts.clear();
    detail::matchAffine(*m.affine, m.frame_kp, m.frame_desc, p.ratio, m.sample_pts, m.work_pts);
    VerifierParams q = p;
    q.min_inliers = p.affine_min_inliers;
    v = decide(m.sample_pts, m.work_pts, m.sample_size, work_to_frame, q, &m.inlier_mask);
    if (v.is_target && detail::inlierSpread(m.sample_pts, m.inlier_mask, m.sample_size) < p.affine_min_spread) {
      v.is_target = false;
      v.reason = Reason::kTooFewInliers;
    }
    return finish(v);
  } catch (const cv::Exception&) {
    v = Verdict{};
    v.reason = Reason::kBadFrame;
    return finish(v);
  }
}

}  // namespace saccade::verify
