#include "pantilt/robot_base.h"

#include <cmath>
#include <cstdio>

#include "common/angles.h"

namespace saccade::pantilt {

namespace {
PtuStatus ok() { return Done{}; }
}  // namespace

ExternalBase::ExternalBase(double timeout_s, std::function<void(const RotateRequest&)> emit, const Clock& clock,
                           double start_heading_deg)
    : timeout_s_(timeout_s), emit_(std::move(emit)), clock_(clock), heading_deg_(wrap360(start_heading_deg)) {}

PtuStatus ExternalBase::rotateBy(double delta_deg) {
  RotateRequest req;
  {
    MutexLock lock(mutex_);
    if (pending_) {
      return PtuStatus::failure(
          {PtuErrorCode::WrongState,
           "robot base: rotate request " + std::to_string(pending_->id) + " is still waiting for its confirmation", 0});
    }
    if (!std::isfinite(delta_deg)) {
      return PtuStatus::failure({PtuErrorCode::OutOfLimits, "robot base: rotation is not finite", 0});
    }
    req.id = next_id_++;
    req.delta_deg = delta_deg;
    req.target_heading_deg = wrap360(heading_deg_ + delta_deg);
    req.timeout_s = timeout_s_;
    pending_ = req;
    deadline_s_ = clock_.now() + timeout_s_;
    answer_ = Answer::None;
  }
  if (emit_) emit_(req);  // outside the lock: the sink may answer at once (and call confirm())
  return ok();
}

Result<bool, PtuError> ExternalBase::done() {
  using R = Result<bool, PtuError>;
  MutexLock lock(mutex_);
  if (!pending_) return true;
  if (answer_ == Answer::Ok) {
    heading_deg_ = answered_heading_;
    pending_.reset();
    return true;
  }
  if (answer_ == Answer::Failed) {
    const std::string ctx = "robot base: the controller failed rotate request " + std::to_string(pending_->id) +
                            (reason_.empty() ? "" : ": " + reason_);
    pending_.reset();
    return R::failure({PtuErrorCode::DriveFault, ctx, 0});
  }
  if (clock_.now() > deadline_s_) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "robot base: no confirmation of rotate request %llu (%+.1f deg) within %.1f s",
                  static_cast<unsigned long long>(pending_->id), pending_->delta_deg, timeout_s_);
    pending_.reset();  // a late confirmation is refused as stale
    return R::failure({PtuErrorCode::Timeout, buf, 0});
  }
  return false;
}

bool ExternalBase::busy() const {
  MutexLock lock(mutex_);
  return pending_.has_value();
}

double ExternalBase::headingDeg() const {
  MutexLock lock(mutex_);
  return heading_deg_;
}

std::optional<RotateRequest> ExternalBase::pending() const {
  MutexLock lock(mutex_);
  return pending_;
}

PtuStatus ExternalBase::confirm(uint64_t id, bool ok_, std::optional<double> heading_deg, std::string reason) {
  MutexLock lock(mutex_);
  if (!pending_ || pending_->id != id) {
    return PtuStatus::failure(
        {PtuErrorCode::WrongState,
         "robot base: no rotate request " + std::to_string(id) + " is waiting (stale, timed out or never sent)", 0});
  }
  if (answer_ != Answer::None) {
    return PtuStatus::failure(
        {PtuErrorCode::WrongState, "robot base: rotate request " + std::to_string(id) + " was already answered", 0});
  }
  if (ok_ && heading_deg && !std::isfinite(*heading_deg)) {
    return PtuStatus::failure({PtuErrorCode::Protocol, "robot base: confirmed heading is not finite", 0});
  }
  answer_ = ok_ ? Answer::Ok : Answer::Failed;
  answered_heading_ = heading_deg ? wrap360(*heading_deg) : pending_->target_heading_deg;
  reason_ = std::move(reason);
  return ok();
}

}  // namespace saccade::pantilt
