#include "camera/rectifier.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace saccade::camera {

StereoRectifier::StereoRectifier(const calib::StereoCalibration& c) : size_(c.image_size) {
  cv::initUndistortRectifyMap(c.K1, c.D1, c.R1, c.P1, size_, CV_16SC2, map1_[0], map2_[0]);
  cv::initUndistortRectifyMap(c.K2, c.D2, c.R2, c.P2, size_, CV_16SC2, map1_[1], map2_[1]);
}

std::string StereoRectifier::apply(int side, const cv::Mat& in, cv::Mat& out) const {
  if (in.size() != size_)
    return "stereo: camera.rectification was calibrated at " + std::to_string(size_.width) + "x" +
           std::to_string(size_.height) + " but the " + (side == 0 ? "left" : "right") + " image is " +
           std::to_string(in.cols) + "x" + std::to_string(in.rows) + " (recalibrate at the size the cameras deliver)";
  if (!out.empty() && out.data == in.data) return "stereo: rectification cannot work in place";
  cv::remap(in, out, map1_[side], map2_[side], cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  return "";
}

}  // namespace saccade::camera
