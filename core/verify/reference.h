// The OpenCV-default pipeline the fast Verifier is measured against (bench `perf verify`):
// cv::SIFT::create() defaults on the full frame, FlannBasedMatcher sample -> frame, ratio 0.75,
// findHomography RANSAC (3 px), then the same sanity checks and inlier threshold as Verifier.
// Thread-bound like Verifier.
#pragma once

#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "common/result.h"
#include "verify/verifier.h"

namespace saccade::verify {

class ReferenceVerifier {
 public:
  // Only min_inliers and the sanity-check fields of params are used; the rest is OpenCV's default.
  static Result<ReferenceVerifier, std::string> create(const cv::Mat& sample, const VerifierParams& params = {});
  ReferenceVerifier(ReferenceVerifier&&) noexcept;
  ReferenceVerifier& operator=(ReferenceVerifier&&) noexcept;
  ~ReferenceVerifier();

  Verdict verify(const cv::Mat& frame);

 private:
  template <typename, typename>
  friend class saccade::Result;
  ReferenceVerifier();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace saccade::verify
