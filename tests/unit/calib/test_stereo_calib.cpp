// Stereo calibration on the 13 real pairs of tests/data/calibration (a 9x6 chessboard, OpenCV's
// stereo_calib sample images), and the same data through the sample's own calib3d calls and flags
// for the comparison in docs/calibration.md.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "calib/board.h"
#include "calib_test_util.h"

namespace saccade::calib {
namespace {

std::vector<CornerPair> realCorners(Detector detector, const BoardSpec& board, cv::Size& size) {
  std::vector<CornerPair> views;
  for (const auto& [l, r] : test::realPairs()) {
    const cv::Mat li = test::readGrey(l), ri = test::readGrey(r);
    size = li.size();
    auto cl = findBoard(li, board, detector);
    auto cr = findBoard(ri, board, detector);
    if (!cl || !cr) continue;
    alignCornerOrder(*cl, *cr);
    views.push_back({*cl, *cr});
  }
  return views;
}

TEST(StereoCalibReal, ThirteenPairsGiveSubPixelRmsAndTheBaseline) {
  const BoardSpec board{{9, 6}, 1.0};  // the sample's unit: one square
  cv::Size size;
  const auto views = realCorners(Detector::Sector, board, size);
  ASSERT_EQ(views.size(), 13u) << "the board should be found in every pair";
  const auto r = calibrateStereo(views, board, size);
  const auto& c = r.calibration;
  std::printf(
      "real: rms left %.4f right %.4f stereo %.4f px; epipolar mean %.4f max %.4f px (sample-style %.4f); "
      "rectified |dy| mean %.4f max %.4f px; baseline %.4f squares; T = [%.4f %.4f %.4f]; "
      "fx %.2f fy %.2f cx %.2f cy %.2f | fx %.2f fy %.2f cx %.2f cy %.2f; rectified f %.2f hfov %.2f deg\n",
      r.rms_left_px, r.rms_right_px, r.rms_stereo_px, r.epipolar.mean_px, r.epipolar.max_px, 2 * r.epipolar.mean_px,
      r.rectified.mean_px, r.rectified.max_px, c.baseline(), c.T[0], c.T[1], c.T[2], c.K1(0, 0), c.K1(1, 1), c.K1(0, 2),
      c.K1(1, 2), c.K2(0, 0), c.K2(1, 1), c.K2(0, 2), c.K2(1, 2), c.rectifiedFocal(), rectifiedHfovDeg(c));
  EXPECT_LT(r.rms_stereo_px, 0.5);
  EXPECT_LT(r.rms_left_px, 0.5);
  EXPECT_LT(r.rms_right_px, 0.5);
  EXPECT_LT(r.epipolar.mean_px, 0.5);
  EXPECT_LT(r.rectified.mean_px, 0.5);
  // The right camera sits about 3.3 squares to the left camera's right: T points along -x.
  EXPECT_NEAR(c.baseline(), 3.3, 0.3);
  EXPECT_LT(c.T[0], 0);
  EXPECT_GT(std::abs(c.T[0]) / c.baseline(), 0.99);
}

// Issue 29: the rectified vertical disparity had mean 0.11 px and max 1.27 px. Not a pair: single
// corners, each in the board's first or last column (next to its border), where one of the two
// detections is off by about a pixel (pair 05's corner 8 sits 0.9 px from the left camera's model;
// cornerSubPix moves it 1.4 px). They are left out and the rest recalibrated; no pair goes.
TEST(StereoCalibReal, CornersWhoseTwoDetectionsDisagreeAreLeftOut) {
  const BoardSpec board{{9, 6}, 1.0};
  cv::Size size;
  const auto views = realCorners(Detector::Sector, board, size);
  ASSERT_EQ(views.size(), 13u);
  StereoCalibOptions keep_all;
  keep_all.reject_k = 0;
  const auto all = calibrateStereo(views, board, size, keep_all);
  const auto r = calibrateStereo(views, board, size);
  std::printf("every corner kept: rms %.4f px, |dy| mean %.4f max %.4f px, baseline %.4f\n", all.rms_stereo_px,
              all.rectified.mean_px, all.rectified.max_px, all.calibration.baseline());
  std::printf(
      "outliers out (%zu corners, %zu pairs, %d rounds, limit %.3f px): rms %.4f px, |dy| mean %.4f max %.4f px "
      "(every corner: mean %.4f max %.4f), epipolar mean %.4f px, baseline %.4f\n",
      r.rejected.corners.size(), r.rejected.views.size(), r.rejected.rounds, r.rejected.dy_limit_px, r.rms_stereo_px,
      r.rectified.mean_px, r.rectified.max_px, r.rectified_all.mean_px, r.rectified_all.max_px, r.epipolar.mean_px,
      r.calibration.baseline());
  EXPECT_TRUE(all.rejected.corners.empty());
  EXPECT_GT(all.rectified.max_px, 1.2);  // what the issue saw
  EXPECT_TRUE(r.rejected.views.empty());
  ASSERT_GE(r.rejected.corners.size(), 3u);
  EXPECT_LE(r.rejected.corners.size(), 10u);  // a handful of 702, not a trim of the tail
  for (const auto& c : r.rejected.corners) {
    const int col = c.corner % board.inner.width;
    EXPECT_TRUE(col == 0 || col == board.inner.width - 1) << "pair " << c.view << " corner " << c.corner;
    EXPECT_GT(std::abs(c.dy_px), 0.5);
  }
  // The three pairs whose maximum passed 1 px (pairs 05, 06, 13: views 4, 5, 11) lose that corner.
  for (std::size_t v : {4u, 5u, 11u})
    EXPECT_TRUE(std::any_of(r.rejected.corners.begin(), r.rejected.corners.end(), [&](const RejectedCorner& c) {
      return c.view == v;
    })) << v;
  EXPECT_LT(r.rectified.max_px, 0.7);
  // The calibration itself is no worse: over every corner, the outliers included, the vertical
  // disparity and the baseline stay where they were.
  EXPECT_LE(r.rectified_all.mean_px, all.rectified.mean_px + 0.002);
  EXPECT_LE(r.rms_stereo_px, all.rms_stereo_px);
  EXPECT_NEAR(r.calibration.baseline(), all.calibration.baseline(), 0.005 * all.calibration.baseline());
}

// A pair whose right image saw the board 2 px lower (it moved between two unsynchronised
// exposures) is left out whole, and the calibration is that of the other 12.
TEST(StereoCalibReal, APairOffTheOthersIsLeftOutWhole) {
  const BoardSpec board{{9, 6}, 1.0};
  cv::Size size;
  auto views = realCorners(Detector::Sector, board, size);
  ASSERT_EQ(views.size(), 13u);
  std::vector<CornerPair> twelve = views;
  twelve.erase(twelve.begin() + 6);
  for (auto& p : views[6].right) p.y += 2.0f;
  StereoCalibOptions keep_all;
  keep_all.reject_k = 0;
  const auto all = calibrateStereo(views, board, size, keep_all);
  const auto r = calibrateStereo(views, board, size);
  const auto clean = calibrateStereo(twelve, board, size);
  std::printf(
      "moved pair kept: rms %.4f px, |dy| mean %.4f max %.4f; left out: rms %.4f, baseline %.4f (12 "
      "pairs: %.4f)\n",
      all.rms_stereo_px, all.rectified.mean_px, all.rectified.max_px, r.rms_stereo_px, r.calibration.baseline(),
      clean.calibration.baseline());
  ASSERT_EQ(r.rejected.views.size(), 1u);
  EXPECT_EQ(r.rejected.views[0].view, 6u);
  EXPECT_FALSE(r.rejected.views[0].reason.empty());
  EXPECT_EQ(r.per_view_rms_px.size(), 13u);
  EXPECT_GT(all.rectified.max_px, 1.5);
  EXPECT_LT(r.rectified.max_px, 0.7);
  EXPECT_NEAR(r.rms_stereo_px, clean.rms_stereo_px, 0.01);
  EXPECT_NEAR(r.calibration.baseline(), clean.calibration.baseline(), 0.002 * clean.calibration.baseline());
}

// OpenCV's samples/cpp/stereo_calib.cpp, as calib3d calls with the sample's flags: classic corners
// (tried at 2x when not found), initCameraMatrix2D, one stereoCalibrate with a fixed aspect ratio,
// no tangential distortion, one focal length and the rational model with k3..k5 fixed.
struct SampleResult {
  double rms = 0, epipolar = 0, baseline = 0;
  int pairs = 0;
};

SampleResult opencvSample() {
  const cv::Size inner(9, 6);
  std::vector<std::vector<cv::Point2f>> img[2];
  cv::Size size;
  for (const auto& [l, r] : test::realPairs()) {
    std::vector<cv::Point2f> corners[2];
    bool ok = true;
    int k = 0;
    for (const std::string& path : {l, r}) {
      const cv::Mat g = test::readGrey(path);
      size = g.size();
      bool found = false;
      for (int scale = 1; scale <= 2 && !found; ++scale) {
        cv::Mat s = g;
        if (scale > 1) cv::resize(g, s, cv::Size(), scale, scale, cv::INTER_LINEAR_EXACT);
        found = cv::findChessboardCorners(s, inner, corners[k],
                                          cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
        if (found && scale > 1)
          for (auto& p : corners[k]) p *= 1.0f / static_cast<float>(scale);
      }
      if (!found) {
        ok = false;
        break;
      }
      cv::cornerSubPix(g, corners[k], cv::Size(11, 11), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, 0.01));
      ++k;
    }
    if (!ok) continue;
    img[0].push_back(corners[0]);
    img[1].push_back(corners[1]);
  }
  SampleResult s;
  s.pairs = static_cast<int>(img[0].size());
  std::vector<std::vector<cv::Point3f>> obj(img[0].size(), boardPoints(BoardSpec{inner, 1.0}));
  cv::Mat K[2], D[2], R, T, E, F;
  K[0] = cv::initCameraMatrix2D(obj, img[0], size, 0);
  K[1] = cv::initCameraMatrix2D(obj, img[1], size, 0);
  s.rms = cv::stereoCalibrate(obj, img[0], img[1], K[0], D[0], K[1], D[1], size, R, T, E, F,
                              cv::CALIB_FIX_ASPECT_RATIO + cv::CALIB_ZERO_TANGENT_DIST + cv::CALIB_USE_INTRINSIC_GUESS +
                                  cv::CALIB_SAME_FOCAL_LENGTH + cv::CALIB_RATIONAL_MODEL + cv::CALIB_FIX_K3 +
                                  cv::CALIB_FIX_K4 + cv::CALIB_FIX_K5,
                              cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-5));
  s.baseline = cv::norm(T);
  // The sample's check: undistorted points (in pixels), each against its match's epipolar line,
  // both directions summed per point, averaged over the points.
  double err = 0;
  int npoints = 0;
  for (std::size_t i = 0; i < img[0].size(); ++i) {
    std::vector<cv::Point2f> u[2];
    std::vector<cv::Vec3f> lines[2];
    for (int k = 0; k < 2; ++k) {
      cv::undistortPoints(img[k][i], u[k], K[k], D[k], cv::Mat(), K[k]);
      cv::computeCorrespondEpilines(u[k], k + 1, F, lines[k]);
    }
    for (std::size_t j = 0; j < u[0].size(); ++j)
      err += std::abs(u[0][j].x * lines[1][j][0] + u[0][j].y * lines[1][j][1] + lines[1][j][2]) +
             std::abs(u[1][j].x * lines[0][j][0] + u[1][j].y * lines[0][j][1] + lines[0][j][2]);
    npoints += static_cast<int>(u[0].size());
  }
  s.epipolar = err / npoints;
  return s;
}

TEST(StereoCalibReal, OpenCvSampleFlagsOnTheSamePairs) {
  const SampleResult s = opencvSample();
  std::printf(
      "opencv stereo_calib sample: %d pairs, rms %.4f px, average epipolar err %.4f px, baseline %.4f squares\n",
      s.pairs, s.rms, s.epipolar, s.baseline);
  EXPECT_EQ(s.pairs, 13);
  EXPECT_LT(s.rms, 1.0);
  EXPECT_NEAR(s.baseline, 3.3, 0.3);
}

TEST(StereoCalibReal, ClassicDetectorAgrees) {
  const BoardSpec board{{9, 6}, 1.0};
  cv::Size size;
  const auto views = realCorners(Detector::Classic, board, size);
  ASSERT_EQ(views.size(), 13u);
  const auto r = calibrateStereo(views, board, size);
  std::printf(
      "real (classic corners): rms stereo %.4f px, epipolar mean %.4f px, baseline %.4f squares; %zu corners "
      "and %zu pairs left out\n",
      r.rms_stereo_px, r.epipolar.mean_px, r.calibration.baseline(), r.rejected.corners.size(),
      r.rejected.views.size());
  EXPECT_LT(r.rms_stereo_px, 0.5);
  EXPECT_NEAR(r.calibration.baseline(), 3.3, 0.3);
  // Pair 02's classic corners have an RMS of 1.23 px, four times the others' median: left out.
  ASSERT_EQ(r.rejected.views.size(), 1u);
  EXPECT_EQ(r.rejected.views[0].view, 1u);
  EXPECT_GT(r.per_view_rms_px[1], 1.0);
}

TEST(StereoCalib, RefusesTooFewViews) {
  EXPECT_THROW(calibrateStereo({}, BoardSpec{}, cv::Size(640, 480)), std::invalid_argument);
}

}  // namespace
}  // namespace saccade::calib
