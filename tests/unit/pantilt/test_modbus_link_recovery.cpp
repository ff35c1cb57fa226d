// A Modbus PTU whose link goes away and comes back: over TCP the in-process saccade-ptu-sim server
// is destroyed mid-session and a new one listens on the same port; over TCP and RTU timeouts past
// the retries re-open the link at recover(). The driver never reconnects inside a request. Faults name the link,
// recover() without a peer fails cleanly and can be repeated, and no descriptor is left behind (/proc/self/fd).
#include <chrono>
#include <filesystem>
#include <memory>
#include <thread>

#include <gtest/gtest.h>

#include "pantilt/modbus_ptu.h"
#include "ptu_sim_server.h"

namespace saccade::pantilt {
namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

size_t openFds() {
  size_t n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator("/proc/self/fd")) ++n;
  return n;
}

PtuLimits limits() {
  PtuLimits l;
  l.pan = {-160.0, 160.0, 180.0, 900.0};
  l.tilt = {-40.0, 55.0, 180.0, 900.0};
  return l;
}

ptusim::SimOptions simOptions() {
  ptusim::SimOptions o;
  o.ringing.amplitude_deg_per_dps = 0;  // exact positions at arrival
  return o;
}

bool waitReached(Ptu& ptu, double timeout_s = 3.0) {
  const auto t0 = std::chrono::steady_clock::now();
  while (since(t0) < timeout_s) {
    auto r = ptu.targetReached();
    if (!r) {
      ADD_FAILURE() << r.error().message();
      return false;
    }
    if (r.value()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

void moveAndReach(Ptu& ptu, double pan, double tilt) {
  auto m = ptu.moveTo(pan, tilt);
  ASSERT_TRUE(m) << m.error().message();
  ASSERT_TRUE(waitReached(ptu));
  auto p = ptu.position();
  ASSERT_TRUE(p) << p.error().message();
  EXPECT_NEAR(p.value().pan_deg, pan, 0.011);
  EXPECT_NEAR(p.value().tilt_deg, tilt, 0.011);
}

TEST(ModbusLinkRecovery, TcpServerRestartedOnTheSamePort) {
  SteadyClock clock;
  auto server = std::make_unique<ptusim::PtuSimServer>(simOptions(), clock);
  auto port = server->listenTcp("127.0.0.1", 0);
  ASSERT_TRUE(port) << port.error();
  server->start();
  const std::string where = "Modbus TCP 127.0.0.1:" + std::to_string(port.value());

  ModbusPtuConfig c;
  c.link.kind = ModbusLinkConfig::Kind::Tcp;
  c.link.host = "127.0.0.1";
  c.link.port = port.value();
  c.link.response_timeout_ms = 60;
  c.link.retries = 2;
  ModbusPtu ptu(c, limits(), clock);
  ASSERT_TRUE(ptu.configure());
  ASSERT_TRUE(ptu.activate());
  moveAndReach(ptu, 10.0, 5.0);

  // The server goes away (its listening socket and our connection closed).
  server.reset();
  const auto t0 = std::chrono::steady_clock::now();
  auto m = ptu.moveTo(20.0, -5.0);
  ASSERT_FALSE(m);
  EXPECT_LT(since(t0), 1.0);
  EXPECT_EQ(m.error().code, PtuErrorCode::Link) << m.error().message();
  EXPECT_NE(m.error().context.find(where + ": link lost"), std::string::npos) << m.error().context;
  // One transaction: no new connection inside the request (that is recover()'s, when the
  // engine's recovery policy asks for it).
  EXPECT_EQ(m.error().context.find("reconnect"), std::string::npos) << m.error().context;
  EXPECT_EQ(ptu.state(), PtuState::Fault);
  ASSERT_TRUE(ptu.lastFault());
  EXPECT_NE(ptu.lastFault()->message().find(where), std::string::npos);
  // Nothing more is sent on the dead link: no "Bad file descriptor" from later calls.
  auto p = ptu.position();
  ASSERT_FALSE(p);
  EXPECT_EQ(p.error().context.find("Bad file descriptor"), std::string::npos) << p.error().context;
  EXPECT_NE(p.error().context.find("link lost"), std::string::npos) << p.error().context;

  // recover() while nobody listens: a clean failure naming host:port and errno, repeatable.
  const size_t fds_down = openFds();
  for (int i = 0; i < 5; ++i) {
    auto r = ptu.recover();
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, PtuErrorCode::Link);
    EXPECT_NE(r.error().context.find(where + ": reconnect"), std::string::npos) << r.error().context;
    EXPECT_EQ(r.error().errno_value, ECONNREFUSED);
    EXPECT_NE(r.error().message().find("Connection refused"), std::string::npos) << r.error().message();
    EXPECT_EQ(ptu.state(), PtuState::Fault);
    EXPECT_EQ(openFds(), fds_down) << "after failed recover() " << i + 1;
  }
  EXPECT_EQ(ptu.activate().error().code, PtuErrorCode::WrongState);

  // A new server on the same port (a restarted drive: fresh pose, drives off, default profile).
  server = std::make_unique<ptusim::PtuSimServer>(simOptions(), clock);
  auto again = server->listenTcp("127.0.0.1", port.value());
  ASSERT_TRUE(again) << again.error();
  server->start();
  auto r = ptu.recover();
  ASSERT_TRUE(r) << r.error().message();
  EXPECT_EQ(ptu.state(), PtuState::Inactive);
  auto a = ptu.activate();
  ASSERT_TRUE(a) << a.error().message();
  moveAndReach(ptu, 20.0, -5.0);
  EXPECT_NEAR(server->sample().pan_deg, 20.0, 1e-6);
  EXPECT_EQ(ptu.counters().faults, 1u);
  EXPECT_EQ(ptu.counters().recoveries, 1u);
  ptu.cleanup();
  server->stop();
}

TEST(ModbusLinkRecovery, TcpServerRestartedBetweenRequestsIsALostLinkThatRecoverReopens) {
  // The drive restarts faster than the next request: the old connection is gone, and the request
  // fails on it as a lost link (the driver does not reconnect inside a request, so a restarted
  // drive is never taken for the one it replaced); recover() re-opens the link and re-configures
  // the drive.
  SteadyClock clock;
  auto server = std::make_unique<ptusim::PtuSimServer>(simOptions(), clock);
  auto port = server->listenTcp("127.0.0.1", 0);
  ASSERT_TRUE(port) << port.error();
  server->start();
  ModbusPtuConfig c;
  c.link.kind = ModbusLinkConfig::Kind::Tcp;
  c.link.port = port.value();
  c.link.response_timeout_ms = 60;
  ModbusPtu ptu(c, limits(), clock);
  ASSERT_TRUE(ptu.configure());
  ASSERT_TRUE(ptu.activate());
  server = std::make_unique<ptusim::PtuSimServer>(simOptions(), clock);
  ASSERT_TRUE(server->listenTcp("127.0.0.1", port.value()));
  server->start();
  PtuError e{PtuErrorCode::Protocol, "none", 0};
  const auto t0 = std::chrono::steady_clock::now();
  while (since(t0) < 2.0) {
    if (auto m = ptu.moveTo(12.0, 0.0); !m) {
      e = m.error();
      break;
    }
    if (auto r = ptu.targetReached(); !r) {
      e = r.error();
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(e.code, PtuErrorCode::Link) << e.message();
  EXPECT_NE(e.context.find("link lost"), std::string::npos) << e.context;
  EXPECT_EQ(ptu.state(), PtuState::Fault);
  auto r = ptu.recover();
  ASSERT_TRUE(r) << r.error().message();
  ASSERT_TRUE(ptu.activate());
  moveAndReach(ptu, 12.0, 0.0);
  ptu.cleanup();
  server->stop();
}

TEST(ModbusLinkRecovery, LinkLostWhileInactiveIsReopenedByActivate) {
  SteadyClock clock;
  auto server = std::make_unique<ptusim::PtuSimServer>(simOptions(), clock);
  auto port = server->listenTcp("127.0.0.1", 0);
  ASSERT_TRUE(port) << port.error();
  server->start();
  ModbusPtuConfig c;
  c.link.kind = ModbusLinkConfig::Kind::Tcp;
  c.link.port = port.value();
  c.link.response_timeout_ms = 60;
  ModbusPtu ptu(c, limits(), clock);
  ASSERT_TRUE(ptu.configure());
  server.reset();
  auto p = ptu.position();
  ASSERT_FALSE(p);
  EXPECT_EQ(p.error().code, PtuErrorCode::Link);
  EXPECT_EQ(ptu.state(), PtuState::Inactive);  // unpowered: no Fault, activate() re-opens
  auto down = ptu.activate();
  ASSERT_FALSE(down);
  EXPECT_NE(down.error().context.find("reconnect"), std::string::npos) << down.error().context;
  server = std::make_unique<ptusim::PtuSimServer>(simOptions(), clock);
  ASSERT_TRUE(server->listenTcp("127.0.0.1", port.value()));
  server->start();
  auto a = ptu.activate();
  ASSERT_TRUE(a) << a.error().message();
  moveAndReach(ptu, -15.0, 8.0);
  ptu.cleanup();
  server->stop();
}

class ModbusTimeoutRecovery : public ::testing::TestWithParam<ModbusLinkConfig::Kind> {};

TEST_P(ModbusTimeoutRecovery, TimeoutsPastTheRetriesReopenTheLinkAtRecover) {
  SteadyClock clock;
  ptusim::PtuSimServer server(simOptions(), clock);
  ModbusPtuConfig c;
  c.link.kind = GetParam();
  c.link.response_timeout_ms = 60;
  c.link.retries = 1;
  std::string where;
  if (GetParam() == ModbusLinkConfig::Kind::Tcp) {
    auto port = server.listenTcp("127.0.0.1", 0);
    ASSERT_TRUE(port) << port.error();
    c.link.port = port.value();
    where = "Modbus TCP 127.0.0.1:" + std::to_string(port.value());
  } else {
    auto path = server.openRtu();
    ASSERT_TRUE(path) << path.error();
    c.link.device = path.value();
    where = "Modbus RTU " + path.value();
  }
  server.start();
  ModbusPtu ptu(c, limits(), clock);
  ASSERT_TRUE(ptu.configure());
  ASSERT_TRUE(ptu.activate());
  const size_t fds = openFds();
  ptusim::SimFaults f;
  f.drop_percent = 100;
  server.setFaults(f);
  auto m = ptu.moveTo(10.0, 0.0);
  ASSERT_FALSE(m);
  EXPECT_EQ(m.error().code, PtuErrorCode::Timeout);
  EXPECT_NE(m.error().context.find(where + ": "), std::string::npos) << m.error().context;
  EXPECT_EQ(ptu.state(), PtuState::Fault);
  auto still = ptu.recover();  // re-opened, but the drive still does not answer
  ASSERT_FALSE(still);
  EXPECT_EQ(ptu.state(), PtuState::Fault);
  server.setFaults({});
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // late replies, if any, are gone
  auto r = ptu.recover();
  ASSERT_TRUE(r) << r.error().message();
  ASSERT_TRUE(ptu.activate());
  moveAndReach(ptu, 10.0, 0.0);
  // Each re-open replaced the old connection (the TCP server's end closes when it sees ours go).
  const auto t0 = std::chrono::steady_clock::now();
  while (openFds() > fds && since(t0) < 1.0) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(openFds(), fds);
  ptu.cleanup();
  server.stop();
}

INSTANTIATE_TEST_SUITE_P(Link, ModbusTimeoutRecovery,
                         ::testing::Values(ModbusLinkConfig::Kind::Tcp, ModbusLinkConfig::Kind::Rtu),
                         [](const auto& p) { return p.param == ModbusLinkConfig::Kind::Tcp ? "Tcp" : "Rtu"; });

}  // namespace
}  // namespace saccade::pantilt
