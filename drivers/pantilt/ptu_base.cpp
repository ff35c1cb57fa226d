#include "pantilt/ptu_base.h"

#include <string>

#include <spdlog/spdlog.h>

namespace saccade::pantilt {

namespace {
PtuStatus ok() { return Done{}; }
}  // namespace

PtuStatus PtuBase::wrongState(const char* call) {
  return PtuStatus::failure(
      {PtuErrorCode::WrongState, std::string(call) + " not allowed in state " + toString(state_), 0});
}

PtuError PtuBase::fail(PtuError e) {
  switch (e.code) {
    case PtuErrorCode::Timeout:
      ++counters_.timeouts;
      break;
    case PtuErrorCode::Link:
      ++counters_.link_errors;
      break;
    case PtuErrorCode::Protocol:
      ++counters_.protocol_errors;
      break;
    default:
      break;
  }
  // Faults the hardware raised, and a link we can no longer rely on while the drives may be
  // powered: the daemon must not go on commanding moves.
  const bool fatal = e.code == PtuErrorCode::DriveFault || e.code == PtuErrorCode::HeartbeatLost ||
                     ((e.code == PtuErrorCode::Link || e.code == PtuErrorCode::Timeout) &&
                      (state_ == PtuState::Active || state_ == PtuState::Moving));
  if (fatal && configured() && state_ != PtuState::Fault) {
    state_ = PtuState::Fault;
    ++counters_.faults;
    last_fault_ = e;
    // Once per fault, not per failed request (those are counted).
    spdlog::error("PTU fault: {}", e.message());
  }
  return e;
}

PtuStatus PtuBase::configure() {
  if (state_ != PtuState::Unconfigured) return wrongState("configure");
  if (auto v = validate(limits_); !v) return PtuStatus::failure(v.error());
  auto r = doConfigure();
  if (!r) {
    if (r.error().code == PtuErrorCode::DriveFault) {
      // The link works and a drive is in fault: Fault, so that recover() can clear it.
      state_ = PtuState::Inactive;
      return PtuStatus::failure(fail(r.error()));
    }
    doCleanup();
    return PtuStatus::failure(fail(r.error()));
  }
  state_ = PtuState::Inactive;
  return ok();
}

PtuStatus PtuBase::activate() {
  if (state_ != PtuState::Inactive) return wrongState("activate");
  auto r = doActivate();
  if (!r) {
    PtuError e = fail(r.error());
    // A partial power-up must not leave one axis powered.
    if (state_ != PtuState::Fault) (void)doDeactivate();
    return PtuStatus::failure(e);
  }
  state_ = PtuState::Active;
  return ok();
}

PtuStatus PtuBase::deactivate() {
  if (state_ == PtuState::Inactive) return ok();
  if (state_ != PtuState::Active && state_ != PtuState::Moving) return wrongState("deactivate");
  auto r = doDeactivate();
  if (!r) return PtuStatus::failure(fail(r.error()));
  state_ = PtuState::Inactive;
  return ok();
}

PtuStatus PtuBase::cleanup() {
  if (state_ != PtuState::Unconfigured) doCleanup();
  state_ = PtuState::Unconfigured;
  return ok();
}

PtuStatus PtuBase::recover() {
  if (state_ != PtuState::Fault) return wrongState("recover");
  auto r = doRecover();
  if (!r) {
    fail(r.error());
    spdlog::warn("PTU recover failed, still in fault: {}", r.error().message());
    return r;
  }
  state_ = PtuState::Inactive;
  ++counters_.recoveries;
  spdlog::warn("PTU recovered (inactive) from: {}", last_fault_ ? last_fault_->message() : "?");
  return ok();
}

Result<PtuPose, PtuError> PtuBase::moveTo(double pan_deg, double tilt_deg) {
  using R = Result<PtuPose, PtuError>;
  if (state_ != PtuState::Active && state_ != PtuState::Moving) {
    ++counters_.rejected_moves;
    return R::failure(wrongState("moveTo").error());
  }
  bool clamped = false;
  auto target = applyLimits(limits_, {pan_deg, tilt_deg}, &clamped);
  if (!target) {
    ++counters_.rejected_moves;
    return target;
  }
  if (clamped) ++counters_.clamped_moves;
  if (auto u = doUpdate(); !u) return R::failure(fail(u.error()));
  if (auto r = doMoveTo(target.value()); !r) return R::failure(fail(r.error()));
  ++counters_.moves;
  state_ = PtuState::Moving;
  return target;
}

PtuStatus PtuBase::stop() {
  if (state_ == PtuState::Active) return ok();
  if (state_ != PtuState::Moving) return wrongState("stop");
  auto r = doStop();
  if (!r) return PtuStatus::failure(fail(r.error()));
  ++counters_.stops;
  return ok();  // still Moving until targetReached() sees standstill
}

Result<PtuPose, PtuError> PtuBase::position() {
  using R = Result<PtuPose, PtuError>;
  if (!configured()) return R::failure(wrongState("position").error());
  if (auto u = update(); !u) return R::failure(u.error());
  auto p = doPosition();
  if (!p) return R::failure(fail(p.error()));
  return p;
}

Result<bool, PtuError> PtuBase::targetReached() {
  using R = Result<bool, PtuError>;
  if (state_ == PtuState::Active) {
    if (auto u = update(); !u) return R::failure(u.error());
    return state_ == PtuState::Active;
  }
  if (state_ != PtuState::Moving) return R::failure(wrongState("targetReached").error());
  if (auto u = update(); !u) return R::failure(u.error());
  auto r = doTargetReached();
  if (!r) return R::failure(fail(r.error()));
  if (r.value()) state_ = PtuState::Active;
  return r;
}

PtuStatus PtuBase::update() {
  if (!configured()) return ok();
  auto r = doUpdate();
  if (!r) return PtuStatus::failure(fail(r.error()));
  return ok();
}

}  // namespace saccade::pantilt
