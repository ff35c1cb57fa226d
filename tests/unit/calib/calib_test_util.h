// Shared fixtures of the calibration tests: the 13 real stereo pairs of tests/data/calibration
// and a rendered stereo rig with known intrinsics, distortion and extrinsics. Thread-bound.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "calib/board_render.h"
#include "calib/stereo_calib.h"

namespace saccade::calib::test {

// left01..14 and right01..14 without 10: OpenCV's stereo_calib sample images (PROVENANCE.md).
inline std::vector<std::pair<std::string, std::string>> realPairs() {
  std::vector<std::pair<std::string, std::string>> out;
  const std::string dir = std::string(SACCADE_DATA_DIR) + "/calibration/";
  for (int i = 1; i <= 14; ++i) {
    if (i == 10) continue;
    char n[8];
    std::snprintf(n, sizeof n, "%02d", i);
    out.emplace_back(dir + "left" + n + ".jpg", dir + "right" + n + ".jpg");
  }
  return out;
}

inline cv::Mat readGrey(const std::string& path) {
  cv::Mat m = cv::imread(path, cv::IMREAD_GRAYSCALE);
  EXPECT_FALSE(m.empty()) << path << " missing";
  return m;
}

// The rendered rig: two slightly different cameras, 10 cm apart, the right one turned a little.
struct RenderedRig {
  BoardSpec board{{9, 6}, 0.03};
  PinholeCamera left{{640, 480}, cv::Matx33d(520, 0, 318, 0, 522, 243, 0, 0, 1), {-0.18, 0.06, 0.0008, -0.0005, 0}};
  PinholeCamera right{{640, 480}, cv::Matx33d(515, 0, 325, 0, 517, 238, 0, 0, 1), {-0.16, 0.04, -0.0006, 0.0004, 0}};
  cv::Matx33d R;  // left frame -> right frame
  cv::Vec3d T;
  BoardRenderer left_renderer{left}, right_renderer{right};
  RenderedRig() {
    cv::Rodrigues(cv::Vec3d(0.01, -0.02, 0.005), R);
    const cv::Vec3d right_centre_in_left(0.10, 0.002, -0.001);
    T = -(R * right_centre_in_left);
  }
  // Board poses in the left camera's frame: (rx, ry, rz) degrees, board centre (x, y, z) metres.
  struct Pose {
    double rx, ry, rz, x, y, z;
  };
  static std::vector<Pose> poses() {
    return {{0, 0, 0, 0.05, 0, 0.55},          {25, 0, 0, 0.05, 0, 0.6},        {-25, 0, 5, 0.05, 0.02, 0.6},
            {0, 30, 0, 0.06, 0, 0.6},          {0, -30, -5, 0.04, 0, 0.6},      {20, 20, 10, -0.05, -0.06, 0.65},
            {-20, -20, -10, 0.15, 0.06, 0.65}, {15, -25, 20, 0.14, -0.07, 0.7}, {-15, 25, -20, -0.04, 0.07, 0.7},
            {10, 10, 0, 0.05, 0, 0.45},        {-30, 10, 0, 0.05, 0.0, 0.7},    {5, -35, 15, 0.08, 0.03, 0.62}};
  }
  // The board pose (board -> left camera) for one Pose.
  void boardPose(const Pose& p, cv::Matx33d& Rb, cv::Vec3d& tb) const {
    const double d = M_PI / 180;
    cv::Matx33d rx, ry, rz;
    cv::Rodrigues(cv::Vec3d(p.rx * d, 0, 0), rx);
    cv::Rodrigues(cv::Vec3d(0, p.ry * d, 0), ry);
    cv::Rodrigues(cv::Vec3d(0, 0, p.rz * d), rz);
    Rb = rz * ry * rx;
    const cv::Vec3d centre((board.inner.width - 1) * board.square / 2, (board.inner.height - 1) * board.square / 2, 0);
    tb = cv::Vec3d(p.x, p.y, p.z) - Rb * centre;
  }
  // The pair for one pose: left and right images.
  std::pair<cv::Mat, cv::Mat> render(const Pose& p, unsigned seed) const {
    cv::Matx33d Rb;
    cv::Vec3d tb;
    boardPose(p, Rb, tb);
    RenderOptions o;
    o.seed = seed;
    cv::Mat l = left_renderer.render(board, Rb, tb, o);
    o.seed = seed + 1000;
    cv::Mat r = right_renderer.render(board, R * Rb, R * tb + T, o);
    return {l, r};
  }
};

// One rig for all tests of a binary (its renderers' rays take a moment to compute).
inline const RenderedRig& renderedRig() {
  static const RenderedRig rig;
  return rig;
}

}  // namespace saccade::calib::test
