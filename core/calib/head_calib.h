// Head calibration: where the telephoto camera and the pan-tilt unit sit relative to the wide
// stereo rig, from chessboards seen by the wide pair and by the telephoto at many PTU poses.
// One least-squares fit (Levenberg-Marquardt) of every corner's reprojection error, in the wide
// images and the telephoto images, over the kinematic chain of geometry::PanTiltKinematics and
// the boards' poses. Pure functions over values; reentrant.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core/types.hpp>

#include "calib/board.h"
#include "geometry/camera.h"
#include "geometry/pan_tilt.h"

namespace saccade::calib {

// One placement of the board, seen by the wide pair (rectified images, the rig's pinhole model).
struct BoardStation {
  std::vector<cv::Point2f> left;   // inner corners in the board's order (orientToBoard)
  std::vector<cv::Point2f> right;  // the same corners in the right image; empty: not used
};

// The board of one station in one telephoto frame, at the pose the PTU reported.
struct TeleView {
  int station = 0;
  geometry::PanTilt reading;
  std::vector<cv::Point2f> corners;  // in the board's order
};

struct HeadCalibOptions {
  bool fit_tele_focal = true;  // the telephoto's focal length (head.telephoto.hfov_deg) too
  int max_iterations = 100;
  // Refit once without each board (and its telephoto views) for the leave-one-board-out spread.
  bool jackknife = true;
};

// One standard deviation of each fitted value: origin and offset in m, angles in degrees.
struct HeadSd {
  Eigen::Vector3d origin_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();
  double zero_pan_deg = 0, zero_tilt_deg = 0, tele_hfov_deg = 0;
};

struct HeadCalibResult {
  // The fitted chain: base_in_head (origin and rotation), zero, camera_offset, camera_rotation,
  // telephoto intrinsics. The gauge: the base's rotation has no yaw about the pan axis (it is
  // the pan zero) and the camera's rotation no pitch about the tilt axis (it is the tilt zero).
  geometry::PanTiltKinematics kinematics;
  std::vector<geometry::Pose> boards_in_head;  // the board frame (boardPoints) in the head frame
  double rms_wide_px = 0;                      // reprojection RMS over the wide corners
  double rms_tele_px = 0;                      // over the telephoto corners
  std::vector<double> per_view_rms_px;         // per TeleView
  std::vector<double> per_station_rms_px;      // per BoardStation, its wide corners
  int iterations = 0;
  // sd_covariance: sigma^2 (J^T J)^-1 at the optimum, which holds every corner's error
  // independent. A board's wide corners share an error (where the detector puts a board of 5-6 px
  // squares, its scale), so on the simulated test scene the covariance gives 0.1 mm where the fit
  // is up to 2.9 mm off the truth (docs/calibration.md).
  // sd_jackknife: the leave-one-board-out spread, sqrt((n-1)/n sum (x_i - mean)^2) over the n
  // boards with telephoto views, which holds what one board shares (zero when not computed: fewer
  // than 3 such boards, a refit would lack views, or options.jackknife is off).
  // sd, the figure to quote: per value the larger of the two.
  HeadSd sd, sd_covariance, sd_jackknife;
  int jackknife_boards = 0;  // n of sd_jackknife
};

// Fits the chain. wide: the rectified rig (its left camera's pose in the head defines the head
// frame); initial: the starting chain (the configured head.*: a few cm and degrees from the truth
// is close enough) with the telephoto's size and limits. At least 2 stations and 6 telephoto views
// over at least 2 stations; throws std::invalid_argument otherwise.
HeadCalibResult calibrateHead(const BoardSpec& board, const geometry::StereoRig& wide,
                              const geometry::PanTiltKinematics& initial, const std::vector<BoardStation>& stations,
                              const std::vector<TeleView>& views, const HeadCalibOptions& options = {});

// The pose of the board in a pinhole camera (cv::solvePnP), as camera_from_board.
geometry::Pose boardPoseInCamera(const BoardSpec& board, const geometry::Intrinsics& k,
                                 const std::vector<cv::Point2f>& corners);

}  // namespace saccade::calib
