// The lifecycle, limit and fault bookkeeping shared by every PTU driver: public Ptu calls check
// the state, apply the limits and count, then call the driver's do*() hooks. Thread-bound.
#pragma once

#include <optional>

#include "pantilt/ptu.h"

namespace saccade::pantilt {

class PtuBase : public Ptu {
 public:
  explicit PtuBase(PtuLimits limits) : limits_(limits) {}

  PtuStatus configure() final;
  PtuStatus activate() final;
  PtuStatus deactivate() final;
  PtuStatus cleanup() final;
  PtuStatus recover() final;
  Result<PtuPose, PtuError> moveTo(double pan_deg, double tilt_deg) final;
  PtuStatus stop() final;
  Result<PtuPose, PtuError> position() final;
  Result<bool, PtuError> targetReached() final;
  PtuStatus update() final;

  PtuState state() const final { return state_; }
  const PtuLimits& limits() const final { return limits_; }
  const PtuCounters& counters() const final { return counters_; }
  std::optional<PtuError> lastFault() const final { return last_fault_; }

 protected:
  // Hooks. Each returns an error value; PtuBase decides the state that follows (see ptu_base.cpp:
  // DriveFault, HeartbeatLost, Link and Timeout errors while configured lead to Fault).
  virtual PtuStatus doConfigure() = 0;
  virtual PtuStatus doActivate() = 0;
  virtual PtuStatus doDeactivate() = 0;
  virtual void doCleanup() = 0;  // best effort, never fails
  virtual PtuStatus doRecover() = 0;
  virtual PtuStatus doMoveTo(PtuPose target) = 0;  // target is within the limits
  virtual PtuStatus doStop() = 0;
  virtual Result<PtuPose, PtuError> doPosition() = 0;
  virtual Result<bool, PtuError> doTargetReached() = 0;
  virtual PtuStatus doUpdate() = 0;  // reports faults found in background traffic

  // Counts the error by kind and, if it means the hardware can no longer be trusted, enters Fault.
  PtuError fail(PtuError e);
  PtuCounters counters_;

 private:
  PtuStatus wrongState(const char* call);
  bool configured() const { return state_ != PtuState::Unconfigured; }

  PtuLimits limits_;
  PtuState state_ = PtuState::Unconfigured;
  std::optional<PtuError> last_fault_;
};

}  // namespace saccade::pantilt
