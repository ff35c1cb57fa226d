// The affine look's sample side (internal to saccade_verify): the sample's SIFT features under
// simulated tilts (cv::AffineFeature over SIFT), a matcher over all of them, and the ratio test
// across views. Built once per Verifier (lazily, on the first verifyAffine()); then read-only
// apart from the matcher's scratch, so thread-bound like the Verifier.
#pragma once

#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "verify/verifier_params.h"

namespace saccade::verify::detail {

struct AffineSample {
  cv::Mat desc;                              // CV_32F, one row per feature of every simulated view
  std::vector<cv::Point2f> pts;              // each row's keypoint in sample pixels (full resolution)
  float same_radius = 4.0f;                  // features of two views closer than this are one sample point
  int views = 0;                             // simulated views (the untilted one included)
  cv::Ptr<cv::BFMatcher> matcher;            // exact L2 over desc
  std::vector<std::vector<cv::DMatch>> knn;  // scratch
};

// Simulated views: tilt 1, then t = sqrt(2)^k for k = 1..max_tilt_index, each at rolls 0, 72/t,
// 2 * 72/t, ... below 180 degrees (the sampling of Morel and Yu's ASIFT). The sample is first
// downscaled to params.affine_sample_side. Throws cv::Exception from OpenCV.
void buildAffineSample(const cv::Mat& sample_grey, const VerifierParams& params, AffineSample& out);

// Ratio-tested matches frame -> sample: the second neighbour is the nearest one of another sample
// point (a feature seen in several simulated views is not its own rival). One match per pair of
// (frame point, sample point) to the pixel. Appends nothing when there are no descriptors.
void matchAffine(AffineSample& s, const std::vector<cv::KeyPoint>& frame_kp, const cv::Mat& frame_desc, double ratio,
                 std::vector<cv::Point2f>& sample_pts, std::vector<cv::Point2f>& work_pts);

// Area of the convex hull of the masked sample points over the sample's area, in [0, 1].
double inlierSpread(const std::vector<cv::Point2f>& sample_pts, const std::vector<unsigned char>& mask,
                    cv::Size sample_size);

}  // namespace saccade::verify::detail
