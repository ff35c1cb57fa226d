// V4L2Camera against the fake kernel: opening by stable name, streaming, format, rate and
// control negotiation, lifecycle, buffer and fd hygiene.
#include <gtest/gtest.h>

#include <linux/videodev2.h>

#include "camera_test_util.h"

namespace saccade::camera {
namespace {

using namespace std::chrono_literals;
using test::kById;
using test::kNode;

class CameraTest : public ::testing::Test {
 protected:
  void SetUp() override {
    kernel.addDevice(test::spec());
    kernel.link(kById, kNode);
  }
  fake::FakeKernel kernel;
};

TEST_F(CameraTest, StreamsMjpegByStableName) {
  V4L2Camera cam(test::config(), kernel);
  EXPECT_EQ(cam.state(), CameraState::Closed);
  ASSERT_EQ(cam.open(), 0) << cam.lastError();
  EXPECT_EQ(cam.state(), CameraState::Opened);
  EXPECT_EQ(cam.resolvedPath(), kNode);
  EXPECT_FALSE(kernel.streaming(kNode));
  EXPECT_EQ(kernel.queuedBuffers(kNode), 4u);  // all mapped buffers handed to the driver
  ASSERT_EQ(cam.start(), 0) << cam.lastError();
  EXPECT_EQ(cam.state(), CameraState::Streaming);

  const cv::Mat expected = test::resized(test::stuff(), 640, 480);
  Frame f;
  std::int64_t last_ts = 0;
  for (std::uint64_t i = 0; i < 10; ++i) {
    ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok) << cam.lastError();
    EXPECT_EQ(f.sequence, i);
    EXPECT_EQ(f.image.size(), cv::Size(640, 480));
    EXPECT_EQ(f.image.type(), CV_8UC3);
    if (i > 0) {
      EXPECT_NEAR(static_cast<double>(f.timestamp_ns - last_ts), 1e9 / 30, 1e3);
    }
    last_ts = f.timestamp_ns;
    EXPECT_EQ(kernel.queuedBuffers(kNode), 4u) << "the camera kept a buffer";
  }
  EXPECT_LT(test::meanAbsDiff(f.image, expected), 4.0);  // JPEG q90 of the same picture
  const CameraCounters c = cam.counters();
  EXPECT_EQ(c.frames, 10u);
  EXPECT_EQ(c.dropped, 0u);
  EXPECT_EQ(c.decode_errors, 0u);
  EXPECT_EQ(c.timestamp_fallbacks, 0u);
  EXPECT_EQ(cam.negotiated().card, "Fake UVC Camera");
  cam.close();
  EXPECT_EQ(cam.state(), CameraState::Closed);
  test::expectNoLeaks(kernel);
}

TEST_F(CameraTest, StreamsYuyvWithPaddedRows) {
  fake::FakeKernel k;
  auto s = test::spec();
  s.yuyv_row_padding = 64;  // bytesperline > 2 * width, as some bridges do
  k.addDevice(s);
  k.link(kById, kNode);
  V4L2Camera cam(test::config(PixelFormat::Yuyv), k);
  ASSERT_EQ(cam.open(), 0) << cam.lastError();
  EXPECT_EQ(cam.negotiated().fourcc, static_cast<std::uint32_t>(V4L2_PIX_FMT_YUYV));
  EXPECT_EQ(cam.negotiated().bytes_per_line, 640u * 2 + 64);
  ASSERT_EQ(cam.start(), 0);
  Frame f;
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok) << cam.lastError();
  // 4:2:2 chroma subsampling and rounding cost a little; a wrong stride would cost a lot.
  EXPECT_LT(test::meanAbsDiff(f.image, test::resized(test::stuff(), 640, 480)), 5.0);
  cam.close();
  test::expectNoLeaks(k);
}

TEST_F(CameraTest, AdaptsToTheSizeTheDriverPicks) {
  auto cfg = test::config();
  cfg.width = 800;
  cfg.height = 600;
  V4L2Camera cam(cfg, kernel);
  ASSERT_EQ(cam.open(), 0) << cam.lastError();
  EXPECT_EQ(cam.negotiated().width, 640u);
  EXPECT_EQ(cam.negotiated().height, 480u);
  ASSERT_EQ(cam.start(), 0);
  Frame f;
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok) << cam.lastError();
  EXPECT_EQ(f.image.size(), cv::Size(640, 480));
  cam.close();

  cfg.accept_other_size = false;
  V4L2Camera strict(cfg, kernel);
  EXPECT_EQ(strict.open(), -EINVAL);
  EXPECT_NE(strict.lastError().find("640x480 instead of 800x600"), std::string::npos) << strict.lastError();
  EXPECT_NE(strict.lastError().find(kById), std::string::npos) << "error must name the stable name";
  test::expectNoLeaks(kernel);
}

TEST_F(CameraTest, SmallerSizeAndNearestFrameRate) {
  auto cfg = test::config();
  cfg.width = 320;
  cfg.height = 240;
  cfg.fps = 14;
  V4L2Camera cam(cfg, kernel);
  ASSERT_EQ(cam.open(), 0) << cam.lastError();
  EXPECT_EQ(cam.negotiated().width, 320u);
  EXPECT_DOUBLE_EQ(cam.negotiated().fps, 15.0);
  EXPECT_EQ(cam.framePeriodNs(), 66'666'667);
  ASSERT_EQ(cam.start(), 0);
  Frame a, b;
  ASSERT_EQ(cam.grab(a, 1s), GrabResult::Ok);
  ASSERT_EQ(cam.grab(b, 1s), GrabResult::Ok);
  EXPECT_NEAR(static_cast<double>(b.timestamp_ns - a.timestamp_ns), 1e9 / 15, 1e3);
}

TEST_F(CameraTest, FormatNotOfferedListsWhatIs) {
  fake::FakeKernel k;
  auto s = test::spec();
  s.formats = {V4L2_PIX_FMT_YUYV};
  k.addDevice(s);
  k.link(kById, kNode);
  V4L2Camera cam(test::config(PixelFormat::Mjpeg), k);
  EXPECT_EQ(cam.open(), -EINVAL);
  EXPECT_NE(cam.lastError().find("MJPEG not offered (offers: YUYV)"), std::string::npos) << cam.lastError();
  EXPECT_EQ(cam.state(), CameraState::Closed);
  test::expectNoLeaks(k);
}

TEST_F(CameraTest, ControlsSetWithAutomaticModesOff) {
  auto cfg = test::config();
  cfg.exposure = 100;
  cfg.gain = 10;
  cfg.white_balance = 5005;  // step 10: snapped down to 5000
  V4L2Camera cam(cfg, kernel);
  ASSERT_EQ(cam.open(), 0) << cam.lastError();
  EXPECT_EQ(kernel.controlValue(kNode, V4L2_CID_EXPOSURE_AUTO), V4L2_EXPOSURE_MANUAL);
  EXPECT_EQ(kernel.controlValue(kNode, V4L2_CID_EXPOSURE_ABSOLUTE), 100);
  EXPECT_EQ(kernel.controlValue(kNode, V4L2_CID_AUTOGAIN), 0);
  EXPECT_EQ(kernel.controlValue(kNode, V4L2_CID_GAIN), 10);
  EXPECT_EQ(kernel.controlValue(kNode, V4L2_CID_AUTO_WHITE_BALANCE), 0);
  EXPECT_EQ(kernel.controlValue(kNode, V4L2_CID_WHITE_BALANCE_TEMPERATURE), 5000);
}

TEST_F(CameraTest, ControlOutsideTheCamerasRangeIsRefused) {
  auto cfg = test::config();
  cfg.exposure = 5000;  // the fake camera allows [3, 2047]
  V4L2Camera cam(cfg, kernel);
  EXPECT_EQ(cam.open(), -ERANGE);
  EXPECT_NE(cam.lastError().find("exposure: 5000 is outside the camera's [3, 2047]"), std::string::npos)
      << cam.lastError();
  EXPECT_EQ(kernel.controlValue(kNode, V4L2_CID_EXPOSURE_ABSOLUTE), 250) << "commanded outside its range";
  test::expectNoLeaks(kernel);
}

TEST_F(CameraTest, UnsupportedControlIsNamed) {
  fake::FakeKernel k;
  auto s = test::spec();
  s.controls.erase(V4L2_CID_GAIN);
  k.addDevice(s);
  k.link(kById, kNode);
  auto cfg = test::config();
  cfg.gain = 3;
  V4L2Camera cam(cfg, k);
  EXPECT_LT(cam.open(), 0);
  EXPECT_NE(cam.lastError().find("gain: control not supported"), std::string::npos) << cam.lastError();
  test::expectNoLeaks(k);
}

TEST_F(CameraTest, MissingCameraNamesTheStableName) {
  auto cfg = test::config();
  cfg.device = "/dev/v4l/by-id/usb-Nobody-video-index0";
  V4L2Camera cam(cfg, kernel);
  EXPECT_EQ(cam.open(), -ENOENT);
  EXPECT_NE(cam.lastError().find("usb-Nobody-video-index0"), std::string::npos) << cam.lastError();
  EXPECT_NE(cam.lastError().find("plugged in"), std::string::npos) << cam.lastError();
}

TEST_F(CameraTest, MetadataNodeIsRefused) {
  fake::FakeKernel k;
  auto s = test::spec("/dev/video1");
  s.capabilities = V4L2_CAP_META_CAPTURE | V4L2_CAP_STREAMING;
  k.addDevice(s);
  auto cfg = test::config();
  cfg.device = "/dev/video1";
  V4L2Camera cam(cfg, k);
  EXPECT_EQ(cam.open(), -EINVAL);
  EXPECT_NE(cam.lastError().find("not a video capture node"), std::string::npos) << cam.lastError();
  EXPECT_EQ(k.openFds(), 0u);
}

TEST_F(CameraTest, InvalidConfigurationNamesFields) {
  auto cfg = test::config();
  cfg.fps = 0;
  cfg.buffers = 1;
  V4L2Camera cam(cfg, kernel);
  EXPECT_EQ(cam.open(), -EINVAL);
  EXPECT_NE(cam.lastError().find("fps"), std::string::npos);
  EXPECT_NE(cam.lastError().find("buffers"), std::string::npos);
  EXPECT_EQ(kernel.opens(), 0u);
}

TEST_F(CameraTest, DriverGrantingFewerBuffersIsFine) {
  fake::FakeKernel k;
  auto s = test::spec();
  s.max_buffers = 3;
  k.addDevice(s);
  k.link(kById, kNode);
  V4L2Camera cam(test::config(), k);
  ASSERT_EQ(cam.open(), 0) << cam.lastError();
  EXPECT_EQ(cam.negotiated().buffers, 3u);
  ASSERT_EQ(cam.start(), 0);
  Frame f;
  for (int i = 0; i < 5; ++i) ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
}

TEST_F(CameraTest, PooledFrameIsReusedNotReallocated) {
  V4L2Camera cam(test::config(), kernel);
  ASSERT_EQ(cam.open(), 0);
  ASSERT_EQ(cam.start(), 0);
  cv::Mat pooled(480, 640, CV_8UC3, cv::Scalar::all(0));
  Frame f;
  f.image = pooled;  // a header on the pool's buffer, as the daemon hands it in
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
    EXPECT_EQ(f.image.data, pooled.data);
  }
  EXPECT_GT(cv::mean(pooled)[0], 10.0) << "the picture went into the pooled buffer";
}

TEST_F(CameraTest, LifecycleStopAndRestart) {
  V4L2Camera cam(test::config(), kernel);
  Frame f;
  EXPECT_EQ(cam.grab(f, 10ms), GrabResult::Failed);  // Closed
  EXPECT_NE(cam.lastError().find("grab() while closed"), std::string::npos) << cam.lastError();
  ASSERT_EQ(cam.open(), 0);
  EXPECT_EQ(cam.grab(f, 10ms), GrabResult::Failed);  // Opened: not streaming yet
  EXPECT_EQ(cam.open(), -EBUSY);
  ASSERT_EQ(cam.start(), 0);
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
  ASSERT_EQ(cam.stop(), 0);
  EXPECT_EQ(cam.state(), CameraState::Opened);
  EXPECT_FALSE(kernel.streaming(kNode));
  EXPECT_EQ(kernel.queuedBuffers(kNode), 4u);  // re-queued for the next start
  ASSERT_EQ(cam.start(), 0);
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
  EXPECT_EQ(f.sequence, 1u);  // continuous for the consumer across stop/start
}

TEST_F(CameraTest, TimeoutWhenNoFrameYet) {
  V4L2Camera cam(test::config(), kernel);
  ASSERT_EQ(cam.open(), 0);
  ASSERT_EQ(cam.start(), 0);
  Frame f;
  const std::int64_t t0 = kernel.monotonicNs();
  EXPECT_EQ(cam.grab(f, 10ms), GrabResult::Timeout);  // the first frame comes after 33 ms
  EXPECT_EQ(kernel.monotonicNs() - t0, 10'000'000);
  EXPECT_EQ(cam.state(), CameraState::Streaming);
  EXPECT_EQ(cam.grab(f, 0ms), GrabResult::Timeout);
  EXPECT_EQ(cam.grab(f, 100ms), GrabResult::Ok);
}

TEST_F(CameraTest, SlowConsumerDropsAreCounted) {
  V4L2Camera cam(test::config(), kernel);
  ASSERT_EQ(cam.open(), 0);
  ASSERT_EQ(cam.start(), 0);
  Frame f;
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);  // sequence 0
  // Ten frame periods without grabbing: 4 buffers fill with frames 1-4, frames 5-10 find none.
  kernel.advance(10 * 33'333'334);
  for (std::uint64_t want : {1u, 2u, 3u, 4u, 11u}) {
    ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
    EXPECT_EQ(f.sequence, want);
  }
  EXPECT_EQ(cam.counters().dropped, 6u);
}

}  // namespace
}  // namespace saccade::camera
