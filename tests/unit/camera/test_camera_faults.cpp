// Every fault the fake kernel injects, recovered and counted, with nothing leaked afterwards.
#include <gtest/gtest.h>

#include <dirent.h>

#include <chrono>
#include <thread>

#include "camera_test_util.h"

namespace saccade::camera {
namespace {

using namespace std::chrono_literals;
using test::kById;
using test::kNode;

class FaultTest : public ::testing::Test {
 protected:
  void SetUp() override {
    kernel.addDevice(test::spec());
    kernel.link(kById, kNode);
  }
  void startCamera(V4L2Camera& cam) {
    ASSERT_EQ(cam.open(), 0) << cam.lastError();
    ASSERT_EQ(cam.start(), 0) << cam.lastError();
  }
  fake::FakeKernel kernel;
  Frame f;
};

TEST_F(FaultTest, UnplugAndReplugUnderANewNumber) {
  V4L2Camera cam(test::config(), kernel);
  startCamera(cam);
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
  const std::uint64_t seq_before = f.sequence;

  kernel.unplug(kNode);
  EXPECT_EQ(cam.grab(f, 500ms), GrabResult::Disconnected);
  EXPECT_EQ(cam.state(), CameraState::Recovering);
  EXPECT_NE(cam.lastError().find(kById), std::string::npos) << cam.lastError();
  EXPECT_EQ(kernel.openFds(), 0u) << "the dead fd must be closed at once";
  EXPECT_EQ(kernel.mappings(), 0u);
  const CameraCounters c1 = cam.counters();
  EXPECT_EQ(c1.disconnects, 1u);
  EXPECT_GE(c1.failed_reopens, 2u);  // the camera was away the whole 500 ms

  kernel.replug(kNode, "/dev/video2");  // re-enumerated as another number; by-id follows
  ASSERT_EQ(cam.grab(f, 10s), GrabResult::Ok) << cam.lastError();
  EXPECT_EQ(cam.state(), CameraState::Streaming);
  EXPECT_EQ(cam.resolvedPath(), "/dev/video2");
  EXPECT_GT(f.sequence, seq_before);
  EXPECT_EQ(cam.counters().reopens, 1u);
  EXPECT_EQ(kernel.openFds(), 1u);
  cam.close();
  test::expectNoLeaks(kernel, "/dev/video2");
}

TEST_F(FaultTest, IoErrorReopens) {
  V4L2Camera cam(test::config(), kernel);
  startCamera(cam);
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
  kernel.failIo(kNode);
  ASSERT_EQ(cam.grab(f, 2s), GrabResult::Ok) << cam.lastError();
  const CameraCounters c = cam.counters();
  EXPECT_EQ(c.disconnects, 1u);
  EXPECT_EQ(c.reopens, 1u);
  EXPECT_EQ(c.failed_reopens, 0u);
  EXPECT_EQ(kernel.openFds(), 1u);
}

TEST_F(FaultTest, ErrorBuffersAreRequeuedAndCounted) {
  V4L2Camera cam(test::config(), kernel);
  startCamera(cam);
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
  kernel.errorBuffers(kNode, 3);
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
  EXPECT_EQ(f.sequence, 4u);  // frames 1-3 were error buffers: lost to the consumer
  EXPECT_EQ(kernel.queuedBuffers(kNode), 4u) << "an error buffer was not re-queued";
  for (int i = 0; i < 10; ++i) ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
  const CameraCounters c = cam.counters();
  EXPECT_EQ(c.error_buffers, 3u);
  EXPECT_EQ(c.dropped, 0u);
  EXPECT_EQ(c.frames, 12u);
}

TEST_F(FaultTest, SequenceGapsCountAsDropped) {
  V4L2Camera cam(test::config(), kernel);
  startCamera(cam);
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
  kernel.dropFrames(kNode, 5);
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
  EXPECT_EQ(f.sequence, 6u);
  EXPECT_EQ(cam.counters().dropped, 5u);
}

TEST_F(FaultTest, EagainAndEintrAreRetried) {
  V4L2Camera cam(test::config(), kernel);
  startCamera(cam);
  kernel.eagainOnDqbuf(3);
  kernel.eintrOnPoll(2);
  kernel.eintrOnIoctl(4);
  for (int i = 0; i < 5; ++i) ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok) << cam.lastError();
  const CameraCounters c = cam.counters();
  EXPECT_EQ(c.spurious_wakeups, 3u);
  EXPECT_EQ(c.interrupted, 6u);
  EXPECT_EQ(c.disconnects, 0u);
  EXPECT_EQ(c.frames, 5u);
}

TEST_F(FaultTest, EintrDuringOpenIsRetried) {
  V4L2Camera cam(test::config(), kernel);
  kernel.eintrOnIoctl(3);
  startCamera(cam);
  EXPECT_EQ(cam.counters().interrupted, 3u);
}

TEST_F(FaultTest, FrozenStreamIsReopenedByTheWatchdog) {
  auto cfg = test::config();
  cfg.watchdog_ms = 500;
  V4L2Camera cam(cfg, kernel);
  startCamera(cam);
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
  kernel.freeze(kNode);
  const std::int64_t t0 = kernel.monotonicNs();
  EXPECT_EQ(cam.grab(f, 200ms), GrabResult::Timeout);  // still within the watchdog
  ASSERT_EQ(cam.grab(f, 2s), GrabResult::Ok) << cam.lastError();
  EXPECT_GE(kernel.monotonicNs() - t0, 500'000'000);
  const CameraCounters c = cam.counters();
  EXPECT_EQ(c.frozen, 1u);
  EXPECT_EQ(c.reopens, 1u);
  EXPECT_EQ(c.usb_resets, 0u);
}

TEST_F(FaultTest, SlowConsumerIsNotMistakenForAFrozenCamera) {
  auto cfg = test::config();
  cfg.watchdog_ms = 300;
  V4L2Camera cam(cfg, kernel);
  startCamera(cam);
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
  kernel.advance(2'000'000'000);  // no grab for 2 s; the camera kept filling buffers
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
  EXPECT_EQ(cam.counters().frozen, 0u);
}

TEST_F(FaultTest, FreezeThatSurvivesReopenIsFixedByUsbReset) {
  auto cfg = test::config();
  cfg.watchdog_ms = 200;
  cfg.usb_reset_after = 2;
  test::FakeUsb usb(kernel);
  V4L2Camera cam(cfg, kernel, &usb);
  startCamera(cam);
  EXPECT_EQ(usb.locates, 1);
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
  kernel.freeze(kNode, /*survives_reopen=*/true);
  ASSERT_EQ(cam.grab(f, 10s), GrabResult::Ok) << cam.lastError();
  const CameraCounters c = cam.counters();
  EXPECT_EQ(usb.resets, 1);
  EXPECT_EQ(c.usb_resets, 1u);
  EXPECT_EQ(c.frozen, 3u);          // the first stall, then two reopens into a frozen stream
  EXPECT_EQ(c.failed_reopens, 2u);  // = usb_reset_after
  EXPECT_EQ(c.reopens, 1u);
  cam.close();
  test::expectNoLeaks(kernel);
}

TEST_F(FaultTest, ReopenBacksOffExponentially) {
  auto cfg = test::config();
  cfg.reopen_backoff_ms = 100;
  cfg.reopen_backoff_max_ms = 400;
  cfg.usb_reset_after = 0;
  V4L2Camera cam(cfg, kernel);
  startCamera(cam);
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
  kernel.unplug(kNode);
  // Attempts at +100, +200, +400, +800, +1200, +1600 ms (the wait doubles up to 400 ms).
  EXPECT_EQ(cam.grab(f, 1700ms), GrabResult::Disconnected);
  EXPECT_EQ(cam.counters().failed_reopens, 6u);
}

TEST_F(FaultTest, LongOutageTriesUsbResetThenRecoversOnReplug) {
  auto cfg = test::config();
  cfg.usb_reset_after = 3;
  cfg.reopen_backoff_max_ms = 200;
  test::FakeUsb usb(kernel);
  V4L2Camera cam(cfg, kernel, &usb);
  startCamera(cam);
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
  kernel.unplug(kNode);
  EXPECT_EQ(cam.grab(f, 2s), GrabResult::Disconnected);
  EXPECT_GE(usb.resets, 1);  // it tried; the device was not there
  EXPECT_EQ(cam.counters().usb_resets, static_cast<std::uint64_t>(usb.resets));
  kernel.replug(kNode);
  ASSERT_EQ(cam.grab(f, 2s), GrabResult::Ok) << cam.lastError();
  EXPECT_EQ(cam.counters().reopens, 1u);
}

TEST_F(FaultTest, GivesUpAfterMaxAttempts) {
  auto cfg = test::config();
  cfg.max_recovery_attempts = 3;
  V4L2Camera cam(cfg, kernel);
  startCamera(cam);
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
  kernel.unplug(kNode);
  EXPECT_EQ(cam.grab(f, 10s), GrabResult::Failed);
  EXPECT_EQ(cam.state(), CameraState::Failed);
  EXPECT_NE(cam.lastError().find("gave up after 3 reopens"), std::string::npos) << cam.lastError();
  EXPECT_EQ(cam.grab(f, 1s), GrabResult::Failed);
  test::expectNoLeaks(kernel);
  kernel.replug(kNode);
  ASSERT_EQ(cam.open(), 0) << cam.lastError();  // an operator's open() starts over
  ASSERT_EQ(cam.start(), 0);
  EXPECT_EQ(cam.grab(f, 1s), GrabResult::Ok);
}

TEST_F(FaultTest, BadBytesAreCountedNeverDecoded) {
  V4L2Camera cam(test::config(), kernel);
  startCamera(cam);
  kernel.truncateFrames(kNode, 2);  // half a JPEG each
  kernel.oversizeFrames(kNode, 2);  // bytesused > buffer length
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok) << cam.lastError();
  EXPECT_EQ(f.sequence, 4u);
  const CameraCounters c = cam.counters();
  EXPECT_EQ(c.decode_errors, 4u);
  EXPECT_EQ(c.frames, 1u);
  EXPECT_EQ(kernel.queuedBuffers(kNode), 4u);
}

TEST_F(FaultTest, ShortYuyvFrameIsCounted) {
  V4L2Camera cam(test::config(PixelFormat::Yuyv), kernel);
  startCamera(cam);
  kernel.truncateFrames(kNode, 1);
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
  EXPECT_EQ(cam.counters().decode_errors, 1u);
  EXPECT_EQ(f.sequence, 1u);
}

TEST_F(FaultTest, LenientMjpegAcceptsTruncatedFrames) {
  auto cfg = test::config();
  cfg.mjpeg_strict = false;
  V4L2Camera cam(cfg, kernel);
  startCamera(cam);
  kernel.truncateFrames(kNode, 1);
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
  EXPECT_EQ(f.sequence, 0u);  // the truncated frame itself, grey at the bottom
  EXPECT_EQ(cam.counters().decode_errors, 0u);
}

class ClockFaultTest : public FaultTest, public ::testing::WithParamInterface<fake::ClockFault> {};

TEST_P(ClockFaultTest, WrongTimestampClockFallsBackToDequeueTime) {
  V4L2Camera cam(test::config(), kernel);
  startCamera(cam);
  kernel.clockFault(kNode, GetParam());
  std::int64_t last = 0;
  for (int i = 0; i < 5; ++i) {
    ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
    EXPECT_LE(f.timestamp_ns, kernel.monotonicNs());
    EXPECT_GT(f.timestamp_ns, kernel.monotonicNs() - 100'000'000);
    EXPECT_GT(f.timestamp_ns, last);
    last = f.timestamp_ns;
  }
  EXPECT_EQ(cam.counters().timestamp_fallbacks, 5u);
}

INSTANTIATE_TEST_SUITE_P(Faults, ClockFaultTest,
                         ::testing::Values(fake::ClockFault::RealtimeValues, fake::ClockFault::UnknownClock,
                                           fake::ClockFault::Zero));

TEST_F(FaultTest, StaleTimestampFallsBack) {
  auto cfg = test::config();
  cfg.max_timestamp_age_ms = 100;
  V4L2Camera cam(cfg, kernel);
  startCamera(cam);
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
  kernel.advance(500'000'000);  // the queued frames are now older than 100 ms
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
  EXPECT_EQ(cam.counters().timestamp_fallbacks, 1u);
}

TEST_F(FaultTest, RequestStopWakesABlockedGrab) {
  fake::FakeKernel real(fake::FakeKernel::Time::Real);
  real.addDevice(test::spec());
  real.link(kById, kNode);
  auto cfg = test::config();
  cfg.watchdog_ms = 10'000;
  V4L2Camera cam(cfg, real);
  ASSERT_EQ(cam.open(), 0);
  ASSERT_EQ(cam.start(), 0);
  ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
  real.freeze(kNode);
  // Frames the sensor finished before the freeze may still wait in the done queue (a slow
  // build, TSan, lets several pile up behind the first grab): take them, so that the grab
  // below is the one that blocks.
  int drained = 0;
  while (cam.grab(f, 100ms) == GrabResult::Ok) ASSERT_LT(++drained, 16) << "the frozen camera kept delivering";
  const auto t0 = std::chrono::steady_clock::now();
  std::thread stopper([&] {
    std::this_thread::sleep_for(50ms);
    cam.requestStop();
  });
  const GrabResult r = cam.grab(f, 5s);
  const auto waited = std::chrono::steady_clock::now() - t0;
  stopper.join();
  EXPECT_EQ(r, GrabResult::Stopped);
  EXPECT_LT(waited, 1s);
  EXPECT_GE(waited, 40ms);
  EXPECT_EQ(cam.grab(f, 1s), GrabResult::Stopped);  // sticky until start()
  cam.close();
  test::expectNoLeaks(real);
}

int countOpenFds() {
  int n = 0;
  if (DIR* d = opendir("/proc/self/fd")) {
    while (readdir(d)) ++n;
    closedir(d);
  }
  return n;
}

TEST_F(FaultTest, NothingLeaksAfterAFaultStorm) {
  const int fds_before = countOpenFds();
  {
    auto cfg = test::config();
    cfg.watchdog_ms = 200;
    cfg.usb_reset_after = 1;
    test::FakeUsb usb(kernel);
    V4L2Camera cam(cfg, kernel, &usb);
    startCamera(cam);
    kernel.errorBuffers(kNode, 2);
    kernel.truncateFrames(kNode, 1);
    kernel.dropFrames(kNode, 2);
    for (int i = 0; i < 3; ++i) ASSERT_EQ(cam.grab(f, 1s), GrabResult::Ok);
    kernel.failIo(kNode);
    ASSERT_EQ(cam.grab(f, 2s), GrabResult::Ok);
    kernel.freeze(kNode, true);
    ASSERT_EQ(cam.grab(f, 5s), GrabResult::Ok) << cam.lastError();
    kernel.unplug(kNode);
    EXPECT_EQ(cam.grab(f, 300ms), GrabResult::Disconnected);
    kernel.replug(kNode);
    ASSERT_EQ(cam.grab(f, 5s), GrabResult::Ok) << cam.lastError();
    EXPECT_EQ(kernel.openFds(), 1u);
    EXPECT_EQ(kernel.mappings(), 4u);
    // Destroyed while streaming: the destructor releases everything.
  }
  test::expectNoLeaks(kernel);
  EXPECT_EQ(countOpenFds(), fds_before) << "the stop eventfd leaked";
}

}  // namespace
}  // namespace saccade::camera
