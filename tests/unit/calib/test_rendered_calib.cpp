// Stereo calibration of rendered chessboard pairs with known intrinsics, distortion and
// extrinsics: what comes out must be what went in.
#include <algorithm>
#include <cstdio>

#include <gtest/gtest.h>

#include "calib/board.h"
#include "calib_test_util.h"

namespace saccade::calib {
namespace {

constexpr Detector kDetector = Detector::Classic;

TEST(BoardRender, DetectedCornersAreWhereTheyWereRendered) {
  const test::RenderedRig& rig = test::renderedRig();
  const auto pose = test::RenderedRig::poses()[5];
  cv::Matx33d Rb;
  cv::Vec3d tb;
  rig.boardPose(pose, Rb, tb);
  const cv::Mat img = rig.render(pose, 7).first;
  const auto found = findBoard(img, rig.board);
  ASSERT_TRUE(found);
  auto truth = projectBoard(rig.left, rig.board, Rb, tb);
  std::vector<cv::Point2f> f = *found;
  alignCornerOrder(truth, f);
  double worst = 0;
  for (std::size_t i = 0; i < f.size(); ++i) worst = std::max(worst, static_cast<double>(cv::norm(f[i] - truth[i])));
  std::printf("rendered corner error: max %.3f px\n", worst);
  EXPECT_LT(worst, 0.5);
}

TEST(StereoCalibRendered, RecoversIntrinsicsAndRectifiesToSubHalfPixel) {
  const test::RenderedRig& rig = test::renderedRig();
  std::vector<CornerPair> views, truth;
  unsigned seed = 1;
  for (const auto& p : test::RenderedRig::poses()) {
    const auto [l, r] = rig.render(p, seed++);
    auto cl = findBoard(l, rig.board, kDetector);
    auto cr = findBoard(r, rig.board, kDetector);
    ASSERT_TRUE(cl && cr) << "pose " << seed - 1;
    alignCornerOrder(*cl, *cr);
    views.push_back({*cl, *cr});
    cv::Matx33d Rb;
    cv::Vec3d tb;
    rig.boardPose(p, Rb, tb);
    truth.push_back({projectBoard(rig.left, rig.board, Rb, tb),
                     projectBoard(rig.right, rig.board, rig.R * Rb, rig.R * tb + rig.T)});
  }
  const auto res = calibrateStereo(views, rig.board, rig.left.size);
  const auto& c = res.calibration;
  auto rel = [](double got, double want) { return std::abs(got - want) / std::abs(want); };
  const double e[] = {rel(c.K1(0, 0), rig.left.K(0, 0)),  rel(c.K1(1, 1), rig.left.K(1, 1)),
                      rel(c.K1(0, 2), rig.left.K(0, 2)),  rel(c.K1(1, 2), rig.left.K(1, 2)),
                      rel(c.K2(0, 0), rig.right.K(0, 0)), rel(c.K2(1, 1), rig.right.K(1, 1)),
                      rel(c.K2(0, 2), rig.right.K(0, 2)), rel(c.K2(1, 2), rig.right.K(1, 2))};
  const double worst = *std::max_element(std::begin(e), std::end(e));
  const double baseline_true = cv::norm(rig.T);
  // The rectification itself, free of detection noise: the true corner positions through it.
  const VerticalDisparity exact = verticalDisparity(c, truth);
  cv::Vec3d dr;
  cv::Rodrigues(c.R * rig.R.t(), dr);
  const double rot_err_deg = cv::norm(dr) * 180 / M_PI;
  std::printf(
      "rendered: rms %.4f px; fx/fy/cx/cy rel. errors L %.3f%% %.3f%% %.3f%% %.3f%% R %.3f%% %.3f%% %.3f%% "
      "%.3f%%; k1 %.4f (true %.4f) | %.4f (%.4f); baseline %.5f m (true %.5f); R error %.4f deg; "
      "epipolar mean %.4f px; rectified |dy| detected corners mean %.4f max %.4f px, true corners mean "
      "%.4f max %.4f px\n",
      res.rms_stereo_px, 100 * e[0], 100 * e[1], 100 * e[2], 100 * e[3], 100 * e[4], 100 * e[5], 100 * e[6], 100 * e[7],
      c.D1[0], rig.left.D[0], c.D2[0], rig.right.D[0], c.baseline(), baseline_true, rot_err_deg, res.epipolar.mean_px,
      res.rectified.mean_px, res.rectified.max_px, exact.mean_px, exact.max_px);
  EXPECT_LT(worst, 0.01) << "every focal length and principal point within 1 %";
  EXPECT_LT(rel(c.baseline(), baseline_true), 0.01);
  EXPECT_LT(rot_err_deg, 0.2);
  EXPECT_LT(res.rms_stereo_px, 0.3);
  EXPECT_LT(res.rectified.mean_px, 0.5);
  EXPECT_LT(exact.max_px, 0.5) << "true corners stay on one row after rectification";
  // Clean boards lose nothing to the outlier rejection (its 0.5 px floor).
  EXPECT_TRUE(res.rejected.corners.empty());
  EXPECT_TRUE(res.rejected.views.empty());
}

}  // namespace
}  // namespace saccade::calib
