// saccade-ptu-sim as a Modbus server, byte by byte (issue 18): exception codes 1-4, the MBAP
// header and unit id checks, limits refused with a drive fault, a velocity written during a move,
// and clients that send slowly or half a request, over raw TCP sockets and the RTU pty.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <memory>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "pantilt/modbus_ptu.h"
#include "ptu_sim_server.h"

namespace saccade::pantilt {
namespace {

using Bytes = std::vector<uint8_t>;
using Ms = std::chrono::milliseconds;

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// A Modbus TCP frame: MBAP header (transaction id, protocol id, length, unit id) and the PDU;
// `length` < 0 gives the length that matches the PDU.
Bytes mbap(uint16_t tid, uint8_t unit, const Bytes& pdu, uint16_t protocol = 0, int length = -1) {
  const auto len = static_cast<uint16_t>(length < 0 ? static_cast<int>(pdu.size()) + 1 : length);
  Bytes f(7 + pdu.size());
  const uint8_t head[7] = {static_cast<uint8_t>(tid >> 8),
                           static_cast<uint8_t>(tid),
                           static_cast<uint8_t>(protocol >> 8),
                           static_cast<uint8_t>(protocol),
                           static_cast<uint8_t>(len >> 8),
                           static_cast<uint8_t>(len),
                           unit};
  std::copy(head, head + 7, f.begin());
  std::copy(pdu.begin(), pdu.end(), f.begin() + 7);
  return f;
}

Bytes read(uint8_t fc, uint16_t addr, uint16_t qty) {
  return {fc, static_cast<uint8_t>(addr >> 8), static_cast<uint8_t>(addr), static_cast<uint8_t>(qty >> 8),
          static_cast<uint8_t>(qty)};
}

// Write multiple registers (fc 16) of int32 values, high word first.
Bytes writeInt32s(uint16_t addr, const std::vector<int32_t>& values) {
  Bytes p{0x10, static_cast<uint8_t>(addr >> 8),         static_cast<uint8_t>(addr),
          0,    static_cast<uint8_t>(2 * values.size()), static_cast<uint8_t>(4 * values.size())};
  for (int32_t v : values) {
    const auto u = static_cast<uint32_t>(v);
    for (int s : {24, 16, 8, 0}) p.push_back(static_cast<uint8_t>(u >> s));
  }
  return p;
}

const Bytes kEnableBoth{0x0F, 0, 0, 0, 2, 1, 0x03};  // coils 0 and 1 on

uint16_t crc16(const Bytes& b) {
  uint16_t crc = 0xFFFF;
  for (uint8_t x : b) {
    crc ^= x;
    for (int i = 0; i < 8; ++i) crc = (crc & 1) ? static_cast<uint16_t>((crc >> 1) ^ 0xA001) : crc >> 1;
  }
  return crc;
}

Bytes rtu(uint8_t addr, const Bytes& pdu) {
  Bytes f(1 + pdu.size());
  f[0] = addr;
  std::copy(pdu.begin(), pdu.end(), f.begin() + 1);
  const uint16_t c = crc16(f);
  f.push_back(static_cast<uint8_t>(c & 0xFF));
  f.push_back(static_cast<uint8_t>(c >> 8));
  return f;
}

// A raw stream to the server: a TCP client, or the RTU pty's slave end.
class Peer {
 public:
  static std::unique_ptr<Peer> tcp(int port) {
    const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(static_cast<uint16_t>(port));
    if (fd < 0 || ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) return nullptr;
    return std::unique_ptr<Peer>(new Peer(fd, true));
  }
  static std::unique_ptr<Peer> pty(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
    if (fd < 0) return nullptr;
    termios t{};
    ::tcgetattr(fd, &t);
    ::cfmakeraw(&t);
    ::tcsetattr(fd, TCSANOW, &t);
    return std::unique_ptr<Peer>(new Peer(fd, false));
  }
  ~Peer() { ::close(fd_); }
  Peer(const Peer&) = delete;
  Peer& operator=(const Peer&) = delete;

  bool send(const Bytes& b) {
    const ssize_t n = socket_ ? ::send(fd_, b.data(), b.size(), MSG_NOSIGNAL) : ::write(fd_, b.data(), b.size());
    return n == static_cast<ssize_t>(b.size());
  }
  // The bytes that arrive within `ms` (stops early once `want` bytes are in).
  Bytes receive(int ms, size_t want = SIZE_MAX) {
    Bytes got;
    const auto end = std::chrono::steady_clock::now() + Ms(ms);
    while (got.size() < want) {
      const auto left = std::chrono::duration_cast<Ms>(end - std::chrono::steady_clock::now()).count();
      if (left <= 0) break;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left)) <= 0) break;
      uint8_t buf[512];
      const ssize_t n = ::read(fd_, buf, std::min(sizeof buf, want - got.size()));
      if (n <= 0) {
        eof_ = true;
        break;
      }
      got.insert(got.end(), buf, buf + n);
    }
    return got;
  }
  // One Modbus TCP reply (MBAP + PDU), or nothing within `ms`.
  Bytes reply(int ms = 1000) {
    Bytes head = receive(ms, 7);
    if (head.size() < 7) return head;
    const size_t len = static_cast<size_t>(head[4] << 8 | head[5]);
    Bytes rest = receive(ms, len - 1);
    head.insert(head.end(), rest.begin(), rest.end());
    return head;
  }
  // The PDU of the reply to `frame`, after checking its MBAP header against the request's.
  Bytes ask(const Bytes& frame, int ms = 1000) {
    if (!send(frame)) return {};
    const Bytes r = reply(ms);
    if (r.size() < 8) return {};
    EXPECT_EQ(r[0], frame[0]);
    EXPECT_EQ(r[1], frame[1]);
    EXPECT_EQ(r[2], 0);
    EXPECT_EQ(r[3], 0);
    EXPECT_EQ(static_cast<size_t>(r[4] << 8 | r[5]), r.size() - 6);
    EXPECT_EQ(r[6], frame[6]);
    return Bytes(r.begin() + 7, r.end());
  }
  // The peer closed the connection within `ms`.
  bool closed(int ms) {
    receive(ms);
    return eof_;
  }

 private:
  Peer(int fd, bool socket) : fd_(fd), socket_(socket) {}
  int fd_;
  bool socket_;
  bool eof_ = false;
};

class PtuSimConformance : public ::testing::Test {
 protected:
  void SetUp() override { startServer({}); }
  void TearDown() override {
    if (server_) server_->stop();
  }
  void startServer(ptusim::SimOptions o) {
    if (server_) server_->stop();
    o.ringing.amplitude_deg_per_dps = 0;
    server_ = std::make_unique<ptusim::PtuSimServer>(o, clock_);
    auto port = server_->listenTcp("127.0.0.1", 0);
    ASSERT_TRUE(port) << port.error();
    port_ = port.value();
    auto pts = server_->openRtu();
    ASSERT_TRUE(pts) << pts.error();
    pts_ = pts.value();
    server_->start();
  }
  std::unique_ptr<Peer> client() {
    auto c = Peer::tcp(port_);
    EXPECT_TRUE(c) << "cannot connect to 127.0.0.1:" << port_;
    return c;
  }
  // Input registers 4 and 5: the status words of pan and tilt.
  std::pair<int, int> status(Peer& c) {
    const Bytes r = c.ask(mbap(900, 1, read(0x04, 4, 2)));
    if (r.size() != 6) return {-1, -1};
    return {r[2] << 8 | r[3], r[4] << 8 | r[5]};
  }

  ManualClock clock_{100.0};
  std::unique_ptr<ptusim::PtuSimServer> server_;
  int port_ = 0;
  std::string pts_;
};

TEST_F(PtuSimConformance, UnsupportedFunctionCodesGetIllegalFunction) {
  auto c = client();
  ASSERT_TRUE(c);
  const std::vector<Bytes> requests{
      {0x07},                                // read exception status (serial line only)
      {0x08, 0x00, 0x00, 0x12, 0x34},        // diagnostics
      {0x11},                                // report server id
      {0x16, 0x00, 0x00, 0xFF, 0xFF, 0, 0},  // mask write register
      {0x2B, 0x0E, 0x01, 0x00},              // read device identification
      {0x41, 1, 2, 3},                       // user-defined
      {0x00},
  };
  uint16_t tid = 1;
  for (const Bytes& pdu : requests) {
    SCOPED_TRACE(testing::Message() << "function code 0x" << std::hex << int{pdu[0]});
    const Bytes r = c->ask(mbap(tid++, 1, pdu));
    EXPECT_EQ(r, (Bytes{static_cast<uint8_t>(pdu[0] | 0x80), 0x01}));
  }
  // The connection is still served.
  EXPECT_EQ(c->ask(mbap(tid, 1, read(0x04, 0, 1))), (Bytes{0x04, 2, 0, 0}));
}

TEST_F(PtuSimConformance, ExceptionFunctionCodesGetIllegalFunctionNotAnAnswer) {
  auto c = client();
  ASSERT_TRUE(c);
  uint16_t tid = 1;
  for (uint8_t fc : {0x81, 0x83, 0x84, 0x90, 0xFF}) {
    SCOPED_TRACE(testing::Message() << "function code 0x" << std::hex << int{fc});
    EXPECT_EQ(c->ask(mbap(tid++, 1, read(fc, 0, 2))), (Bytes{static_cast<uint8_t>(fc | 0x80), 0x01}));
  }
  EXPECT_EQ(c->ask(mbap(tid, 1, read(0x03, 0, 1))), (Bytes{0x03, 2, 0, 0}));
}

TEST_F(PtuSimConformance, ProtocolIdentifierOtherThanZeroIsNotModbusAndDropped) {
  auto c = client();
  ASSERT_TRUE(c);
  // A frame of another protocol (a write that would power the pan axis), then a Modbus read:
  // only the read is answered, and the write did nothing.
  ASSERT_TRUE(c->send(mbap(7, 1, {0x05, 0, 0, 0xFF, 0}, 0x0001)));
  EXPECT_EQ(c->ask(mbap(8, 1, read(0x01, 0, 2))), (Bytes{0x01, 1, 0x00}));
  EXPECT_TRUE(c->receive(150).empty());
  EXPECT_EQ(server_->stats().not_modbus, 1u);
}

TEST_F(PtuSimConformance, MbapLengthMustMatchThePdu) {
  auto c = client();
  ASSERT_TRUE(c);
  // One byte more than a read holds, then one less: exception 3 (illegal data value), and the
  // stream stays in step (the next frame starts where the length says).
  Bytes longer = read(0x04, 0, 2);
  longer.push_back(0xAA);
  EXPECT_EQ(c->ask(mbap(1, 1, longer)), (Bytes{0x84, 0x03}));
  const Bytes shorter = {0x04, 0x00, 0x00, 0x00};
  EXPECT_EQ(c->ask(mbap(2, 1, shorter)), (Bytes{0x84, 0x03}));
  // Write multiple registers whose byte count disagrees with the quantity or with the length.
  EXPECT_EQ(c->ask(mbap(3, 1, {0x10, 0, 4, 0, 2, 2, 0, 1})), (Bytes{0x90, 0x03}));
  EXPECT_EQ(c->ask(mbap(4, 1, {0x10, 0, 4, 0, 2, 4, 0, 1})), (Bytes{0x90, 0x03}));
  EXPECT_EQ(c->ask(mbap(5, 1, {0x0F, 0, 0, 0, 9, 1, 0xFF})), (Bytes{0x8F, 0x03}));
  EXPECT_EQ(c->ask(mbap(6, 1, read(0x04, 0, 2))), (Bytes{0x04, 4, 0, 0, 0, 0}));
}

TEST_F(PtuSimConformance, MbapLengthOutOfRangeClosesTheConnectionOnly) {
  for (int len : {0, 1, 255, 0xFFFF}) {
    SCOPED_TRACE(len);
    auto bad = client();
    auto good = client();
    ASSERT_TRUE(bad && good);
    ASSERT_TRUE(bad->send(mbap(1, 1, read(0x04, 0, 2), 0, len)));
    EXPECT_TRUE(bad->closed(1000));
    EXPECT_EQ(good->ask(mbap(2, 1, read(0x04, 0, 1))), (Bytes{0x04, 2, 0, 0}));
  }
  EXPECT_EQ(server_->stats().clients_dropped, 4u);
}

TEST_F(PtuSimConformance, UnitIdentifierIsThisDrive0xFFOr0OtherwiseNoReply) {
  auto c = client();
  ASSERT_TRUE(c);
  EXPECT_EQ(c->ask(mbap(1, 1, read(0x04, 0, 1))), (Bytes{0x04, 2, 0, 0}));
  EXPECT_EQ(c->ask(mbap(2, 0xFF, read(0x04, 0, 1))), (Bytes{0x04, 2, 0, 0}));
  EXPECT_EQ(c->ask(mbap(3, 0, read(0x04, 0, 1))), (Bytes{0x04, 2, 0, 0}));
  ASSERT_TRUE(c->send(mbap(4, 7, kEnableBoth)));  // for unit 7: not executed, not answered
  EXPECT_TRUE(c->receive(200).empty());
  EXPECT_EQ(c->ask(mbap(5, 1, read(0x01, 0, 2))), (Bytes{0x01, 1, 0x00}));
  EXPECT_EQ(server_->stats().other_unit, 1u);
}

TEST_F(PtuSimConformance, IllegalDataAddressAndIllegalDataValue) {
  auto c = client();
  ASSERT_TRUE(c);
  struct Case {
    Bytes pdu, reply;
  };
  const std::vector<Case> cases{
      {read(0x04, 8, 1), {0x84, 0x02}},  // input registers 0-7
      {read(0x04, 7, 2), {0x84, 0x02}},
      {read(0x03, 0xFFFF, 1), {0x83, 0x02}},
      {read(0x01, 8, 1), {0x81, 0x02}},  // coils 0-7
      {read(0x02, 0, 9), {0x82, 0x02}},  // discrete inputs 0-7
      {{0x05, 0, 9, 0xFF, 0x00}, {0x85, 0x02}},
      {{0x06, 0, 8, 0, 1}, {0x86, 0x02}},
      {read(0x04, 0, 0), {0x84, 0x03}},                            // quantity 0
      {read(0x03, 0, 126), {0x83, 0x03}},                          // more than 125 registers
      {read(0x01, 0, 2001), {0x81, 0x03}},                         // more than 2000 coils
      {{0x05, 0, 0, 0x12, 0x34}, {0x85, 0x03}},                    // a coil is 0x0000 or 0xFF00
      {{0x10, 0, 0, 0, 0, 0}, {0x90, 0x03}},                       // quantity 0
      {{0x17, 0, 0, 0, 1, 0, 4, 0, 1, 3, 0, 0, 0}, {0x97, 0x03}},  // byte count 3 for 1 register
      {{0x17, 0, 0, 0, 1, 0, 8, 0, 1, 2, 0, 0}, {0x97, 0x02}},     // write address 8
      {{0x17, 0, 4, 0, 2, 0, 4, 0, 2, 4, 0, 0, 0x2E, 0xE0}, {0x17, 4, 0, 0, 0x2E, 0xE0}},  // write, then read
  };
  uint16_t tid = 1;
  for (const Case& k : cases) {
    SCOPED_TRACE(testing::Message() << "request " << tid);
    EXPECT_EQ(c->ask(mbap(tid++, 1, k.pdu)), k.reply);
  }
}

TEST_F(PtuSimConformance, TargetOutsideTheLimitsIsRefusedWithExceptionThreeAndADriveFault) {
  auto c = client();
  ASSERT_TRUE(c);
  ASSERT_EQ(c->ask(mbap(1, 1, kEnableBoth)), (Bytes{0x0F, 0, 0, 0, 2}));
  EXPECT_EQ(status(*c), std::make_pair(0b0101, 0b0101));  // enabled, reached
  // Pan 200 degrees (the limit is 170): refused, nothing written, pan faults, nothing moves.
  EXPECT_EQ(c->ask(mbap(2, 1, writeInt32s(0, {20000, 1000}))), (Bytes{0x90, 0x03}));
  EXPECT_EQ(c->ask(mbap(3, 1, read(0x03, 0, 4))), (Bytes{0x03, 8, 0, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(status(*c), std::make_pair(0b1000, 0b0101));
  clock_.advance(1.0);
  EXPECT_EQ(server_->sample().pan_deg, 0.0);
  EXPECT_EQ(server_->sample().tilt_deg, 0.0);
  EXPECT_EQ(server_->stats().set_points, 0u);
  // Exception 4 (server device failure) while the fault stands: even an in-limit target.
  EXPECT_EQ(c->ask(mbap(4, 1, writeInt32s(0, {1000}))), (Bytes{0x90, 0x04}));
  // Tilt below its limit through a single register (the high word of -4600 counts).
  EXPECT_EQ(c->ask(mbap(5, 1, {0x05, 0, 4, 0xFF, 0})), (Bytes{0x05, 0, 4, 0xFF, 0}));  // fault reset
  EXPECT_EQ(status(*c), std::make_pair(0b0101, 0b0101));
  EXPECT_EQ(c->ask(mbap(6, 1, writeInt32s(2, {-4600}))), (Bytes{0x90, 0x03}));
  EXPECT_EQ(status(*c), std::make_pair(0b0101, 0b1000));
  EXPECT_EQ(c->ask(mbap(7, 1, {0x05, 0, 4, 0xFF, 0})), (Bytes{0x05, 0, 4, 0xFF, 0}));
  // The limits themselves are targets like any other.
  EXPECT_EQ(c->ask(mbap(8, 1, writeInt32s(0, {17000, -4500}))), (Bytes{0x10, 0, 0, 0, 4}));
  clock_.advance(5.0);
  EXPECT_EQ(status(*c), std::make_pair(0b0101, 0b0101));
  EXPECT_NEAR(server_->sample().pan_deg, 170.0, 1e-9);
  EXPECT_NEAR(server_->sample().tilt_deg, -45.0, 1e-9);
}

TEST_F(PtuSimConformance, TargetForAnAxisInFaultGetsServerDeviceFailure) {
  auto c = client();
  ASSERT_TRUE(c);
  ASSERT_EQ(c->ask(mbap(1, 1, kEnableBoth)), (Bytes{0x0F, 0, 0, 0, 2}));
  server_->injectDriveFault(false, true);
  EXPECT_EQ(c->ask(mbap(2, 1, writeInt32s(0, {1000, 1000}))), (Bytes{0x90, 0x04}));
  EXPECT_EQ(c->ask(mbap(3, 1, read(0x03, 0, 4))), (Bytes{0x03, 8, 0, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(c->ask(mbap(4, 1, writeInt32s(0, {1000}))), (Bytes{0x10, 0, 0, 0, 2}));  // pan is fine
}

TEST_F(PtuSimConformance, VelocityWrittenDuringAMoveDoesNotEndTheMove) {
  auto c = client();
  ASSERT_TRUE(c);
  ASSERT_EQ(c->ask(mbap(1, 1, kEnableBoth)), (Bytes{0x0F, 0, 0, 0, 2}));
  ASSERT_EQ(c->ask(mbap(2, 1, writeInt32s(0, {15000, 0}))), (Bytes{0x10, 0, 0, 0, 4}));  // pan to 150
  clock_.advance(0.3);
  // Both axes arrive together (synchronised profiles): both report moving until then.
  EXPECT_EQ(status(*c), std::make_pair(0b0011, 0b0011));
  const double at = server_->sample().pan_deg;
  ASSERT_EQ(c->ask(mbap(3, 1, writeInt32s(4, {9000}))), (Bytes{0x10, 0, 4, 0, 2}));  // pan 90 deg/s
  EXPECT_EQ(status(*c), std::make_pair(0b0011, 0b0011)) << "still moving after the velocity write";
  clock_.advance(0.5);
  EXPECT_EQ(status(*c), std::make_pair(0b0011, 0b0011));
  EXPECT_GT(server_->sample().pan_deg, at + 10.0);
  clock_.advance(3.0);  // 150 - at degrees at 90 deg/s take under 2 s
  EXPECT_EQ(status(*c), std::make_pair(0b0101, 0b0101));
  EXPECT_NEAR(server_->sample().pan_deg, 150.0, 1e-9);
}

TEST_F(PtuSimConformance, AProfileVelocityOfAllOnesIsClampedToTheDrivesLimit) {
  // 0xFFFFFFFF (an unsigned 32-bit profile velocity) was read as -1: 1 count/s, "moving" for hours.
  auto c = client();
  ASSERT_TRUE(c);
  ASSERT_EQ(c->ask(mbap(1, 1, kEnableBoth)), (Bytes{0x0F, 0, 0, 0, 2}));
  ASSERT_EQ(c->ask(mbap(2, 1, writeInt32s(4, {-1, -1}))), (Bytes{0x10, 0, 4, 0, 4}));
  ASSERT_EQ(c->ask(mbap(3, 1, writeInt32s(0, {9000, 0}))), (Bytes{0x10, 0, 0, 0, 4}));  // pan to 90
  clock_.advance(0.1);
  const double early = server_->sample().pan_deg;
  EXPECT_GT(early, 1.0) << "moves at the drive's limit (180 deg/s), not 1 count/s";
  clock_.advance(3.0);  // 90 degrees at 180 deg/s
  EXPECT_EQ(status(*c), std::make_pair(0b0101, 0b0101));
  EXPECT_NEAR(server_->sample().pan_deg, 90.0, 1e-9);
}

TEST_F(PtuSimConformance, IdleConnectionsAreClosedSoTheMasterGetsIn) {
  // 16 idle TCP connections locked the real master out for as long as they stayed open.
  ptusim::SimOptions o;
  o.max_clients = 2;
  o.idle_timeout_ms = 300;
  startServer(o);
  auto a = client(), b = client();
  ASSERT_TRUE(a && b);
  std::this_thread::sleep_for(Ms(100));
  auto refused = client();
  ASSERT_TRUE(refused);
  EXPECT_TRUE(refused->closed(1000));
  EXPECT_TRUE(a->closed(2000)) << "an idle connection stays open";
  EXPECT_TRUE(b->closed(2000));
  auto master = client();
  ASSERT_TRUE(master);
  EXPECT_EQ(master->ask(mbap(1, 1, read(0x04, 0, 1))), (Bytes{0x04, 2, 0, 0}));
  // One that talks is not idle.
  for (int i = 0; i < 4; ++i) {
    std::this_thread::sleep_for(Ms(150));
    EXPECT_EQ(master->ask(mbap(static_cast<uint16_t>(2 + i), 1, read(0x04, 0, 1))), (Bytes{0x04, 2, 0, 0}));
  }
  EXPECT_GE(server_->stats().clients_dropped, 3u);
}

TEST_F(PtuSimConformance, PipelinedRequestsAreAnsweredInOrder) {
  auto c = client();
  ASSERT_TRUE(c);
  Bytes all;
  for (uint16_t tid = 1; tid <= 20; ++tid) {
    const Bytes f = mbap(tid, 1, read(0x04, 0, 1 + tid % 6));
    all.insert(all.end(), f.begin(), f.end());
  }
  ASSERT_TRUE(c->send(all));
  for (uint16_t tid = 1; tid <= 20; ++tid) {
    const Bytes r = c->reply();
    ASSERT_GE(r.size(), 9u);
    EXPECT_EQ(r[0] << 8 | r[1], tid);
    EXPECT_EQ(r[8], 2 * (1 + tid % 6));
  }
}

// While one client sends its request a byte at a time, another is answered at once.
TEST_F(PtuSimConformance, AClientSendingOneByteAtATimeStallsNobody) {
  auto slow = client();
  auto fast = client();
  ASSERT_TRUE(slow && fast);
  const Bytes slow_request = mbap(42, 1, read(0x04, 0, 6));
  std::thread trickle([&] {
    for (uint8_t b : slow_request) {
      slow->send({b});
      std::this_thread::sleep_for(Ms(100));
    }
  });
  double worst = 0;
  const auto t0 = std::chrono::steady_clock::now();
  int answered = 0;
  while (since(t0) < 1.1) {
    const auto t = std::chrono::steady_clock::now();
    if (fast->ask(mbap(static_cast<uint16_t>(answered), 1, read(0x04, 4, 2)), 2000).size() == 6) ++answered;
    worst = std::max(worst, since(t));
    std::this_thread::sleep_for(Ms(20));
  }
  trickle.join();
  EXPECT_GT(answered, 20);
  EXPECT_LT(worst, 0.25) << "the slowest answer to the other client, seconds";
  // The slow client's request is answered too, once it is complete.
  const Bytes r = slow->reply(1000);
  ASSERT_EQ(r.size(), 7u + 2 + 12);
  EXPECT_EQ(r[1], 42);
}

TEST_F(PtuSimConformance, HalfARequestStallsNobodyAndIsDroppedAfterTheFrameTimeout) {
  ptusim::SimOptions o;
  o.frame_timeout_ms = 300;
  startServer(o);
  auto half = client();
  auto other = client();
  ASSERT_TRUE(half && other);
  const Bytes f = mbap(1, 1, read(0x04, 0, 2));
  ASSERT_TRUE(half->send(Bytes(f.begin(), f.begin() + 9)));
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(other->ask(mbap(2, 1, read(0x04, 0, 1))), (Bytes{0x04, 2, 0, 0}));
  EXPECT_LT(since(t0), 0.2);
  EXPECT_TRUE(half->closed(2000));
  EXPECT_GT(since(t0), 0.25);
  EXPECT_EQ(server_->stats().clients_dropped, 1u);
  EXPECT_EQ(other->ask(mbap(3, 1, read(0x04, 0, 1))), (Bytes{0x04, 2, 0, 0}));
}

TEST_F(PtuSimConformance, ClientsBeyondMaxClientsAreClosed) {
  ptusim::SimOptions o;
  o.max_clients = 2;
  startServer(o);
  auto a = client(), b = client();
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->ask(mbap(1, 1, read(0x04, 0, 1))), (Bytes{0x04, 2, 0, 0}));
  EXPECT_EQ(b->ask(mbap(1, 1, read(0x04, 0, 1))), (Bytes{0x04, 2, 0, 0}));
  auto third = client();
  ASSERT_TRUE(third);
  EXPECT_TRUE(third->closed(1000));
  a.reset();
  std::this_thread::sleep_for(Ms(100));
  auto fourth = client();
  ASSERT_TRUE(fourth);
  EXPECT_EQ(fourth->ask(mbap(1, 1, read(0x04, 0, 1))), (Bytes{0x04, 2, 0, 0}));
}

TEST_F(PtuSimConformance, RtuExceptionsCrcAddressAndBroadcast) {
  auto line = Peer::pty(pts_);
  ASSERT_TRUE(line) << pts_;
  auto ask = [&](const Bytes& frame, size_t want) {
    EXPECT_TRUE(line->send(frame));
    return line->receive(1000, want);
  };
  EXPECT_EQ(ask(rtu(1, {0x08, 0, 0, 0x12, 0x34}), 5), rtu(1, {0x88, 0x01}));  // ends at the silence
  EXPECT_EQ(ask(rtu(1, read(0x83, 0, 2)), 5), rtu(1, {0x83, 0x01}));
  EXPECT_EQ(ask(rtu(1, read(0x04, 8, 1)), 5), rtu(1, {0x84, 0x02}));
  EXPECT_EQ(ask(rtu(1, read(0x04, 0, 0)), 5), rtu(1, {0x84, 0x03}));
  Bytes bad_crc = rtu(1, {0x05, 0, 0, 0xFF, 0});
  bad_crc.back() ^= 1;
  EXPECT_TRUE(ask(bad_crc, 1).empty());
  EXPECT_TRUE(ask(rtu(2, {0x05, 0, 0, 0xFF, 0}), 1).empty());            // another slave's
  EXPECT_TRUE(ask(rtu(0, {0x05, 0, 1, 0xFF, 0}), 1).empty());            // a broadcast: done, not answered
  EXPECT_EQ(ask(rtu(1, read(0x01, 0, 2)), 6), rtu(1, {0x01, 1, 0x02}));  // only tilt is enabled
  EXPECT_EQ(ask(rtu(1, writeInt32s(0, {20000})), 5), rtu(1, {0x90, 0x03}));
  const auto s = server_->stats();
  EXPECT_EQ(s.bad_frames, 1u);
  EXPECT_EQ(s.other_unit, 1u);
}

// The Modbus driver against a drive whose limits are narrower than its own: the refused target
// is a protocol error naming the request, and the drive fault that follows is reported as such.
TEST(PtuSimDriver, ARefusedTargetIsReportedAsADriveFault) {
  SteadyClock clock;
  ptusim::SimOptions o;
  o.ringing.amplitude_deg_per_dps = 0;
  o.limits.pan_min_deg = -30;
  o.limits.pan_max_deg = 30;
  ptusim::PtuSimServer server(o, clock);
  auto port = server.listenTcp("127.0.0.1", 0);
  ASSERT_TRUE(port) << port.error();
  server.start();
  ModbusPtuConfig c;
  c.link.kind = ModbusLinkConfig::Kind::Tcp;
  c.link.port = port.value();
  c.link.response_timeout_ms = 200;
  c.status_poll_interval_ms = 0;
  ModbusPtu ptu(c, PtuLimits{}, clock);  // pan -170..170
  ASSERT_TRUE(ptu.configure());
  ASSERT_TRUE(ptu.activate());
  auto m = ptu.moveTo(100.0, 0.0);
  ASSERT_FALSE(m) << "a target outside the drive's limits was taken";
  EXPECT_EQ(m.error().code, PtuErrorCode::Protocol);
  EXPECT_NE(m.error().context.find("write holding registers 0 x4 (slave 1): Illegal data value"), std::string::npos)
      << m.error().context;
  auto u = ptu.update();
  ASSERT_FALSE(u);
  EXPECT_EQ(u.error().code, PtuErrorCode::DriveFault);
  EXPECT_NE(u.error().context.find("status pan 0x0008"), std::string::npos) << u.error().context;
  EXPECT_EQ(ptu.state(), PtuState::Fault);
  EXPECT_NEAR(server.sample().pan_deg, 0.0, 1e-9);
  ASSERT_TRUE(ptu.recover());
  ASSERT_TRUE(ptu.activate());
  ASSERT_TRUE(ptu.moveTo(20.0, 0.0));
  bool reached = false;
  for (int i = 0; i < 400 && !reached; ++i) {
    auto r = ptu.targetReached();
    ASSERT_TRUE(r) << r.error().message();
    reached = r.value();
    std::this_thread::sleep_for(Ms(5));
  }
  EXPECT_TRUE(reached);
  (void)ptu.cleanup();
  server.stop();
}

}  // namespace
}  // namespace saccade::pantilt
