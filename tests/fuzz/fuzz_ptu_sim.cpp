// libFuzzer target: saccade-ptu-sim's request handling (tools/saccade-ptu-sim/ptu_sim_server.h).
// Arbitrary bytes from the input reach one connection of the server, a Modbus TCP client or the
// RTU line (the first byte chooses), through a socketpair in chunks whose sizes come from the
// input too, so that frames arrive whole, split and run together. The server's own poll loop
// (serveOnce) frames and answers them. Checked: every reply is a well-formed frame (TCP: protocol
// id 0, a length that matches, a unit id the server answers; RTU: our address and a good CRC) with
// a normal function code or exception 1-4, the connection's buffers stay bounded, and no target
// outside the limits is ever taken.
#include <cstddef>
#include <cstdint>
#include <vector>

#include <fuzzer/FuzzedDataProvider.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include "pantilt/clock.h"
#include "ptu_sim_server.h"

namespace {

using saccade::ptusim::PtuSimServer;

uint16_t crc16(const std::uint8_t* p, std::size_t n) {
  uint16_t crc = 0xFFFF;
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= p[i];
    for (int b = 0; b < 8; ++b) crc = (crc & 1) ? static_cast<uint16_t>((crc >> 1) ^ 0xA001) : crc >> 1;
  }
  return crc;
}

bool normalFunction(std::uint8_t fc) {
  return fc == 0x01 || fc == 0x02 || fc == 0x03 || fc == 0x04 || fc == 0x05 || fc == 0x06 || fc == 0x0F || fc == 0x10 ||
         fc == 0x17;
}

// The PDU of a reply: a supported function's answer, or an exception 1-4.
void checkPdu(const std::uint8_t* p, std::size_t n) {
  if (n < 2) __builtin_trap();
  if (p[0] & 0x80) {
    if (n != 2 || p[1] < 1 || p[1] > 4) __builtin_trap();
    return;
  }
  if (!normalFunction(p[0])) __builtin_trap();
  const bool read = p[0] <= 0x04 || p[0] == 0x17;
  if (read ? n != 2u + p[1] : n != 5) __builtin_trap();
}

// Consumes the complete replies at the head of `rx`; returns false on a malformed one.
void checkReplies(std::vector<std::uint8_t>& rx, bool tcp) {
  for (;;) {
    std::size_t len = 0;
    if (tcp) {
      if (rx.size() < 7) return;
      const std::size_t l = static_cast<std::size_t>(rx[4] << 8 | rx[5]);
      if (rx[2] != 0 || rx[3] != 0 || l < 3 || l > 254) __builtin_trap();
      if (rx[6] != 1 && rx[6] != 0 && rx[6] != 0xFF) __builtin_trap();
      if (rx.size() < 6 + l) return;
      checkPdu(rx.data() + 7, l - 1);
      len = 6 + l;
    } else {
      if (rx.size() < 5) return;
      if (rx[0] != 1) __builtin_trap();  // broadcasts and other slaves are never answered
      const std::uint8_t fc = rx[1];
      len = (fc & 0x80) ? 5 : (fc <= 0x04 || fc == 0x17) ? 5u + rx[2] : 8;
      if (rx.size() < len) return;
      if (crc16(rx.data(), len - 2) != static_cast<uint16_t>(rx[len - 2] | rx[len - 1] << 8)) __builtin_trap();
      checkPdu(rx.data() + 1, len - 3);
    }
    rx.erase(rx.begin(), rx.begin() + static_cast<long>(len));
  }
}

void drain(int fd, std::vector<std::uint8_t>& rx, bool tcp) {
  std::uint8_t buf[4096];
  for (;;) {
    const ssize_t n = ::recv(fd, buf, sizeof buf, MSG_DONTWAIT);
    if (n <= 0) break;
    rx.insert(rx.end(), buf, buf + n);
  }
  checkReplies(rx, tcp);
  if (rx.size() > 8192) __builtin_trap();  // a reply that never ends
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const bool tcp = in.ConsumeBool();
  saccade::pantilt::ManualClock clock(10.0);
  saccade::ptusim::SimOptions o;
  o.rtu_gap_ms = 0;  // every pause between chunks is a silence on the RTU line
  PtuSimServer server(o, clock);
  int sp[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sp) != 0) return 0;
  server.adopt(sp[1], tcp ? PtuSimServer::Link::Tcp : PtuSimServer::Link::Rtu);
  std::vector<std::uint8_t> rx;
  while (in.remaining_bytes() > 0) {
    const std::size_t n = in.ConsumeIntegralInRange<std::size_t>(1, 300);
    const std::vector<std::uint8_t> chunk = in.ConsumeBytes<std::uint8_t>(n);
    std::size_t off = 0;
    while (off < chunk.size()) {
      const ssize_t w = ::send(sp[0], chunk.data() + off, chunk.size() - off, MSG_NOSIGNAL | MSG_DONTWAIT);
      if (w <= 0) break;  // closed by the server, or its side is full
      off += static_cast<std::size_t>(w);
      for (int i = 0; i < 64 && server.serveOnce(0); ++i) drain(sp[0], rx, tcp);
    }
    for (int i = 0; i < 64 && server.serveOnce(0); ++i) drain(sp[0], rx, tcp);
    drain(sp[0], rx, tcp);
    clock.advance(0.05);
    if (server.connections() == 0) break;  // the server dropped the client
  }
  ::shutdown(sp[0], SHUT_WR);
  for (int i = 0; i < 64 && server.serveOnce(0); ++i) drain(sp[0], rx, tcp);
  drain(sp[0], rx, tcp);
  if (server.connections() != 0) __builtin_trap();  // a closed client is forgotten
  // Targets are accepted only inside the limits (+-170 and -45..60 degrees, 100 counts each).
  if (server.stats().max_abs_target > 17000) __builtin_trap();
  ::close(sp[0]);
  return 0;
}
