// The Modbus PTU driver against saccade-ptu-sim's server (in-process, on a thread) over Modbus
// TCP on 127.0.0.1 and Modbus RTU on a pseudo-terminal; injected faults give errors, never hangs.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <thread>

#include "pantilt/modbus_ptu.h"
#include "ptu_sim_server.h"

namespace saccade::pantilt {
namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

PtuLimits modbusLimits() {
  PtuLimits l;
  l.pan = {-160.0, 160.0, 180.0, 900.0};
  l.tilt = {-40.0, 55.0, 180.0, 900.0};
  return l;
}

class ModbusPtuTest : public ::testing::TestWithParam<ModbusLinkConfig::Kind> {
 protected:
  void SetUp() override {
    ptusim::SimOptions o;
    o.ringing.amplitude_deg_per_dps = 0;  // exact positions at arrival
    server_ = std::make_unique<ptusim::PtuSimServer>(o, clock_);
    config_.link.kind = GetParam();
    config_.link.response_timeout_ms = 60;
    config_.link.retries = 2;
    config_.state_timeout_ms = 500;
    if (GetParam() == ModbusLinkConfig::Kind::Tcp) {
      auto port = server_->listenTcp("127.0.0.1", 0);
      ASSERT_TRUE(port) << port.error();
      config_.link.host = "127.0.0.1";
      config_.link.port = port.value();
    } else {
      auto path = server_->openRtu();
      ASSERT_TRUE(path) << path.error();
      config_.link.device = path.value();
      config_.link.baud = 115200;
    }
    server_->start();
  }
  void TearDown() override {
    ptu_.reset();
    server_->stop();
  }
  void build(PtuLimits limits = modbusLimits()) {
    ptu_ = std::make_unique<ModbusPtu>(config_, limits, clock_);
  }
  void bringUp() {
    build();
    auto c = ptu_->configure();
    ASSERT_TRUE(c) << c.error().message();
    auto a = ptu_->activate();
    ASSERT_TRUE(a) << a.error().message();
  }
  bool waitReached(double timeout_s = 3.0) {
    const auto t0 = std::chrono::steady_clock::now();
    while (since(t0) < timeout_s) {
      auto r = ptu_->targetReached();
      if (!r) {
        ADD_FAILURE() << r.error().message();
        return false;
      }
      if (r.value()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }

  SteadyClock clock_;
  ModbusPtuConfig config_;
  std::unique_ptr<ptusim::PtuSimServer> server_;
  std::unique_ptr<ModbusPtu> ptu_;
};

TEST_P(ModbusPtuTest, EnableMoveTargetReached) {
  build();
  ASSERT_TRUE(ptu_->configure());
  EXPECT_EQ(ptu_->state(), PtuState::Inactive);
  ASSERT_TRUE(ptu_->activate());
  EXPECT_EQ(ptu_->state(), PtuState::Active);
  auto m = ptu_->moveTo(20.0, -10.0);
  ASSERT_TRUE(m) << m.error().message();
  EXPECT_EQ(ptu_->state(), PtuState::Moving);
  ASSERT_TRUE(waitReached());
  EXPECT_EQ(ptu_->state(), PtuState::Active);
  auto p = ptu_->position();
  ASSERT_TRUE(p) << p.error().message();
  EXPECT_NEAR(p.value().pan_deg, 20.0, 0.011);
  EXPECT_NEAR(p.value().tilt_deg, -10.0, 0.011);
  const auto s = server_->sample();
  EXPECT_NEAR(s.pan_deg, 20.0, 1e-6);
  EXPECT_NEAR(s.tilt_deg, -10.0, 1e-6);
  EXPECT_EQ(server_->stats().set_points, 2u);  // the hold set-point at activate, then the move
  ASSERT_TRUE(ptu_->deactivate());
  EXPECT_EQ(ptu_->state(), PtuState::Inactive);
}

TEST_P(ModbusPtuTest, MoveTakesTheSimulatedTime) {
  bringUp();
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(ptu_->moveTo(40.0, 0.0));
  EXPECT_EQ(ptu_->targetReached().value(), false);
  ASSERT_TRUE(waitReached());
  // 40 deg at 180 deg/s and 900 deg/s^2: 0.2 s ramps + 0.02 s cruise = 0.42 s.
  EXPECT_GT(since(t0), 0.35);
}

TEST_P(ModbusPtuTest, LimitsAreEnforcedBeforeTheBus) {
  bringUp();
  const auto before = server_->stats();
  auto m = ptu_->moveTo(200.0, 0.0);
  ASSERT_FALSE(m);
  EXPECT_EQ(m.error().code, PtuErrorCode::OutOfLimits);
  EXPECT_EQ(server_->stats().set_points, before.set_points);
  EXPECT_EQ(server_->stats().max_abs_target, before.max_abs_target);
  EXPECT_LE(server_->stats().max_abs_target, 1);  // only the hold set-point at 0 was written
}

TEST_P(ModbusPtuTest, StopMidMove) {
  bringUp();
  ASSERT_TRUE(ptu_->moveTo(150.0, 0.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  ASSERT_TRUE(ptu_->stop());
  ASSERT_TRUE(waitReached());
  auto p = ptu_->position();
  ASSERT_TRUE(p);
  EXPECT_GT(p.value().pan_deg, 5.0);
  EXPECT_LT(p.value().pan_deg, 120.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_NEAR(ptu_->position().value().pan_deg, p.value().pan_deg, 1e-9);  // halted, not creeping
  ASSERT_TRUE(ptu_->moveTo(0.0, 10.0));  // clears halt
  ASSERT_TRUE(waitReached());
  EXPECT_NEAR(ptu_->position().value().tilt_deg, 10.0, 0.011);
}

TEST_P(ModbusPtuTest, ExceptionIsReportedWithFunctionAndAddress) {
  bringUp();
  ptusim::SimFaults f;
  f.exception_code = 2;  // illegal data address
  server_->setFaults(f);
  auto p = ptu_->position();
  ASSERT_FALSE(p);
  EXPECT_EQ(p.error().code, PtuErrorCode::Protocol);
  const std::string& ctx = p.error().context;
  EXPECT_NE(ctx.find("pan: read input registers 0 x2 (slave 1)"), std::string::npos) << ctx;
  EXPECT_NE(ctx.find("Illegal data address"), std::string::npos) << ctx;
  EXPECT_EQ(ptu_->counters().retries, 0u);  // an exception is an answer: not retried
  EXPECT_EQ(ptu_->state(), PtuState::Active);
  server_->setFaults({});
  EXPECT_TRUE(ptu_->position());
}

TEST_P(ModbusPtuTest, DroppedRepliesTimeOutAfterRetriesAndNeverHang) {
  bringUp();
  ptusim::SimFaults f;
  f.drop_percent = 100;
  server_->setFaults(f);
  const auto t0 = std::chrono::steady_clock::now();
  auto m = ptu_->moveTo(10.0, 0.0);
  ASSERT_FALSE(m);
  EXPECT_LT(since(t0), 1.5);
  EXPECT_EQ(m.error().code, PtuErrorCode::Timeout);
  EXPECT_NE(m.error().context.find("after 3 tries"), std::string::npos) << m.error().context;
  EXPECT_EQ(ptu_->state(), PtuState::Fault);  // a powered drive we cannot reach
  EXPECT_GE(ptu_->counters().retries, 2u);
  server_->setFaults({});
}

TEST_P(ModbusPtuTest, SomeDroppedRepliesAreRiddenOutByRetries) {
  bringUp();
  ptusim::SimFaults f;
  f.drop_percent = 25;
  server_->setFaults(f);
  ASSERT_TRUE(ptu_->moveTo(15.0, 5.0));
  // Every Modbus request is retried twice: a request fails only with 3 drops in a row (1.6%).
  int failures = 0;
  const auto t0 = std::chrono::steady_clock::now();
  bool reached = false;
  while (!reached && since(t0) < 5.0 && ptu_->state() == PtuState::Moving) {
    auto r = ptu_->targetReached();
    if (!r) ++failures;
    reached = r && r.value();
  }
  server_->setFaults({});
  if (!reached) {
    GTEST_LOG_(INFO) << "three drops in a row happened; the PTU went to " << toString(ptu_->state());
    EXPECT_EQ(ptu_->state(), PtuState::Fault);
  }
  EXPECT_GT(server_->stats().dropped, 0u);
  EXPECT_GT(ptu_->counters().retries, 0u);
}

TEST_P(ModbusPtuTest, SlowRepliesAreTimeouts) {
  bringUp();
  ptusim::SimFaults f;
  // The server answers one request at a time, 400 ms late each: no reply lands inside any of the
  // three tries (60 ms each, plus 60 ms after each to drain a late one). With a delay just over
  // the timeout an RTU master would take the late reply for the answer to its identical retry.
  f.delay_ms = 400;
  server_->setFaults(f);
  const auto t0 = std::chrono::steady_clock::now();
  auto p = ptu_->position();
  ASSERT_FALSE(p);
  EXPECT_EQ(p.error().code, PtuErrorCode::Timeout);
  EXPECT_NE(p.error().context.find("after 3 tries"), std::string::npos) << p.error().context;
  EXPECT_LT(since(t0), 2.0);
  server_->setFaults({});
  // The three late replies arrive (by 1.2 s); the next request must not take one for its answer.
  std::this_thread::sleep_for(std::chrono::milliseconds(1300));
  auto q = ptu_->position();
  EXPECT_TRUE(q) << q.error().message();
}

TEST_P(ModbusPtuTest, CorruptRepliesAreReportedAsSuch) {
  bringUp();
  ptusim::SimFaults f;
  f.corrupt_percent = 100;
  server_->setFaults(f);
  auto p = ptu_->position();
  ASSERT_FALSE(p);
  EXPECT_EQ(p.error().code, PtuErrorCode::Link);
  EXPECT_EQ(ptu_->state(), PtuState::Fault);  // powered, and the link garbles every reply
  const std::string& ctx = p.error().context;
  if (GetParam() == ModbusLinkConfig::Kind::Rtu) {
    EXPECT_NE(ctx.find("Invalid CRC"), std::string::npos) << ctx;
  } else {
    EXPECT_NE(ctx.find("Invalid data"), std::string::npos) << ctx;
  }
  EXPECT_NE(ctx.find("after 3 tries"), std::string::npos) << ctx;
  EXPECT_GE(server_->stats().corrupted, 3u);
  server_->setFaults({});
}

TEST_P(ModbusPtuTest, DriveFaultAndRecovery) {
  bringUp();
  ASSERT_TRUE(ptu_->moveTo(60.0, 0.0));
  server_->injectDriveFault(false, true);
  const auto t0 = std::chrono::steady_clock::now();
  PtuStatus u = Done{};
  while (u && since(t0) < 2.0) {
    u = ptu_->update();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_FALSE(u);
  EXPECT_EQ(u.error().code, PtuErrorCode::DriveFault);
  EXPECT_NE(u.error().context.find("tilt 0x0008"), std::string::npos) << u.error().context;
  EXPECT_EQ(ptu_->state(), PtuState::Fault);
  EXPECT_EQ(ptu_->moveTo(1, 1).error().code, PtuErrorCode::WrongState);
  auto r = ptu_->recover();
  ASSERT_TRUE(r) << r.error().message();
  EXPECT_EQ(ptu_->state(), PtuState::Inactive);
  ASSERT_TRUE(ptu_->activate());
  ASSERT_TRUE(ptu_->moveTo(-20.0, 3.0));
  ASSERT_TRUE(waitReached());
  EXPECT_EQ(ptu_->counters().recoveries, 1u);
}

INSTANTIATE_TEST_SUITE_P(Link, ModbusPtuTest,
                         ::testing::Values(ModbusLinkConfig::Kind::Tcp, ModbusLinkConfig::Kind::Rtu),
                         [](const auto& p) {
                           return p.param == ModbusLinkConfig::Kind::Tcp ? "Tcp" : "Rtu";
                         });

TEST(ModbusPtu, NothingListeningIsALinkErrorNotAHang) {
  SteadyClock clock;
  ModbusPtuConfig c;
  c.link.kind = ModbusLinkConfig::Kind::Tcp;
  c.link.host = "127.0.0.1";
  c.link.port = 1;  // nothing listens on tcpmux
  ModbusPtu ptu(c, modbusLimits(), clock);
  auto r = ptu.configure();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, PtuErrorCode::Link);
  EXPECT_NE(r.error().context.find("Modbus TCP 127.0.0.1:1: connect"), std::string::npos) << r.error().context;
  EXPECT_EQ(ptu.state(), PtuState::Unconfigured);
}

TEST(ModbusPtu, MissingSerialPortIsALinkError) {
  SteadyClock clock;
  ModbusPtuConfig c;
  c.link.device = "/dev/saccade-no-such-tty";
  ModbusPtu ptu(c, modbusLimits(), clock);
  auto r = ptu.configure();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, PtuErrorCode::Link);
  EXPECT_NE(r.error().message().find("/dev/saccade-no-such-tty"), std::string::npos);
}

TEST(ModbusRegisters, Int32WordOrders) {
  uint16_t r[2];
  modbus::putInt32(-2, r, modbus::WordOrder::HighFirst);
  EXPECT_EQ(r[0], 0xFFFF);
  EXPECT_EQ(r[1], 0xFFFE);
  EXPECT_EQ(modbus::getInt32(r, modbus::WordOrder::HighFirst), -2);
  modbus::putInt32(0x12345678, r, modbus::WordOrder::LowFirst);
  EXPECT_EQ(r[0], 0x5678);
  EXPECT_EQ(r[1], 0x1234);
  EXPECT_EQ(modbus::getInt32(r, modbus::WordOrder::LowFirst), 0x12345678);
}

}  // namespace
}  // namespace saccade::pantilt
