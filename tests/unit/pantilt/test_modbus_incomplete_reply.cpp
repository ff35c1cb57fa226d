// Regression (found by tests/fuzz/fuzz_modbus): a Modbus TCP reply that stops mid-frame must cost
// the configured response timeout, not libmodbus's default 500 ms byte timeout per try.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <thread>

#include "pantilt/clock.h"
#include "pantilt/modbus_ptu.h"

namespace saccade::pantilt {
namespace {

TEST(ModbusIncompleteReply, TimesOutWithinTheResponseTimeout) {
  const int lfd = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(lfd, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  ASSERT_EQ(::bind(lfd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(::listen(lfd, 1), 0);
  ASSERT_EQ(::getsockname(lfd, reinterpret_cast<sockaddr*>(&a), &len), 0);

  // The device: answers the first request with the MBAP header and function code of a
  // read-registers reply whose byte count promises 4 bytes, sends one of them, then says nothing.
  std::thread device([lfd] {
    const int fd = ::accept(lfd, nullptr, nullptr);
    if (fd < 0) return;
    unsigned char req[260];
    if (::read(fd, req, sizeof req) >= 8) {
      const unsigned char reply[] = {req[0], req[1], 0, 0, 0, 7, req[6], req[7], 4, 0x12};
      (void)::send(fd, reply, sizeof reply, MSG_NOSIGNAL);
    }
    unsigned char rest[260];
    while (::read(fd, rest, sizeof rest) > 0) {
    }
    ::close(fd);
  });

  ModbusPtuConfig cfg;
  cfg.link.kind = ModbusLinkConfig::Kind::Tcp;
  cfg.link.host = "127.0.0.1";
  cfg.link.port = ntohs(a.sin_port);
  cfg.link.response_timeout_ms = 20;
  cfg.link.retries = 0;
  SteadyClock clock;
  {
    ModbusPtu ptu(cfg, PtuLimits{}, clock);
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = ptu.configure();
    const auto ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, PtuErrorCode::Timeout) << r.error().message();
    // Each unanswered request costs 20 ms waiting for the rest and 20 ms for a late reply to
    // drain; before the fix the first alone took libmodbus's 500 ms byte timeout.
    EXPECT_LT(ms, 450.0) << r.error().message();
    std::printf("configure failed after %.0f ms: %s\n", ms, r.error().message().c_str());
    (void)ptu.cleanup();
  }
  device.join();
  ::close(lfd);
}

}  // namespace
}  // namespace saccade::pantilt
