#include <cmath>
#include <cstdio>
#include <cstring>

#include "pantilt/ptu.h"

namespace saccade::pantilt {

const char* toString(PtuState s) {
  switch (s) {
    case PtuState::Unconfigured: return "unconfigured";
    case PtuState::Inactive: return "inactive";
    case PtuState::Active: return "active";
    case PtuState::Moving: return "moving";
    case PtuState::Fault: return "fault";
  }
  return "?";
}

const char* toString(PtuErrorCode c) {
  switch (c) {
    case PtuErrorCode::WrongState: return "wrong state";
    case PtuErrorCode::OutOfLimits: return "out of limits";
    case PtuErrorCode::Timeout: return "timeout";
    case PtuErrorCode::Link: return "link error";
    case PtuErrorCode::Protocol: return "protocol error";
    case PtuErrorCode::DriveFault: return "drive fault";
    case PtuErrorCode::HeartbeatLost: return "heartbeat lost";
    case PtuErrorCode::Config: return "configuration error";
  }
  return "?";
}

std::string PtuError::message() const {
  std::string s = std::string(toString(code)) + ": " + context;
  if (errno_value != 0) s += std::string(" (") + std::strerror(errno_value) + ")";
  return s;
}

namespace {

PtuError axisError(const char* axis, const char* what, double v1, double v2) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s %s %.3f %.3f", axis, what, v1, v2);
  return {PtuErrorCode::Config, buf, 0};
}

}  // namespace

Result<Done, PtuError> validate(const PtuLimits& limits) {
  using R = Result<Done, PtuError>;
  const struct {
    const char* name;
    const AxisLimits& a;
  } axes[] = {{"pan", limits.pan}, {"tilt", limits.tilt}};
  for (const auto& [name, a] : axes) {
    if (!std::isfinite(a.min_deg) || !std::isfinite(a.max_deg) || !(a.min_deg < a.max_deg)) {
      return R::failure(axisError(name, "limits need min_deg < max_deg, got", a.min_deg, a.max_deg));
    }
    if (!(a.max_velocity_dps > 0) || !(a.acceleration_dps2 > 0)) {
      return R::failure(axisError(name, "needs positive max_velocity_dps and acceleration_dps2, got",
                                  a.max_velocity_dps, a.acceleration_dps2));
    }
  }
  if (!(limits.target_tolerance_deg > 0)) {
    return R::failure({PtuErrorCode::Config, "target_tolerance_deg must be positive", 0});
  }
  return Done{};
}

Result<PtuPose, PtuError> applyLimits(const PtuLimits& limits, PtuPose target, bool* clamped) {
  using R = Result<PtuPose, PtuError>;
  if (clamped) *clamped = false;
  if (!std::isfinite(target.pan_deg) || !std::isfinite(target.tilt_deg)) {
    return R::failure({PtuErrorCode::OutOfLimits, "target is not a finite number", 0});
  }
  const bool pan_out = target.pan_deg < limits.pan.min_deg || target.pan_deg > limits.pan.max_deg;
  const bool tilt_out =
      target.tilt_deg < limits.tilt.min_deg || target.tilt_deg > limits.tilt.max_deg;
  if (!pan_out && !tilt_out) return target;
  if (limits.policy == LimitPolicy::Reject) {
    char buf[200];
    const bool pan = pan_out;
    const AxisLimits& a = pan ? limits.pan : limits.tilt;
    std::snprintf(buf, sizeof buf, "%s target %.3f deg outside [%.3f, %.3f]", pan ? "pan" : "tilt",
                  pan ? target.pan_deg : target.tilt_deg, a.min_deg, a.max_deg);
    return R::failure({PtuErrorCode::OutOfLimits, buf, 0});
  }
  target.pan_deg = std::fmin(std::fmax(target.pan_deg, limits.pan.min_deg), limits.pan.max_deg);
  target.tilt_deg = std::fmin(std::fmax(target.tilt_deg, limits.tilt.min_deg), limits.tilt.max_deg);
  if (clamped) *clamped = true;
  return target;
}

}  // namespace saccade::pantilt
