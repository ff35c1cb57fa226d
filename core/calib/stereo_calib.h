// Stereo calibration from chessboard corners seen by both cameras, and the measures of its
// quality: reprojection RMS, epipolar error, and the vertical disparity left after rectification.
// Pure functions over values; reentrant.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core/types.hpp>

#include "calib/board.h"
#include "calib/stereo_calibration.h"

namespace saccade::calib {

// One stereo view of the board: the same inner corners, in the same order, in both images.
struct CornerPair {
  std::vector<cv::Point2f> left, right;
};

struct StereoCalibOptions {
  // Distortion model: 5 gives (k1, k2, p1, p2, k3), 4 drops k3 (narrow lenses), 8 the rational
  // model (k4..k6; wide lenses, needs many well-spread views).
  int distortion_coefficients = 5;
  // stereoRectify's free scaling: 0 keeps only valid pixels (zoomed in), 1 keeps every source
  // pixel (black borders).
  double alpha = 0;
  // Outliers, left out and the rest recalibrated until none is new (at most 5 rounds): a corner
  // whose rectified vertical disparity lies more than reject_k robust standard deviations
  // (1.4826 MAD over every corner kept) and reject_min_px from the median (its two detections
  // disagree, whatever the calibration); a pair whose RMS lies as far above the pairs' median, or
  // with more than half of its corners out. At least 3 pairs stay. 0: keep everything.
  double reject_k = 5;
  double reject_min_px = 0.5;
};

// A corner left out of the calibration (of a pair that stays).
struct RejectedCorner {
  std::size_t view = 0;  // index into the views given
  int corner = 0;        // in the board's order: row * columns + column
  double dy_px = 0;      // its rectified y_left - y_right when it was left out
};

// A pair left out whole.
struct RejectedView {
  std::size_t view = 0;
  std::string reason;
};

struct Rejection {
  std::vector<RejectedCorner> corners;
  std::vector<RejectedView> views;
  double dy_median_px = 0, dy_limit_px = 0;  // corners: |dy - median| above the limit (last round)
  double rms_limit_px = 0;                   // pairs: RMS above this (last round)
  int rounds = 1;                            // calibrations run
};

struct EpipolarError {
  double mean_px = 0;  // mean distance of a corner to the epipolar line of its match (both ways)
  double max_px = 0;
};

struct VerticalDisparity {
  double mean_px = 0;  // mean |y_left - y_right| of matched corners in the rectified images
  double max_px = 0;
};

struct StereoCalibResult {
  StereoCalibration calibration;
  double rms_left_px = 0;    // cv::calibrateCamera, left camera alone
  double rms_right_px = 0;   // right camera alone
  double rms_stereo_px = 0;  // cv::stereoCalibrate, both cameras jointly (the figure to quote)
  // Per pair given, the larger of its two images' RMS over its corners kept; for a pair left out,
  // its RMS in the first calibration (which had it).
  std::vector<double> per_view_rms_px;
  EpipolarError epipolar;           // over the corners kept
  VerticalDisparity rectified;      // over the corners kept
  VerticalDisparity rectified_all;  // over every corner of every pair given, the outliers too
  Rejection rejected;
};

// Calibrates each camera (cv::calibrateCamera), then both jointly (cv::stereoCalibrate refining
// the intrinsics from there), then rectifies (cv::stereoRectify, CALIB_ZERO_DISPARITY) and
// measures; leaves outliers out and recalibrates (options.reject_k). At least 3 pairs; throws
// std::invalid_argument otherwise.
StereoCalibResult calibrateStereo(const std::vector<CornerPair>& views, const BoardSpec& board, cv::Size image_size,
                                  const StereoCalibOptions& options = {});

// Fills R1, R2, P1, P2, Q from the intrinsics and extrinsics (cv::stereoRectify with
// CALIB_ZERO_DISPARITY), then moves both rectified principal points to the image centre
// ((w-1)/2, (h-1)/2), where saccade's pinhole model has it; alpha's crop is stereoRectify's, before
// that shift, so a few pixels of border may show.
void rectify(StereoCalibration& c, double alpha = 0);

// Distances of the undistorted corners to the epipolar lines of their matches (from F made of
// K1, K2, R, T). The OpenCV stereo_calib sample's "average epipolar err" is 2 * mean_px (it sums
// both directions per point).
EpipolarError epipolarError(const StereoCalibration& c, const std::vector<CornerPair>& views);

// Maps the corners through the rectification (undistort, Rk, Pk) and measures |y_l - y_r|.
VerticalDisparity verticalDisparity(const StereoCalibration& c, const std::vector<CornerPair>& views);

// Corner points of one camera mapped into its rectified image (k = 0 left, 1 right).
std::vector<cv::Point2f> rectifyPoints(const StereoCalibration& c, int k, const std::vector<cv::Point2f>& pts);

// Horizontal field of view of the rectified images (what head.wide.hfov_deg means), degrees.
double rectifiedHfovDeg(const StereoCalibration& c);

}  // namespace saccade::calib
