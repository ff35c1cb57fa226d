// The simulated PTU over sim::PtuModel on virtual time: lifecycle, limits, stop mid-move, faults.
#include <gtest/gtest.h>

#include "sim/sim_ptu.h"

namespace saccade::pantilt {
namespace {

using sim::SimPtu;

PtuLimits limits() {
  PtuLimits l;
  l.pan = {-100.0, 100.0, 90.0, 360.0};
  l.tilt = {-30.0, 40.0, 90.0, 360.0};
  return l;
}

TEST(SimPtu, LifecycleAndMoveOnVirtualTime) {
  ManualClock clock(10.0);
  SimPtu ptu(limits(), clock, sim::PtuRinging{0, 6, 5, 0.002});
  EXPECT_EQ(ptu.state(), PtuState::Unconfigured);
  EXPECT_FALSE(ptu.position());
  ASSERT_TRUE(ptu.configure());
  EXPECT_EQ(ptu.moveTo(10, 0).error().code, PtuErrorCode::WrongState);  // Inactive: braked
  ASSERT_TRUE(ptu.activate());
  ASSERT_TRUE(ptu.moveTo(45.0, 10.0));
  EXPECT_EQ(ptu.state(), PtuState::Moving);
  EXPECT_FALSE(ptu.targetReached().value());
  // 45 deg at 90 deg/s, 360 deg/s^2: 0.25 s ramps each + 0.25 s cruise = 0.75 s.
  clock.advance(0.7);
  EXPECT_FALSE(ptu.targetReached().value());
  clock.advance(0.1);
  EXPECT_TRUE(ptu.targetReached().value());
  EXPECT_EQ(ptu.state(), PtuState::Active);
  EXPECT_NEAR(ptu.position().value().pan_deg, 45.0, 1e-9);
  EXPECT_NEAR(ptu.position().value().tilt_deg, 10.0, 1e-9);
  ASSERT_TRUE(ptu.deactivate());
  EXPECT_EQ(ptu.state(), PtuState::Inactive);
}

TEST(SimPtu, LimitsRejectOrClamp) {
  ManualClock clock;
  SimPtu reject(limits(), clock);
  ASSERT_TRUE(reject.configure());
  ASSERT_TRUE(reject.activate());
  EXPECT_EQ(reject.moveTo(101.0, 0).error().code, PtuErrorCode::OutOfLimits);
  EXPECT_EQ(reject.model().target().first, 0.0);  // nothing was commanded
  auto l = limits();
  l.policy = LimitPolicy::Clamp;
  SimPtu clamp(l, clock);
  ASSERT_TRUE(clamp.configure());
  ASSERT_TRUE(clamp.activate());
  auto m = clamp.moveTo(150.0, -50.0);
  ASSERT_TRUE(m);
  EXPECT_EQ(m.value().pan_deg, 100.0);
  EXPECT_EQ(m.value().tilt_deg, -30.0);
  EXPECT_EQ(clamp.model().target().first, 100.0);
  EXPECT_EQ(clamp.counters().clamped_moves, 1u);
}

TEST(SimPtu, StopMidMove) {
  ManualClock clock;
  SimPtu ptu(limits(), clock, sim::PtuRinging{0, 6, 5, 0.002});
  ASSERT_TRUE(ptu.configure());
  ASSERT_TRUE(ptu.activate());
  ASSERT_TRUE(ptu.moveTo(90.0, 0.0));
  clock.advance(0.5);
  ASSERT_TRUE(ptu.stop());
  EXPECT_EQ(ptu.state(), PtuState::Moving);  // decelerating
  clock.advance(0.5);
  ASSERT_TRUE(ptu.targetReached().value());
  const double p = ptu.position().value().pan_deg;
  EXPECT_GT(p, 20.0);
  EXPECT_LT(p, 60.0);
  clock.advance(1.0);
  EXPECT_DOUBLE_EQ(ptu.position().value().pan_deg, p);
}

TEST(SimPtu, InjectedFaultAndRecovery) {
  ManualClock clock;
  SimPtu ptu(limits(), clock);
  ASSERT_TRUE(ptu.configure());
  ASSERT_TRUE(ptu.activate());
  ptu.injectFault("encoder lost");
  auto u = ptu.update();
  ASSERT_FALSE(u);
  EXPECT_EQ(u.error().code, PtuErrorCode::DriveFault);
  EXPECT_EQ(u.error().context, "simulated PTU: encoder lost");
  EXPECT_EQ(ptu.state(), PtuState::Fault);
  EXPECT_EQ(ptu.moveTo(1, 1).error().code, PtuErrorCode::WrongState);
  ASSERT_TRUE(ptu.recover());
  ASSERT_TRUE(ptu.activate());
  EXPECT_TRUE(ptu.moveTo(1, 1));
}

TEST(SimPtu, DrivesAnExternalModel) {
  ManualClock clock;
  sim::PtuModel shared(sim::PtuLimits{}, sim::PtuRinging{});
  SimPtu ptu(limits(), clock, shared);
  ASSERT_TRUE(ptu.configure());
  ASSERT_TRUE(ptu.activate());
  ASSERT_TRUE(ptu.moveTo(30, 5));
  EXPECT_EQ(shared.target().first, 30.0);
  EXPECT_EQ(shared.target().second, 5.0);
}

TEST(PtuLimits, ValidateNamesTheBadAxis) {
  auto l = limits();
  l.tilt.min_deg = 50;
  auto v = validate(l);
  ASSERT_FALSE(v);
  EXPECT_EQ(v.error().code, PtuErrorCode::Config);
  EXPECT_NE(v.error().context.find("tilt"), std::string::npos);
  ManualClock clock;
  SimPtu ptu(l, clock);
  EXPECT_EQ(ptu.configure().error().code, PtuErrorCode::Config);
  EXPECT_EQ(ptu.state(), PtuState::Unconfigured);
}

}  // namespace
}  // namespace saccade::pantilt
