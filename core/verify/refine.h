// Sub-pixel refinement of a verified homography at the frame's full resolution. Reentrant.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace saccade::verify {

// Keypoints found on the downscaled work image are good to about one work pixel, i.e. several
// frame pixels. For up to max_points of the inliers (sample_pts, sample pixels), the sample patch
// around each is warped into the frame by h and re-found there by normalised cross-correlation
// within search_px; the homography is then re-fitted on the refined pairs. Returns false (h
// unchanged) when too few patches lock on. sample and frame: CV_8UC1.
bool refineHomography(const cv::Mat& sample, const cv::Mat& frame, const std::vector<cv::Point2f>& sample_pts,
                      int search_px, int max_points, cv::Matx33d& h);

}  // namespace saccade::verify
