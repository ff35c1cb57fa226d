// The one recovery policy (RecoveryPolicy: what the engine does about a device fault or an
// overrun stage) and the fault-injection wrappers around the devices (withFaults(): FaultyWide,
// FaultyPtu), plus the world clock they share (issue 15).
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "devices/devices.h"
#include "engine/faults.h"
#include "engine/recovery.h"
#include "pantilt/clock.h"
#include "sim/sim_ptu.h"

namespace saccade::daemon {
namespace {

using Act = RecoveryPolicy::Act;
using search::Device;
using search::State;

search::Fault fault(Device d, bool recoverable, std::string message = "boom") {
  return search::Fault{d, std::move(message), recoverable};
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// ---------------------------------------------------------------- RecoveryPolicy: faults

TEST(RecoveryPolicy, RecoverablePtuFaultIsRetriedThenFatal) {
  RecoveryConfig c;
  c.ptu_retries = 2;
  RecoveryPolicy p(c);
  for (int i = 1; i <= 2; ++i) {
    const auto d = p.onFault(fault(Device::Ptu, true, "refused"), "ptu_refused", true);
    EXPECT_EQ(d.act, Act::RetryMove) << i;
    EXPECT_EQ(d.device, Device::Ptu);
    ASSERT_TRUE(d.report) << i;
    EXPECT_EQ(d.report->device, "ptu");
    EXPECT_EQ(d.report->kind, "ptu_refused");
    EXPECT_EQ(d.report->action, "retry");
    EXPECT_TRUE(contains(d.report->message, "retry " + std::to_string(i) + " of 2")) << d.report->message;
    EXPECT_TRUE(contains(d.report->message, "refused")) << d.report->message;
    EXPECT_EQ(p.retriesUsed(), i);
  }
  const auto d = p.onFault(fault(Device::Ptu, true, "refused"), "ptu_refused", true);
  EXPECT_EQ(d.act, Act::Fatal);
  ASSERT_TRUE(d.report);
  EXPECT_EQ(d.report->action, "fault");
  EXPECT_EQ(d.report->kind, "ptu_refused");
  EXPECT_TRUE(contains(d.report->message, "2 retries spent")) << d.report->message;
  // Still spent: no new move came.
  EXPECT_EQ(p.onFault(fault(Device::Ptu, true), "ptu_refused", true).act, Act::Fatal);
}

TEST(RecoveryPolicy, NewMoveResetsThePtuRetries) {
  RecoveryPolicy p;  // ptu_retries 1 by default
  ASSERT_EQ(p.config().ptu_retries, 1);
  EXPECT_EQ(p.onFault(fault(Device::Ptu, true), "ptu_timeout", true).act, Act::RetryMove);
  EXPECT_EQ(p.onFault(fault(Device::Ptu, true), "ptu_timeout", true).act, Act::Fatal);
  p.newMove();
  EXPECT_EQ(p.retriesUsed(), 0);
  const auto d = p.onFault(fault(Device::Ptu, true), "ptu_timeout", true);
  EXPECT_EQ(d.act, Act::RetryMove);
  ASSERT_TRUE(d.report);
  EXPECT_TRUE(contains(d.report->message, "retry 1 of 1")) << d.report->message;
}

TEST(RecoveryPolicy, ZeroPtuRetriesIsFatalAtOnce) {
  RecoveryConfig c;
  c.ptu_retries = 0;
  RecoveryPolicy p(c);
  const auto d = p.onFault(fault(Device::Ptu, true), "ptu_refused", true);
  EXPECT_EQ(d.act, Act::Fatal);
  ASSERT_TRUE(d.report);
  EXPECT_TRUE(contains(d.report->message, "0 retries spent")) << d.report->message;
}

TEST(RecoveryPolicy, RecoverableVerifierFaultIsRetriedThenSkipped) {
  RecoveryConfig c;
  c.verifier_retries = 2;
  RecoveryPolicy p(c);
  for (int i = 1; i <= 2; ++i) {
    const auto d = p.onFault(fault(Device::Verifier, true, "sift threw"), "verifier_throws", true);
    EXPECT_EQ(d.act, Act::RetryVerify) << i;
    ASSERT_TRUE(d.report);
    EXPECT_EQ(d.report->device, "verifier");
    EXPECT_EQ(d.report->kind, "verifier_throws");
    EXPECT_EQ(d.report->action, "retry");
    EXPECT_TRUE(contains(d.report->message, "retry " + std::to_string(i) + " of 2")) << d.report->message;
  }
  const auto d = p.onFault(fault(Device::Verifier, true, "sift threw"), "verifier_throws", true);
  EXPECT_EQ(d.act, Act::Pass);
  ASSERT_TRUE(d.report);
  EXPECT_EQ(d.report->action, "skip");
  EXPECT_TRUE(contains(d.report->message, "sift threw")) << d.report->message;
  // The verifier's retries are its own: the PTU's are untouched.
  EXPECT_EQ(p.retriesUsed(), 0);
  EXPECT_EQ(p.onFault(fault(Device::Ptu, true), "ptu_refused", true).act, Act::RetryMove);
  // A new verification starts its retries afresh.
  p.newVerification();
  EXPECT_EQ(p.onFault(fault(Device::Verifier, true), "verifier_throws", true).act, Act::RetryVerify);
}

TEST(RecoveryPolicy, UnrecoverableFaultIsFatal) {
  RecoveryPolicy p;
  for (Device dev : {Device::Cameras, Device::Ptu, Device::Verifier, Device::Base}) {
    const auto d = p.onFault(fault(dev, false, "gone"), "some_kind", true);
    EXPECT_EQ(d.act, Act::Fatal) << search::toString(dev);
    ASSERT_TRUE(d.report);
    EXPECT_EQ(d.report->device, search::toString(dev));
    EXPECT_EQ(d.report->action, "fault");
    EXPECT_EQ(d.report->message, "gone");
  }
  // An unrecoverable PTU fault spends no retry.
  EXPECT_EQ(p.retriesUsed(), 0);
}

TEST(RecoveryPolicy, FaultWithoutASearchIsDropped) {
  RecoveryPolicy p;
  for (Device dev : {Device::Cameras, Device::Ptu, Device::Verifier, Device::Base})
    for (bool recoverable : {false, true}) {
      const auto d = p.onFault(fault(dev, recoverable, "late"), "k", false);
      EXPECT_EQ(d.act, Act::Drop) << search::toString(dev) << recoverable;
      ASSERT_TRUE(d.report);
      EXPECT_EQ(d.report->action, "ignored");
      EXPECT_TRUE(contains(d.report->message, "late")) << d.report->message;
    }
  // Dropped faults spend no retries.
  EXPECT_EQ(p.retriesUsed(), 0);
  EXPECT_EQ(p.onFault(fault(Device::Ptu, true), "ptu_refused", true).act, Act::RetryMove);
}

// ---------------------------------------------------------------- RecoveryPolicy: stages

TEST(RecoveryPolicy, MoveDeadlineIsWorldTimeOverScaleWithARealTimeFloor) {
  RecoveryConfig c;
  c.move_timeout_s = 5;
  RecoveryPolicy p(c);
  EXPECT_DOUBLE_EQ(p.moveDeadlineS(1.0, 1.0), 6.0);
  EXPECT_DOUBLE_EQ(p.moveDeadlineS(1.0, 2.0), 3.0);
  EXPECT_DOUBLE_EQ(p.moveDeadlineS(1.0, 10.0), 0.6);
  // 6 world seconds at 100x would be 0.06 s: the floor holds it at 0.5 s of real time.
  EXPECT_DOUBLE_EQ(p.moveDeadlineS(1.0, 100.0), 0.5);
  // A non-positive scale does not divide by zero.
  EXPECT_GE(p.moveDeadlineS(1.0, 0.0), 0.5);
}

TEST(RecoveryPolicy, OverrunMoveIsRetriedThenTimesOut) {
  RecoveryConfig c;
  c.move_timeout_s = 5;
  c.ptu_retries = 1;
  RecoveryPolicy p(c);
  const double limit = p.moveDeadlineS(1.0, 2.0);  // 3 s
  ASSERT_DOUBLE_EQ(limit, 3.0);
  EXPECT_FALSE(p.onStage(State::Saccading, 2.9, 1.0, 2.0));
  EXPECT_FALSE(p.onStage(State::Saccading, 3.0, 1.0, 2.0));  // at the limit: not yet over
  // 3.5 s real would be within 6 s at scale 1: the division by time_scale matters.
  EXPECT_FALSE(p.onStage(State::Saccading, 3.5, 1.0, 1.0));
  auto d = p.onStage(State::Saccading, 3.5, 1.0, 2.0);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->act, Act::RetryMove);
  EXPECT_EQ(d->device, Device::Ptu);
  ASSERT_TRUE(d->report);
  EXPECT_EQ(d->report->kind, "ptu_timeout");
  EXPECT_EQ(d->report->action, "retry");
  EXPECT_TRUE(contains(d->report->message, "retry 1 of 1")) << d->report->message;
  EXPECT_TRUE(contains(d->report->message, "3.00 s")) << d->report->message;
  d = p.onStage(State::Saccading, 3.5, 1.0, 2.0);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->act, Act::Timeout);
  EXPECT_EQ(d->device, Device::Ptu);
  EXPECT_FALSE(d->cancel_verification);
  ASSERT_TRUE(d->report);
  EXPECT_EQ(d->report->action, "fault");
  EXPECT_TRUE(contains(d->report->message, "retries spent")) << d->report->message;
}

TEST(RecoveryPolicy, OverrunMoveHonoursTheRealTimeFloor) {
  RecoveryConfig c;
  c.move_timeout_s = 5;
  RecoveryPolicy p(c);
  // At 100x the world deadline is 0.06 s real; 0.4 s is still within the 0.5 s floor.
  EXPECT_FALSE(p.onStage(State::Saccading, 0.4, 1.0, 100.0));
  EXPECT_FALSE(p.onStage(State::Stabilising, 0.5, 1.0, 100.0));
  const auto d = p.onStage(State::Stabilising, 0.51, 1.0, 100.0);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->act, Act::RetryMove);
}

TEST(RecoveryPolicy, OverrunVerificationTimesOutTheVerifier) {
  RecoveryConfig c;
  c.verify_timeout_s = 4;
  RecoveryPolicy p(c);
  EXPECT_FALSE(p.onStage(State::Verifying, 4.0, 1.0, 1.0));
  // Verification time is real time: the scale does not shorten it.
  EXPECT_FALSE(p.onStage(State::Verifying, 3.9, 1.0, 10.0));
  const auto d = p.onStage(State::Verifying, 4.1, 1.0, 1.0);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->act, Act::Timeout);
  EXPECT_EQ(d->device, Device::Verifier);
  EXPECT_TRUE(d->cancel_verification);
  ASSERT_TRUE(d->report);
  EXPECT_EQ(d->report->device, "verifier");
  EXPECT_EQ(d->report->kind, "verify_timeout");
  EXPECT_EQ(d->report->action, "skip");
  EXPECT_TRUE(contains(d->report->message, "4.00 s")) << d->report->message;
}

TEST(RecoveryPolicy, OverrunMapsAndRotationTimeOutCamerasAndBase) {
  RecoveryConfig c;
  c.maps_timeout_s = 7;
  RecoveryPolicy p(c);
  EXPECT_FALSE(p.onStage(State::Predicting, 7.0, 1.0, 1.0));
  EXPECT_FALSE(p.onStage(State::Rotating, 6.0, 1.0, 1.0));
  auto d = p.onStage(State::Predicting, 7.5, 1.0, 1.0);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->act, Act::Timeout);
  EXPECT_EQ(d->device, Device::Cameras);
  EXPECT_FALSE(d->cancel_verification);
  ASSERT_TRUE(d->report);
  EXPECT_EQ(d->report->device, "cameras");
  EXPECT_EQ(d->report->kind, "maps_timeout");
  EXPECT_EQ(d->report->action, "fault");
  d = p.onStage(State::Rotating, 7.5, 1.0, 1.0);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->act, Act::Timeout);
  EXPECT_EQ(d->device, Device::Base);
  ASSERT_TRUE(d->report);
  EXPECT_EQ(d->report->device, "base");
  EXPECT_EQ(d->report->kind, "base_timeout");
  // Neither spends a PTU retry.
  EXPECT_EQ(p.retriesUsed(), 0);
}

TEST(RecoveryPolicy, OtherStatesHaveNoDeadline) {
  RecoveryPolicy p;
  for (State s : {State::Idle, State::Adapting, State::Paused, State::Done, State::Fault})
    EXPECT_FALSE(p.onStage(s, 1e6, 1.0, 1.0)) << search::toString(s);
}

// ---------------------------------------------------------------- FaultyPtu

// Fires each kind once for every time it was armed; records every opportunity drawn.
struct Fire {
  std::multiset<FaultKind> armed;
  std::vector<FaultKind> drawn;
  bool operator()(FaultKind k) {
    drawn.push_back(k);
    auto it = armed.find(k);
    if (it == armed.end()) return false;
    armed.erase(it);
    return true;
  }
};

struct PtuRig {
  pantilt::ManualClock clock{100.0};
  Fire fire;
  int resets = 0;
  sim::SimPtu* inner = nullptr;
  std::unique_ptr<pantilt::Ptu> ptu;
  static constexpr double kLossS = 0.2;

  explicit PtuRig(bool with_reset = true) {
    auto sim = std::make_unique<sim::SimPtu>(pantilt::PtuLimits{}, clock);
    inner = sim.get();
    std::function<void()> reset;
    if (with_reset) reset = [this] { ++resets; };
    ptu = withFaults(
        std::move(sim), [this](FaultKind k) { return fire(k); }, clock, kLossS, reset);
    EXPECT_TRUE(ptu->configure().ok());
    EXPECT_TRUE(ptu->activate().ok());
    EXPECT_EQ(ptu->state(), pantilt::PtuState::Active);
  }
  // Advances the clock in small steps until the target is reached (or 10 s pass).
  bool runUntilReached() {
    for (int i = 0; i < 1000; ++i) {
      auto r = ptu->targetReached();
      if (!r) return false;
      if (r.value()) return true;
      clock.advance(0.01);
    }
    return false;
  }
};

TEST(FaultyPtu, MoveWithoutFaultReachesItsTarget) {
  PtuRig rig;
  const auto m = rig.ptu->moveTo(20, 10);
  ASSERT_TRUE(m.ok()) << m.error().message();
  EXPECT_DOUBLE_EQ(m.value().pan_deg, 20);
  EXPECT_DOUBLE_EQ(m.value().tilt_deg, 10);
  EXPECT_EQ(rig.ptu->state(), pantilt::PtuState::Moving);
  EXPECT_TRUE(rig.runUntilReached());
  EXPECT_EQ(rig.ptu->state(), pantilt::PtuState::Active);
  const auto pos = rig.ptu->position();
  ASSERT_TRUE(pos.ok());
  EXPECT_NEAR(pos.value().pan_deg, 20, 0.1);
  EXPECT_NEAR(pos.value().tilt_deg, 10, 0.1);
  EXPECT_EQ(rig.inner->counters().moves, 1u);
  EXPECT_EQ(rig.resets, 0);
  // Each PTU kind had its opportunity for this move.
  for (FaultKind k :
       {FaultKind::PtuNodeReset, FaultKind::PtuHeartbeatLost, FaultKind::PtuRefused, FaultKind::PtuTimeout})
    EXPECT_EQ(std::count(rig.fire.drawn.begin(), rig.fire.drawn.end(), k), 1) << toString(k);
}

TEST(FaultyPtu, RefusedMoveFailsWithProtocolAndNeverMoves) {
  PtuRig rig;
  rig.fire.armed = {FaultKind::PtuRefused};
  const auto m = rig.ptu->moveTo(30, 5);
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.error().code, pantilt::PtuErrorCode::Protocol);
  EXPECT_EQ(rig.inner->counters().moves, 0u);
  EXPECT_EQ(rig.inner->state(), pantilt::PtuState::Active);
  rig.clock.advance(5);
  const auto pos = rig.inner->position();
  ASSERT_TRUE(pos.ok());
  EXPECT_DOUBLE_EQ(pos.value().pan_deg, 0);
  EXPECT_DOUBLE_EQ(pos.value().tilt_deg, 0);
  // A refusal is no fault: the next move goes through.
  EXPECT_NE(rig.ptu->state(), pantilt::PtuState::Fault);
  ASSERT_TRUE(rig.ptu->moveTo(30, 5).ok());
  EXPECT_TRUE(rig.runUntilReached());
  EXPECT_NEAR(rig.ptu->position().value().pan_deg, 30, 0.1);
}

TEST(FaultyPtu, TimedOutMoveIsNeverReached) {
  PtuRig rig;
  rig.fire.armed = {FaultKind::PtuTimeout};
  const auto m = rig.ptu->moveTo(20, 10);
  ASSERT_TRUE(m.ok()) << m.error().message();
  EXPECT_DOUBLE_EQ(m.value().pan_deg, 20);
  EXPECT_EQ(rig.ptu->state(), pantilt::PtuState::Moving);
  for (int i = 0; i < 10; ++i) {
    rig.clock.advance(3);  // 30 s in all: a 20 degree move takes well under a second
    const auto r = rig.ptu->targetReached();
    ASSERT_TRUE(r.ok());
    EXPECT_FALSE(r.value()) << i;
  }
  EXPECT_EQ(rig.ptu->state(), pantilt::PtuState::Moving);
  EXPECT_EQ(rig.inner->counters().moves, 0u);
  // The next move (no fault) is acknowledged again.
  ASSERT_TRUE(rig.ptu->moveTo(20, 10).ok());
  EXPECT_TRUE(rig.runUntilReached());
}

TEST(FaultyPtu, HeartbeatLostFaultsAfterTheLossTimeAndRecovers) {
  PtuRig rig;
  rig.fire.armed = {FaultKind::PtuHeartbeatLost};
  ASSERT_TRUE(rig.ptu->moveTo(20, 10).ok());
  EXPECT_EQ(rig.ptu->state(), pantilt::PtuState::Moving);
  auto r = rig.ptu->targetReached();
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r.value());
  rig.clock.advance(PtuRig::kLossS * 0.75);
  r = rig.ptu->targetReached();
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r.value());
  EXPECT_EQ(rig.ptu->state(), pantilt::PtuState::Moving);
  rig.clock.advance(PtuRig::kLossS * 0.5);  // 1.25 x the loss time since the move
  r = rig.ptu->targetReached();
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, pantilt::PtuErrorCode::HeartbeatLost);
  EXPECT_EQ(rig.ptu->state(), pantilt::PtuState::Fault);
  ASSERT_TRUE(rig.ptu->lastFault());
  EXPECT_EQ(rig.ptu->lastFault()->code, pantilt::PtuErrorCode::HeartbeatLost);
  // At fault, moves are refused.
  const auto refused = rig.ptu->moveTo(0, 0);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code, pantilt::PtuErrorCode::WrongState);

  ASSERT_TRUE(rig.ptu->recover().ok());
  EXPECT_NE(rig.ptu->state(), pantilt::PtuState::Fault);
  // As the engine does (ensureActive): activate when recover() left it Inactive.
  if (rig.ptu->state() == pantilt::PtuState::Inactive) {
    ASSERT_TRUE(rig.ptu->activate().ok());
  }
  ASSERT_TRUE(rig.ptu->moveTo(-15, 20).ok());
  EXPECT_TRUE(rig.runUntilReached());
  const auto pos = rig.ptu->position();
  ASSERT_TRUE(pos.ok());
  EXPECT_NEAR(pos.value().pan_deg, -15, 0.1);
  EXPECT_NEAR(pos.value().tilt_deg, 20, 0.1);
}

TEST(FaultyPtu, NodeResetCallsTheResetHookOnce) {
  PtuRig rig;
  rig.fire.armed = {FaultKind::PtuNodeReset};
  ASSERT_TRUE(rig.ptu->moveTo(10, 0).ok());
  EXPECT_EQ(rig.resets, 1);
  EXPECT_TRUE(rig.runUntilReached());
  ASSERT_TRUE(rig.ptu->moveTo(0, 0).ok());
  EXPECT_EQ(rig.resets, 1);  // not armed again: no second reset
}

TEST(FaultyPtu, NodeResetWithoutAHookIsNotDrawn) {
  PtuRig rig(/*with_reset=*/false);
  rig.fire.armed = {FaultKind::PtuNodeReset};
  ASSERT_TRUE(rig.ptu->moveTo(10, 0).ok());
  EXPECT_EQ(std::count(rig.fire.drawn.begin(), rig.fire.drawn.end(), FaultKind::PtuNodeReset), 0);
  EXPECT_TRUE(rig.runUntilReached());
}

// ---------------------------------------------------------------- FaultyWide

// Frames with increasing stamps (1000, 2000, ...) whose pixels are the frame number.
class FakeWide final : public WideSource {
 public:
  std::string open() override { return ""; }
  cv::Size size() const override { return {8, 6}; }
  bool continuous() const override { return false; }
  camera::GrabResult grab(cv::Mat& left, cv::Mat& right, std::int64_t& stamp_ns, double, Ms) override {
    ++grabs;
    left.create(size(), CV_8UC3);
    right.create(size(), CV_8UC3);
    left.setTo(cv::Scalar::all(static_cast<double>(grabs)));
    right.setTo(cv::Scalar::all(static_cast<double>(100 + grabs)));
    stamp_ns = 1000 * grabs;
    return camera::GrabResult::Ok;
  }
  void requestStop() override {}
  std::string lastError() const override { return "fake: fine"; }
  nlohmann::json counters() const override { return {{"frames", grabs}}; }
  std::int64_t grabs = 0;
};

struct WideRig {
  Fire fire;
  FakeWide* inner = nullptr;
  std::unique_ptr<WideSource> wide;
  cv::Mat left, right;
  std::int64_t stamp = -1;
  WideRig() {
    auto fake = std::make_unique<FakeWide>();
    inner = fake.get();
    wide = withFaults(std::move(fake), [this](FaultKind k) { return fire(k); });
  }
  camera::GrabResult grab() { return wide->grab(left, right, stamp, 0.0, Ms(100)); }
  int leftValue() const { return left.at<cv::Vec3b>(0, 0)[0]; }
  int rightValue() const { return right.at<cv::Vec3b>(0, 0)[0]; }
};

TEST(FaultyWide, PassesFramesThroughWithoutFaults) {
  WideRig rig;
  for (int i = 1; i <= 3; ++i) {
    ASSERT_EQ(rig.grab(), camera::GrabResult::Ok);
    EXPECT_EQ(rig.stamp, 1000 * i);
    EXPECT_EQ(rig.leftValue(), i);
    EXPECT_EQ(rig.rightValue(), 100 + i);
  }
  EXPECT_EQ(rig.wide->lastError(), "fake: fine");
}

TEST(FaultyWide, DisconnectFailsTheGrabWithENODEV) {
  WideRig rig;
  ASSERT_EQ(rig.grab(), camera::GrabResult::Ok);
  rig.fire.armed = {FaultKind::CameraDisconnect};
  EXPECT_EQ(rig.grab(), camera::GrabResult::Disconnected);
  EXPECT_EQ(rig.inner->grabs, 1);  // the camera was not read
  EXPECT_TRUE(contains(rig.wide->lastError(), "No such device")) << rig.wide->lastError();
  // Back: the next grab is a new frame and the error is the inner source's again.
  ASSERT_EQ(rig.grab(), camera::GrabResult::Ok);
  EXPECT_EQ(rig.stamp, 2000);
  EXPECT_EQ(rig.wide->lastError(), "fake: fine");
}

TEST(FaultyWide, FrozenRedeliversThePreviousFrame) {
  WideRig rig;
  ASSERT_EQ(rig.grab(), camera::GrabResult::Ok);
  ASSERT_EQ(rig.grab(), camera::GrabResult::Ok);
  ASSERT_EQ(rig.stamp, 2000);
  rig.fire.armed = {FaultKind::CameraFrozen, FaultKind::CameraFrozen};
  for (int i = 0; i < 2; ++i) {
    rig.left.setTo(cv::Scalar::all(77));  // the caller's buffers are overwritten with the old pair
    rig.right.setTo(cv::Scalar::all(77));
    rig.stamp = -1;
    ASSERT_EQ(rig.grab(), camera::GrabResult::Ok);
    EXPECT_EQ(rig.stamp, 2000) << i;
    EXPECT_EQ(rig.leftValue(), 2) << i;
    EXPECT_EQ(rig.rightValue(), 102) << i;
  }
  EXPECT_EQ(rig.inner->grabs, 2);
  // Thawed: the stream moves on.
  ASSERT_EQ(rig.grab(), camera::GrabResult::Ok);
  EXPECT_EQ(rig.stamp, 3000);
  EXPECT_EQ(rig.leftValue(), 3);
}

TEST(FaultyWide, FrozenFromTheFirstGrabHasAStampThatNeverAdvances) {
  WideRig rig;
  rig.fire.armed = {FaultKind::CameraFrozen, FaultKind::CameraFrozen};
  ASSERT_EQ(rig.grab(), camera::GrabResult::Ok);
  EXPECT_EQ(rig.stamp, 0);
  ASSERT_FALSE(rig.left.empty());
  EXPECT_EQ(rig.left.size(), rig.wide->size());
  ASSERT_EQ(rig.grab(), camera::GrabResult::Ok);
  EXPECT_EQ(rig.stamp, 0);
  // Thawed: a real stamp.
  ASSERT_EQ(rig.grab(), camera::GrabResult::Ok);
  EXPECT_GT(rig.stamp, 0);
}

// ---------------------------------------------------------------- WorldClock

TEST(WorldClock, ScaleTenRunsTenTimesRealTime) {
  const std::int64_t before = steadyNowNs();
  const WorldClock clock(10.0);
  const std::int64_t after = steadyNowNs();
  EXPECT_DOUBLE_EQ(clock.scale(), 10.0);
  // The epoch is the construction: world time 0 lies between before and after.
  EXPECT_LE(clock.fromSteadyNs(before), 0.0);
  EXPECT_GE(clock.fromSteadyNs(after), 0.0);
  // One real second is ten world seconds, wherever it is taken.
  EXPECT_NEAR(clock.fromSteadyNs(after + 1'000'000'000) - clock.fromSteadyNs(after), 10.0, 1e-6);
  EXPECT_NEAR(clock.fromSteadyNs(before + 250'000'000) - clock.fromSteadyNs(before), 2.5, 1e-6);
  EXPECT_NEAR(clock.fromSteadyNs(after + 3'000'000'000LL) - clock.fromSteadyNs(after + 1'000'000'000), 20.0, 1e-6);
  // now() reads the same scale: it lies between the world times of the steady stamps around it.
  const std::int64_t a = steadyNowNs();
  const double now = clock.now();
  const std::int64_t b = steadyNowNs();
  EXPECT_GE(now, clock.fromSteadyNs(a));
  EXPECT_LE(now, clock.fromSteadyNs(b));
}

TEST(WorldClock, RealIsWorldTimeOverScale) {
  const WorldClock clock(10.0);
  EXPECT_EQ(std::chrono::duration_cast<std::chrono::milliseconds>(clock.real(1.0)).count(), 100);
  EXPECT_NEAR(std::chrono::duration<double>(clock.real(1.0)).count(), 0.1, 1e-9);
  EXPECT_NEAR(std::chrono::duration<double>(clock.real(2.5)).count(), 0.25, 1e-9);
  const WorldClock unit;
  EXPECT_DOUBLE_EQ(unit.scale(), 1.0);
  EXPECT_NEAR(std::chrono::duration<double>(unit.real(1.0)).count(), 1.0, 1e-9);
  // A non-positive scale is taken as real time.
  EXPECT_DOUBLE_EQ(WorldClock(0.0).scale(), 1.0);
  EXPECT_DOUBLE_EQ(WorldClock(-3.0).scale(), 1.0);
}

}  // namespace
}  // namespace saccade::daemon
