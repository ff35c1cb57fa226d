// A chessboard seen through a pinhole camera with OpenCV's lens distortion: exact per-pixel ray
// casting onto the board plane with box-filtered (anti-aliased) squares, optional blur and sensor
// noise. Ground truth for calibration tests. Pure; reentrant.
#pragma once

#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/matx.hpp>

#include "calib/board.h"

namespace saccade::calib {

struct PinholeCamera {
  cv::Size size{640, 480};
  cv::Matx33d K = cv::Matx33d::eye();
  std::vector<double> D;  // OpenCV's (k1, k2, p1, p2[, k3 ...]); empty: none
};

struct RenderOptions {
  double blur_sigma_px = 0.6;  // optics; 0 for none
  double noise_sigma = 2.0;    // grey levels of Gaussian sensor noise
  unsigned seed = 1;
  int background = 110;  // grey outside the board
};

// Renders one camera's views; the per-pixel rays (the costly inversion of the distortion) are
// computed once, in the constructor. render() is const and reentrant.
class BoardRenderer {
 public:
  explicit BoardRenderer(PinholeCamera camera);
  // The board (its inner corners at boardPoints(), one white square of margin around the outer
  // squares) at pose (R, t): a board point X is R X + t in the camera frame. CV_8UC1.
  cv::Mat render(const BoardSpec& board, const cv::Matx33d& R, const cv::Vec3d& t,
                 const RenderOptions& options = {}) const;
  const PinholeCamera& camera() const { return camera_; }

 private:
  PinholeCamera camera_;
  std::vector<cv::Point2f> rays_;  // per pixel, row-major: undistorted normalised coordinates
};

// One view without keeping the renderer.
cv::Mat renderBoard(const PinholeCamera& camera, const BoardSpec& board, const cv::Matx33d& R, const cv::Vec3d& t,
                    const RenderOptions& options = {});

// Where the board's inner corners appear (cv::projectPoints), for comparing with detections.
std::vector<cv::Point2f> projectBoard(const PinholeCamera& camera, const BoardSpec& board, const cv::Matx33d& R,
                                      const cv::Vec3d& t);

}  // namespace saccade::calib
