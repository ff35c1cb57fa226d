// saccade-calib stereo --capture (tools/saccade-calib/capture.h) through saccaded's own V4L2 wide
// cameras (daemon/devices/devices.h) over the simulated kernel: two capture devices that show the 13 real
// chessboard pairs of tests/data/calibration in turn, as an operator moving a board would. The
// pairs kept, written as PNG, calibrate to what the files themselves give.
#include <filesystem>
#include <memory>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "calib/stereo_calib.h"
#include "calib_test_util.h"
#include "camera/fake_kernel.h"
#include "capture.h"
#include "config/config.h"
#include "devices/devices.h"

namespace saccade::calib_tool {
namespace {

namespace fs = std::filesystem;
using camera::fake::FakeDeviceSpec;
using camera::fake::FakeKernel;

constexpr double kFps = 30;

// Which picture a camera shows in frame k (k counts from the stream's start).
using Script = std::function<cv::Mat(long k)>;

struct Rig {
  FakeKernel kernel{FakeKernel::Time::Virtual};
  std::unique_ptr<daemon::WideSource> wide;
  fs::path dir;

  Rig(Script left, Script right) {
    const auto period_ns = static_cast<std::int64_t>(1e9 / kFps);
    auto device = [&](const char* node, Script script) {
      FakeDeviceSpec s;
      s.node = node;
      s.formats = {V4L2_PIX_FMT_YUYV};
      s.fps = {kFps};
      s.render = [script, period_ns, first = std::int64_t{-1}](std::int64_t exposure_ns, cv::Mat& bgr) mutable {
        if (first < 0) first = exposure_ns;
        const long k = static_cast<long>((exposure_ns - first + period_ns / 2) / period_ns);
        cv::cvtColor(script(k), bgr, cv::COLOR_GRAY2BGR);
      };
      kernel.addDevice(s);
    };
    device("/dev/video0", std::move(left));
    device("/dev/video2", std::move(right));
    daemon::Config config;
    config.drivers.camera = "v4l2";
    config.camera.rig.left.name = "left";
    config.camera.rig.left.device = "/dev/video0";
    config.camera.rig.left.format = camera::PixelFormat::Yuyv;
    config.camera.rig.left.fps = kFps;
    auto right_cam = config.camera.rig.left;
    right_cam.name = "right";
    right_cam.device = "/dev/video2";
    config.camera.rig.right = right_cam;
    wide = daemon::makeV4L2Wide(config, kernel, false);
    if (auto e = wide->open(); !e.empty()) ADD_FAILURE() << e;
    dir = fs::temp_directory_path() / ("saccade-capture-" + std::to_string(::getpid()) + "-" +
                                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
  }
  ~Rig() { fs::remove_all(dir); }
};

struct Images {
  std::vector<cv::Mat> left, right;
  cv::Mat blank = cv::Mat(480, 640, CV_8UC1, cv::Scalar(128));
  Images() {
    for (const auto& [l, r] : calib::test::realPairs()) {
      left.push_back(calib::test::readGrey(l));
      right.push_back(calib::test::readGrey(r));
    }
  }
};

const Images& images() {
  static const Images im;
  return im;
}

// Each pair held still for 3 frames, then 2 frames without a board (the board moving away).
cv::Mat held(const std::vector<cv::Mat>& pictures, long k) {
  const long slot = k / 5;
  if (k % 5 >= 3 || slot >= static_cast<long>(pictures.size())) return images().blank;
  return pictures[static_cast<std::size_t>(slot)];
}

TEST(Capture, KeepsEveryPoseOfABoardMovedBetweenStillsAndCalibratesLikeTheFiles) {
  Rig rig([](long k) { return held(images().left, k); }, [](long k) { return held(images().right, k); });
  CaptureOptions opt;
  opt.pairs = 13;
  opt.min_motion_px = 5;  // two of the sample's 13 poses lie within 20 px of each other
  opt.max_frames = 5 * 13 + 10;
  opt.save_dir = rig.dir.string();
  const auto got = captureBoardPairs(*rig.wide, {{9, 6}, 1.0}, calib::Detector::Sector, opt, nullptr);
  ASSERT_TRUE(got.error.empty()) << got.error;
  ASSERT_EQ(got.pairs.size(), 13u) << got.frames << " grabbed, " << got.boards << " with the board, " << got.moving
                                   << " moving, " << got.repeats << " repeats";
  EXPECT_EQ(got.moving, 13) << "the first sight of each pose is not yet known to be still";
  EXPECT_EQ(got.repeats, 12) << "the third still of a kept pose is a repeat (the capture ends at the 13th)";

  // The saved pairs are the cameras' frames, and calibrate as the source files do.
  std::vector<calib::CornerPair> saved, files;
  const calib::BoardSpec board{{9, 6}, 1.0};
  const auto real = calib::test::realPairs();
  for (std::size_t i = 0; i < got.pairs.size(); ++i) {
    const cv::Mat l = calib::test::readGrey(got.pairs[i].first), r = calib::test::readGrey(got.pairs[i].second);
    ASSERT_EQ(l.size(), cv::Size(640, 480));
    cv::Mat diff;
    cv::absdiff(l, images().left[i], diff);
    EXPECT_LT(cv::mean(diff)[0], 1.5) << got.pairs[i].first << " should be " << real[i].first
                                      << " as the camera saw it";
    auto cl = calib::findBoard(l, board), cr = calib::findBoard(r, board);
    auto fl = calib::findBoard(images().left[i], board), fr = calib::findBoard(images().right[i], board);
    ASSERT_TRUE(cl && cr && fl && fr);
    calib::alignCornerOrder(*cl, *cr);
    calib::alignCornerOrder(*fl, *fr);
    saved.push_back({*cl, *cr});
    files.push_back({*fl, *fr});
  }
  const auto a = calib::calibrateStereo(saved, board, {640, 480});
  const auto b = calib::calibrateStereo(files, board, {640, 480});
  std::printf("captured: rms %.4f px, baseline %.4f squares; files: rms %.4f px, baseline %.4f squares\n",
              a.rms_stereo_px, a.calibration.baseline(), b.rms_stereo_px, b.calibration.baseline());
  EXPECT_NEAR(a.rms_stereo_px, b.rms_stereo_px, 0.03);
  EXPECT_NEAR(a.calibration.baseline(), b.calibration.baseline(), 0.01 * b.calibration.baseline());
}

// Asks for `pairs` poses of the 9x6 board within max_frames pairs grabbed.
CaptureResult capture(Rig& rig, int pairs, long max_frames) {
  CaptureOptions opt;
  opt.pairs = pairs;
  opt.max_frames = max_frames;
  opt.save_dir = rig.dir.string();
  auto got = captureBoardPairs(*rig.wide, {{9, 6}, 1.0}, calib::Detector::Sector, opt, nullptr);
  EXPECT_TRUE(got.error.empty()) << got.error;
  return got;
}

TEST(Capture, ABoardThatNeverMovesGivesOnePair) {
  Rig rig([](long) { return images().left[0]; }, [](long) { return images().right[0]; });
  const auto got = capture(rig, 5, 12);
  EXPECT_EQ(got.pairs.size(), 1u);
  EXPECT_EQ(got.frames, 12);
  EXPECT_EQ(got.boards, 12);
  EXPECT_EQ(got.moving, 1);
  EXPECT_EQ(got.repeats, 10);
}

TEST(Capture, ABoardThatNeverHoldsStillGivesNone) {
  // A new pose every frame: motion blur and left/right skew would spoil any of them.
  auto moving = [](const std::vector<cv::Mat>& pictures) {
    return [&pictures](long k) { return pictures[static_cast<std::size_t>(k) % pictures.size()]; };
  };
  Rig rig(moving(images().left), moving(images().right));
  const auto got = capture(rig, 3, 15);
  EXPECT_TRUE(got.pairs.empty());
  EXPECT_EQ(got.moving, got.boards);
  EXPECT_GE(got.boards, 13);
}

TEST(Capture, BoardDistanceIgnoresWhichCornerTheDetectorStartedAt) {
  std::vector<cv::Point2f> a{{0, 0}, {10, 0}, {20, 0}}, b{{20, 0}, {10, 0}, {0, 0}}, c{{3, 4}, {13, 4}, {23, 4}};
  EXPECT_DOUBLE_EQ(boardDistance(a, b), 0.0);
  EXPECT_DOUBLE_EQ(boardDistance(a, c), 5.0);
  EXPECT_TRUE(std::isinf(boardDistance(a, {})));
}

}  // namespace
}  // namespace saccade::calib_tool
