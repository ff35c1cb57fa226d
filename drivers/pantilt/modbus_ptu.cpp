#include "pantilt/modbus_ptu.h"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <thread>

#include <modbus.h>
#include <spdlog/spdlog.h>

namespace saccade::pantilt {

using modbus::Table;

namespace {

PtuStatus ok() { return Done{}; }

// The link itself is gone (not a garbled or late reply): the connection or the serial device must
// be opened again before it can carry a request.
bool linkLost(int err) {
  return err == ECONNRESET || err == EPIPE || err == EBADF || err == ENOTCONN || err == ECONNREFUSED ||
         err == ECONNABORTED || err == EHOSTUNREACH || err == ENETUNREACH || err == ENETDOWN || err == ENODEV ||
         err == ENXIO || err == EIO;
}

// Answered by sending the same frame again, within the one transaction: a timeout, a garbled or
// foreign reply, a serial I/O error. A connection that was reset or closed (ECONNRESET, EPIPE) is
// not: it needs a new connection, which is recover()'s (the engine's recovery policy asks for it).
bool retryable(int err) {
  return err == ETIMEDOUT || err == EMBBADCRC || err == EMBBADDATA || err == EMBBADSLAVE || err == EMBMDATA ||
         err == EIO;
}

int32_t toCounts(const modbus::AxisRegisters& a, double deg) {
  return static_cast<int32_t>(std::lround(deg * a.counts_per_degree)) + a.zero_offset_counts;
}

double toDeg(const modbus::AxisRegisters& a, int32_t counts) {
  return static_cast<double>(counts - a.zero_offset_counts) / a.counts_per_degree;
}

}  // namespace

ModbusPtu::ModbusPtu(ModbusPtuConfig config, PtuLimits limits, const Clock& clock)
    : PtuBase(limits),
      config_(std::move(config)),
      clock_(clock),
      where_(config_.link.kind == ModbusLinkConfig::Kind::Rtu
                 ? "Modbus RTU " + config_.link.device
                 : "Modbus TCP " + config_.link.host + ":" + std::to_string(config_.link.port)) {}

ModbusPtu::~ModbusPtu() { cleanup(); }

template <typename Op>
PtuStatus ModbusPtu::transact(const char* axis, const char* function, uint16_t address, int count, Op op) {
  char head[160];
  std::snprintf(head, sizeof head, "%s: %s %u x%d (slave %d)", axis, function, address, count, config_.link.slave_id);
  if (link_lost_ || !ctx_) {
    // Not sent: the link failed before and has not been re-opened (recover() or activate() do).
    return PtuStatus::failure(
        {PtuErrorCode::Link,
         where_ + ": link lost: " + head + ": not sent (" + link_lost_why_ + "; recover() re-opens the link)", 0});
  }
  const int tries = 1 + std::max(0, config_.link.retries);
  if (dirty_) {
    // Replies that came too late for an earlier request have arrived by now: discard them.
    modbus_flush(ctx_);
    dirty_ = false;
  }
  int err = 0;
  bool timed_out = false;
  int attempt = 1;
  for (;; ++attempt) {
    if (attempt > 1) ++counters_.retries;
    errno = 0;
    if (op() != -1) return ok();
    err = errno;
    if (err == ETIMEDOUT) {
      ++counters_.timeouts;
      timed_out = true;
      // A late reply must not be taken for the answer to the next request: RTU frames carry no
      // transaction id. Give it the response time to arrive, then discard it.
      std::this_thread::sleep_for(std::chrono::milliseconds(config_.link.response_timeout_ms));
    }
    if (!retryable(err) || attempt == tries) break;
    modbus_flush(ctx_);
  }
  if (retryable(err)) {
    modbus_flush(ctx_);
    dirty_ = true;
  }
  const bool exception = err > MODBUS_ENOBASE && err < MODBUS_ENOBASE + MODBUS_EXCEPTION_MAX;
  // An exception is the drive refusing one request; anything else (CRC, framing, a reply from
  // another slave, I/O errors) is a link that cannot be relied on.
  PtuErrorCode code = exception ? PtuErrorCode::Protocol : PtuErrorCode::Link;
  // A slow device shows first as a timeout, then as late replies to earlier requests.
  if (timed_out) code = PtuErrorCode::Timeout;
  const bool lost = linkLost(err);
  std::string ctx;
  if (lost) {
    ctx = where_ + ": link lost: ";
  } else if (code != PtuErrorCode::Protocol) {
    ctx = where_ + ": ";
  }
  ctx += std::string(head) + ": " + modbus_strerror(err);
  if (timed_out && err != ETIMEDOUT) ctx += " (after timeouts)";
  if (attempt > 1) ctx += " after " + std::to_string(attempt) + " tries";
  if (lost) {
    // Not used again until recover() or activate() re-opens it; its descriptor is freed now.
    link_lost_ = true;
    link_lost_why_ = modbus_strerror(err);
    closeLink();
  }
  // Timeouts were counted per try above; fail() counts the error once more by its kind.
  if (code == PtuErrorCode::Timeout && counters_.timeouts > 0) --counters_.timeouts;
  return PtuStatus::failure({code, ctx, err < MODBUS_ENOBASE ? err : 0});
}

PtuStatus ModbusPtu::writeBit(const char* axis, modbus::BitOutput out, bool value) {
  if (out.table == Table::Coil) {
    return transact(axis, "write coil", out.address, 1,
                    [&] { return modbus_write_bit(ctx_, out.address, value ? 1 : 0); });
  }
  return transact(axis, "write holding register", out.address, 1,
                  [&] { return modbus_write_register(ctx_, out.address, value ? 1 : 0); });
}

PtuStatus ModbusPtu::writeInt32(const char* axis, uint16_t address, int32_t value) {
  uint16_t regs[2];
  modbus::putInt32(value, regs, config_.registers.word_order);
  return transact(axis, "write holding registers", address, 2,
                  [&] { return modbus_write_registers(ctx_, address, 2, regs); });
}

PtuStatus ModbusPtu::readInt32(const char* axis, modbus::ValueInput in, int32_t* value) {
  uint16_t regs[2] = {0, 0};
  const bool input = in.table == Table::InputRegister;
  auto r = transact(axis, input ? "read input registers" : "read holding registers", in.address, 2, [&] {
    const int rc = input ? modbus_read_input_registers(ctx_, in.address, 2, regs)
                         : modbus_read_registers(ctx_, in.address, 2, regs);
    if (rc != -1 && rc != 2) errno = EMBBADDATA;
    return rc == 2 ? rc : -1;
  });
  if (r) *value = modbus::getInt32(regs, config_.registers.word_order);
  return r;
}

PtuStatus ModbusPtu::readWord(const char* axis, modbus::ValueInput in, uint16_t* value) {
  const bool input = in.table == Table::InputRegister;
  return transact(axis, input ? "read input registers" : "read holding registers", in.address, 1, [&] {
    const int rc = input ? modbus_read_input_registers(ctx_, in.address, 1, value)
                         : modbus_read_registers(ctx_, in.address, 1, value);
    if (rc != -1 && rc != 1) errno = EMBBADDATA;
    return rc == 1 ? rc : -1;
  });
}

Result<ModbusPtu::Status, PtuError> ModbusPtu::readStatus() {
  using R = Result<Status, PtuError>;
  Status s;
  const auto& m = config_.registers;
  if (m.pan.status.table == m.tilt.status.table && m.tilt.status.address == m.pan.status.address + 1) {
    // Adjacent status words: one request for both axes.
    uint16_t regs[2] = {0, 0};
    const bool input = m.pan.status.table == Table::InputRegister;
    auto r =
        transact("pan+tilt", input ? "read input registers" : "read holding registers", m.pan.status.address, 2, [&] {
          const int rc = input ? modbus_read_input_registers(ctx_, m.pan.status.address, 2, regs)
                               : modbus_read_registers(ctx_, m.pan.status.address, 2, regs);
          if (rc != -1 && rc != 2) errno = EMBBADDATA;
          return rc == 2 ? rc : -1;
        });
    if (!r) return R::failure(r.error());
    s.pan = regs[0];
    s.tilt = regs[1];
  } else {
    if (auto r = readWord("pan", m.pan.status, &s.pan); !r) return R::failure(r.error());
    if (auto r = readWord("tilt", m.tilt.status, &s.tilt); !r) return R::failure(r.error());
  }
  last_status_s_ = clock_.now();
  return s;
}

PtuError ModbusPtu::faultError(const Status& s) const {
  char buf[160];
  std::snprintf(buf, sizeof buf, "drive reports a fault: status pan 0x%04X, tilt 0x%04X (fault bit %d)", s.pan, s.tilt,
                config_.registers.bits.fault);
  return {PtuErrorCode::DriveFault, buf, 0};
}

template <typename Pred>
PtuStatus ModbusPtu::waitStatus(const char* what, Pred want, bool fault_ok) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(config_.state_timeout_ms);
  Status s;
  for (;;) {
    auto r = readStatus();
    if (!r) return PtuStatus::failure(r.error());
    s = r.value();
    const int fb = config_.registers.bits.fault;
    if (!fault_ok && (bit(s.pan, fb) || bit(s.tilt, fb))) return PtuStatus::failure(faultError(s));
    if (want(s)) return ok();
    if (std::chrono::steady_clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  char buf[160];
  std::snprintf(buf, sizeof buf, "waiting for %s: status pan 0x%04X, tilt 0x%04X after %d ms", what, s.pan, s.tilt,
                config_.state_timeout_ms);
  return PtuStatus::failure({PtuErrorCode::Timeout, buf, ETIMEDOUT});
}

PtuStatus ModbusPtu::openLink(const char* what) {
  const auto& l = config_.link;
  if (l.kind == ModbusLinkConfig::Kind::Rtu) {
    ctx_ = modbus_new_rtu(l.device.c_str(), l.baud, l.parity, l.data_bits, l.stop_bits);
  } else {
    ctx_ = modbus_new_tcp(l.host.c_str(), l.port);
  }
  if (!ctx_) {
    return PtuStatus::failure({PtuErrorCode::Config, where_ + ": invalid link parameters", errno});
  }
  if (modbus_set_slave(ctx_, l.slave_id) == -1) {
    closeLink();
    return PtuStatus::failure({PtuErrorCode::Config, where_ + ": invalid slave id " + std::to_string(l.slave_id), 0});
  }
  const int ms = std::max(1, l.response_timeout_ms);
  modbus_set_response_timeout(ctx_, static_cast<uint32_t>(ms / 1000), static_cast<uint32_t>((ms % 1000) * 1000));
  // libmodbus waits its default 500 ms between the bytes of a reply: an incomplete frame would
  // hold the PTU thread 0.5 s per try whatever response_timeout_ms says (found by fuzz_modbus).
  modbus_set_byte_timeout(ctx_, static_cast<uint32_t>(ms / 1000), static_cast<uint32_t>((ms % 1000) * 1000));
  if (modbus_connect(ctx_) == -1) {
    const int err = errno;
    closeLink();
    return PtuStatus::failure({PtuErrorCode::Link, where_ + ": " + what + ": " + modbus_strerror(err), err});
  }
  link_lost_ = false;
  link_lost_why_.clear();
  dirty_ = false;
  last_status_s_ = -1e9;
  return ok();
}

void ModbusPtu::closeLink() {
  if (!ctx_) return;
  modbus_close(ctx_);
  modbus_free(ctx_);
  ctx_ = nullptr;
}

PtuStatus ModbusPtu::writeProfile() {
  const auto& m = config_.registers;
  for (const auto* a : {&m.pan, &m.tilt}) {
    if (!a->velocity) continue;
    const AxisLimits& lim = a == &m.pan ? limits().pan : limits().tilt;
    const auto v = static_cast<int32_t>(std::lround(lim.max_velocity_dps * std::fabs(a->counts_per_degree)));
    if (auto r = writeInt32(a == &m.pan ? "pan" : "tilt", *a->velocity, v); !r) return r;
  }
  return ok();
}

PtuStatus ModbusPtu::reopenLink() {
  spdlog::warn("{}: re-opening the link ({})", where_, link_lost_why_.empty() ? "after a fault" : link_lost_why_);
  closeLink();
  const bool tcp = config_.link.kind == ModbusLinkConfig::Kind::Tcp;
  if (auto r = openLink(tcp ? "reconnect" : "re-open"); !r) {
    // Requests fail at once until the next try; the old context is freed (no descriptor left).
    link_lost_ = true;
    link_lost_why_ = r.error().errno_value != 0 ? std::strerror(r.error().errno_value) : "re-open failed";
    return r;
  }
  // What configure() set up on the drive (a drive that restarted has its defaults again).
  if (auto s = readStatus(); !s) return PtuStatus::failure(s.error());
  return writeProfile();
}

PtuStatus ModbusPtu::doConfigure() {
  if (config_.registers.pan.counts_per_degree == 0 || config_.registers.tilt.counts_per_degree == 0) {
    return PtuStatus::failure({PtuErrorCode::Config, "modbus counts_per_degree must not be 0", 0});
  }
  if (auto r = openLink("connect"); !r) return r;
  auto s = readStatus();
  if (!s) return PtuStatus::failure(s.error());
  if (auto r = writeProfile(); !r) return r;
  const int fb = config_.registers.bits.fault;
  if (bit(s.value().pan, fb) || bit(s.value().tilt, fb)) return PtuStatus::failure(faultError(s.value()));
  return doDeactivate();
}

PtuStatus ModbusPtu::doActivate() {
  // Inactive with a lost link (it failed while unpowered): re-open it rather than fail forever.
  if (link_lost_ || !ctx_) {
    if (auto r = reopenLink(); !r) return r;
  }
  const auto& m = config_.registers;
  // Hold where we are: the target registers may still hold an old set-point.
  for (const auto* a : {&m.pan, &m.tilt}) {
    const char* axis = a == &m.pan ? "pan" : "tilt";
    int32_t actual = 0;
    if (auto r = readInt32(axis, a->actual, &actual); !r) return r;
    if (auto r = writeInt32(axis, a->target, actual); !r) return r;
    if (a->halt) {
      if (auto r = writeBit(axis, *a->halt, false); !r) return r;
    }
    if (auto r = writeBit(axis, a->enable, true); !r) return r;
  }
  const int eb = m.bits.enabled;
  return waitStatus("both axes enabled", [&](const Status& s) { return bit(s.pan, eb) && bit(s.tilt, eb); });
}

PtuStatus ModbusPtu::doDeactivate() {
  const auto& m = config_.registers;
  auto a = writeBit("pan", m.pan.enable, false);
  auto b = writeBit("tilt", m.tilt.enable, false);
  if (!a) return a;
  if (!b) return b;
  const int eb = m.bits.enabled;
  return waitStatus(
      "both axes disabled", [&](const Status& s) { return !bit(s.pan, eb) && !bit(s.tilt, eb); }, true);
}

void ModbusPtu::doCleanup() {
  if (ctx_ && !link_lost_) {
    (void)writeBit("pan", config_.registers.pan.enable, false);
    (void)writeBit("tilt", config_.registers.tilt.enable, false);
  }
  closeLink();
  link_lost_ = false;
  link_lost_why_.clear();
}

PtuStatus ModbusPtu::doRecover() {
  // A fault of the link (lost, or timeouts and garbled replies past the retries): a new context,
  // so a peer that restarted (or a half-open connection, a serial adapter re-plugged) is usable.
  const auto f = lastFault();
  if (link_lost_ || !ctx_ || (f && (f->code == PtuErrorCode::Link || f->code == PtuErrorCode::Timeout))) {
    if (auto r = reopenLink(); !r) return r;
  }
  if (auto r = writeBit("pan+tilt", config_.registers.fault_reset, true); !r) return r;
  const int fb = config_.registers.bits.fault;
  if (auto r = waitStatus(
          "faults cleared", [&](const Status& s) { return !bit(s.pan, fb) && !bit(s.tilt, fb); }, true);
      !r) {
    return r;
  }
  return doDeactivate();
}

PtuStatus ModbusPtu::doMoveTo(PtuPose target) {
  const auto& m = config_.registers;
  const int32_t pan = toCounts(m.pan, target.pan_deg);
  const int32_t tilt = toCounts(m.tilt, target.tilt_deg);
  for (const auto* a : {&m.pan, &m.tilt}) {
    if (a->halt) {
      if (auto r = writeBit(a == &m.pan ? "pan" : "tilt", *a->halt, false); !r) return r;
    }
  }
  if (m.tilt.target == m.pan.target + 2) {
    // Both set-points in one request, so the drive starts both axes together.
    uint16_t regs[4];
    modbus::putInt32(pan, regs, m.word_order);
    modbus::putInt32(tilt, regs + 2, m.word_order);
    return transact("pan+tilt", "write holding registers", m.pan.target, 4,
                    [&] { return modbus_write_registers(ctx_, m.pan.target, 4, regs); });
  }
  if (auto r = writeInt32("pan", m.pan.target, pan); !r) return r;
  return writeInt32("tilt", m.tilt.target, tilt);
}

PtuStatus ModbusPtu::doStop() {
  const auto& m = config_.registers;
  for (const auto* a : {&m.pan, &m.tilt}) {
    const char* axis = a == &m.pan ? "pan" : "tilt";
    if (a->halt) {
      if (auto r = writeBit(axis, *a->halt, true); !r) return r;
    } else {
      int32_t actual = 0;
      if (auto r = readInt32(axis, a->actual, &actual); !r) return r;
      if (auto r = writeInt32(axis, a->target, actual); !r) return r;
    }
  }
  return ok();
}

Result<PtuPose, PtuError> ModbusPtu::doPosition() {
  using R = Result<PtuPose, PtuError>;
  const auto& m = config_.registers;
  int32_t pan = 0, tilt = 0;
  if (auto r = readInt32("pan", m.pan.actual, &pan); !r) return R::failure(r.error());
  if (auto r = readInt32("tilt", m.tilt.actual, &tilt); !r) return R::failure(r.error());
  return PtuPose{toDeg(m.pan, pan), toDeg(m.tilt, tilt)};
}

Result<bool, PtuError> ModbusPtu::doTargetReached() {
  using R = Result<bool, PtuError>;
  auto s = readStatus();
  if (!s) return R::failure(s.error());
  const auto& b = config_.registers.bits;
  if (bit(s.value().pan, b.fault) || bit(s.value().tilt, b.fault)) return R::failure(faultError(s.value()));
  if (auto e = poweredMismatch(s.value())) return R::failure(*e);
  return bit(s.value().pan, b.reached) && bit(s.value().tilt, b.reached) && !bit(s.value().pan, b.moving) &&
         !bit(s.value().tilt, b.moving);
}

PtuStatus ModbusPtu::doUpdate() {
  if (state() == PtuState::Fault) return ok();
  if (clock_.now() - last_status_s_ < config_.status_poll_interval_ms / 1000.0) return ok();
  auto s = readStatus();
  if (!s) return PtuStatus::failure(s.error());
  const int fb = config_.registers.bits.fault;
  if (bit(s.value().pan, fb) || bit(s.value().tilt, fb)) return PtuStatus::failure(faultError(s.value()));
  if (auto e = poweredMismatch(s.value())) return PtuStatus::failure(*e);
  return ok();
}

std::optional<PtuError> ModbusPtu::poweredMismatch(const Status& s) const {
  if (state() != PtuState::Active && state() != PtuState::Moving) return std::nullopt;
  const int eb = config_.registers.bits.enabled;
  if (bit(s.pan, eb) && bit(s.tilt, eb)) return std::nullopt;
  // Nobody here switched it off: the drive restarted (behind a link that stayed up, e.g. a
  // gateway, or between recover()'s re-open and activate()), or another master wrote the enable
  // outputs. Its set-points would be stored, never moved to.
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "%s: drive not enabled while active: status pan 0x%04X, tilt 0x%04X (enabled bit %d); "
                "restarted or switched off by someone else?",
                where_.c_str(), s.pan, s.tilt, eb);
  return PtuError{PtuErrorCode::DriveFault, buf, 0};
}

}  // namespace saccade::pantilt
