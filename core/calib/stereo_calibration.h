// StereoCalibration: what a stereo calibration produces and what rectification needs, in
// OpenCV's conventions. A plain value (header only, so the camera driver can carry one without
// linking the calibration code). Thread-safety: a value.
#pragma once

#include <vector>

#include <opencv2/core/matx.hpp>
#include <opencv2/core/types.hpp>

namespace saccade::calib {

struct StereoCalibration {
  cv::Size image_size;  // the size the cameras were calibrated at (one camera's image)
  // Intrinsics: K = [fx 0 cx; 0 fy cy; 0 0 1] in pixels; D = (k1, k2, p1, p2[, k3[, k4, k5, k6]]).
  cv::Matx33d K1 = cv::Matx33d::eye(), K2 = cv::Matx33d::eye();
  std::vector<double> D1, D2;
  // Extrinsics: a point X in the left camera's frame is R X + T in the right camera's frame
  // (T in the board's unit, metres when the square size was given in metres).
  cv::Matx33d R = cv::Matx33d::eye();
  cv::Vec3d T{0, 0, 0};
  // Rectification (cv::stereoRectify): Rk rotates camera k's frame into the common rectified one,
  // Pk projects rectified points into the rectified image k; Q reprojects disparity to depth.
  cv::Matx33d R1 = cv::Matx33d::eye(), R2 = cv::Matx33d::eye();
  cv::Matx34d P1 = cv::Matx34d::eye(), P2 = cv::Matx34d::eye();
  cv::Matx44d Q = cv::Matx44d::eye();

  double baseline() const { return cv::norm(T); }
  // Focal length of the rectified pair (both images share it), pixels.
  double rectifiedFocal() const { return P1(0, 0); }
};

}  // namespace saccade::calib
