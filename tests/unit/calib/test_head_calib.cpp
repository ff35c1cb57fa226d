// Head calibration on rendered boards: a head whose PTU and telephoto sit off the defaults, boards
// seen by the wide pair and by the telephoto at PTU poses aimed with the default (wrong) chain;
// the fit must give the true chain back.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "calib/board.h"
#include "calib/board_render.h"
#include "calib/head_calib.h"

namespace saccade::calib {
namespace {

using Eigen::Vector3d;
constexpr double kDeg = M_PI / 180.0;

PinholeCamera pinhole(const geometry::Intrinsics& k) {
  return {{k.width, k.height}, cv::Matx33d(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1), {}};
}

void toCv(const geometry::Pose& p, cv::Matx33d& R, cv::Vec3d& t) {
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) R(a, b) = p.linear()(a, b);
    t[a] = p.translation()[a];
  }
}

// The true head: PTU 12 mm right, 15 mm lower and 18 mm forward of the default, its pan axis
// tilted by 0.6 and 0.4 degrees, zero off by 1.5 / -2 degrees, the telephoto 8 mm / 12 mm / 11 mm
// off and turned 0.8 / -0.3 degrees, its field 12.3 instead of 12 degrees.
geometry::PanTiltKinematics trueHead() {
  geometry::PanTiltKinematics k;
  k.base_in_head = geometry::Pose::Identity();
  k.base_in_head.translation() = Vector3d(0.012, -0.115, 0.018);
  k.base_in_head.linear() =
      (Eigen::AngleAxisd(-0.4 * kDeg, Vector3d::UnitZ()) * Eigen::AngleAxisd(0.6 * kDeg, Vector3d::UnitX()))
          .toRotationMatrix();
  k.zero = {1.5, -2.0};
  k.camera_offset = Vector3d(0.008, -0.052, 0.061);
  k.camera_rotation =
      (Eigen::AngleAxisd(0.8 * kDeg, Vector3d::UnitY()) * Eigen::AngleAxisd(-0.3 * kDeg, Vector3d::UnitZ()))
          .toRotationMatrix();
  k.telephoto = geometry::Intrinsics::fromHorizontalFov(1280, 960, 12.3);
  return k;
}

struct Rendered {
  std::vector<BoardStation> stations;
  std::vector<TeleView> views;
  std::vector<geometry::Pose> boards;  // truth, in the head frame
};

Rendered renderRun(const BoardSpec& board, const geometry::StereoRig& rig, const geometry::PanTiltKinematics& truth,
                   const geometry::PanTiltKinematics& aim) {
  Rendered run;
  const BoardRenderer left(pinhole(rig.intrinsics));
  const BoardRenderer tele(pinhole(truth.telephoto));
  const Vector3d centre_in_board(0.5 * board.square * (board.inner.width - 1),
                                 0.5 * board.square * (board.inner.height - 1), 0);
  // Eight stations over the wide field, 1.7 to 2.2 m away, each turned differently.
  const double az[] = {-32, -12, 10, 30, -25, 0, 22, 5}, el[] = {10, 14, 12, 8, -10, -14, -9, 0};
  const double dist[] = {1.8, 2.1, 1.7, 2.0, 2.2, 1.75, 2.05, 1.9};
  unsigned seed = 1;
  for (int s = 0; s < 8; ++s) {
    const Vector3d c = dist[s] * geometry::directionFromAzEl(az[s], el[s]);
    geometry::Pose hb = geometry::Pose::Identity();
    hb.linear() = (Eigen::AngleAxisd((az[s] + 15.0 * ((s % 3) - 1)) * kDeg, Vector3d::UnitY()) *
                   Eigen::AngleAxisd((-el[s] + 10.0 * ((s % 2) ? 1 : -1)) * kDeg, Vector3d::UnitX()) *
                   Eigen::AngleAxisd(4.0 * (s - 4) * kDeg, Vector3d::UnitZ()))
                      .toRotationMatrix();
    hb.translation() = c - hb.linear() * centre_in_board;
    cv::Matx33d R;
    cv::Vec3d t;
    RenderOptions o;
    BoardStation st;
    for (int cam = 0; cam < 2; ++cam) {
      o.seed = seed++;
      toCv((cam ? rig.rightInHead() : rig.left_in_head).inverse() * hb, R, t);
      const cv::Mat img = left.render(board, R, t, o);
      auto found = findBoard(img, board);
      EXPECT_TRUE(found) << "station " << s << " camera " << cam;
      if (!found) break;
      EXPECT_TRUE(orientToBoard(img, board, *found));
      (cam ? st.right : st.left) = *found;
    }
    if (st.right.empty()) continue;
    const int station = static_cast<int>(run.stations.size());
    run.stations.push_back(st);
    run.boards.push_back(hb);
    const auto centre = aim.inverse(hb * centre_in_board);
    EXPECT_TRUE(centre);
    if (!centre) continue;
    for (int i = -1; i <= 1; ++i)
      for (int j = -1; j <= 1; ++j) {
        const geometry::PanTilt reading{centre->pan_deg + 1.2 * i, centre->tilt_deg + 0.8 * j};
        o.seed = seed++;
        toCv(truth.forward(reading).inverse() * hb, R, t);
        const cv::Mat img = tele.render(board, R, t, o);
        auto found = findBoardLarge(img, board);
        if (!found || !orientToBoard(img, board, *found)) continue;
        run.views.push_back({station, reading, *found});
      }
  }
  return run;
}

TEST(Board, OrientToBoardUndoesAHalfTurn) {
  const BoardSpec board{{6, 5}, 0.03};
  const geometry::Intrinsics k = geometry::Intrinsics::fromHorizontalFov(640, 480, 60);
  cv::Matx33d R = cv::Matx33d::eye();
  const cv::Vec3d t(-0.08, -0.06, 0.6);
  const cv::Mat img = renderBoard(pinhole(k), board, R, t);
  const auto truth = projectBoard(pinhole(k), board, R, t);
  auto found = findBoard(img, board);
  ASSERT_TRUE(found);
  std::vector<cv::Point2f> reversed(found->rbegin(), found->rend());
  for (auto* c : {&*found, &reversed}) {
    ASSERT_TRUE(orientToBoard(img, board, *c));
    EXPECT_LT(cv::norm(c->front() - truth.front()), 0.5);
    EXPECT_LT(cv::norm(c->back() - truth.back()), 0.5);
  }
}

TEST(Board, DrawBoardIsFoundWithItsCornersOnTheSquareGrid) {
  const BoardSpec board{{6, 5}, 1};
  const cv::Mat img = drawBoard(board, 40);
  EXPECT_EQ(img.cols, 9 * 40);
  EXPECT_EQ(img.rows, 8 * 40);
  auto found = findBoard(img, board);
  ASSERT_TRUE(found);
  ASSERT_TRUE(orientToBoard(img, board, *found));
  // Corner (c, r) lies on the edge between pixels (c + 2) * 40 - 1 and (c + 2) * 40.
  EXPECT_NEAR(found->front().x, 79.5, 0.3);
  EXPECT_NEAR(found->front().y, 79.5, 0.3);
  EXPECT_NEAR(found->back().x, 279.5, 0.3);
  EXPECT_NEAR(found->back().y, 239.5, 0.3);
}

TEST(HeadCalibRendered, RecoversTheChainFromTheDefaults) {
  const BoardSpec board{{5, 4}, 0.04};
  const geometry::StereoRig rig;  // the default wide pair (640x480, 90 deg, 0.12 m)
  const geometry::PanTiltKinematics truth = trueHead();
  const geometry::PanTiltKinematics defaults;
  // Aimed with the truth (saccade-calib head centres each board by looking; here the pattern
  // is the point, not the search).
  const Rendered run = renderRun(board, rig, truth, truth);
  ASSERT_GE(run.stations.size(), 7u);
  ASSERT_GE(run.views.size(), 50u);
  const HeadCalibResult res = calibrateHead(board, rig, defaults, run.stations, run.views);
  const auto& k = res.kinematics;
  const Vector3d d_origin = k.base_in_head.translation() - truth.base_in_head.translation();
  const Vector3d d_offset = k.camera_offset - truth.camera_offset;
  const double base_rot =
      Eigen::AngleAxisd(k.base_in_head.rotation().transpose() * truth.base_in_head.rotation()).angle() / kDeg;
  const double cam_rot = Eigen::AngleAxisd(k.camera_rotation.transpose() * truth.camera_rotation).angle() / kDeg;
  const double d_hfov = k.telephoto.horizontalFovDeg() - truth.telephoto.horizontalFovDeg();
  // The telephoto's pose over the PTU's range, the quantity a search depends on.
  double worst_pos = 0, worst_rot = 0;
  for (double pan = -60; pan <= 60; pan += 20)
    for (double tilt = -30; tilt <= 40; tilt += 10) {
      const geometry::Pose a = k.forward({pan, tilt}), b = truth.forward({pan, tilt});
      worst_pos = std::max(worst_pos, (a.translation() - b.translation()).norm());
      worst_rot = std::max(worst_rot, Eigen::AngleAxisd(a.rotation().transpose() * b.rotation()).angle() / kDeg);
    }
  std::printf(
      "%zu stations, %zu views, %d iterations; rms wide %.3f px, tele %.3f px\n"
      "origin error [%.2f %.2f %.2f] mm (sd %.2f %.2f %.2f), offset error [%.2f %.2f %.2f] mm (sd %.2f %.2f %.2f)\n"
      "zero error pan %.4f tilt %.4f deg (sd %.4f %.4f); base rotation %.4f deg, camera rotation %.4f deg; "
      "hfov %.5f deg (sd %.5f)\ntelephoto pose over pan -60..60, tilt -30..40: worst %.2f mm, %.4f deg\n",
      run.stations.size(), run.views.size(), res.iterations, res.rms_wide_px, res.rms_tele_px, 1e3 * d_origin.x(),
      1e3 * d_origin.y(), 1e3 * d_origin.z(), 1e3 * res.sd.origin_m.x(), 1e3 * res.sd.origin_m.y(),
      1e3 * res.sd.origin_m.z(), 1e3 * d_offset.x(), 1e3 * d_offset.y(), 1e3 * d_offset.z(), 1e3 * res.sd.offset_m.x(),
      1e3 * res.sd.offset_m.y(), 1e3 * res.sd.offset_m.z(), k.zero.pan_deg - truth.zero.pan_deg,
      k.zero.tilt_deg - truth.zero.tilt_deg, res.sd.zero_pan_deg, res.sd.zero_tilt_deg, base_rot, cam_rot, d_hfov,
      res.sd.tele_hfov_deg, 1e3 * worst_pos, worst_rot);
  EXPECT_LT(res.rms_tele_px, 0.5);
  EXPECT_LT(res.rms_wide_px, 0.5);
  EXPECT_LT(d_origin.cwiseAbs().maxCoeff(), 0.002);
  // The telephoto's offset comes out within 3 mm, not 2: it trades against the camera's yaw
  // (0.08 deg is 2.7 mm at 2 m in a 12 deg field), and the boards' poses come from the wide
  // images, where a board's squares are 6 px and its corners carry 0.25 px of error.
  EXPECT_LT(d_offset.cwiseAbs().maxCoeff(), 0.003);
  EXPECT_LT(std::abs(k.zero.pan_deg - truth.zero.pan_deg), 0.2);
  EXPECT_LT(std::abs(k.zero.tilt_deg - truth.zero.tilt_deg), 0.2);
  EXPECT_LT(base_rot, 0.2);
  EXPECT_LT(cam_rot, 0.2);
  EXPECT_LT(std::abs(d_hfov) / truth.telephoto.horizontalFovDeg(), 0.01);
  EXPECT_LT(worst_pos, 0.003);
  EXPECT_LT(worst_rot, 0.2);
  // Issue 29: the reported deviations cover the errors (within 3 sd). The covariance alone gives
  // 0.06-0.37 mm here, the offset's x error of 2.4 mm being 7 of them; the leave-one-board-out
  // spread 0.6-3.5 mm.
  std::printf("covariance alone: origin sd %.2f %.2f %.2f mm, offset sd %.2f %.2f %.2f mm, zero sd %.4f %.4f deg\n",
              1e3 * res.sd_covariance.origin_m.x(), 1e3 * res.sd_covariance.origin_m.y(),
              1e3 * res.sd_covariance.origin_m.z(), 1e3 * res.sd_covariance.offset_m.x(),
              1e3 * res.sd_covariance.offset_m.y(), 1e3 * res.sd_covariance.offset_m.z(),
              res.sd_covariance.zero_pan_deg, res.sd_covariance.zero_tilt_deg);
  EXPECT_EQ(res.jackknife_boards, static_cast<int>(run.stations.size()));
  for (int i = 0; i < 3; ++i) {
    EXPECT_LE(std::abs(d_origin[i]), 3 * res.sd.origin_m[i]) << i;
    EXPECT_LE(std::abs(d_offset[i]), 3 * res.sd.offset_m[i]) << i;
    EXPECT_GE(res.sd.origin_m[i], res.sd_covariance.origin_m[i]) << i;
  }
  EXPECT_LE(std::abs(k.zero.pan_deg - truth.zero.pan_deg), 3 * res.sd.zero_pan_deg);
  EXPECT_LE(std::abs(k.zero.tilt_deg - truth.zero.tilt_deg), 3 * res.sd.zero_tilt_deg);
  EXPECT_LE(std::abs(d_hfov), 3 * res.sd.tele_hfov_deg);
  // The defaults themselves are far off: what the calibration is for.
  double default_rot = 0;
  for (double pan = -60; pan <= 60; pan += 20)
    default_rot = std::max(default_rot, Eigen::AngleAxisd(defaults.forward({pan, 0}).rotation().transpose() *
                                                          truth.forward({pan, 0}).rotation())
                                                .angle() /
                                            kDeg);
  EXPECT_GT(default_rot, 1.0);
}

TEST(HeadCalib, TooFewObservationsAreRefused) {
  const BoardSpec board{{6, 5}, 0.03};
  EXPECT_THROW(calibrateHead(board, geometry::StereoRig{}, geometry::PanTiltKinematics{}, {}, {}),
               std::invalid_argument);
}

}  // namespace
}  // namespace saccade::calib
