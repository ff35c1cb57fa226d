// A CiA 402 node that reboots (boot-up 0x700+id 0x00, NMT pre-operational, drive switched off,
// configuration lost) during or between moves: the CANopen PTU sees it, enters Fault with a
// message that says so, and recover() + activate() bring the node back so moves work again.
#include <chrono>
#include <cmath>
#include <thread>

#include <gtest/gtest.h>

#include "canopen_fixture.h"

namespace saccade::pantilt::testing {
namespace {

using canopen::DriveState;
using canopen::NmtState;

class CanOpenNodeResetTest : public CanOpenPtuTest {
 protected:
  // Polls targetReached() (as the daemon does while a move runs) until it fails; the error.
  PtuError waitForMoveFault(double timeout_s = 2.0) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < end) {
      auto r = ptu_->targetReached();
      if (!r) return r.error();
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return {PtuErrorCode::Protocol, "none", 0};
  }
  void recoverAndMove(double pan, double tilt) {
    auto r = ptu_->recover();
    ASSERT_TRUE(r) << r.error().message();
    EXPECT_EQ(ptu_->state(), PtuState::Inactive);
    for (uint8_t node : {1, 2}) {
      const auto s = sim_->snapshot(node);
      EXPECT_EQ(s.nmt, NmtState::Operational) << int(node);
      EXPECT_EQ(s.mode, canopen::kModeProfilePosition) << int(node);
      EXPECT_EQ(s.state, DriveState::ReadyToSwitchOn) << int(node);
    }
    auto a = ptu_->activate();
    ASSERT_TRUE(a) << a.error().message();
    auto m = ptu_->moveTo(pan, tilt);
    ASSERT_TRUE(m) << m.error().message();
    ASSERT_TRUE(waitReached());
    auto p = ptu_->position();
    ASSERT_TRUE(p) << p.error().message();
    EXPECT_NEAR(p.value().pan_deg, pan, 0.02);
    EXPECT_NEAR(p.value().tilt_deg, tilt, 0.02);
    EXPECT_NEAR(sim_->snapshot(1).position, pan * 100.0, 1.0);
    EXPECT_NEAR(sim_->snapshot(2).position, 500 - tilt * 100.0, 1.0);
    // The heartbeat producer was written again: supervision holds over a consumer time.
    pump(0.3);
    EXPECT_EQ(ptu_->state(), PtuState::Active);
  }
};

TEST_F(CanOpenNodeResetTest, ResetBetweenMovesIsAFaultThenRecoverMovesAgain) {
  build();
  bringUp();
  ASSERT_TRUE(ptu_->moveTo(10.0, 5.0));
  ASSERT_TRUE(waitReached());

  sim_->reset(1);
  const PtuError e = waitForFault();
  EXPECT_EQ(e.code, PtuErrorCode::DriveFault) << e.message();
  EXPECT_NE(e.context.find("pan (node 1)"), std::string::npos) << e.context;
  EXPECT_NE(e.context.find("node reset (boot-up message received)"), std::string::npos) << e.context;
  EXPECT_EQ(ptu_->state(), PtuState::Fault);
  ASSERT_TRUE(ptu_->lastFault());
  EXPECT_NE(ptu_->lastFault()->message().find("boot-up"), std::string::npos);
  EXPECT_EQ(ptu_->moveTo(0, 0).error().code, PtuErrorCode::WrongState);
  EXPECT_EQ(sim_->snapshot(1).nmt, NmtState::PreOperational);
  EXPECT_EQ(sim_->snapshot(1).state, DriveState::SwitchOnDisabled);
  EXPECT_EQ(sim_->snapshot(1).mode, 0);
  EXPECT_EQ(sim_->snapshot(1).resets, 1u);

  recoverAndMove(-20.0, 12.0);
  EXPECT_EQ(ptu_->counters().faults, 1u);
  EXPECT_EQ(ptu_->counters().recoveries, 1u);
}

TEST_F(CanOpenNodeResetTest, ResetIsSeenWithSdoPollingToo) {
  CanOpenPtuConfig cfg = testCanConfig();
  cfg.timing.use_tpdo = false;
  build(cfg);
  bringUp();
  ASSERT_TRUE(ptu_->moveTo(30.0, 0.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  sim_->reset(1);
  const PtuError e = waitForMoveFault();
  EXPECT_EQ(e.code, PtuErrorCode::DriveFault) << e.message();
  EXPECT_NE(e.context.find("pan (node 1): node reset"), std::string::npos) << e.context;
  recoverAndMove(30.0, 0.0);
}

TEST_F(CanOpenNodeResetTest, ResetDuringAMoveIsAFaultThenRecoverReachesTheTarget) {
  build();
  bringUp();
  ASSERT_TRUE(ptu_->moveTo(80.0, 40.0));  // 0.4 s and more at 200 deg/s
  std::this_thread::sleep_for(std::chrono::milliseconds(80));
  ASSERT_EQ(ptu_->state(), PtuState::Moving);
  sim_->reset(2);
  const PtuError e = waitForMoveFault();
  EXPECT_EQ(e.code, PtuErrorCode::DriveFault) << e.message();
  EXPECT_NE(e.context.find("tilt (node 2)"), std::string::npos) << e.context;
  EXPECT_NE(e.context.find("node reset (boot-up message received)"), std::string::npos) << e.context;
  EXPECT_EQ(ptu_->state(), PtuState::Fault);
  // The reset stopped the tilt axis short of its target.
  EXPECT_GT(std::fabs(sim_->snapshot(2).position - (500 - 40.0 * 100.0)), 10.0);

  recoverAndMove(80.0, 40.0);
}

TEST_F(CanOpenNodeResetTest, ResetOfBothNodesWithTheirHeartbeatOnIsStillSeenAsAReset) {
  // Nodes whose boot default produces heartbeats: the pre-operational heartbeat alone would read
  // "left the operational state"; the boot-up before it names the cause.
  build(testCanConfig(), testLimits(), 10);
  bringUp();
  sim_->reset(1);
  sim_->reset(2);
  const PtuError e = waitForFault();
  EXPECT_EQ(e.code, PtuErrorCode::DriveFault) << e.message();
  EXPECT_NE(e.context.find("node reset"), std::string::npos) << e.context;
  recoverAndMove(3.0, -3.0);
}

TEST_F(CanOpenNodeResetTest, RecoverWhileTheNodeIsStillSilentFailsAndCanBeRetried) {
  build();
  bringUp();
  sim_->setSdoSilent(1, true);
  sim_->reset(1);
  ASSERT_EQ(waitForFault().code, PtuErrorCode::DriveFault);
  auto still = ptu_->recover();
  ASSERT_FALSE(still);
  EXPECT_EQ(still.error().code, PtuErrorCode::Timeout) << still.error().message();
  EXPECT_NE(still.error().context.find("pan (node 1)"), std::string::npos) << still.error().context;
  EXPECT_EQ(ptu_->state(), PtuState::Fault);
  sim_->setSdoSilent(1, false);
  recoverAndMove(7.0, 7.0);
}

}  // namespace
}  // namespace saccade::pantilt::testing
