// StereoRectifier: undistorts and rectifies a wide stereo pair with maps computed once from a
// StereoCalibration (cv::initUndistortRectifyMap, fixed-point maps) and one cv::remap per image.
// Immutable after construction: apply() is const and reentrant (each caller its own output).
#pragma once

#include <string>

#include <opencv2/core/mat.hpp>

#include "calib/stereo_calibration.h"

namespace saccade::camera {

class StereoRectifier {
 public:
  explicit StereoRectifier(const calib::StereoCalibration& c);
  cv::Size size() const { return size_; }
  // Rectifies one camera's image (side 0 left, 1 right) into out, reusing out's buffer when it
  // has the right size and type. in must be size() and must not share out's buffer; otherwise
  // returns an error message (and leaves out alone), empty on success.
  std::string apply(int side, const cv::Mat& in, cv::Mat& out) const;

 private:
  cv::Size size_;
  cv::Mat map1_[2], map2_[2];
};

}  // namespace saccade::camera
