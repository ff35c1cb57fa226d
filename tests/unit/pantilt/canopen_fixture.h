// A CANopen PTU on a socketpair bus against the CiA 402 node simulator (nodes 1 = pan, 2 = tilt).
#pragma once

#include <chrono>
#include <memory>
#include <thread>

#include <gtest/gtest.h>

#include "can/socketpair_transport.h"
#include "pantilt/canopen_ptu.h"
#include "pantilt/cia402_node_sim.h"

namespace saccade::pantilt::testing {

inline PtuLimits testLimits() {
  PtuLimits l;
  l.pan = {-90.0, 90.0, 200.0, 2000.0};
  l.tilt = {-30.0, 45.0, 200.0, 2000.0};
  l.target_tolerance_deg = 0.02;
  return l;
}

inline CanOpenPtuConfig testCanConfig() {
  CanOpenPtuConfig c;
  c.interface = "socketpair";
  c.pan = {1, 100.0, 0};
  c.tilt = {2, -100.0, 500};  // inverted axis with an offset: conversions must be honoured
  c.timing.sdo_timeout_ms = 40;
  c.timing.sdo_retries = 1;
  c.timing.state_timeout_ms = 400;
  c.timing.heartbeat_producer_ms = 20;
  c.timing.heartbeat_consumer_ms = 250;
  c.timing.use_tpdo = true;
  return c;
}

class CanOpenPtuTest : public ::testing::Test {
 protected:
  // boot_heartbeat_ms: the nodes' 0x1017 at boot (and after a reset), before the master's.
  void build(CanOpenPtuConfig cfg = testCanConfig(), PtuLimits limits = testLimits(), uint16_t boot_heartbeat_ms = 0) {
    auto bus = can::makeSocketPairBus();
    ASSERT_TRUE(bus) << "socketpair: " << bus.error();
    canopen::SimNodeConfig pan{1, -20000, 20000, 0, boot_heartbeat_ms, 5};
    canopen::SimNodeConfig tilt{2, -20000, 20000, 500, boot_heartbeat_ms, 5};
    sim_ = std::make_unique<canopen::Cia402NodeSimulator>(std::move(bus.value().nodes), std::vector{pan, tilt});
    sim_->start();
    auto master_end = std::make_shared<std::unique_ptr<can::FrameTransport>>(std::move(bus.value().master));
    BusOpener opener = [master_end]() -> Result<std::unique_ptr<can::FrameTransport>, int> {
      if (!*master_end) return Result<std::unique_ptr<can::FrameTransport>, int>::failure(-EBUSY);
      return std::move(*master_end);
    };
    ptu_ = std::make_unique<CanOpenPtu>(cfg, limits, opener, clock_);
  }
  void TearDown() override {
    ptu_.reset();
    if (sim_) sim_->stop();
  }
  void bringUp() {
    auto c = ptu_->configure();
    ASSERT_TRUE(c) << c.error().message();
    auto a = ptu_->activate();
    ASSERT_TRUE(a) << a.error().message();
  }
  // Calls targetReached() until true; fails the test after timeout_s.
  bool waitReached(double timeout_s = 3.0) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < end) {
      auto r = ptu_->targetReached();
      if (!r) {
        ADD_FAILURE() << r.error().message();
        return false;
      }
      if (r.value()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return false;
  }
  // Calls update() until it reports an error; returns it (or a Protocol error "none" on timeout).
  PtuError waitForFault(double timeout_s = 2.0) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < end) {
      auto r = ptu_->update();
      if (!r) return r.error();
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return {PtuErrorCode::Protocol, "none", 0};
  }
  void pump(double seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      (void)ptu_->update();
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }

  SteadyClock clock_;
  std::unique_ptr<canopen::Cia402NodeSimulator> sim_;
  std::unique_ptr<CanOpenPtu> ptu_;
};

}  // namespace saccade::pantilt::testing
