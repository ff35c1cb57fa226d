// StereoGrabber: the pairing rule, two fake cameras on one clock, a side-by-side device.
#include <gtest/gtest.h>

#include "camera/stereo_grabber.h"
#include "camera_test_util.h"

namespace saccade::camera {
namespace {

using namespace std::chrono_literals;

TEST(PairDecision, EqualRatesPairWithinTolerance) {
  EXPECT_EQ(decidePair(1000, 1000, 10, 20, 20), PairDecision::Pair);
  EXPECT_EQ(decidePair(1010, 1000, 10, 20, 20), PairDecision::Pair);
  EXPECT_EQ(decidePair(990, 1000, 10, 20, 20), PairDecision::Pair);
  EXPECT_EQ(decidePair(989, 1000, 10, 20, 20), PairDecision::DropLeft);  // left older: drop it
  EXPECT_EQ(decidePair(1011, 1000, 10, 20, 20), PairDecision::DropRight);
}

TEST(PairDecision, FasterSideWaitsForItsNearerFrame) {
  // Right runs at twice the rate: a right frame 8 units older than left has a successor ~2 units
  // after left, which is nearer, although 8 is within the tolerance of 10.
  EXPECT_EQ(decidePair(1000, 992, 10, 20, 10), PairDecision::DropRight);
  EXPECT_EQ(decidePair(1000, 996, 10, 20, 10), PairDecision::Pair);
  EXPECT_EQ(decidePair(992, 1000, 10, 20, 10), PairDecision::Pair);  // left's successor is 12 away
}

constexpr const char* kLeft = "/dev/v4l/by-id/usb-Fake_Left-video-index0";
constexpr const char* kRight = "/dev/v4l/by-id/usb-Fake_Right-video-index0";

class StereoTest : public ::testing::Test {
 protected:
  void addPair(std::int64_t right_phase_ns, double right_fps = 30) {
    auto l = test::spec("/dev/video0");
    auto r = test::spec("/dev/video2");
    r.phase_ns = right_phase_ns;
    r.fps = {right_fps};
    kernel.addDevice(l);
    kernel.addDevice(r);
    kernel.link(kLeft, "/dev/video0");
    kernel.link(kRight, "/dev/video2");
  }
  static CameraConfig cfg(const char* dev, double fps = 30) {
    auto c = test::config();
    c.device = dev;
    c.fps = fps;
    return c;
  }
  StereoGrabber::Clock clock() {
    return [this] { return kernel.monotonicNs(); };
  }
  fake::FakeKernel kernel;
};

TEST_F(StereoTest, PairsTwoCamerasWithinHalfAPeriod) {
  addPair(5'000'000);  // right exposes 5 ms after left
  V4L2Camera left(cfg(kLeft), kernel), right(cfg(kRight), kernel);
  for (V4L2Camera* c : {&left, &right}) {
    ASSERT_EQ(c->open(), 0) << c->lastError();
    ASSERT_EQ(c->start(), 0);
  }
  StereoGrabber stereo(left, right, clock());
  EXPECT_EQ(stereo.toleranceNs(), 33'333'333 / 2);
  StereoFrame sf;
  for (int i = 0; i < 20; ++i) {
    ASSERT_EQ(stereo.grab(sf, 1s), GrabResult::Ok) << stereo.lastError();
    EXPECT_EQ(sf.right.timestamp_ns - sf.left.timestamp_ns, 5'000'000);
    EXPECT_EQ(sf.left.sequence, static_cast<std::uint64_t>(i));
    EXPECT_EQ(sf.right.sequence, static_cast<std::uint64_t>(i));
    EXPECT_EQ(sf.left.image.size(), cv::Size(640, 480));
    EXPECT_EQ(sf.right.image.size(), cv::Size(640, 480));
  }
  const StereoCounters c = stereo.counters();
  EXPECT_EQ(c.pairs, 20u);
  EXPECT_EQ(c.unpaired_left + c.unpaired_right, 0u);
  EXPECT_EQ(c.max_skew_ns, 5'000'000);
}

TEST_F(StereoTest, PicksTheNearestPartnerWhenPhasesDiffer) {
  addPair(20'000'000);  // right 20 ms after left: the right frame before the next left is nearer
  V4L2Camera left(cfg(kLeft), kernel), right(cfg(kRight), kernel);
  for (V4L2Camera* c : {&left, &right}) {
    ASSERT_EQ(c->open(), 0);
    ASSERT_EQ(c->start(), 0);
  }
  StereoGrabber stereo(left, right, clock());
  StereoFrame sf;
  for (int i = 0; i < 10; ++i) {
    ASSERT_EQ(stereo.grab(sf, 1s), GrabResult::Ok);
    // |20 ms| > 16.7 ms, so left k pairs with right k-1, 13.3 ms apart.
    // V4L2 timestamps are a timeval: microseconds.
    EXPECT_NEAR(static_cast<double>(sf.left.timestamp_ns - sf.right.timestamp_ns), 33'333'333 - 20'000'000, 2000);
  }
  EXPECT_EQ(stereo.counters().unpaired_left, 1u);  // the very first left had no earlier right
}

TEST_F(StereoTest, FramesLostOnOneSideLeaveUnpairedFrames) {
  addPair(2'000'000);
  V4L2Camera left(cfg(kLeft), kernel), right(cfg(kRight), kernel);
  for (V4L2Camera* c : {&left, &right}) {
    ASSERT_EQ(c->open(), 0);
    ASSERT_EQ(c->start(), 0);
  }
  StereoGrabber stereo(left, right, clock());
  StereoFrame sf;
  ASSERT_EQ(stereo.grab(sf, 1s), GrabResult::Ok);
  kernel.dropFrames("/dev/video2", 3);
  ASSERT_EQ(stereo.grab(sf, 1s), GrabResult::Ok);
  EXPECT_EQ(sf.left.sequence, 4u);
  EXPECT_EQ(sf.right.sequence, 4u);
  const StereoCounters c = stereo.counters();
  EXPECT_EQ(c.unpaired_left, 3u);
  EXPECT_EQ(c.unpaired_right, 0u);
  EXPECT_EQ(right.counters().dropped, 3u);
}

TEST_F(StereoTest, FasterRightCameraPairsItsNearestFrame) {
  addPair(0, 60);
  V4L2Camera left(cfg(kLeft), kernel), right(cfg(kRight, 60), kernel);
  for (V4L2Camera* c : {&left, &right}) {
    ASSERT_EQ(c->open(), 0);
    ASSERT_EQ(c->start(), 0);
  }
  StereoGrabber stereo(left, right, clock());
  StereoFrame sf;
  for (int i = 0; i < 10; ++i) {
    ASSERT_EQ(stereo.grab(sf, 1s), GrabResult::Ok);
    EXPECT_LE(std::llabs(sf.left.timestamp_ns - sf.right.timestamp_ns), 2000);  // the simultaneous one (us)
  }
  EXPECT_EQ(stereo.counters().unpaired_right, 10u);
  EXPECT_EQ(stereo.counters().unpaired_left, 0u);
}

TEST_F(StereoTest, TimeoutKeepsTheWaitingFrame) {
  addPair(5'000'000);
  V4L2Camera left(cfg(kLeft), kernel), right(cfg(kRight), kernel);
  for (V4L2Camera* c : {&left, &right}) {
    ASSERT_EQ(c->open(), 0);
    ASSERT_EQ(c->start(), 0);
  }
  StereoGrabber stereo(left, right, clock());
  StereoFrame sf;
  // Left arrives at 33.3 ms, right at 38.3 ms: a 35 ms deadline gets only the left one.
  EXPECT_EQ(stereo.grab(sf, 35ms), GrabResult::Timeout);
  ASSERT_EQ(stereo.grab(sf, 1s), GrabResult::Ok);
  EXPECT_EQ(sf.left.sequence, 0u);
  EXPECT_EQ(sf.right.sequence, 0u);
  EXPECT_EQ(stereo.counters().unpaired_left, 0u);
}

TEST_F(StereoTest, SideBySideDeviceIsSplit) {
  const cv::Mat a = test::resized(test::stuff(), 320, 240);
  cv::Mat b;
  cv::flip(a, b, 1);
  auto s = test::spec();
  cv::hconcat(a, b, s.scene);
  s.sizes = {{640, 240}};
  kernel.addDevice(s);
  auto c = test::config();
  c.device = "/dev/video0";
  c.width = 640;
  c.height = 240;
  V4L2Camera cam(c, kernel);
  ASSERT_EQ(cam.open(), 0) << cam.lastError();
  ASSERT_EQ(cam.start(), 0);
  StereoGrabber stereo(cam, clock());
  StereoFrame sf;
  cv::Mat pooled_left(240, 320, CV_8UC3);
  sf.left.image = pooled_left;
  ASSERT_EQ(stereo.grab(sf, 1s), GrabResult::Ok) << stereo.lastError();
  EXPECT_EQ(sf.left.image.data, pooled_left.data);
  EXPECT_EQ(sf.left.image.size(), cv::Size(320, 240));
  EXPECT_EQ(sf.right.image.size(), cv::Size(320, 240));
  EXPECT_EQ(sf.left.timestamp_ns, sf.right.timestamp_ns);
  EXPECT_LT(test::meanAbsDiff(sf.left.image, a), 6.0);
  EXPECT_LT(test::meanAbsDiff(sf.right.image, b), 6.0);
  EXPECT_GT(test::meanAbsDiff(sf.left.image, b), 10.0);  // the halves are not swapped
}

TEST_F(StereoTest, OddWidthSideBySideIsAnError) {
  auto s = test::spec();
  s.sizes = {{641, 240}};
  kernel.addDevice(s);
  auto c = test::config();
  c.device = "/dev/video0";
  c.width = 641;
  c.height = 240;
  V4L2Camera cam(c, kernel);
  ASSERT_EQ(cam.open(), 0) << cam.lastError();
  ASSERT_EQ(cam.start(), 0);
  StereoGrabber stereo(cam, clock());
  StereoFrame sf;
  EXPECT_EQ(stereo.grab(sf, 1s), GrabResult::Failed);
  EXPECT_NE(stereo.lastError().find("641 wide"), std::string::npos) << stereo.lastError();
}

TEST_F(StereoTest, StopReachesBothCameras) {
  addPair(5'000'000);
  V4L2Camera left(cfg(kLeft), kernel), right(cfg(kRight), kernel);
  for (V4L2Camera* c : {&left, &right}) {
    ASSERT_EQ(c->open(), 0);
    ASSERT_EQ(c->start(), 0);
  }
  StereoGrabber stereo(left, right, clock());
  stereo.requestStop();
  StereoFrame sf;
  EXPECT_EQ(stereo.grab(sf, 1s), GrabResult::Stopped);
  Frame f;
  EXPECT_EQ(left.grab(f, 1s), GrabResult::Stopped);
  EXPECT_EQ(right.grab(f, 1s), GrabResult::Stopped);
}

TEST_F(StereoTest, DisconnectOfOneSideIsReported) {
  addPair(5'000'000);
  V4L2Camera left(cfg(kLeft), kernel), right(cfg(kRight), kernel);
  for (V4L2Camera* c : {&left, &right}) {
    ASSERT_EQ(c->open(), 0);
    ASSERT_EQ(c->start(), 0);
  }
  StereoGrabber stereo(left, right, clock());
  StereoFrame sf;
  ASSERT_EQ(stereo.grab(sf, 1s), GrabResult::Ok);
  kernel.unplug("/dev/video2");
  EXPECT_EQ(stereo.grab(sf, 300ms), GrabResult::Disconnected);
  EXPECT_NE(stereo.lastError().find(kRight), std::string::npos) << stereo.lastError();
  kernel.replug("/dev/video2");
  ASSERT_EQ(stereo.grab(sf, 2s), GrabResult::Ok) << stereo.lastError();
  EXPECT_LE(std::llabs(sf.left.timestamp_ns - sf.right.timestamp_ns), stereo.toleranceNs());
}

}  // namespace
}  // namespace saccade::camera
