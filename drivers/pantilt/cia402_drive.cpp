#include "pantilt/cia402_drive.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <thread>

namespace saccade::pantilt {

using namespace canopen;  // NOLINT(google-build-using-namespace): the constants read better bare

namespace {
PtuStatus ok() { return Done{}; }

std::string hex(const char* fmt, unsigned v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}
}  // namespace

Cia402Drive::Cia402Drive(CanOpenMaster& master, std::string axis, CanOpenAxisConfig cfg, AxisLimits limits,
                         const CanOpenTiming& timing)
    : master_(master),
      name_(axis + " (node " + std::to_string(cfg.node_id) + ")"),
      cfg_(cfg),
      limits_(limits),
      timing_(timing) {}

int32_t Cia402Drive::toCounts(double deg) const {
  return static_cast<int32_t>(std::lround(deg * cfg_.counts_per_degree)) + cfg_.zero_offset_counts;
}

double Cia402Drive::toDeg(int32_t counts) const {
  return static_cast<double>(counts - cfg_.zero_offset_counts) / cfg_.counts_per_degree;
}

PtuError Cia402Drive::sdoError(const SdoError& e, bool upload, uint16_t index, uint8_t sub) const {
  PtuError p;
  p.context = name_ + ": " + describe(e, upload, cfg_.node_id, index, sub);
  switch (e.kind) {
    case SdoError::Kind::Timeout:
      p.code = PtuErrorCode::Timeout;
      break;
    case SdoError::Kind::Link:
      p.code = PtuErrorCode::Link;
      p.errno_value = -e.err;
      break;
    case SdoError::Kind::Abort:
    case SdoError::Kind::Protocol:
      p.code = PtuErrorCode::Protocol;
      break;
  }
  return p;
}

Result<uint32_t, PtuError> Cia402Drive::read(uint16_t index, uint8_t sub) {
  using R = Result<uint32_t, PtuError>;
  for (int attempt = 0;; ++attempt) {
    auto r = master_.sdoUpload(cfg_.node_id, index, sub, timing_.sdo_timeout_ms);
    if (r) return r.value().value;
    if (r.error().kind != SdoError::Kind::Timeout || attempt >= timing_.sdo_retries) {
      PtuError e = sdoError(r.error(), true, index, sub);
      if (attempt > 0) e.context += " after " + std::to_string(attempt + 1) + " tries";
      return R::failure(e);
    }
  }
}

PtuStatus Cia402Drive::write(uint16_t index, uint8_t sub, uint32_t value, unsigned size) {
  for (int attempt = 0;; ++attempt) {
    auto r = master_.sdoDownload(cfg_.node_id, index, sub, value, size, timing_.sdo_timeout_ms);
    if (r) return ok();
    if (r.error().kind != SdoError::Kind::Timeout || attempt >= timing_.sdo_retries) {
      PtuError e = sdoError(r.error(), false, index, sub);
      if (attempt > 0) e.context += " after " + std::to_string(attempt + 1) + " tries";
      return PtuStatus::failure(e);
    }
  }
}

PtuStatus Cia402Drive::controlword(uint16_t cw) { return write(kControlword, 0, cw, 2); }

Result<uint16_t, PtuError> Cia402Drive::statusword() {
  using R = Result<uint16_t, PtuError>;
  if (timing_.use_tpdo) {
    if (const int rc = master_.poll(0); rc < 0) {
      return R::failure({PtuErrorCode::Link, name_ + ": receiving from the bus", -rc});
    }
  }
  // A node that rebooted answers with its boot defaults, and the last TPDO1 is from before.
  if (rebooted()) return R::failure(resetError());
  if (timing_.use_tpdo) {
    const NodeMonitor& m = master_.monitor(cfg_.node_id);
    if (m.tpdo_seen) return m.statusword;
  }
  auto r = read(kStatusword, 0);
  if (!r) return R::failure(r.error());
  return static_cast<uint16_t>(r.value());
}

PtuError Cia402Drive::driveFault(uint16_t sw) const {
  std::string ctx = name_ + ": drive in fault, statusword " + hex("0x%04X", sw);
  const NodeMonitor& m = master_.monitor(cfg_.node_id);
  if (m.emergencies > 0 && m.last_emcy_code != kEmcyNoError) {
    ctx += ", last EMCY " + hex("0x%04X", m.last_emcy_code) + " (" + emcyText(m.last_emcy_code) + ")";
  }
  return {PtuErrorCode::DriveFault, ctx, 0};
}

PtuStatus Cia402Drive::waitStatus(uint16_t mask, uint16_t want, const char* what, bool fault_ok) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timing_.state_timeout_ms);
  uint16_t sw = 0;
  for (;;) {
    auto s = statusword();
    if (!s) return PtuStatus::failure(s.error());
    sw = s.value();
    if ((sw & mask) == want) return ok();
    if (!fault_ok && (sw & kSwFault)) return PtuStatus::failure(driveFault(sw));
    if (std::chrono::steady_clock::now() >= deadline) break;
    if (timing_.use_tpdo) {
      if (const int rc = master_.poll(2); rc < 0) {
        return PtuStatus::failure({PtuErrorCode::Link, name_ + ": receiving from the bus", -rc});
      }
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  return PtuStatus::failure({PtuErrorCode::Timeout,
                             name_ + ": waiting for " + what + ", statusword " + hex("0x%04X", sw) + " (" +
                                 toString(decodeDriveState(sw)) + ")",
                             ETIMEDOUT});
}

PtuStatus Cia402Drive::configure() {
  auto type = read(kDeviceType, 0);
  if (!type) return PtuStatus::failure(type.error());
  if ((type.value() & 0xFFFF) != 0x0192) {
    return PtuStatus::failure(
        {PtuErrorCode::Config,
         name_ + ": device type " + hex("0x%08X", type.value()) + " is not a CiA 402 drive (profile 0x0192)", 0});
  }
  if (auto r = write(kProducerHeartbeatTime, 0, timing_.heartbeat_producer_ms, 2); !r) return r;
  if (auto r = write(kModesOfOperation, 0, static_cast<uint8_t>(kModeProfilePosition), 1); !r) {
    return r;
  }
  auto mode = read(kModesOfOperationDisplay, 0);
  if (!mode) return PtuStatus::failure(mode.error());
  if (static_cast<int8_t>(mode.value()) != kModeProfilePosition) {
    return PtuStatus::failure({PtuErrorCode::Protocol,
                               name_ + ": mode of operation display is " +
                                   std::to_string(static_cast<int8_t>(mode.value())) +
                                   " after selecting 1 (profile position)",
                               0});
  }
  const double cpd = std::fabs(cfg_.counts_per_degree);
  const auto velocity = static_cast<uint32_t>(std::lround(limits_.max_velocity_dps * cpd));
  const auto accel = static_cast<uint32_t>(std::lround(limits_.acceleration_dps2 * cpd));
  if (auto r = write(kProfileVelocity, 0, velocity, 4); !r) return r;
  if (auto r = write(kProfileAcceleration, 0, accel, 4); !r) return r;
  if (auto r = write(kProfileDeceleration, 0, accel, 4); !r) return r;

  auto sw = statusword();
  if (!sw) return PtuStatus::failure(sw.error());
  if (sw.value() & kSwFault) return PtuStatus::failure(driveFault(sw.value()));
  return disable();
}

PtuStatus Cia402Drive::disable() {
  // Shutdown leads from every powered state (and from switch on disabled) to ready to switch on.
  if (auto r = controlword(kCmdShutdown); !r) return r;
  return waitStatus(0x6F, driveStateBits(DriveState::ReadyToSwitchOn), "ready to switch on");
}

PtuStatus Cia402Drive::enable() {
  // Hold where we are: a stale 0x607A must not become a move once the set-point is acknowledged.
  auto actual = read(kPositionActual, 0);
  if (!actual) return PtuStatus::failure(actual.error());
  if (auto r = write(kTargetPosition, 0, actual.value(), 4); !r) return r;
  if (auto r = controlword(kCmdShutdown); !r) return r;
  if (auto r = waitStatus(0x6F, driveStateBits(DriveState::ReadyToSwitchOn), "ready to switch on"); !r) {
    return r;
  }
  if (auto r = controlword(kCmdSwitchOn); !r) return r;
  if (auto r = waitStatus(0x6F, driveStateBits(DriveState::SwitchedOn), "switched on"); !r) return r;
  if (auto r = controlword(kCmdEnableOperation); !r) return r;
  return waitStatus(0x6F, driveStateBits(DriveState::OperationEnabled), "operation enabled");
}

PtuStatus Cia402Drive::moveTo(double deg) {
  const int32_t counts = toCounts(deg);
  if (auto r = write(kTargetPosition, 0, static_cast<uint32_t>(counts), 4); !r) return r;
  // New set-point with "change set immediately": a saccade replaces the move in progress.
  if (auto r = controlword(kCmdEnableOperation | kCwNewSetPoint | kCwChangeSetImmediately); !r) {
    return r;
  }
  if (auto r = waitStatus(kSwSetPointAcknowledge, kSwSetPointAcknowledge, "set-point acknowledge"); !r) {
    return r;
  }
  // Completes the handshake; the drive then clears bit 12 and is ready for the next set-point.
  return controlword(kCmdEnableOperation);
}

PtuStatus Cia402Drive::halt() { return controlword(kCmdEnableOperation | kCwHalt); }

PtuStatus Cia402Drive::faultReset() {
  // Bit 7 acts on its rising edge: clear it first.
  if (auto r = controlword(kCmdDisableVoltage); !r) return r;
  if (auto r = controlword(kCmdFaultReset); !r) return r;
  if (auto r = waitStatus(kSwFault, 0, "fault cleared", true); !r) return r;
  emcy_seen_ = master_.monitor(cfg_.node_id).emergencies;
  return ok();
}

Result<bool, PtuError> Cia402Drive::targetReached() {
  using R = Result<bool, PtuError>;
  auto sw = statusword();
  if (!sw) return R::failure(sw.error());
  if (sw.value() & kSwFault) return R::failure(driveFault(sw.value()));
  return (sw.value() & kSwTargetReached) != 0;
}

Result<double, PtuError> Cia402Drive::positionDeg() {
  using R = Result<double, PtuError>;
  if (timing_.use_tpdo) {
    if (const int rc = master_.poll(0); rc < 0) {
      return R::failure({PtuErrorCode::Link, name_ + ": receiving from the bus", -rc});
    }
    const NodeMonitor& m = master_.monitor(cfg_.node_id);
    if (m.tpdo_seen) return toDeg(m.position);
  }
  auto r = read(kPositionActual, 0);
  if (!r) return R::failure(r.error());
  return toDeg(static_cast<int32_t>(r.value()));
}

void Cia402Drive::startSupervision() {
  supervise_since_s_ = master_.clock().now();
  emcy_seen_ = master_.monitor(cfg_.node_id).emergencies;
  boot_ups_seen_ = master_.monitor(cfg_.node_id).boot_ups;
  supervising_ = true;
}

void Cia402Drive::beginRecovery() {
  if (rebooted()) master_.forgetTpdo(cfg_.node_id);
  boot_ups_seen_ = master_.monitor(cfg_.node_id).boot_ups;
  supervising_ = false;
}

bool Cia402Drive::rebooted() const { return supervising_ && master_.monitor(cfg_.node_id).boot_ups != boot_ups_seen_; }

PtuError Cia402Drive::resetError() const {
  return {PtuErrorCode::DriveFault,
          name_ +
              ": node reset (boot-up message received): NMT pre-operational, drive switched off "
              "and its configuration lost",
          0};
}

PtuStatus Cia402Drive::supervise(bool powered) {
  const NodeMonitor& m = master_.monitor(cfg_.node_id);
  // First: after a reset the heartbeat stops (0x1017 back to its default) and the NMT state says
  // pre-operational; the boot-up says why.
  if (rebooted()) return PtuStatus::failure(resetError());
  const double now = master_.clock().now();
  const double limit_s = timing_.heartbeat_consumer_ms / 1000.0;
  if (timing_.heartbeat_consumer_ms > 0) {
    const double since =
        m.heartbeat_seen && m.last_heartbeat_s > supervise_since_s_ ? m.last_heartbeat_s : supervise_since_s_;
    if (now - since > limit_s) {
      char buf[120];
      std::snprintf(buf, sizeof buf, ": no heartbeat for %.0f ms (consumer time %d ms)", (now - since) * 1000.0,
                    timing_.heartbeat_consumer_ms);
      return PtuStatus::failure({PtuErrorCode::HeartbeatLost, name_ + buf, 0});
    }
  }
  if (m.heartbeat_seen && m.last_heartbeat_s > supervise_since_s_ && m.nmt_state != NmtState::Operational) {
    return PtuStatus::failure({PtuErrorCode::DriveFault,
                               name_ + ": node left the operational state (NMT state " +
                                   hex("0x%02X", static_cast<unsigned>(m.nmt_state)) + ")",
                               0});
  }
  if (m.emergencies != emcy_seen_) {
    emcy_seen_ = m.emergencies;
    if (m.last_emcy_code != kEmcyNoError) {
      return PtuStatus::failure({PtuErrorCode::DriveFault,
                                 name_ + ": EMCY " + hex("0x%04X", m.last_emcy_code) + " (" +
                                     emcyText(m.last_emcy_code) + "), error register " +
                                     hex("0x%02X", m.last_emcy_register),
                                 0});
    }
  }
  if (timing_.use_tpdo && m.tpdo_seen && (m.statusword & kSwFault)) {
    return PtuStatus::failure(driveFault(m.statusword));
  }
  if (powered && timing_.use_tpdo && m.tpdo_seen && m.last_tpdo_s > supervise_since_s_ &&
      decodeDriveState(m.statusword) != DriveState::OperationEnabled) {
    // Nobody here switched it off: a reset whose boot-up was lost, or another master.
    return PtuStatus::failure({PtuErrorCode::DriveFault,
                               name_ + ": drive left operation enabled unasked, statusword " +
                                   hex("0x%04X", m.statusword) + " (" + toString(decodeDriveState(m.statusword)) + ")",
                               0});
  }
  return ok();
}

}  // namespace saccade::pantilt
