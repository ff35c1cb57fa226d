// The recovery policy's answers to what the pipeline threads report (issue 28): the camera
// re-grab (deliver, wait for a fresh pair, re-grab after a delay, give up), the PTU's reconnect
// (again after an interval, give up), which PTU errors may clear on a retry; every timing from
// the configuration (faults.recovery), with today's values as defaults. And the verifier fault
// kinds as a decorator over a verification's frame source. Pure: no sleeps, no threads.
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "config/config.h"
#include "engine/faults.h"
#include "engine/recovery.h"
#include "engine/verifier_faults.h"

namespace saccade::daemon {
namespace {

using O = RecoveryPolicy::GrabOutcome;
using A = RecoveryPolicy::GrabAct;
using pantilt::PtuErrorCode;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// ---------------------------------------------------------------- defaults are today's values

TEST(RecoveryDecisions, DefaultsAreTheValuesThatWereHardCoded) {
  const RecoveryConfig c;
  EXPECT_DOUBLE_EQ(c.camera_fresh_timeout_s, 3.0);  // the grab thread's 3 s
  EXPECT_DOUBLE_EQ(c.ptu_reconnect_interval_s, 0.25);
  EXPECT_DOUBLE_EQ(c.camera_failed_wait_s, 0.1);  // the grab and tele-grab threads' 100 ms
  EXPECT_DOUBLE_EQ(c.tele_frame_timeout_s, 2.0);  // the verifier's 2 s
  EXPECT_DOUBLE_EQ(c.ptu_reconnect_s, 3.0);
  EXPECT_EQ(c.camera_retries, 3);
  EXPECT_DOUBLE_EQ(c.camera_retry_delay_s, 0.05);
}

// ---------------------------------------------------------------- camera re-grab

TEST(RecoveryDecisions, FreshPairIsDelivered) {
  const RecoveryPolicy p;
  EXPECT_EQ(p.onGrab(O::Fresh, 0, 0, "").act, A::Deliver);
  EXPECT_EQ(p.onGrab(O::Fresh, 3, 100, "").act, A::Deliver);  // however long it took
}

TEST(RecoveryDecisions, StalePairOrNoFrameIsGrabbedAgainUntilTheFreshTimeout) {
  RecoveryConfig c;
  c.camera_fresh_timeout_s = 0.7;
  const RecoveryPolicy p(c);
  for (O o : {O::Stale, O::NoFrame}) {
    EXPECT_EQ(p.onGrab(o, 0, 0.0, "").act, A::GrabAgain);
    EXPECT_EQ(p.onGrab(o, 0, 0.7, "").act, A::GrabAgain);
    const auto d = p.onGrab(o, 0, 0.71, "");
    EXPECT_EQ(d.act, A::GiveUp);
    EXPECT_STREQ(d.kind, "camera_timeout");
    EXPECT_TRUE(contains(d.message, "no fresh stereo pair within 0.7 s")) << d.message;
    EXPECT_TRUE(contains(d.message, o == O::Stale ? "(ok)" : "(timeout)")) << d.message;
  }
}

TEST(RecoveryDecisions, TheDefaultFreshTimeoutIsThreeSecondsAsBefore) {
  const RecoveryPolicy p;
  EXPECT_EQ(p.onGrab(O::Stale, 0, 2.99, "").act, A::GrabAgain);
  const auto d = p.onGrab(O::NoFrame, 0, 3.01, "");
  EXPECT_EQ(d.act, A::GiveUp);
  EXPECT_EQ(d.message, "no fresh stereo pair within 3 s (timeout)");
}

TEST(RecoveryDecisions, DisconnectedGrabIsReGrabbedAfterTheDelayThenGivenUp) {
  RecoveryConfig c;
  c.camera_retries = 2;
  c.camera_retry_delay_s = 0.3;
  const RecoveryPolicy p(c);
  for (int used = 0; used < 2; ++used) {
    const auto d = p.onGrab(O::Disconnected, used, 0.1, "left: No such device");
    EXPECT_EQ(d.act, A::ReGrab) << used;
    EXPECT_DOUBLE_EQ(d.delay_s, 0.3);
    EXPECT_STREQ(d.kind, "camera_disconnect");
    EXPECT_EQ(d.message, "left: No such device; re-grabbing");
  }
  const auto d = p.onGrab(O::Disconnected, 2, 0.1, "left: No such device");
  EXPECT_EQ(d.act, A::GiveUp);
  EXPECT_STREQ(d.kind, "camera_disconnect");
  EXPECT_EQ(d.message, "left: No such device after 2 re-grabs");
  // Without the source's words the policy names what happened.
  EXPECT_EQ(p.onGrab(O::Disconnected, 0, 0, "").message, "the camera disconnected; re-grabbing");
}

TEST(RecoveryDecisions, FrozenStreamIsReGrabbedThenGivenUp) {
  RecoveryConfig c;
  c.camera_retries = 1;
  const RecoveryPolicy p(c);
  auto d = p.onGrab(O::Frozen, 0, 0, "");
  EXPECT_EQ(d.act, A::ReGrab);
  EXPECT_STREQ(d.kind, "camera_frozen");
  EXPECT_TRUE(contains(d.message, "frame stamp did not advance")) << d.message;
  d = p.onGrab(O::Frozen, 1, 0, "");
  EXPECT_EQ(d.act, A::GiveUp);
  EXPECT_STREQ(d.kind, "camera_frozen");
  EXPECT_TRUE(contains(d.message, "after 1 re-grabs")) << d.message;
}

TEST(RecoveryDecisions, ZeroCameraRetriesGivesUpAtOnce) {
  RecoveryConfig c;
  c.camera_retries = 0;
  EXPECT_EQ(RecoveryPolicy(c).onGrab(O::Frozen, 0, 0, "").act, A::GiveUp);
}

TEST(RecoveryDecisions, FailedSourceIsGivenUpAtOnceAndStoppedIsAbandoned) {
  const RecoveryPolicy p;
  const auto d = p.onGrab(O::Failed, 0, 0, "left: gave up after 5 reopens");
  EXPECT_EQ(d.act, A::GiveUp);
  EXPECT_STREQ(d.kind, "camera_error");
  EXPECT_EQ(d.message, "left: gave up after 5 reopens");
  EXPECT_EQ(p.onGrab(O::Stopped, 0, 0, "").act, A::Abandon);
}

TEST(RecoveryDecisions, CameraAndTelephotoWaitsComeFromTheConfiguration) {
  RecoveryConfig c;
  c.camera_failed_wait_s = 0.4;
  c.tele_frame_timeout_s = 5.5;
  const RecoveryPolicy p(c);
  EXPECT_DOUBLE_EQ(p.cameraFailedWaitS(), 0.4);
  EXPECT_DOUBLE_EQ(p.teleFrameTimeoutS(), 5.5);
}

// ---------------------------------------------------------------- PTU errors and reconnect

TEST(RecoveryDecisions, PtuErrorsThatMayClearOnARetry) {
  struct Row {
    PtuErrorCode code;
    const char* kind;
    bool recoverable;
  };
  const std::vector<Row> rows = {
      {PtuErrorCode::Protocol, "ptu_refused", true},
      {PtuErrorCode::Timeout, "ptu_timeout", true},
      {PtuErrorCode::Link, "ptu_link", true},
      {PtuErrorCode::DriveFault, "ptu_drive_fault", true},
      {PtuErrorCode::HeartbeatLost, "ptu_heartbeat_lost", false},
      {PtuErrorCode::WrongState, "ptu_error", false},
      {PtuErrorCode::OutOfLimits, "ptu_error", false},
      {PtuErrorCode::Config, "ptu_error", false},
  };
  for (const auto& r : rows) {
    const auto c = RecoveryPolicy::classify(r.code);
    EXPECT_STREQ(c.kind, r.kind) << pantilt::toString(r.code);
    EXPECT_EQ(c.recoverable, r.recoverable) << pantilt::toString(r.code);
  }
}

TEST(RecoveryDecisions, LostLinkIsReconnectedEveryIntervalUntilTheReconnectTime) {
  RecoveryConfig c;
  c.ptu_reconnect_s = 1.5;
  c.ptu_reconnect_interval_s = 0.125;
  const RecoveryPolicy p(c);
  auto d = p.onRecoverFailed(PtuErrorCode::Link, 0.0);
  EXPECT_TRUE(d.again);
  EXPECT_DOUBLE_EQ(d.delay_s, 0.125);
  EXPECT_TRUE(p.onRecoverFailed(PtuErrorCode::Link, 1.49).again);
  EXPECT_FALSE(p.onRecoverFailed(PtuErrorCode::Link, 1.5).again);
  EXPECT_FALSE(p.onRecoverFailed(PtuErrorCode::Link, 10).again);
}

TEST(RecoveryDecisions, OtherRecoverFailuresAreNotReconnected) {
  const RecoveryPolicy p;
  for (auto code : {PtuErrorCode::Timeout, PtuErrorCode::Protocol, PtuErrorCode::DriveFault,
                    PtuErrorCode::HeartbeatLost, PtuErrorCode::WrongState, PtuErrorCode::Config})
    EXPECT_FALSE(p.onRecoverFailed(code, 0).again) << pantilt::toString(code);
}

TEST(RecoveryDecisions, ZeroReconnectTimeGivesUpAtOnce) {
  RecoveryConfig c;
  c.ptu_reconnect_s = 0;
  EXPECT_FALSE(RecoveryPolicy(c).onRecoverFailed(PtuErrorCode::Link, 0).again);
}

// ---------------------------------------------------------------- from the configuration file

TEST(RecoveryDecisions, TheReGrabWaitAndTheReconnectTimingsAreReadFromTheConfiguration) {
  const Config cfg = parseConfig(
      "sim:\n  scene: s.yaml\nfaults:\n  recovery:\n    camera_fresh_timeout_s: 0.5\n    ptu_reconnect_interval_s: "
      "0.5\n"
      "    camera_failed_wait_s: 0.02\n    tele_frame_timeout_s: 4\n",
      "t.yaml", ".");
  const RecoveryPolicy p(cfg.faults.recovery);
  EXPECT_EQ(p.onGrab(O::Stale, 0, 0.45, "").act, A::GrabAgain);
  const auto d = p.onGrab(O::Stale, 0, 0.55, "");
  EXPECT_EQ(d.act, A::GiveUp);
  EXPECT_TRUE(contains(d.message, "within 0.5 s")) << d.message;
  EXPECT_DOUBLE_EQ(p.onRecoverFailed(PtuErrorCode::Link, 0).delay_s, 0.5);
  EXPECT_DOUBLE_EQ(p.cameraFailedWaitS(), 0.02);
  EXPECT_DOUBLE_EQ(p.teleFrameTimeoutS(), 4.0);
}

TEST(RecoveryDecisions, RecoveryTimingsOutOfRangeAreRefused) {
  for (const char* bad : {"camera_fresh_timeout_s: 0", "ptu_reconnect_interval_s: 0", "tele_frame_timeout_s: -1",
                          "camera_failed_wait_s: 100"}) {
    EXPECT_THROW(
        parseConfig(std::string("sim:\n  scene: s.yaml\nfaults:\n  recovery:\n    ") + bad + "\n", "t.yaml", "."),
        ConfigError)
        << bad;
  }
}

// ---------------------------------------------------------------- the verifier fault decorator

struct Hooks {
  std::vector<FaultKind> drawn;
  std::vector<double> waited;
  bool fire_slow = false, fire_throws = false, wait_ok = true;
  VerifierFaultHooks hooks() {
    return {[this](FaultKind k) {
              drawn.push_back(k);
              return (k == FaultKind::VerifierSlow && fire_slow) || (k == FaultKind::VerifierThrows && fire_throws);
            },
            [this](double s) {
              waited.push_back(s);
              return wait_ok;
            }};
  }
};

verify::FrameSource counting(int& calls) {
  return [&calls](cv::Mat& out) {
    ++calls;
    out = cv::Mat(2, 2, CV_8UC1, cv::Scalar(calls));
    return true;
  };
}

TEST(VerifierFaults, DrawsSlowThenThrowsOncePerVerification) {
  Hooks h;
  int calls = 0;
  auto src = withVerifierFaults(counting(calls), h.hooks(), 1.5);
  ASSERT_EQ(h.drawn.size(), 2u);
  EXPECT_EQ(h.drawn[0], FaultKind::VerifierSlow);
  EXPECT_EQ(h.drawn[1], FaultKind::VerifierThrows);
  cv::Mat m;
  EXPECT_TRUE(src(m));
  EXPECT_TRUE(src(m));
  EXPECT_EQ(calls, 2);  // nothing fired: the frames pass through
  EXPECT_TRUE(h.waited.empty());
  EXPECT_EQ(h.drawn.size(), 2u);  // frames are no opportunities
}

TEST(VerifierFaults, SlowHoldsTheFirstFrameBackByTheDelay) {
  Hooks h;
  h.fire_slow = true;
  int calls = 0;
  auto src = withVerifierFaults(counting(calls), h.hooks(), 1.5);
  cv::Mat m;
  EXPECT_TRUE(src(m));
  ASSERT_EQ(h.waited.size(), 1u);
  EXPECT_DOUBLE_EQ(h.waited[0], 1.5);
  EXPECT_EQ(calls, 1);
  EXPECT_TRUE(src(m));
  EXPECT_EQ(h.waited.size(), 1u);  // only the first
  EXPECT_EQ(calls, 2);
}

TEST(VerifierFaults, SlowCutShortByShutdownGivesNoFrame) {
  Hooks h;
  h.fire_slow = true;
  h.wait_ok = false;
  int calls = 0;
  auto src = withVerifierFaults(counting(calls), h.hooks(), 2.0);
  cv::Mat m;
  EXPECT_FALSE(src(m));
  EXPECT_EQ(calls, 0);
}

TEST(VerifierFaults, ThrowsFromTheFirstFrameThenPassesFramesThrough) {
  Hooks h;
  h.fire_throws = true;
  int calls = 0;
  auto src = withVerifierFaults(counting(calls), h.hooks(), 2.0);
  cv::Mat m;
  try {
    src(m);
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(contains(e.what(), "injected fault: the verifier threw")) << e.what();
  }
  EXPECT_EQ(calls, 0);
  EXPECT_TRUE(src(m));
  EXPECT_EQ(calls, 1);
}

TEST(VerifierFaults, SlowAndThrowsTogetherWaitFirstThenThrow) {
  Hooks h;
  h.fire_slow = h.fire_throws = true;
  int calls = 0;
  auto src = withVerifierFaults(counting(calls), h.hooks(), 0.5);
  cv::Mat m;
  EXPECT_THROW(src(m), std::runtime_error);
  EXPECT_EQ(h.waited.size(), 1u);
  EXPECT_TRUE(src(m));
}

TEST(VerifierFaults, OverTheSeededInjectorFiresAtTheConfiguredVerification) {
  FaultsConfig fc;
  fc[FaultKind::VerifierThrows].at = {2};
  FaultInjector inj(fc);
  const VerifierFaultHooks hooks{[&](FaultKind k) { return inj.fire(k); }, [](double) { return true; }};
  int calls = 0;
  cv::Mat m;
  auto first = withVerifierFaults(counting(calls), hooks, 0);
  EXPECT_TRUE(first(m));
  auto second = withVerifierFaults(counting(calls), hooks, 0);
  EXPECT_THROW(second(m), std::runtime_error);
  auto third = withVerifierFaults(counting(calls), hooks, 0);
  EXPECT_TRUE(third(m));
  EXPECT_EQ(inj.injected(FaultKind::VerifierThrows), 1u);
  EXPECT_EQ(inj.injected(FaultKind::VerifierSlow), 0u);
}

}  // namespace
}  // namespace saccade::daemon
