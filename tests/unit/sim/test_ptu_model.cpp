#include <cmath>

#include <gtest/gtest.h>

#include "sim/ptu_model.h"

namespace saccade::sim {
namespace {

TEST(PtuModel, TrapezoidalProfileTakesTheAnalyticTime) {
  PtuModel ptu;  // 180 deg/s, 900 deg/s^2
  ptu.commandTarget(90, 0, 10.0);
  // 0.2 s accelerating over 18 deg, 54 deg cruising in 0.3 s, 0.2 s decelerating.
  EXPECT_NEAR(ptu.arrivalTime(), 10.7, 1e-9);
  EXPECT_NEAR(ptu.at(10.1).pan_deg, 0.5 * 900 * 0.01, 1e-9);
  EXPECT_NEAR(ptu.at(10.35).pan_velocity_dps, 180, 1e-9);
  EXPECT_TRUE(ptu.at(10.35).moving);
  EXPECT_FALSE(ptu.targetReached(10.69));
  EXPECT_TRUE(ptu.targetReached(10.7));
}

TEST(PtuModel, TriangularProfileForShortMoves) {
  PtuModel ptu;
  ptu.commandTarget(0, 9, 0);
  // 9 deg cannot reach 180 deg/s: peak sqrt(900 * 9) = 90 deg/s, total 2 * 0.1 s.
  EXPECT_NEAR(ptu.arrivalTime(), 0.2, 1e-9);
  EXPECT_NEAR(ptu.at(0.1).tilt_velocity_dps, 90, 1e-6);
}

TEST(PtuModel, RespectsVelocityAndAccelerationLimits) {
  PtuModel ptu;
  ptu.commandTarget(120, -30, 0);
  double prev_v = 0, prev_p = 0;
  const double dt = 1e-3;
  bool reversed = false;
  for (int i = 0; i < 3000; ++i) {
    const double t = i * dt;
    if (!reversed && t >= 0.33) {
      ptu.commandTarget(-60, 40, t);  // reversal in mid-flight, at full speed
      reversed = true;
    }
    const PtuSample s = ptu.at(t);
    if (reversed && !s.moving) break;
    // The pan axis: the superseded move never stopped, so there is no ringing yet.
    const double p = s.pan_deg, v = s.pan_velocity_dps;
    EXPECT_LE(std::abs(v), 180 + 1e-6);
    EXPECT_LE(std::abs(s.tilt_velocity_dps), 180 + 1e-6);
    if (i > 0) {
      EXPECT_LE(std::abs(v - prev_v) / dt, 900 + 1e-3) << t;
      // Continuous position (the trapezoid rule is off by up to a dt^2 / 4 across a kink).
      EXPECT_NEAR(p - prev_p, 0.5 * (v + prev_v) * dt, 900 * dt * dt / 4) << t;
    }
    prev_v = v;
    prev_p = p;
  }
  EXPECT_TRUE(reversed);
  EXPECT_NEAR(ptu.at(ptu.arrivalTime()).pan_deg, -60, 1e-6);
  EXPECT_NEAR(ptu.at(ptu.arrivalTime()).tilt_deg, 40, 1e-6);
}

TEST(PtuModel, AxesArriveTogether) {
  PtuModel ptu;
  ptu.commandTarget(100, 5, 0);
  const double t_end = ptu.arrivalTime();
  EXPECT_NEAR(t_end, 0.4 + 64.0 / 180, 1e-6);  // set by pan; tilt is slowed to match
  // Just before the end both axes still move; at the end both are at their targets.
  const PtuSample before = ptu.at(t_end - 0.005);
  EXPECT_GT(std::abs(before.pan_velocity_dps), 1);
  EXPECT_GT(std::abs(before.tilt_velocity_dps), 0.1);
  EXPECT_LT(before.tilt_deg, 5);
  const PtuSample end = ptu.at(t_end);
  EXPECT_FALSE(end.moving);
  EXPECT_NEAR(end.pan_deg, 100, 1e-9);  // the ringing starts at zero offset
  EXPECT_NEAR(end.tilt_deg, 5, 1e-9);
}

TEST(PtuModel, TargetsAreClampedToTheLimits) {
  PtuModel ptu;
  const auto t = ptu.commandTarget(400, -90, 0);
  EXPECT_EQ(t.first, 170);
  EXPECT_EQ(t.second, -45);
  const PtuSample s = ptu.at(100);
  EXPECT_NEAR(s.pan_deg, 170, 1e-9);
  EXPECT_NEAR(s.tilt_deg, -45, 1e-9);
  const auto n = ptu.commandTarget(std::nan(""), 10, 100);
  EXPECT_EQ(n.first, 170);  // NaN keeps the axis where it is
}

TEST(PtuModel, StopDeceleratesAtTheMaximum) {
  PtuModel ptu;
  ptu.commandTarget(150, 0, 0);
  const double t_stop = 0.5;  // cruising at 180 deg/s
  const PtuSample s0 = ptu.at(t_stop);
  ASSERT_NEAR(s0.pan_velocity_dps, 180, 1e-9);
  ptu.stop(t_stop);
  EXPECT_NEAR(ptu.arrivalTime(), t_stop + 0.2, 1e-9);
  EXPECT_NEAR(ptu.target().first, s0.pan_deg + 18, 1e-9);
  EXPECT_NEAR(ptu.at(t_stop + 0.1).pan_velocity_dps, 90, 1e-6);
}

TEST(PtuModel, RingsAfterStopAndDecays) {
  PtuModel ptu;
  ptu.commandTarget(90, 0, 0);
  const double t_end = ptu.arrivalTime();
  const PtuSample at_end = ptu.at(t_end);
  EXPECT_FALSE(at_end.moving);
  // Amplitude scales with the speed at the start of the deceleration: 0.004 * 180 = 0.72 deg.
  double peak = 0, late_peak = 0;
  for (int i = 0; i < 200; ++i) {
    const double t = t_end + i * 1e-3;  // first 0.2 s: more than a period at 6 Hz
    peak = std::max(peak, std::abs(ptu.at(t).pan_deg - 90));
    late_peak = std::max(late_peak, std::abs(ptu.at(t + 0.8).pan_deg - 90));
  }
  EXPECT_GT(peak, 0.5);
  EXPECT_LT(peak, 0.72);
  EXPECT_LT(late_peak, peak * std::exp(-5 * 0.7));
  EXPECT_TRUE(ptu.at(t_end + 0.05).ringing);
  const double settled = ptu.settledTime();
  EXPECT_GT(settled, t_end + 0.5);
  EXPECT_FALSE(ptu.at(settled + 1e-6).ringing);
  EXPECT_LT(std::abs(ptu.at(settled + 1e-6).pan_deg - 90), 0.002);
  // Velocity (what blurs the image) decays with the same envelope.
  EXPECT_GT(std::abs(ptu.at(t_end + 0.02).pan_velocity_dps), 5 * std::abs(ptu.at(t_end + 0.52).pan_velocity_dps));
}

TEST(PtuModel, SlowMoveRingsLess) {
  PtuModel fast, slow;
  fast.commandTarget(60, 0, 0);
  slow.commandTarget(2, 0, 0);  // peak speed sqrt(900 * 2) = 42 deg/s
  double a_fast = 0, a_slow = 0;
  for (int i = 0; i < 200; ++i) {
    a_fast = std::max(a_fast, std::abs(fast.at(fast.arrivalTime() + i * 1e-3).pan_deg - 60));
    a_slow = std::max(a_slow, std::abs(slow.at(slow.arrivalTime() + i * 1e-3).pan_deg - 2));
  }
  EXPECT_GT(a_fast, 3 * a_slow);
  EXPECT_LT(slow.settledTime() - slow.arrivalTime(), fast.settledTime() - fast.arrivalTime());
}

TEST(PtuModel, ResetPutsTheHeadAtRest) {
  PtuModel ptu;
  ptu.reset(30, -10, 5);
  const PtuSample s = ptu.at(5);
  EXPECT_EQ(s.pan_deg, 30);
  EXPECT_EQ(s.tilt_deg, -10);
  EXPECT_FALSE(s.moving);
  EXPECT_FALSE(s.ringing);
  EXPECT_TRUE(ptu.targetReached(5));
}

}  // namespace
}  // namespace saccade::sim
