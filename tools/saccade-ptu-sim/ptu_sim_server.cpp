#include "ptu_sim_server.h"

#include <fcntl.h>
#include <modbus.h>
#include <poll.h>
#include <pty.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <netinet/in.h>

namespace saccade::ptusim {

using pantilt::modbus::AxisRegisters;
using pantilt::modbus::BitOutput;
using pantilt::modbus::Table;
using pantilt::modbus::ValueInput;

namespace {

uint16_t be16(const uint8_t* p) { return static_cast<uint16_t>(p[0] << 8 | p[1]); }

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

}  // namespace

PtuSimServer::PtuSimServer(SimOptions options, const pantilt::Clock& clock)
    : options_(std::move(options)),
      clock_(clock),
      model_(options_.limits, options_.ringing),
      rng_(options_.seed) {
  const auto& m = options_.map;
  mapping_ = modbus_mapping_new(highestAddress(m, Table::Coil), 8,
                                highestAddress(m, Table::HoldingRegister),
                                highestAddress(m, Table::InputRegister));
  model_.reset(options_.start_pan_deg, options_.start_tilt_deg, clock_.now());
  std::lock_guard lock(mutex_);
  refreshLocked(clock_.now());
}

PtuSimServer::~PtuSimServer() {
  stop();
  for (int fd : clients_) ::close(fd);
  if (listen_fd_ >= 0) ::close(listen_fd_);
  if (pty_master_ >= 0) ::close(pty_master_);
  if (pty_slave_ >= 0) ::close(pty_slave_);
  // modbus_close() is not used: the sockets are ours, and for RTU it would tcsetattr() the pty
  // with a termios it never read.
  if (tcp_) modbus_free(tcp_);
  if (rtu_) modbus_free(rtu_);
  if (mapping_) modbus_mapping_free(mapping_);
}

Result<int, std::string> PtuSimServer::listenTcp(const std::string& host, int port) {
  using R = Result<int, std::string>;
  tcp_ = modbus_new_tcp(host.c_str(), port);
  if (!tcp_) return R::failure("modbus_new_tcp(" + host + "): " + modbus_strerror(errno));
  listen_fd_ = modbus_tcp_listen(tcp_, 4);
  if (listen_fd_ < 0) {
    return R::failure("listen on " + host + ":" + std::to_string(port) + ": " + modbus_strerror(errno));
  }
  struct sockaddr_in addr{};
  socklen_t len = sizeof addr;
  if (::getsockname(listen_fd_, reinterpret_cast<struct sockaddr*>(&addr), &len) != 0) {
    return R::failure(std::string("getsockname: ") + std::strerror(errno));
  }
  return static_cast<int>(ntohs(addr.sin_port));
}

Result<std::string, std::string> PtuSimServer::openRtu() {
  using R = Result<std::string, std::string>;
  char name[256] = {0};
  struct termios raw{};
  cfmakeraw(&raw);
  cfsetspeed(&raw, B115200);
  if (::openpty(&pty_master_, &pty_slave_, name, &raw, nullptr) != 0) {
    return R::failure(std::string("openpty: ") + std::strerror(errno));
  }
  // The slave end stays open here too, so the master does not see a hang-up (EIO) each time a
  // Modbus master closes the port.
  ::fcntl(pty_master_, F_SETFD, FD_CLOEXEC);
  ::fcntl(pty_slave_, F_SETFD, FD_CLOEXEC);
  rtu_ = modbus_new_rtu(name, 115200, 'N', 8, 1);
  if (!rtu_) return R::failure(std::string("modbus_new_rtu: ") + modbus_strerror(errno));
  modbus_set_slave(rtu_, options_.slave_id);
  return std::string(name);
}

void PtuSimServer::start() {
  stop_ = false;
  thread_ = std::thread([this] { run(stop_); });
}

void PtuSimServer::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void PtuSimServer::setFaults(const SimFaults& f) {
  std::lock_guard lock(mutex_);
  options_.faults = f;
}

void PtuSimServer::injectDriveFault(bool pan, bool tilt) {
  std::lock_guard lock(mutex_);
  const double now = clock_.now();
  const sim::PtuSample s = model_.at(now);
  if (pan) fault_[0] = true;
  if (tilt) fault_[1] = true;
  model_.reset(s.pan_deg, s.tilt_deg, now);  // fault reaction: both axes stop
  refreshLocked(now);
}

SimStats PtuSimServer::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

sim::PtuSample PtuSimServer::sample() const {
  std::lock_guard lock(mutex_);
  return model_.at(clock_.now());
}

void PtuSimServer::refreshLocked(double now) {
  const auto& m = options_.map;
  const sim::PtuSample s = model_.at(now);
  const bool reached = model_.targetReached(now);
  int i = 0;
  for (const AxisRegisters* a : {&m.pan, &m.tilt}) {
    const double deg = i == 0 ? s.pan_deg : s.tilt_deg;
    const auto counts = static_cast<int32_t>(std::lround(deg * a->counts_per_degree)) + a->zero_offset_counts;
    uint16_t* actual = a->actual.table == Table::InputRegister ? mapping_->tab_input_registers
                                                               : mapping_->tab_registers;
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
    uint16_t* st = a->status.table == Table::InputRegister ? mapping_->tab_input_registers
                                                           : mapping_->tab_registers;
    st[a->status.address] = status;
    ++i;
  }
}

double PtuSimServer::degrees(const AxisRegisters& a, bool pan) const {
  (void)pan;
  const int32_t counts = pantilt::modbus::getInt32(mapping_->tab_registers + a.target, options_.map.word_order);
  return static_cast<double>(counts - a.zero_offset_counts) / a.counts_per_degree;
}

void PtuSimServer::applyWritesLocked(const uint8_t* q, int hdr, double now) {
  const uint8_t fc = q[hdr];
  Table table;
  int addr = 0, count = 0;
  switch (fc) {
    case 0x05: table = Table::Coil; addr = be16(q + hdr + 1); count = 1; break;
    case 0x0F: table = Table::Coil; addr = be16(q + hdr + 1); count = be16(q + hdr + 3); break;
    case 0x06: table = Table::HoldingRegister; addr = be16(q + hdr + 1); count = 1; break;
    case 0x10: table = Table::HoldingRegister; addr = be16(q + hdr + 1); count = be16(q + hdr + 3); break;
    case 0x17: table = Table::HoldingRegister; addr = be16(q + hdr + 5); count = be16(q + hdr + 7); break;
    default: return;  // reads change nothing
  }
  auto touched = [&](Table t, int a, int n) { return t == table && a < addr + count && addr < a + n; };
  auto bitValue = [&](const BitOutput& b) {
    return b.table == Table::Coil ? mapping_->tab_bits[b.address] != 0
                                  : mapping_->tab_registers[b.address] != 0;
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
      const int32_t v = pantilt::modbus::getInt32(mapping_->tab_registers + *a.velocity, m.word_order);
      const double dps = std::fabs(v / a.counts_per_degree);
      if (dps > 0) {
        // PtuModel has one speed limit for both axes: the slower axis' setting wins.
        sim::PtuLimits l = model_.limits();
        l.max_velocity_dps = i == 0 ? dps : std::min(dps, l.max_velocity_dps);
        const sim::PtuSample s = model_.at(now);
        model_ = sim::PtuModel(l, options_.ringing);
        model_.reset(s.pan_deg, s.tilt_deg, now);
      }
    }
    if (touched(Table::HoldingRegister, a.target, 2)) {
      retarget = true;
      const int32_t t = pantilt::modbus::getInt32(mapping_->tab_registers + a.target, m.word_order);
      const int64_t mag = std::llabs(static_cast<int64_t>(t));
      stats_.max_abs_target = static_cast<int32_t>(std::max<int64_t>(stats_.max_abs_target, std::min<int64_t>(mag, INT32_MAX)));
    }
  }
  if (touched(m.fault_reset.table, m.fault_reset.address, 1) && bitValue(m.fault_reset)) {
    fault_[0] = fault_[1] = false;
    if (m.fault_reset.table == Table::Coil) {
      mapping_->tab_bits[m.fault_reset.address] = 0;
    } else {
      mapping_->tab_registers[m.fault_reset.address] = 0;
    }
  }
  if (retarget) {
    const sim::PtuSample s = model_.at(now);
    const bool can[2] = {enabled_[0] && !halted_[0] && !fault_[0], enabled_[1] && !halted_[1] && !fault_[1]};
    if (can[0] || can[1]) {
      model_.commandTarget(can[0] ? degrees(m.pan, true) : s.pan_deg,
                           can[1] ? degrees(m.tilt, false) : s.tilt_deg, now);
      ++stats_.set_points;
    }
  }
  refreshLocked(now);
}

bool PtuSimServer::replyLocked(modbus_t* ctx, const uint8_t* query, int length, int fd) {
  std::uniform_real_distribution<double> pct(0.0, 100.0);
  if (options_.faults.corrupt_percent > 0 && pct(rng_) < options_.faults.corrupt_percent) {
    // Let libmodbus build the reply into a socketpair, flip one bit, and send that instead.
    int sp[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sp) == 0) {
      modbus_set_socket(ctx, sp[1]);
      const int n = modbus_reply(ctx, query, length, mapping_);
      modbus_set_socket(ctx, fd);
      uint8_t buf[512];
      const ssize_t got = n > 0 ? ::recv(sp[0], buf, sizeof buf, MSG_DONTWAIT) : -1;
      ::close(sp[0]);
      ::close(sp[1]);
      if (got > 0) {
        // RTU: a bit of the CRC, so the master sees a CRC error; TCP has no checksum of its own:
        // the MBAP transaction identifier, so the master sees a reply to no request of its own.
        buf[ctx == rtu_ ? got - 1 : std::min<ssize_t>(1, got - 1)] ^= 0x10;
        ++stats_.corrupted;
        return ::write(fd, buf, static_cast<size_t>(got)) == got;
      }
    }
  }
  modbus_set_socket(ctx, fd);
  return modbus_reply(ctx, query, length, mapping_) != -1;
}

void PtuSimServer::serveOne(modbus_t* ctx, int fd, bool* closed) {
  *closed = false;
  uint8_t query[MODBUS_TCP_MAX_ADU_LENGTH];
  modbus_set_socket(ctx, fd);
  const int rc = modbus_receive(ctx, query);
  if (rc == 0) return;  // RTU: a request for another slave
  if (rc < 0) {
    std::lock_guard lock(mutex_);
    if (ctx == tcp_) {
      *closed = true;  // EOF, reset, or a broken stream we cannot resynchronise
      if (errno != ECONNRESET) ++stats_.bad_frames;
    } else {
      ++stats_.bad_frames;
      modbus_flush(ctx);
    }
    return;
  }
  SimFaults f;
  {
    std::lock_guard lock(mutex_);
    ++stats_.requests;
    f = options_.faults;
    std::uniform_real_distribution<double> pct(0.0, 100.0);
    if (f.drop_percent > 0 && pct(rng_) < f.drop_percent) {
      ++stats_.dropped;
      return;
    }
    if (f.exception_code > 0 && stats_.requests % static_cast<uint64_t>(std::max(1, f.exception_every)) == 0) {
      ++stats_.exceptions;
      modbus_reply_exception(ctx, query, static_cast<unsigned>(f.exception_code));
      return;
    }
  }
  if (f.delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(f.delay_ms));
  std::lock_guard lock(mutex_);
  const double now = clock_.now();
  refreshLocked(now);
  if (replyLocked(ctx, query, rc, fd)) ++stats_.replies;
  applyWritesLocked(query, modbus_get_header_length(ctx), now);
}

void PtuSimServer::run(const std::atomic<bool>& stop) {
  std::vector<struct pollfd> fds;
  while (!stop) {
    fds.clear();
    if (listen_fd_ >= 0) fds.push_back({listen_fd_, POLLIN, 0});
    if (pty_master_ >= 0) fds.push_back({pty_master_, POLLIN, 0});
    for (int c : clients_) fds.push_back({c, POLLIN, 0});
    const int n = ::poll(fds.data(), fds.size(), 20);
    if (n <= 0) continue;
    for (const auto& p : fds) {
      if (!(p.revents & (POLLIN | POLLHUP | POLLERR))) continue;
      if (p.fd == listen_fd_) {
        const int c = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
        if (c >= 0) {
          clients_.push_back(c);
          std::lock_guard lock(mutex_);
          ++stats_.tcp_clients;
        }
      } else if (p.fd == pty_master_) {
        bool closed = false;
        serveOne(rtu_, pty_master_, &closed);
      } else {
        bool closed = false;
        serveOne(tcp_, p.fd, &closed);
        if (closed) {
          ::close(p.fd);
          clients_.erase(std::find(clients_.begin(), clients_.end(), p.fd));
        }
      }
    }
  }
}

}  // namespace saccade::ptusim
