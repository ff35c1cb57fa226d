#include "engine/recovery.h"

#include <algorithm>
#include <cstdio>

namespace saccade::daemon {

RecoveryPolicy::Decision RecoveryPolicy::retryOrGiveUp(const std::string& kind, const std::string& what,
                                                       search::Device device) {
  const int retries = config_.ptu_retries;
  Decision d;
  d.device = device;
  if (retries_used_ >= retries) {
    d.act = Act::Fatal;
    d.report = FaultReport{"ptu", kind, what + "; " + std::to_string(retries) + " retries spent", "fault"};
    return d;
  }
  ++retries_used_;
  d.act = Act::RetryMove;
  d.report = FaultReport{
      "ptu", kind,
      what + "; re-sending the move (retry " + std::to_string(retries_used_) + " of " + std::to_string(retries) + ")",
      "retry"};
  return d;
}

RecoveryPolicy::Decision RecoveryPolicy::onFault(const search::Fault& f, const std::string& kind, bool active) {
  const std::string device = search::toString(f.device);
  Decision d;
  if (!active) {
    // The search already ended (stopped meanwhile): reported, but it ends nothing.
    d.act = Act::Drop;
    d.report = FaultReport{device, kind, f.message + " (no search running)", "ignored"};
    return d;
  }
  if (f.device == search::Device::Ptu && f.recoverable) return retryOrGiveUp(kind, f.message, f.device);
  if (f.device == search::Device::Verifier && f.recoverable) {
    // A verifier error (an exception, no telephoto frame) says nothing about the candidate: it is
    // verified again before it is given up, so that one transient error costs no target.
    if (verify_retries_used_ < config_.verifier_retries) {
      ++verify_retries_used_;
      d.act = Act::RetryVerify;
      d.report = FaultReport{device, kind,
                             f.message + "; verifying again (retry " + std::to_string(verify_retries_used_) + " of " +
                                 std::to_string(config_.verifier_retries) + ")",
                             "retry"};
      return d;
    }
    d.act = Act::Pass;
    d.report = FaultReport{device, kind, f.message + "; the candidate is skipped", "skip"};
    return d;
  }
  d.act = Act::Fatal;
  d.report = FaultReport{device, kind, f.message, "fault"};
  return d;
}

double RecoveryPolicy::moveDeadlineS(double stabilisation_s, double time_scale) const {
  return std::max(0.5, (config_.move_timeout_s + stabilisation_s) / std::max(time_scale, 1e-9));
}

std::optional<RecoveryPolicy::Decision> RecoveryPolicy::onStage(search::State st, double in_stage_s,
                                                                double stabilisation_s, double time_scale) {
  char what[160];
  switch (st) {
    case search::State::Saccading:
    case search::State::Stabilising: {
      const double limit = moveDeadlineS(stabilisation_s, time_scale);
      if (in_stage_s <= limit) return std::nullopt;
      std::snprintf(what, sizeof(what), "move not acknowledged within %.2f s", limit);
      Decision d = retryOrGiveUp("ptu_timeout", what, search::Device::Ptu);
      if (d.act == Act::Fatal) d.act = Act::Timeout;
      return d;
    }
    case search::State::Verifying: {
      if (in_stage_s <= config_.verify_timeout_s) return std::nullopt;
      std::snprintf(what, sizeof(what), "verification took longer than %.2f s; the candidate is skipped",
                    config_.verify_timeout_s);
      Decision d;
      d.act = Act::Timeout;
      d.device = search::Device::Verifier;
      d.cancel_verification = true;
      d.report = FaultReport{"verifier", "verify_timeout", what, "skip"};
      return d;
    }
    case search::State::Predicting:
    case search::State::Rotating: {
      if (in_stage_s <= config_.maps_timeout_s) return std::nullopt;
      const bool cams = st == search::State::Predicting;
      std::snprintf(what, sizeof(what), "%s within %.2f s", cams ? "no saliency maps" : "base rotation not finished",
                    config_.maps_timeout_s);
      Decision d;
      d.act = Act::Timeout;
      d.device = cams ? search::Device::Cameras : search::Device::Base;
      d.report = FaultReport{cams ? "cameras" : "base", cams ? "maps_timeout" : "base_timeout", what, "fault"};
      return d;
    }
    default:
      return std::nullopt;
  }
}

RecoveryPolicy::GrabDecision RecoveryPolicy::onGrab(GrabOutcome outcome, int regrabs, double waited_s,
                                                    const std::string& detail) const {
  GrabDecision d;
  const char* kind = nullptr;
  std::string what;
  switch (outcome) {
    case GrabOutcome::Fresh:
      d.act = GrabAct::Deliver;
      return d;
    case GrabOutcome::Stopped:
      d.act = GrabAct::Abandon;
      return d;
    case GrabOutcome::Failed:
      // The source gave up (its own recovery is spent): no re-grab can help.
      d.act = GrabAct::GiveUp;
      d.kind = "camera_error";
      d.message = detail;
      return d;
    case GrabOutcome::Stale:
    case GrabOutcome::NoFrame: {
      // Pairs exposed before the request (or none yet): wait for a fresh one, up to the bound.
      if (waited_s <= config_.camera_fresh_timeout_s) {
        d.act = GrabAct::GrabAgain;
        return d;
      }
      char buf[96];
      std::snprintf(buf, sizeof buf, "no fresh stereo pair within %g s (%s)", config_.camera_fresh_timeout_s,
                    outcome == GrabOutcome::Stale ? "ok" : "timeout");
      d.act = GrabAct::GiveUp;
      d.kind = "camera_timeout";
      d.message = buf;
      return d;
    }
    case GrabOutcome::Frozen:
      kind = "camera_frozen";
      what = "frozen stream: the frame stamp did not advance";
      break;
    case GrabOutcome::Disconnected:
      kind = "camera_disconnect";
      what = detail.empty() ? std::string("the camera disconnected") : detail;
      break;
  }
  d.kind = kind;
  if (regrabs >= config_.camera_retries) {
    d.act = GrabAct::GiveUp;
    d.message = what + " after " + std::to_string(regrabs) + " re-grabs";
    return d;
  }
  d.act = GrabAct::ReGrab;
  d.delay_s = config_.camera_retry_delay_s;
  d.message = what + "; re-grabbing";
  return d;
}

RecoveryPolicy::PtuErrorClass RecoveryPolicy::classify(pantilt::PtuErrorCode code) {
  using C = pantilt::PtuErrorCode;
  switch (code) {
    case C::HeartbeatLost:
      return {"ptu_heartbeat_lost", false};
    case C::Protocol:
      return {"ptu_refused", true};
    case C::Timeout:
      return {"ptu_timeout", true};
    case C::Link:
      return {"ptu_link", true};
    case C::DriveFault:
      return {"ptu_drive_fault", true};
    case C::WrongState:
    case C::OutOfLimits:
    case C::Config:
      break;
  }
  return {"ptu_error", false};
}

RecoveryPolicy::ReconnectDecision RecoveryPolicy::onRecoverFailed(pantilt::PtuErrorCode code, double elapsed_s) const {
  // A lost link (a drive's Modbus TCP server restarting, a re-plugged cable) is re-tried for
  // ptu_reconnect_s before the move faults: the move's retry (onFault) would otherwise spend
  // itself at once on a link that is seconds from coming back. Anything else fails the move now.
  ReconnectDecision d;
  if (code != pantilt::PtuErrorCode::Link || elapsed_s >= config_.ptu_reconnect_s) return d;
  d.again = true;
  d.delay_s = config_.ptu_reconnect_interval_s;
  return d;
}

}  // namespace saccade::daemon
