// Robot bases: the simulated one (a rotation takes its configured time) and the external one
// (request, confirmation, timeout).
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "pantilt/robot_base.h"
#include "sim/sim_base.h"

namespace saccade::pantilt {
namespace {

using sim::SimulatedBase;

TEST(SimulatedBase, RotationTakesTheConfiguredTime) {
  ManualClock clock(100.0);
  SimulatedBase base({5.0, 0.5, 0.0}, clock);  // 5 s per 90 deg, 0.5 s settle
  ASSERT_TRUE(base.rotateBy(90.0));
  EXPECT_TRUE(base.busy());
  EXPECT_EQ(base.rotateBy(90.0).error().code, PtuErrorCode::WrongState);
  clock.advance(2.5);
  EXPECT_NEAR(base.headingDeg(), 45.0, 1e-9);
  EXPECT_FALSE(base.done().value());
  clock.advance(2.6);
  EXPECT_NEAR(base.headingDeg(), 90.0, 1e-9);
  EXPECT_FALSE(base.done().value());  // settling
  clock.advance(0.5);
  EXPECT_TRUE(base.done().value());
  // Four quarter turns come back round: the paper's 4 x 90 degrees take 4 x 5.5 s here.
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(base.rotateBy(90.0));
    clock.advance(5.5);
    ASSERT_TRUE(base.done().value());
  }
  EXPECT_NEAR(base.headingDeg(), 0.0, 1e-9);
}

TEST(ExternalBase, EmitsARequestAndWaitsForItsConfirmation) {
  ManualClock clock;
  std::vector<RotateRequest> emitted;
  ExternalBase base(
      30.0, [&](const RotateRequest& r) { emitted.push_back(r); }, clock, 350.0);
  ASSERT_TRUE(base.rotateBy(90.0));
  ASSERT_EQ(emitted.size(), 1u);
  EXPECT_EQ(emitted[0].delta_deg, 90.0);
  EXPECT_DOUBLE_EQ(emitted[0].target_heading_deg, 80.0);
  EXPECT_EQ(emitted[0].timeout_s, 30.0);
  EXPECT_TRUE(base.busy());
  EXPECT_EQ(base.rotateBy(90.0).error().code, PtuErrorCode::WrongState);
  clock.advance(10.0);
  EXPECT_FALSE(base.done().value());
  EXPECT_EQ(base.confirm(emitted[0].id + 1, true).error().code, PtuErrorCode::WrongState);  // wrong id
  ASSERT_TRUE(base.confirm(emitted[0].id, true));
  EXPECT_EQ(base.confirm(emitted[0].id, true).error().code, PtuErrorCode::WrongState);  // twice
  EXPECT_TRUE(base.done().value());
  EXPECT_FALSE(base.busy());
  EXPECT_DOUBLE_EQ(base.headingDeg(), 80.0);
}

TEST(ExternalBase, ConfirmedHeadingWinsAndFailuresAreReported) {
  ManualClock clock;
  uint64_t id = 0;
  ExternalBase base(
      5.0, [&](const RotateRequest& r) { id = r.id; }, clock);
  ASSERT_TRUE(base.rotateBy(90.0));
  ASSERT_TRUE(base.confirm(id, true, 92.5));  // the controller measured where it ended
  EXPECT_TRUE(base.done().value());
  EXPECT_DOUBLE_EQ(base.headingDeg(), 92.5);
  ASSERT_TRUE(base.rotateBy(90.0));
  ASSERT_TRUE(base.confirm(id, false, std::nullopt, "bumper pressed"));
  auto d = base.done();
  ASSERT_FALSE(d);
  EXPECT_EQ(d.error().code, PtuErrorCode::DriveFault);
  EXPECT_NE(d.error().context.find("bumper pressed"), std::string::npos);
  EXPECT_DOUBLE_EQ(base.headingDeg(), 92.5);
  EXPECT_FALSE(base.busy());
}

TEST(ExternalBase, NoConfirmationIsATimeoutAndLateOnesAreRefused) {
  ManualClock clock;
  uint64_t id = 0;
  ExternalBase base(
      5.0, [&](const RotateRequest& r) { id = r.id; }, clock);
  ASSERT_TRUE(base.rotateBy(-90.0));
  clock.advance(5.01);
  auto d = base.done();
  ASSERT_FALSE(d);
  EXPECT_EQ(d.error().code, PtuErrorCode::Timeout);
  EXPECT_NE(d.error().context.find("-90.0 deg"), std::string::npos) << d.error().context;
  EXPECT_NE(d.error().context.find("within 5.0 s"), std::string::npos) << d.error().context;
  EXPECT_EQ(base.confirm(id, true).error().code, PtuErrorCode::WrongState);
  EXPECT_DOUBLE_EQ(base.headingDeg(), 0.0);
  EXPECT_TRUE(base.rotateBy(-90.0));  // a new request can follow
}

TEST(ExternalBase, ConfirmFromAnotherThread) {
  ManualClock clock;
  std::optional<RotateRequest> req;
  ExternalBase base(
      5.0, [&](const RotateRequest& r) { req = r; }, clock);
  ASSERT_TRUE(base.rotateBy(90.0));
  std::thread control([&] { EXPECT_TRUE(base.confirm(req->id, true)); });
  control.join();
  EXPECT_TRUE(base.done().value());
}

TEST(ExternalBase, EmitMayConfirmAtOnce) {
  ManualClock clock;
  ExternalBase* self = nullptr;
  ExternalBase base(
      5.0, [&](const RotateRequest& r) { EXPECT_TRUE(self->confirm(r.id, true)); }, clock);
  self = &base;
  ASSERT_TRUE(base.rotateBy(90.0));
  EXPECT_TRUE(base.done().value());
}

}  // namespace
}  // namespace saccade::pantilt
