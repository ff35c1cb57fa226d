// The decision shared by the fast verifier and the OpenCV-default reference pipeline: RANSAC
// homography on ratio-tested matches, sanity checks on the projected sample outline, inlier
// threshold. Reentrant (pure function).
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "verify/verifier.h"

namespace saccade::verify {

// sample_pts[i] (sample pixels) matches work_pts[i] (pixels of the analysed image); work_to_frame
// maps analysed-image pixels to frame pixels (identity when the full frame was analysed).
// Fills every field of the verdict but ms; inlier_mask (optional) gets RANSAC's mask.
Verdict decide(const std::vector<cv::Point2f>& sample_pts, const std::vector<cv::Point2f>& work_pts,
               cv::Size sample_size, const cv::Matx33d& work_to_frame, const VerifierParams& params,
               std::vector<unsigned char>* inlier_mask = nullptr);

// The sanity checks alone, on a homography sample -> frame. kTarget when it passes.
Reason checkHomography(const cv::Matx33d& h, cv::Size sample_size, const VerifierParams& params,
                       std::array<cv::Point2f, 4>* quad);

}  // namespace saccade::verify
