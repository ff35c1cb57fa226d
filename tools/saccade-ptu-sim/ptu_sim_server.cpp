#include "ptu_sim_server.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <pty.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <modbus.h>

namespace saccade::ptusim {

using pantilt::modbus::AxisRegisters;
using pantilt::modbus::BitOutput;
using pantilt::modbus::Table;
using pantilt::modbus::ValueInput;

namespace {

constexpr size_t kRtuMaxAdu = 256;      // address, PDU of at most 253 bytes, CRC
constexpr size_t kInCapacity = 1024;    // received bytes held per connection: a few pipelined requests
constexpr size_t kOutHighWater = 4096;  // queued reply bytes above which a connection's requests wait

// Modbus exception codes.
constexpr uint8_t kIllegalFunction = 1, kIllegalAddress = 2, kIllegalValue = 3, kDeviceFailure = 4;

uint16_t be16(const uint8_t* p) { return static_cast<uint16_t>(p[0] << 8 | p[1]); }

void putBe16(std::vector<uint8_t>& v, unsigned x) {
  v.push_back(static_cast<uint8_t>(x >> 8));
  v.push_back(static_cast<uint8_t>(x));
}

// CRC-16/MODBUS (reflected polynomial 0xA001, initial value 0xFFFF), sent low byte first.
uint16_t crc16(const uint8_t* p, size_t n) {
  uint16_t crc = 0xFFFF;
  for (size_t i = 0; i < n; ++i) {
    crc ^= p[i];
    for (int b = 0; b < 8; ++b) crc = (crc & 1) ? static_cast<uint16_t>((crc >> 1) ^ 0xA001) : crc >> 1;
  }
  return crc;
}

bool crcOk(const uint8_t* p, size_t n) {
  return n >= 4 && crc16(p, n - 2) == static_cast<uint16_t>(p[n - 2] | p[n - 1] << 8);
}

enum class Framing { NeedMore, Frame, Skip, Malformed };
struct Framed {
  Framing what = Framing::NeedMore;
  size_t bytes = 0;
};

// Modbus TCP: MBAP header (transaction id, protocol id, length, unit id), then the PDU. The length
// counts the unit id and the PDU (1 to 253 bytes): outside 2..254 the stream cannot be trusted.
Framed tcpFrame(const std::vector<uint8_t>& in) {
  if (in.size() < 7) return {};
  const size_t len = be16(in.data() + 4);
  if (len < 2 || len > 254) return {Framing::Malformed, 0};
  if (in.size() < 6 + len) return {};
  // Not a Modbus frame (Modbus Messaging on TCP/IP Implementation Guide): dropped unanswered.
  if (be16(in.data() + 2) != 0) return {Framing::Skip, 6 + len};
  return {Framing::Frame, 6 + len};
}

// The length of an RTU request of a supported function from its first bytes: 0 while more bytes
// are needed to tell, -1 where only the silence after it ends the frame.
long rtuRequestLength(const std::vector<uint8_t>& in) {
  if (in.size() < 2) return 0;
  switch (in[1]) {
    case 0x01:
    case 0x02:
    case 0x03:
    case 0x04:
    case 0x05:
    case 0x06:
      return 8;
    case 0x0F:
    case 0x10:
      return in.size() < 7 ? 0 : 9 + long{in[6]};
    case 0x17:
      return in.size() < 11 ? 0 : 13 + long{in[10]};
    default:
      return -1;
  }
}

// Modbus RTU: address, PDU, CRC. A request of a known length is served as soon as it is in; any
// other frame ends at a silence, and whatever is there then fails the CRC or is a frame.
Framed rtuFrame(const std::vector<uint8_t>& in, bool silence) {
  if (in.empty()) return {};
  const long need = rtuRequestLength(in);
  if (need > 0 && in.size() >= static_cast<size_t>(need) && crcOk(in.data(), static_cast<size_t>(need))) {
    return {Framing::Frame, static_cast<size_t>(need)};
  }
  if (silence || in.size() >= kRtuMaxAdu) {
    if (in.size() <= kRtuMaxAdu && crcOk(in.data(), in.size())) return {Framing::Frame, in.size()};
    return {Framing::Malformed, in.size()};
  }
  return {};
}

std::vector<uint8_t> exceptionPdu(uint8_t fc, uint8_t code) { return {static_cast<uint8_t>(fc | 0x80), code}; }

// The reply PDU of a read of qty bits (function codes 1, 2) from table at addr.
std::vector<uint8_t> readBitsPdu(uint8_t fc, const std::vector<uint8_t>& table, unsigned addr, unsigned qty) {
  std::vector<uint8_t> r(2 + (qty + 7) / 8, 0);
  r[0] = fc;
  r[1] = static_cast<uint8_t>((qty + 7) / 8);
  for (unsigned i = 0; i < qty; ++i) {
    if (table[addr + i]) r[2 + i / 8] = static_cast<uint8_t>(r[2 + i / 8] | 1u << (i % 8));
  }
  return r;
}

// The reply PDU of a read of qty registers (function codes 3, 4, 0x17) from table at addr.
std::vector<uint8_t> readRegistersPdu(uint8_t fc, const std::vector<uint16_t>& table, unsigned addr, unsigned qty) {
  std::vector<uint8_t> r{fc, static_cast<uint8_t>(2 * qty)};
  for (unsigned i = 0; i < qty; ++i) putBe16(r, table[addr + i]);
  return r;
}

int highestAddress(const pantilt::modbus::RegisterMap& m, Table t) {
  int hi = 0;
  auto bit = [&](const BitOutput& b) {
    if (b.table == t) hi = std::max(hi, int{b.address} + 1);
  };
  auto val = [&](const ValueInput& v, int n) {
    if (v.table == t) hi = std::max(hi, v.address + n);
  };
  for (const AxisRegisters* a : {&m.pan, &m.tilt}) {
    bit(a->enable);
    if (a->halt) bit(*a->halt);
    if (t == Table::HoldingRegister) {
      hi = std::max(hi, a->target + 2);
      if (a->velocity) hi = std::max(hi, *a->velocity + 2);
    }
    val(a->actual, 2);
    val(a->status, 1);
  }
  bit(m.fault_reset);
  return std::max(hi, 8);
}

// The head of `in` is an incomplete request (bytes are still to come).
bool partial(const std::vector<uint8_t>& in, bool tcp) {
  return !in.empty() && (tcp ? tcpFrame(in) : rtuFrame(in, false)).what == Framing::NeedMore;
}

int msUntil(std::chrono::steady_clock::time_point t, std::chrono::steady_clock::time_point now) {
  if (t <= now) return 0;
  return static_cast<int>(std::chrono::ceil<std::chrono::milliseconds>(t - now).count());
}

}  // namespace

struct PtuSimServer::Connection {
  int fd = -1;
  Link link = Link::Tcp;
  bool owns_fd = true;  // the pty master is closed by the destructor, never dropped
  bool dead = false;
  std::vector<uint8_t> in;   // received, not yet framed (at most kInCapacity)
  std::vector<uint8_t> out;  // replies not yet sent
  IoClock::time_point first_byte{}, last_byte{};
  IoClock::time_point last_active = IoClock::now();  // accepted or last byte received
  std::optional<IoClock::time_point> due;            // the head request's reply, delayed by fault injection
};

PtuSimServer::PtuSimServer(SimOptions options, const pantilt::Clock& clock)
    : options_(std::move(options)), clock_(clock), model_(options_.limits, options_.ringing), rng_(options_.seed) {
  const auto& m = options_.map;
  coils_.assign(static_cast<size_t>(highestAddress(m, Table::Coil)), 0);
  discrete_.assign(8, 0);
  holding_.assign(static_cast<size_t>(highestAddress(m, Table::HoldingRegister)), 0);
  input_.assign(static_cast<size_t>(highestAddress(m, Table::InputRegister)), 0);
  model_.reset(options_.start_pan_deg, options_.start_tilt_deg, clock_.now());
  MutexLock lock(mutex_);
  refreshLocked(clock_.now());
}

PtuSimServer::~PtuSimServer() {
  stop();
  for (const auto& c : conns_) {
    if (c->owns_fd) ::close(c->fd);
  }
  if (listen_fd_ >= 0) ::close(listen_fd_);
  if (pty_master_ >= 0) ::close(pty_master_);
  if (pty_slave_ >= 0) ::close(pty_slave_);
  if (tcp_) modbus_free(tcp_);  // not modbus_close(): the listening socket is closed above
}

Result<int, std::string> PtuSimServer::listenTcp(const std::string& host, int port) {
  using R = Result<int, std::string>;
  tcp_ = modbus_new_tcp(host.c_str(), port);
  if (!tcp_) return R::failure("modbus_new_tcp(" + host + "): " + modbus_strerror(errno));
  listen_fd_ = modbus_tcp_listen(tcp_, 4);
  if (listen_fd_ < 0) {
    return R::failure("listen on " + host + ":" + std::to_string(port) + ": " + modbus_strerror(errno));
  }
  ::fcntl(listen_fd_, F_SETFL, ::fcntl(listen_fd_, F_GETFL) | O_NONBLOCK);
  struct sockaddr_in addr {};
  socklen_t len = sizeof addr;
  if (::getsockname(listen_fd_, reinterpret_cast<struct sockaddr*>(&addr), &len) != 0) {
    return R::failure(std::string("getsockname: ") + std::strerror(errno));
  }
  return static_cast<int>(ntohs(addr.sin_port));
}

Result<std::string, std::string> PtuSimServer::openRtu() {
  using R = Result<std::string, std::string>;
  char name[256] = {0};
  struct termios raw {};
  cfmakeraw(&raw);
  cfsetspeed(&raw, B115200);
  if (::openpty(&pty_master_, &pty_slave_, name, &raw, nullptr) != 0) {
    return R::failure(std::string("openpty: ") + std::strerror(errno));
  }
  // The slave end stays open here too, so the master does not see a hang-up (EIO) each time a
  // Modbus master closes the port.
  ::fcntl(pty_master_, F_SETFD, FD_CLOEXEC);
  ::fcntl(pty_slave_, F_SETFD, FD_CLOEXEC);
  ::fcntl(pty_master_, F_SETFL, ::fcntl(pty_master_, F_GETFL) | O_NONBLOCK);
  auto c = std::make_unique<Connection>();
  c->fd = pty_master_;
  c->link = Link::Rtu;
  c->owns_fd = false;
  conns_.push_back(std::move(c));
  return std::string(name);
}

void PtuSimServer::adopt(int fd, Link link) {
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
  auto c = std::make_unique<Connection>();
  c->fd = fd;
  c->link = link;
  conns_.push_back(std::move(c));
}

size_t PtuSimServer::connections() const { return conns_.size(); }

void PtuSimServer::start() {
  stop_ = false;
  thread_ = std::thread([this] { run(stop_); });
}

void PtuSimServer::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void PtuSimServer::setFaults(const SimFaults& f) {
  MutexLock lock(mutex_);
  options_.faults = f;
}

void PtuSimServer::injectDriveFault(bool pan, bool tilt) {
  MutexLock lock(mutex_);
  faultLocked(pan, tilt, clock_.now());
}

SimStats PtuSimServer::stats() const {
  MutexLock lock(mutex_);
  return stats_;
}

sim::PtuSample PtuSimServer::sample() const {
  MutexLock lock(mutex_);
  return model_.at(clock_.now());
}

void PtuSimServer::faultLocked(bool pan, bool tilt, double now) {
  const sim::PtuSample s = model_.at(now);
  if (pan) fault_[0] = true;
  if (tilt) fault_[1] = true;
  model_.reset(s.pan_deg, s.tilt_deg, now);  // fault reaction: both axes stop
  refreshLocked(now);
}

void PtuSimServer::refreshLocked(double now) {
  const auto& m = options_.map;
  const sim::PtuSample s = model_.at(now);
  const bool reached = model_.targetReached(now);
  int i = 0;
  for (const AxisRegisters* a : {&m.pan, &m.tilt}) {
    const double deg = i == 0 ? s.pan_deg : s.tilt_deg;
    const auto counts = static_cast<int32_t>(std::lround(deg * a->counts_per_degree)) + a->zero_offset_counts;
    uint16_t* actual = a->actual.table == Table::InputRegister ? input_.data() : holding_.data();
    pantilt::modbus::putInt32(counts, actual + a->actual.address, m.word_order);
    const bool enabled = enabled_[i] && !fault_[i];
    uint16_t status = 0;
    auto set = [&](int bit, bool v) {
      if (v && bit >= 0 && bit < 16) status |= static_cast<uint16_t>(1u << bit);
    };
    set(m.bits.enabled, enabled);
    set(m.bits.moving, enabled && !reached);
    set(m.bits.reached, enabled && reached);
    set(m.bits.fault, fault_[i]);
    uint16_t* st = a->status.table == Table::InputRegister ? input_.data() : holding_.data();
    st[a->status.address] = status;
    ++i;
  }
}

double PtuSimServer::degrees(const AxisRegisters& a) const {
  const int32_t counts = pantilt::modbus::getInt32(holding_.data() + a.target, options_.map.word_order);
  return static_cast<double>(counts - a.zero_offset_counts) / a.counts_per_degree;
}

uint8_t PtuSimServer::checkTargetsLocked(const std::vector<uint16_t>& regs, int addr, int count, double now) {
  const auto& m = options_.map;
  const AxisRegisters* axes[2] = {&m.pan, &m.tilt};
  bool touched[2], outside[2] = {false, false};
  for (int i = 0; i < 2; ++i) touched[i] = addr < axes[i]->target + 2 && axes[i]->target < addr + count;
  // A drive in fault takes no set-point until the fault is reset.
  for (int i = 0; i < 2; ++i) {
    if (touched[i] && fault_[i]) return kDeviceFailure;
  }
  const auto& l = options_.limits;
  for (int i = 0; i < 2; ++i) {
    if (!touched[i]) continue;
    const AxisRegisters& a = *axes[i];
    const int32_t counts = pantilt::modbus::getInt32(regs.data() + a.target, m.word_order);
    const double deg = static_cast<double>(counts - a.zero_offset_counts) / a.counts_per_degree;
    const double lo = i == 0 ? l.pan_min_deg : l.tilt_min_deg, hi = i == 0 ? l.pan_max_deg : l.tilt_max_deg;
    const double half_count = 0.5 / std::fabs(a.counts_per_degree);  // the rounding of a limit to counts
    outside[i] = !(deg >= lo - half_count && deg <= hi + half_count);
  }
  if (!outside[0] && !outside[1]) return 0;
  // A set-point beyond the software limits: refused, and the drive faults (as a real one does).
  faultLocked(outside[0], outside[1], now);
  return kIllegalValue;
}

void PtuSimServer::applyWritesLocked(Table table, int addr, int count, double now) {
  auto touched = [&](Table t, int a, int n) { return t == table && a < addr + count && addr < a + n; };
  // Called under this function's lock (the analysis needs to be told so inside a lambda).
  auto bitValue = [&](const BitOutput& b) SACCADE_REQUIRES(mutex_) {
    return b.table == Table::Coil ? coils_[b.address] != 0 : holding_[b.address] != 0;
  };
  const auto& m = options_.map;
  const AxisRegisters* axes[2] = {&m.pan, &m.tilt};
  bool retarget = false;
  for (int i = 0; i < 2; ++i) {
    const AxisRegisters& a = *axes[i];
    if (touched(a.enable.table, a.enable.address, 1)) {
      const bool on = bitValue(a.enable);
      if (on != enabled_[i]) {
        // Power on holds the pose; power off engages the brake: either way the axis stops here.
        const sim::PtuSample s = model_.at(now);
        model_.reset(s.pan_deg, s.tilt_deg, now);
        enabled_[i] = on;
      }
    }
    if (a.halt && touched(a.halt->table, a.halt->address, 1)) {
      const bool h = bitValue(*a.halt);
      if (h && !halted_[i]) model_.stop(now);
      halted_[i] = h;
    }
    if (a.velocity && touched(Table::HoldingRegister, *a.velocity, 2)) {
      // An unsigned 32-bit profile velocity (counts/s), clamped to the drive's limit: 0xFFFFFFFF
      // was read as -1 and moved at 1 count/s, reported "moving" (issue 27).
      const auto v = static_cast<uint32_t>(pantilt::modbus::getInt32(holding_.data() + *a.velocity, m.word_order));
      const double dps = std::min(options_.limits.max_velocity_dps, v / std::fabs(a.counts_per_degree));
      if (dps > 0) {
        // PtuModel has one speed limit for both axes: the slower axis' setting wins.
        sim::PtuLimits l = model_.limits();
        l.max_velocity_dps = i == 0 ? dps : std::min(dps, l.max_velocity_dps);
        const bool moving = !model_.targetReached(now);
        const auto target = model_.target();
        const sim::PtuSample s = model_.at(now);
        model_ = sim::PtuModel(l, options_.ringing);
        model_.reset(s.pan_deg, s.tilt_deg, now);
        // A new profile velocity during a move: the move goes on to its target at the new speed.
        if (moving) model_.commandTarget(target.first, target.second, now);
      }
    }
    if (touched(Table::HoldingRegister, a.target, 2)) {
      retarget = true;
      const int32_t t = pantilt::modbus::getInt32(holding_.data() + a.target, m.word_order);
      const int64_t mag = std::llabs(static_cast<int64_t>(t));
      stats_.max_abs_target =
          static_cast<int32_t>(std::max<int64_t>(stats_.max_abs_target, std::min<int64_t>(mag, INT32_MAX)));
    }
  }
  if (touched(m.fault_reset.table, m.fault_reset.address, 1) && bitValue(m.fault_reset)) {
    fault_[0] = fault_[1] = false;
    if (m.fault_reset.table == Table::Coil) {
      coils_[m.fault_reset.address] = 0;
    } else {
      holding_[m.fault_reset.address] = 0;
    }
  }
  if (retarget) {
    const sim::PtuSample s = model_.at(now);
    const bool can[2] = {enabled_[0] && !halted_[0] && !fault_[0], enabled_[1] && !halted_[1] && !fault_[1]};
    if (can[0] || can[1]) {
      model_.commandTarget(can[0] ? degrees(m.pan) : s.pan_deg, can[1] ? degrees(m.tilt) : s.tilt_deg, now);
      ++stats_.set_points;
    }
  }
  refreshLocked(now);
}

// The checks in the order of the Modbus Application Protocol (sec. 6, figure 9 and the state
// diagrams): function code (exception 1), quantity and byte count (3), address range (2), then
// the drive's own refusal (3: a target outside the limits; 4: a target for an axis in fault).
std::vector<uint8_t> PtuSimServer::executeLocked(const uint8_t* pdu, size_t n, bool broadcast, double now) {
  const uint8_t fc = pdu[0];
  auto refuse = [&](uint8_t code) SACCADE_REQUIRES(mutex_) {
    ++stats_.refused;
    return exceptionPdu(fc, code);
  };
  switch (fc) {
    case 0x01:
    case 0x02:
    case 0x03:
    case 0x04: {
      if (n != 5) return refuse(kIllegalValue);
      const unsigned addr = be16(pdu + 1), qty = be16(pdu + 3);
      const bool bits = fc <= 0x02;
      if (qty < 1 || qty > (bits ? 2000u : 125u)) return refuse(kIllegalValue);
      const size_t size = fc == 0x01   ? coils_.size()
                          : fc == 0x02 ? discrete_.size()
                          : fc == 0x03 ? holding_.size()
                                       : input_.size();
      if (addr + qty > size) return refuse(kIllegalAddress);
      if (broadcast) return {};
      if (fc == 0x01) return readBitsPdu(fc, coils_, addr, qty);
      if (fc == 0x02) return readBitsPdu(fc, discrete_, addr, qty);
      return readRegistersPdu(fc, fc == 0x03 ? holding_ : input_, addr, qty);
    }
    case 0x05: {
      if (n != 5) return refuse(kIllegalValue);
      const unsigned addr = be16(pdu + 1), value = be16(pdu + 3);
      if (value != 0x0000 && value != 0xFF00) return refuse(kIllegalValue);
      if (addr >= coils_.size()) return refuse(kIllegalAddress);
      coils_[addr] = value ? 1 : 0;
      applyWritesLocked(Table::Coil, static_cast<int>(addr), 1, now);
      return std::vector<uint8_t>(pdu, pdu + n);
    }
    case 0x06: {
      if (n != 5) return refuse(kIllegalValue);
      const unsigned addr = be16(pdu + 1);
      if (addr >= holding_.size()) return refuse(kIllegalAddress);
      std::vector<uint16_t> regs = holding_;
      regs[addr] = be16(pdu + 3);
      if (const uint8_t e = writeHoldingLocked(regs, addr, 1, now)) return refuse(e);
      return std::vector<uint8_t>(pdu, pdu + n);
    }
    case 0x0F: {
      if (n < 6) return refuse(kIllegalValue);
      const unsigned addr = be16(pdu + 1), qty = be16(pdu + 3), bytes = pdu[5];
      if (qty < 1 || qty > 0x7B0 || bytes != (qty + 7) / 8 || n != 6 + bytes) return refuse(kIllegalValue);
      if (addr + qty > coils_.size()) return refuse(kIllegalAddress);
      for (unsigned i = 0; i < qty; ++i) coils_[addr + i] = (pdu[6 + i / 8] >> (i % 8)) & 1;
      applyWritesLocked(Table::Coil, static_cast<int>(addr), static_cast<int>(qty), now);
      return std::vector<uint8_t>(pdu, pdu + 5);
    }
    case 0x10: {
      if (n < 6) return refuse(kIllegalValue);
      const unsigned addr = be16(pdu + 1), qty = be16(pdu + 3), bytes = pdu[5];
      if (qty < 1 || qty > 123 || bytes != 2 * qty || n != 6 + bytes) return refuse(kIllegalValue);
      if (addr + qty > holding_.size()) return refuse(kIllegalAddress);
      std::vector<uint16_t> regs = holding_;
      for (unsigned i = 0; i < qty; ++i) regs[addr + i] = be16(pdu + 6 + 2 * i);
      if (const uint8_t e = writeHoldingLocked(regs, addr, qty, now)) return refuse(e);
      return std::vector<uint8_t>(pdu, pdu + 5);
    }
    case 0x17: {  // read/write multiple registers: the write first, then the read
      if (n < 10) return refuse(kIllegalValue);
      const unsigned raddr = be16(pdu + 1), rqty = be16(pdu + 3), waddr = be16(pdu + 5), wqty = be16(pdu + 7);
      const unsigned bytes = pdu[9];
      if (rqty < 1 || rqty > 125 || wqty < 1 || wqty > 121 || bytes != 2 * wqty || n != 10 + bytes) {
        return refuse(kIllegalValue);
      }
      if (raddr + rqty > holding_.size() || waddr + wqty > holding_.size()) return refuse(kIllegalAddress);
      std::vector<uint16_t> regs = holding_;
      for (unsigned i = 0; i < wqty; ++i) regs[waddr + i] = be16(pdu + 10 + 2 * i);
      if (const uint8_t e = writeHoldingLocked(regs, waddr, wqty, now)) return refuse(e);
      if (broadcast) return {};
      return readRegistersPdu(fc, holding_, raddr, rqty);
    }
    default:
      return refuse(kIllegalFunction);  // exception codes (0x80..) and what this drive lacks
  }
}

// Writes `regs` (a copy of the holding registers with the request's values) if the drive takes
// them: 0, or the exception code.
uint8_t PtuSimServer::writeHoldingLocked(std::vector<uint16_t>& regs, unsigned addr, unsigned qty, double now) {
  if (const uint8_t e = checkTargetsLocked(regs, static_cast<int>(addr), static_cast<int>(qty), now)) return e;
  holding_.swap(regs);
  applyWritesLocked(Table::HoldingRegister, static_cast<int>(addr), static_cast<int>(qty), now);
  return 0;
}

std::optional<std::vector<uint8_t>> PtuSimServer::handleLocked(const uint8_t* pdu, size_t n, bool broadcast,
                                                               bool* corrupt) {
  *corrupt = false;
  ++stats_.requests;
  const SimFaults& f = options_.faults;
  std::uniform_real_distribution<double> pct(0.0, 100.0);
  if (f.drop_percent > 0 && pct(rng_) < f.drop_percent) {
    ++stats_.dropped;
    return std::nullopt;
  }
  if (f.exception_code > 0 && stats_.requests % static_cast<uint64_t>(std::max(1, f.exception_every)) == 0) {
    ++stats_.exceptions;
    return exceptionPdu(pdu[0], static_cast<uint8_t>(f.exception_code));
  }
  const double now = clock_.now();
  refreshLocked(now);
  std::vector<uint8_t> reply = executeLocked(pdu, n, broadcast, now);
  if (!broadcast && f.corrupt_percent > 0 && pct(rng_) < f.corrupt_percent) {
    *corrupt = true;
    ++stats_.corrupted;
  }
  return reply;
}

void PtuSimServer::serveFrame(Connection& c, size_t length) {
  const uint8_t* p = c.in.data();
  const bool tcp = c.link == Link::Tcp;
  // TCP: the unit identifier is this drive's slave id, 0xFF or 0 (both "the device at this IP
  // address" per the TCP implementation guide); RTU: the address is ours or 0, the broadcast
  // (executed, never answered). Others are for another device: a drive, not a gateway, says
  // nothing (a gateway would answer exception 0x0B).
  const uint8_t unit = tcp ? p[6] : p[0];
  const auto id = static_cast<uint8_t>(options_.slave_id);
  const bool broadcast = !tcp && unit == 0;
  const bool ours = unit == id || broadcast || (tcp && (unit == 0xFF || unit == 0));
  const uint8_t* pdu = p + (tcp ? 7 : 1);
  const size_t n = length - (tcp ? 7 : 3);
  MutexLock lock(mutex_);
  if (!ours) {
    ++stats_.other_unit;
    return;
  }
  bool corrupt = false;
  const auto reply = handleLocked(pdu, n, broadcast, &corrupt);
  if (!reply || broadcast) return;
  std::vector<uint8_t> adu;
  if (tcp) {
    adu = {p[0], p[1], 0, 0};
    putBe16(adu, static_cast<unsigned>(reply->size() + 1));
    adu.push_back(unit);
    adu.insert(adu.end(), reply->begin(), reply->end());
    // TCP has no checksum of its own: a bit of the transaction identifier, so the master sees a
    // reply to no request of its own.
    if (corrupt) adu[1] ^= 0x10;
  } else {
    adu.push_back(unit);
    adu.insert(adu.end(), reply->begin(), reply->end());
    const uint16_t crc = crc16(adu.data(), adu.size());
    adu.push_back(static_cast<uint8_t>(crc & 0xFF));
    adu.push_back(static_cast<uint8_t>(crc >> 8));
    if (corrupt) adu.back() ^= 0x10;  // a bit of the CRC: the master sees a CRC error
  }
  c.out.insert(c.out.end(), adu.begin(), adu.end());
  ++stats_.replies;
}

// Frames and serves what connection `c` has received, in order; stops at a partial frame, at a
// delayed reply that is not due yet, or while too many reply bytes wait for the client to read.
bool PtuSimServer::serveBuffered(Connection& c, IoClock::time_point now) {
  bool progress = false;
  while (!c.dead && !c.in.empty() && c.out.size() < kOutHighWater) {
    const bool silence = c.link == Link::Rtu && now - c.last_byte >= std::chrono::milliseconds(options_.rtu_gap_ms);
    const Framed f = c.link == Link::Tcp ? tcpFrame(c.in) : rtuFrame(c.in, silence);
    if (f.what == Framing::NeedMore) break;
    progress = true;
    if (f.what == Framing::Malformed) {
      MutexLock lock(mutex_);
      ++stats_.bad_frames;
      if (c.link == Link::Tcp) {
        c.dead = true;  // a length we cannot trust: no way to find the next frame
        ++stats_.clients_dropped;
        break;
      }
      c.in.clear();  // RTU: garbage or a CRC error; the next frame starts after a silence
      continue;
    }
    if (f.what == Framing::Frame) {
      int delay_ms = 0;
      {
        MutexLock lock(mutex_);
        delay_ms = options_.faults.delay_ms;
      }
      if (delay_ms > 0) {
        if (!c.due) c.due = now + std::chrono::milliseconds(delay_ms);
        if (now < *c.due) break;
        c.due.reset();
      }
      serveFrame(c, f.bytes);
    } else {
      MutexLock lock(mutex_);
      ++stats_.not_modbus;
    }
    c.in.erase(c.in.begin(), c.in.begin() + static_cast<long>(f.bytes));
    c.first_byte = now;  // what is left is the start of the next request
  }
  return progress;
}

void PtuSimServer::receive(Connection& c, IoClock::time_point now) {
  if (c.link == Link::Rtu && !c.in.empty() && now - c.last_byte >= std::chrono::milliseconds(options_.rtu_gap_ms)) {
    serveBuffered(c, now);  // a silence ended what came before
  }
  const size_t room = kInCapacity - std::min(kInCapacity, c.in.size());
  if (room == 0) return;
  uint8_t buf[kInCapacity];
  const ssize_t n = ::read(c.fd, buf, room);
  if (n > 0) {
    if (c.in.empty()) c.first_byte = now;
    c.in.insert(c.in.end(), buf, buf + n);
    c.last_byte = c.last_active = now;
  } else if (n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
    if (c.owns_fd) c.dead = true;  // EOF or reset; the pty master stays (its slave is held open)
  }
}

void PtuSimServer::send(Connection& c) {
  while (!c.out.empty() && !c.dead) {
    const ssize_t n = c.link == Link::Tcp ? ::send(c.fd, c.out.data(), c.out.size(), MSG_NOSIGNAL | MSG_DONTWAIT)
                                          : ::write(c.fd, c.out.data(), c.out.size());
    if (n > 0) {
      c.out.erase(c.out.begin(), c.out.begin() + n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      // A serial line does not wait for a listener: what the master does not read is lost.
      if (c.link == Link::Rtu) c.out.clear();
      return;
    }
    if (c.owns_fd) c.dead = true;
    c.out.clear();
    return;
  }
}

void PtuSimServer::accept() {
  for (int i = 0; i < 16; ++i) {
    const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK);
    if (fd < 0) return;
    const auto tcp =
        std::count_if(conns_.begin(), conns_.end(), [](const auto& c) { return c->link == Link::Tcp && !c->dead; });
    MutexLock lock(mutex_);
    if (tcp >= options_.max_clients) {
      ::close(fd);  // as many clients as the drive serves: this one is refused
      ++stats_.clients_dropped;
      continue;
    }
    const int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    auto c = std::make_unique<Connection>();
    c->fd = fd;
    conns_.push_back(std::move(c));
    ++stats_.tcp_clients;
  }
}

bool PtuSimServer::serveOnce(int timeout_ms) {
  std::vector<struct pollfd> fds;
  fds.reserve(conns_.size() + 1);
  int wait = std::max(0, timeout_ms);
  const IoClock::time_point before = IoClock::now();
  for (const auto& c : conns_) {
    short events = 0;
    if (c->in.size() < kInCapacity) events |= POLLIN;
    if (!c->out.empty()) events |= POLLOUT;
    fds.push_back({c->fd, events, 0});
    if (c->due) wait = std::min(wait, msUntil(*c->due, before));
    if (!c->due && partial(c->in, c->link == Link::Tcp)) {
      const auto end = c->link == Link::Rtu ? c->last_byte + std::chrono::milliseconds(options_.rtu_gap_ms)
                                            : c->first_byte + std::chrono::milliseconds(options_.frame_timeout_ms);
      wait = std::min(wait, msUntil(end, before));
    }
  }
  const size_t polled = conns_.size();
  if (listen_fd_ >= 0) fds.push_back({listen_fd_, POLLIN, 0});
  const int ready = ::poll(fds.data(), fds.size(), wait);
  const IoClock::time_point now = IoClock::now();
  bool progress = ready > 0;
  for (size_t i = 0; i < polled; ++i) {
    Connection& c = *conns_[i];
    if (fds[i].revents & (POLLIN | POLLHUP | POLLERR)) receive(c, now);
  }
  if (listen_fd_ >= 0 && (fds.back().revents & POLLIN)) accept();
  for (const auto& c : conns_) {
    if (serveBuffered(*c, now)) progress = true;
    send(*c);
    if (c->link == Link::Tcp && !c->dead && !c->due && partial(c->in, true) &&
        now - c->first_byte > std::chrono::milliseconds(options_.frame_timeout_ms)) {
      c->dead = true;  // a request that does not come to an end holds a connection for nothing
      MutexLock lock(mutex_);
      ++stats_.clients_dropped;
    }
    if (c->link == Link::Tcp && !c->dead && !c->due && c->in.empty() && c->out.empty() &&
        now - c->last_active > std::chrono::milliseconds(options_.idle_timeout_ms)) {
      c->dead = true;  // idle: its slot goes to a master that talks
      MutexLock lock(mutex_);
      ++stats_.clients_dropped;
    }
  }
  const auto dead = std::remove_if(conns_.begin(), conns_.end(), [](const auto& c) {
    if (c->dead && c->owns_fd) ::close(c->fd);
    return c->dead;
  });
  if (dead != conns_.end()) progress = true;
  conns_.erase(dead, conns_.end());
  return progress;
}

void PtuSimServer::run(const std::atomic<bool>& stop) {
  while (!stop) serveOnce(20);
}

}  // namespace saccade::ptusim
