// CANopen CiA 402 PTU over the socketpair bus against the node simulator: enable, move, target
// reached, limits, stop mid-move, SDO abort, SDO timeout, EMCY, heartbeat loss, fault reset.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "canopen_fixture.h"

namespace saccade::pantilt::testing {
namespace {

using canopen::DriveState;

TEST_F(CanOpenPtuTest, ConfigureLeavesDrivesUnpoweredAndOperational) {
  build();
  auto c = ptu_->configure();
  ASSERT_TRUE(c) << c.error().message();
  EXPECT_EQ(ptu_->state(), PtuState::Inactive);
  for (uint8_t node : {1, 2}) {
    const auto s = sim_->snapshot(node);
    EXPECT_EQ(s.state, DriveState::ReadyToSwitchOn) << "node " << int(node);
    EXPECT_EQ(s.nmt, canopen::NmtState::Operational);
    EXPECT_EQ(s.mode, canopen::kModeProfilePosition);
    EXPECT_EQ(s.profile_velocity, 20000u);       // 200 deg/s * 100 counts/deg
    EXPECT_EQ(s.profile_acceleration, 200000u);  // 2000 deg/s^2
  }
  // The tilt drive starts at 500 counts = 0 degrees with this offset.
  auto p = ptu_->position();
  ASSERT_TRUE(p) << p.error().message();
  EXPECT_NEAR(p.value().pan_deg, 0.0, 1e-9);
  EXPECT_NEAR(p.value().tilt_deg, 0.0, 1e-9);
}

void moveAndReach(CanOpenPtuTest& t, std::unique_ptr<CanOpenPtu>& ptu,
                  canopen::Cia402NodeSimulator& sim) {
  auto m = ptu->moveTo(20.0, -10.0);
  ASSERT_TRUE(m) << m.error().message();
  EXPECT_EQ(ptu->state(), PtuState::Moving);
  (void)t;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  bool reached = false;
  while (!reached && std::chrono::steady_clock::now() < end) {
    auto r = ptu->targetReached();
    ASSERT_TRUE(r) << r.error().message();
    reached = r.value();
  }
  ASSERT_TRUE(reached);
  EXPECT_EQ(ptu->state(), PtuState::Active);
  auto p = ptu->position();
  ASSERT_TRUE(p);
  EXPECT_NEAR(p.value().pan_deg, 20.0, 0.011);
  EXPECT_NEAR(p.value().tilt_deg, -10.0, 0.011);
  EXPECT_EQ(sim.snapshot(1).target, 2000);
  EXPECT_EQ(sim.snapshot(2).target, 1500);  // -(-10 * 100) + 500: inverted axis with offset
  EXPECT_EQ(ptu->counters().moves, 1u);
}

TEST_F(CanOpenPtuTest, EnableMoveTargetReachedWithTpdo) {
  build();
  bringUp();
  EXPECT_EQ(ptu_->state(), PtuState::Active);
  EXPECT_EQ(sim_->snapshot(1).state, DriveState::OperationEnabled);
  EXPECT_EQ(sim_->snapshot(2).state, DriveState::OperationEnabled);
  moveAndReach(*this, ptu_, *sim_);
  ASSERT_TRUE(ptu_->deactivate());
  EXPECT_EQ(ptu_->state(), PtuState::Inactive);
  EXPECT_EQ(sim_->snapshot(1).state, DriveState::ReadyToSwitchOn);
  EXPECT_EQ(sim_->snapshot(2).state, DriveState::ReadyToSwitchOn);
}

TEST_F(CanOpenPtuTest, EnableMoveTargetReachedBySdoPolling) {
  auto cfg = testCanConfig();
  cfg.timing.use_tpdo = false;
  build(cfg);
  bringUp();
  moveAndReach(*this, ptu_, *sim_);
  EXPECT_GT(sim_->snapshot(1).sdo_requests, 10u);
}

TEST_F(CanOpenPtuTest, ReachedOnlyAfterTheMoveTakesItsTime) {
  build();
  bringUp();
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(ptu_->moveTo(60.0, 0.0));
  ASSERT_TRUE(waitReached());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // 60 deg at 200 deg/s with 2000 deg/s^2: 0.4 s of profile (0.3 s cruise + 0.1 s ramps).
  EXPECT_GT(s, 0.35);
  EXPECT_LT(s, 1.5);
}

TEST_F(CanOpenPtuTest, TargetsOutsideLimitsAreRejectedAndNeverSent) {
  build();
  bringUp();
  const uint64_t before = sim_->snapshot(1).set_points;
  auto m = ptu_->moveTo(120.0, 0.0);
  ASSERT_FALSE(m);
  EXPECT_EQ(m.error().code, PtuErrorCode::OutOfLimits);
  EXPECT_NE(m.error().context.find("pan target 120.000 deg outside [-90.000, 90.000]"), std::string::npos)
      << m.error().context;
  auto t = ptu_->moveTo(0.0, -31.0);
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().context.find("tilt"), std::string::npos);
  EXPECT_FALSE(ptu_->moveTo(std::nan(""), 0.0));
  EXPECT_EQ(ptu_->state(), PtuState::Active);
  EXPECT_EQ(sim_->snapshot(1).set_points, before);
  EXPECT_EQ(sim_->snapshot(1).max_abs_target, 0);  // 0x607A only ever held 0 (from enable)
  EXPECT_EQ(ptu_->counters().rejected_moves, 3u);
}

TEST_F(CanOpenPtuTest, ClampPolicyCommandsTheNearestPoseInside) {
  auto limits = testLimits();
  limits.policy = LimitPolicy::Clamp;
  build(testCanConfig(), limits);
  bringUp();
  auto m = ptu_->moveTo(120.0, 50.0);
  ASSERT_TRUE(m) << m.error().message();
  EXPECT_DOUBLE_EQ(m.value().pan_deg, 90.0);
  EXPECT_DOUBLE_EQ(m.value().tilt_deg, 45.0);
  EXPECT_EQ(sim_->snapshot(1).target, 9000);
  EXPECT_EQ(sim_->snapshot(1).max_abs_target, 9000);
  EXPECT_EQ(ptu_->counters().clamped_moves, 1u);
  ASSERT_TRUE(waitReached());
}

TEST_F(CanOpenPtuTest, MovesAreRefusedUnlessActive) {
  build();
  EXPECT_EQ(ptu_->moveTo(1, 1).error().code, PtuErrorCode::WrongState);
  ASSERT_TRUE(ptu_->configure());
  auto m = ptu_->moveTo(1, 1);
  ASSERT_FALSE(m);
  EXPECT_EQ(m.error().code, PtuErrorCode::WrongState);
  EXPECT_NE(m.error().context.find("inactive"), std::string::npos);
  EXPECT_EQ(sim_->snapshot(1).set_points, 0u);
}

TEST_F(CanOpenPtuTest, StopMidMoveHaltsBetweenStartAndTarget) {
  build();
  bringUp();
  ASSERT_TRUE(ptu_->moveTo(80.0, 0.0));
  pump(0.12);
  ASSERT_EQ(ptu_->state(), PtuState::Moving);
  ASSERT_TRUE(ptu_->stop());
  ASSERT_TRUE(waitReached());
  EXPECT_EQ(ptu_->state(), PtuState::Active);
  auto p = ptu_->position();
  ASSERT_TRUE(p);
  EXPECT_GT(p.value().pan_deg, 2.0);
  EXPECT_LT(p.value().pan_deg, 60.0);
  EXPECT_EQ(sim_->snapshot(1).velocity, 0.0);
  EXPECT_EQ(ptu_->counters().stops, 1u);
  // Still at standstill a little later: halt holds.
  pump(0.05);
  auto q = ptu_->position();
  ASSERT_TRUE(q);
  EXPECT_NEAR(q.value().pan_deg, p.value().pan_deg, 1e-9);
  // The next move clears halt and arrives.
  ASSERT_TRUE(ptu_->moveTo(-5.0, 5.0));
  ASSERT_TRUE(waitReached());
  auto r = ptu_->position();
  ASSERT_TRUE(r);
  EXPECT_NEAR(r.value().pan_deg, -5.0, 0.011);
}

TEST_F(CanOpenPtuTest, NewTargetDuringAMoveReplacesIt) {
  build();
  bringUp();
  ASSERT_TRUE(ptu_->moveTo(80.0, 0.0));
  pump(0.08);
  ASSERT_TRUE(ptu_->moveTo(10.0, 20.0));
  ASSERT_TRUE(waitReached());
  auto p = ptu_->position();
  ASSERT_TRUE(p);
  EXPECT_NEAR(p.value().pan_deg, 10.0, 0.011);
  EXPECT_NEAR(p.value().tilt_deg, 20.0, 0.011);
}

TEST_F(CanOpenPtuTest, SdoAbortIsReportedWithItsText) {
  build();
  bringUp();
  sim_->setSdoAbort(1, canopen::kTargetPosition, canopen::kAbortValueTooHigh);
  auto m = ptu_->moveTo(10.0, 0.0);
  ASSERT_FALSE(m);
  EXPECT_EQ(m.error().code, PtuErrorCode::Protocol);
  const std::string& ctx = m.error().context;
  EXPECT_NE(ctx.find("pan (node 1)"), std::string::npos) << ctx;
  EXPECT_NE(ctx.find("0x607A:00"), std::string::npos) << ctx;
  EXPECT_NE(ctx.find("0x06090031"), std::string::npos) << ctx;
  EXPECT_NE(ctx.find("value of parameter written too high"), std::string::npos) << ctx;
  // An abort is the drive refusing one request: the PTU stays usable.
  EXPECT_EQ(ptu_->state(), PtuState::Active);
  EXPECT_EQ(ptu_->counters().protocol_errors, 1u);
  sim_->setSdoAbort(1, canopen::kTargetPosition, 0);
  ASSERT_TRUE(ptu_->moveTo(10.0, 0.0));
  ASSERT_TRUE(waitReached());
}

TEST_F(CanOpenPtuTest, SdoAbortDuringConfigureLeavesItUnconfigured) {
  build();
  sim_->setSdoAbort(2, canopen::kModesOfOperation, canopen::kAbortDeviceState);
  auto c = ptu_->configure();
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().code, PtuErrorCode::Protocol);
  EXPECT_NE(c.error().context.find("tilt (node 2)"), std::string::npos) << c.error().context;
  EXPECT_NE(c.error().context.find("present device state"), std::string::npos);
  EXPECT_EQ(ptu_->state(), PtuState::Unconfigured);
}

TEST_F(CanOpenPtuTest, SilentNodeTimesOutWithRetriesAndNeverHangs) {
  build();
  bringUp();
  sim_->setSdoSilent(1, true);
  const auto t0 = std::chrono::steady_clock::now();
  auto m = ptu_->moveTo(10.0, 0.0);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_FALSE(m);
  EXPECT_EQ(m.error().code, PtuErrorCode::Timeout);
  EXPECT_NE(m.error().context.find("after 2 tries"), std::string::npos) << m.error().context;
  EXPECT_LT(s, 1.0);
  // A powered drive we cannot command: Fault.
  EXPECT_EQ(ptu_->state(), PtuState::Fault);
  EXPECT_GE(ptu_->master()->counters().sdo_timeouts, 2u);
}

TEST_F(CanOpenPtuTest, EmcyFaultThenRecoveryByFaultReset) {
  build();
  bringUp();
  ASSERT_TRUE(ptu_->moveTo(60.0, 10.0));
  sim_->injectFault(2, canopen::kEmcyOverCurrent);
  const PtuError e = waitForFault();
  EXPECT_EQ(e.code, PtuErrorCode::DriveFault) << e.message();
  EXPECT_NE(e.context.find("tilt (node 2)"), std::string::npos) << e.context;
  EXPECT_NE(e.context.find("EMCY 0x2310"), std::string::npos) << e.context;
  EXPECT_NE(e.context.find("over-current"), std::string::npos) << e.context;
  EXPECT_EQ(ptu_->state(), PtuState::Fault);
  ASSERT_TRUE(ptu_->lastFault());
  EXPECT_EQ(ptu_->lastFault()->code, PtuErrorCode::DriveFault);
  EXPECT_EQ(ptu_->moveTo(0, 0).error().code, PtuErrorCode::WrongState);
  EXPECT_EQ(sim_->snapshot(2).state, DriveState::Fault);

  auto r = ptu_->recover();
  ASSERT_TRUE(r) << r.error().message();
  EXPECT_EQ(ptu_->state(), PtuState::Inactive);
  EXPECT_EQ(sim_->snapshot(2).state, DriveState::ReadyToSwitchOn);
  ASSERT_TRUE(ptu_->activate());
  ASSERT_TRUE(ptu_->moveTo(5.0, 5.0));
  ASSERT_TRUE(waitReached());
  EXPECT_EQ(ptu_->counters().faults, 1u);
  EXPECT_EQ(ptu_->counters().recoveries, 1u);
  EXPECT_GE(ptu_->counters().emergencies, 2u);  // the fault and its "error reset"
}

TEST_F(CanOpenPtuTest, FaultStatuswordAtConfigureNeedsRecover) {
  build();
  sim_->injectFault(1, canopen::kEmcyDriveTemperature);
  auto c = ptu_->configure();
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().code, PtuErrorCode::DriveFault);
  EXPECT_EQ(ptu_->state(), PtuState::Fault);
  auto r = ptu_->recover();
  ASSERT_TRUE(r) << r.error().message();
  EXPECT_EQ(ptu_->state(), PtuState::Inactive);
}

TEST_F(CanOpenPtuTest, HeartbeatLossIsAFaultUntilItReturns) {
  build();
  bringUp();
  sim_->setHeartbeat(1, false);
  const auto t0 = std::chrono::steady_clock::now();
  const PtuError e = waitForFault();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(e.code, PtuErrorCode::HeartbeatLost) << e.message();
  EXPECT_NE(e.context.find("pan (node 1)"), std::string::npos) << e.context;
  EXPECT_NE(e.context.find("consumer time 250 ms"), std::string::npos) << e.context;
  EXPECT_GT(s, 0.15);  // not before the consumer time (less the last heartbeat's age)
  EXPECT_EQ(ptu_->state(), PtuState::Fault);

  auto still = ptu_->recover();
  ASSERT_FALSE(still);
  EXPECT_EQ(still.error().code, PtuErrorCode::HeartbeatLost);
  EXPECT_EQ(ptu_->state(), PtuState::Fault);

  sim_->setHeartbeat(1, true);
  auto r = ptu_->recover();
  ASSERT_TRUE(r) << r.error().message();
  ASSERT_TRUE(ptu_->activate());
  ASSERT_TRUE(ptu_->moveTo(-3.0, 2.0));
  ASSERT_TRUE(waitReached());
}

TEST_F(CanOpenPtuTest, NoNodesOnTheBusIsATimeoutNotAHang) {
  build();
  sim_->setSdoSilent(1, true);
  sim_->setSdoSilent(2, true);
  const auto t0 = std::chrono::steady_clock::now();
  auto c = ptu_->configure();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().code, PtuErrorCode::Timeout);
  EXPECT_EQ(ptu_->state(), PtuState::Unconfigured);
  EXPECT_LT(s, 1.0);
}

TEST_F(CanOpenPtuTest, MalformedFramesAreCountedNotTrusted) {
  build();
  bringUp();
  can_frame bad{};
  bad.can_id = canopen::kCobEmcyBase + 1;
  bad.can_dlc = 1;  // an EMCY needs at least 3 bytes
  sim_->sendRaw(bad);
  can_frame tpdo{};
  tpdo.can_id = canopen::kCobTpdo1Base + 2;
  tpdo.can_dlc = 2;  // TPDO1 carries 6 bytes
  sim_->sendRaw(tpdo);
  pump(0.05);
  EXPECT_EQ(ptu_->state(), PtuState::Active);
  EXPECT_GE(ptu_->master()->counters().malformed, 2u);
}

TEST_F(CanOpenPtuTest, CleanupPowersDown) {
  build();
  bringUp();
  ASSERT_TRUE(ptu_->cleanup());
  EXPECT_EQ(ptu_->state(), PtuState::Unconfigured);
  EXPECT_EQ(sim_->snapshot(1).state, DriveState::ReadyToSwitchOn);
}

}  // namespace
}  // namespace saccade::pantilt::testing
