// saccade-calib stereo --capture: chessboard pairs taken live from the configured wide cameras
// (saccaded's own devices, daemon/devices/devices.h: V4L2 on a robot, the mock kernel in tests). The
// operator holds the board still, then moves and tilts it; a pair is kept when the board is found
// in both images, has not moved since the previous pair (no motion blur, no left/right skew) and
// lies far enough from every pair kept so far. Kept pairs are written as PNG files, so that the
// calibration runs on files, the same way as from --list, and can be repeated. Thread-bound.
#pragma once

#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "calib/board.h"

namespace saccade::hal {
class WideSource;
}
namespace saccade::daemon {
using hal::WideSource;  // drivers/hal/wide_source.h
}

namespace saccade::calib_tool {

struct CaptureOptions {
  int pairs = 15;             // board poses to keep
  double min_motion_px = 40;  // mean corner distance (left image) from every pose kept so far
  double still_px = 1.5;      // largest mean corner motion since the previous pair
  double timeout_s = 600;     // real seconds before giving up
  long max_frames = 0;        // pairs grabbed before giving up (0: no limit)
  std::string save_dir;       // where left_NN.png and right_NN.png go (required)
};

struct CaptureResult {
  std::vector<std::pair<std::string, std::string>> pairs;  // the kept pairs' files: left, right
  long frames = 0;                                         // pairs grabbed
  long boards = 0;                                         // of them, with the board in both images
  long moving = 0;    // of those, refused because the board moved since the previous pair
  long repeats = 0;   // refused because they lie too near a kept pose
  std::string error;  // a camera or file error that ended the capture; empty otherwise
};

// The mean distance between two detections of the same board (corner order as the detector
// gave it, or reversed: a detector may start at the opposite corner).
double boardDistance(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b);

// Grabs pairs from wide (opened) until opt.pairs are kept, the time or frame limit passes, or a
// camera or file error; log (may be null) gets a line per kept pair.
CaptureResult captureBoardPairs(daemon::WideSource& wide, const calib::BoardSpec& board, calib::Detector detector,
                                const CaptureOptions& opt, std::FILE* log);

}  // namespace saccade::calib_tool
