// Target verification on the telephoto frame (loop step 5): SIFT features of the sample image,
// ratio-tested matches, a RANSAC homography with sanity checks, and an inlier threshold.
// Thread-safety: a Verifier is thread-bound (the daemon's verifier thread); verify() mutates
// scratch state. Distinct Verifier objects are independent. The work inside one verify() runs on
// OpenCV's parallel_for_ pool, whose size the caller sets once (cv::setNumThreads).
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "common/result.h"
#include "verify/verifier_params.h"

namespace saccade::verify {

// Filled by the daemon configuration (verify: section); the defaults are the tuned values
// documented in docs/config.md. validate() names the first bad field.
enum class Reason {
  kTarget,            // verified
  kTooFewMatches,     // fewer than 4 ratio-test matches: no homography possible
  kNoHomography,      // RANSAC found no model
  kDegenerate,        // singular, mirrored or non-finite homography
  kImplausibleScale,  // the quad is far too small or large, or squashed
  kNotConvex,         // the projected sample outline is not a convex quadrilateral
  kTooFewInliers,     // a sane homography with fewer than min_inliers inliers (the affine look:
                      // fewer than affine_min_inliers, or inliers covering too little of the sample)
  kNoFrame,           // verifyAttempts: the frame source gave no frame
  kBadFrame,          // empty frame or unsupported type
};
const char* toString(Reason r);

struct Verdict {
  bool is_target = false;
  Reason reason = Reason::kTooFewMatches;
  int inliers = 0;
  int good_matches = 0;                           // matches that passed the ratio test
  cv::Matx33d homography = cv::Matx33d::zeros();  // sample pixels -> frame pixels
  // Sample corners (tl, tr, br, bl) in frame pixels; zeros when no complete outline exists.
  std::array<cv::Point2f, 4> quad{};
  double ms = 0.0;  // wall time of this verify()
  // Not the target, but a sane outline (kTooFewInliers) with at least near_miss_min_inliers
  // inliers, centred in the frame: worth a second look (verifyAffine) on quad's region.
  bool near_miss = false;
};

struct AttemptsVerdict {
  Verdict verdict;   // the first success, else the attempt with the most inliers
  int attempts = 0;  // frames actually verified
};

// Returns false when no further frame can be had (then the attempts stop).
using FrameSource = std::function<bool(cv::Mat& frame)>;

class Verifier {
 public:
  // Detects and caches the sample's keypoints, descriptors and matcher index. Refuses an empty
  // sample, an unsupported type or one with too few features (e.g. a flat image).
  static Result<Verifier, std::string> create(const cv::Mat& sample, const VerifierParams& params = {});
  // Same, reading the sample from an image file (grey or colour).
  static Result<Verifier, std::string> fromFile(const std::string& path, const VerifierParams& params = {});

  Verifier(Verifier&&) noexcept;
  Verifier& operator=(Verifier&&) noexcept;
  ~Verifier();

  // frame: CV_8UC1, CV_8UC3 (BGR) or CV_8UC4. hint: where the target is expected, in frame pixels.
  Verdict verify(const cv::Mat& frame, std::optional<cv::Rect> hint = std::nullopt);
  // Up to n attempts (n <= 0: params.max_attempts), each on a fresh frame from source, stopping
  // at the first success.
  AttemptsVerdict verifyAttempts(const FrameSource& source, int n = 0, std::optional<cv::Rect> hint = std::nullopt);
  // The second look at a near miss: plain SIFT of the region roi (grown by hint_margin; the whole
  // frame if none) downscaled to affine_long_side, matched against the sample's features under
  // simulated tilts (built on the first call), a RANSAC homography with the sanity checks, at
  // least affine_min_inliers inliers spread over affine_min_spread of the sample. quad and
  // homography in frame pixels; never a near miss. Never throws.
  Verdict verifyAffine(const cv::Mat& frame, std::optional<cv::Rect> roi = std::nullopt);
  // Builds the affine look's sample views now (else the first verifyAffine() does: 0.65 s of CPU
  // for box.png, more for a larger sample). false when OpenCV fails on the sample. Never throws.
  bool prepareAffine();
  // Simulated views of the sample and their features (0 before the first verifyAffine()).
  int affineSampleViews() const;
  int affineSampleFeatures() const;

  const VerifierParams& params() const;
  cv::Size sampleSize() const;
  int sampleFeatures() const;

 private:
  template <typename, typename>
  friend class saccade::Result;
  Verifier();
  Verdict verifyImpl(const cv::Mat& frame, std::optional<cv::Rect> hint, int work_long_side);
  // Grey frame, region (hint grown by its margin) and its downscaled, stretched copy in the
  // scratch; false for a bad frame.
  bool prepareWork(const cv::Mat& frame, std::optional<cv::Rect> hint, int work_long_side, double& scale,
                   cv::Matx33d& work_to_frame);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace saccade::verify
