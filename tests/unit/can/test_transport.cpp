// The frame transports: the socketpair bus (always) and SocketCAN (where the kernel has AF_CAN).
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>

#include "can/socketcan_transport.h"
#include "can/socketpair_transport.h"

namespace saccade::can {
namespace {

can_frame frame(canid_t id, std::initializer_list<uint8_t> bytes) {
  can_frame f{};
  f.can_id = id;
  f.can_dlc = static_cast<uint8_t>(bytes.size());
  std::copy(bytes.begin(), bytes.end(), f.data);
  return f;
}

TEST(SocketPairBus, CarriesFramesBothWays) {
  auto bus = makeSocketPairBus();
  ASSERT_TRUE(bus);
  auto& [a, b] = bus.value();
  ASSERT_EQ(a->send(frame(0x601, {0x40, 0x41, 0x60, 0x00}), 100), 0);
  can_frame got{};
  ASSERT_EQ(b->receive(got, 100), 0);
  EXPECT_EQ(got.can_id, 0x601u);
  EXPECT_EQ(got.can_dlc, 4);
  EXPECT_EQ(got.data[1], 0x41);
  ASSERT_EQ(b->send(frame(0x581, {0x4B, 0x41, 0x60, 0x00, 0x37, 0x02}), 100), 0);
  ASSERT_EQ(a->receive(got, 100), 0);
  EXPECT_EQ(got.can_id, 0x581u);
  EXPECT_EQ(got.data[4], 0x37);
}

TEST(SocketPairBus, PreservesFrameBoundariesAndOrder) {
  auto bus = makeSocketPairBus();
  ASSERT_TRUE(bus);
  auto& [a, b] = bus.value();
  for (uint8_t i = 0; i < 50; ++i) ASSERT_EQ(a->send(frame(0x100 + i, {i}), 100), 0);
  for (uint8_t i = 0; i < 50; ++i) {
    can_frame got{};
    ASSERT_EQ(b->receive(got, 100), 0);
    EXPECT_EQ(got.can_id, 0x100u + i);
    EXPECT_EQ(got.data[0], i);
  }
}

TEST(SocketPairBus, ReceiveTimesOutWithoutBlocking) {
  auto bus = makeSocketPairBus();
  ASSERT_TRUE(bus);
  can_frame got{};
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(bus.value().master->receive(got, 30), -ETIMEDOUT);
  const auto ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(ms, 25.0);
  EXPECT_LT(ms, 1000.0);
  EXPECT_EQ(bus.value().master->receive(got, 0), -ETIMEDOUT);
}

TEST(SocketPairBus, WrongSizedDatagramIsRejected) {
  auto bus = makeSocketPairBus();
  ASSERT_TRUE(bus);
  const char junk[5] = {1, 2, 3, 4, 5};
  ASSERT_EQ(::write(bus.value().nodes->fd(), junk, sizeof junk), 5);
  can_frame got{};
  EXPECT_EQ(bus.value().master->receive(got, 100), -EBADMSG);
  // A frame claiming more than 8 data bytes is not a classic CAN frame.
  can_frame bad = frame(0x181, {});
  bad.can_dlc = 12;
  ASSERT_EQ(::write(bus.value().nodes->fd(), &bad, sizeof bad), static_cast<ssize_t>(sizeof bad));
  EXPECT_EQ(bus.value().master->receive(got, 100), -EBADMSG);
}

TEST(SocketPairBus, ClosedPeerIsReported) {
  auto bus = makeSocketPairBus();
  ASSERT_TRUE(bus);
  bus.value().nodes.reset();
  can_frame got{};
  EXPECT_EQ(bus.value().master->receive(got, 100), -EPIPE);
  EXPECT_LT(bus.value().master->send(frame(0x000, {1, 0}), 100), 0);
}

TEST(SocketPairBus, FullBufferTimesOutOnSend) {
  auto bus = makeSocketPairBus();
  ASSERT_TRUE(bus);
  int rc = 0;
  int sent = 0;
  while ((rc = bus.value().master->send(frame(0x700, {5}), 0)) == 0 && sent < 1'000'000) ++sent;
  EXPECT_EQ(rc, -ETIMEDOUT);
  EXPECT_GT(sent, 10);
}

TEST(SocketCan, OpensVcanWhereAvailable) {
  std::string why;
  if (!socketCanAvailable(&why)) {
    std::printf("skipped: %s (this kernel has no AF_CAN)\n", why.c_str());
    GTEST_SKIP() << why;
  }
  // AF_CAN exists: an unknown interface is an error value, never a crash.
  auto missing = SocketCanTransport::open("saccade-none0", {});
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error(), -ENODEV);
  auto vcan = SocketCanTransport::open("vcan0", {{0x581, CAN_SFF_MASK}});
  if (!vcan) {
    std::printf("skipped: no vcan0 interface (ip link add vcan0 type vcan): %s\n",
                std::strerror(-vcan.error()));
    GTEST_SKIP() << "no vcan0";
  }
  // A second socket on the same interface sends; the filtered one receives only 0x581.
  auto tx = SocketCanTransport::open("vcan0", {});
  ASSERT_TRUE(tx);
  ASSERT_EQ(tx.value()->send(frame(0x123, {1}), 100), 0);
  ASSERT_EQ(tx.value()->send(frame(0x581, {0x60, 0x40, 0x60, 0}), 100), 0);
  can_frame got{};
  ASSERT_EQ(vcan.value()->receive(got, 200), 0);
  EXPECT_EQ(got.can_id, 0x581u);
  EXPECT_EQ(vcan.value()->receive(got, 20), -ETIMEDOUT);
}

TEST(SocketCan, RejectsBadInterfaceNames) {
  EXPECT_EQ(SocketCanTransport::open("", {}).error(), -EINVAL);
  EXPECT_EQ(SocketCanTransport::open(std::string(40, 'x'), {}).error(), -ENAMETOOLONG);
}

}  // namespace
}  // namespace saccade::can
