#include "verify/reference.h"

#include <chrono>
#include <vector>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "verify/geometry_check.h"

namespace saccade::verify {

struct ReferenceVerifier::Impl {
  VerifierParams params;
  cv::Size sample_size;
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create();
  std::vector<cv::KeyPoint> sample_kp;
  cv::Mat sample_desc;
};

ReferenceVerifier::ReferenceVerifier() = default;
ReferenceVerifier::ReferenceVerifier(ReferenceVerifier&&) noexcept = default;
ReferenceVerifier& ReferenceVerifier::operator=(ReferenceVerifier&&) noexcept = default;
ReferenceVerifier::~ReferenceVerifier() = default;

Result<ReferenceVerifier, std::string> ReferenceVerifier::create(const cv::Mat& sample, const VerifierParams& params) {
  using R = Result<ReferenceVerifier, std::string>;
  if (sample.empty() || sample.depth() != CV_8U)
    return R::failure("reference: the sample must be a non-empty 8-bit image");
  auto impl = std::make_unique<Impl>();
  impl->params = params;
  impl->params.ransac_reproj_px = 3.0;  // findHomography's default
  cv::Mat grey = sample;
  if (sample.channels() == 3) cv::cvtColor(sample, grey, cv::COLOR_BGR2GRAY);
  if (sample.channels() == 4) cv::cvtColor(sample, grey, cv::COLOR_BGRA2GRAY);
  impl->sample_size = grey.size();
  impl->sift->detectAndCompute(grey, cv::noArray(), impl->sample_kp, impl->sample_desc);
  if (impl->sample_kp.size() < 2) return R::failure("reference: the sample has fewer than 2 SIFT features");
  ReferenceVerifier v;
  v.impl_ = std::move(impl);
  return v;
}

Verdict ReferenceVerifier::verify(const cv::Mat& frame) {
  const auto t0 = std::chrono::steady_clock::now();
  Impl& m = *impl_;
  cv::Mat grey = frame;
  if (frame.channels() == 3) cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
  if (frame.channels() == 4) cv::cvtColor(frame, grey, cv::COLOR_BGRA2GRAY);
  std::vector<cv::KeyPoint> kp;
  cv::Mat desc;
  m.sift->detectAndCompute(grey, cv::noArray(), kp, desc);
  std::vector<cv::Point2f> obj, scene;
  if (desc.rows >= 2) {
    cv::FlannBasedMatcher matcher;
    std::vector<std::vector<cv::DMatch>> knn;
    matcher.knnMatch(m.sample_desc, desc, knn, 2);
    for (const auto& k : knn) {
      if (k.size() == 2 && k[0].distance < 0.75f * k[1].distance) {
        obj.push_back(m.sample_kp[static_cast<std::size_t>(k[0].queryIdx)].pt);
        scene.push_back(kp[static_cast<std::size_t>(k[0].trainIdx)].pt);
      }
    }
  }
  Verdict v = decide(obj, scene, m.sample_size, cv::Matx33d::eye(), m.params);
  v.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return v;
}

}  // namespace saccade::verify
