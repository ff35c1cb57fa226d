#include "pantilt/sim_ptu.h"

#include <algorithm>

namespace saccade::pantilt {

namespace {
PtuStatus ok() { return Done{}; }
}  // namespace

sim::PtuLimits toModelLimits(const PtuLimits& l) {
  sim::PtuLimits m;
  m.pan_min_deg = l.pan.min_deg;
  m.pan_max_deg = l.pan.max_deg;
  m.tilt_min_deg = l.tilt.min_deg;
  m.tilt_max_deg = l.tilt.max_deg;
  m.max_velocity_dps = std::min(l.pan.max_velocity_dps, l.tilt.max_velocity_dps);
  m.max_accel_dps2 = std::min(l.pan.acceleration_dps2, l.tilt.acceleration_dps2);
  return m;
}

SimPtu::SimPtu(PtuLimits limits, const Clock& clock, sim::PtuRinging ringing)
    : PtuBase(limits), clock_(clock), own_(std::in_place, toModelLimits(limits), ringing), model_(&*own_) {}

SimPtu::SimPtu(PtuLimits limits, const Clock& clock, sim::PtuModel& external)
    : PtuBase(limits), clock_(clock), model_(&external) {}

void SimPtu::holdHere() {
  const double now = clock_.now();
  const sim::PtuSample s = model_->at(now);
  model_->reset(s.pan_deg, s.tilt_deg, now);
}

PtuStatus SimPtu::doConfigure() {
  holdHere();
  return ok();
}

PtuStatus SimPtu::doActivate() { return ok(); }

PtuStatus SimPtu::doDeactivate() {
  holdHere();  // the brake holds the pose where it is
  return ok();
}

PtuStatus SimPtu::doRecover() {
  pending_fault_.reset();
  holdHere();
  return ok();
}

PtuStatus SimPtu::doMoveTo(PtuPose target) {
  model_->commandTarget(target.pan_deg, target.tilt_deg, clock_.now());
  return ok();
}

PtuStatus SimPtu::doStop() {
  model_->stop(clock_.now());
  return ok();
}

Result<PtuPose, PtuError> SimPtu::doPosition() {
  const sim::PtuSample s = model_->at(clock_.now());
  return PtuPose{s.pan_deg, s.tilt_deg};
}

Result<bool, PtuError> SimPtu::doTargetReached() { return model_->targetReached(clock_.now()); }

PtuStatus SimPtu::doUpdate() {
  if (pending_fault_ && state() != PtuState::Fault) {
    holdHere();  // a faulted drive stops
    return PtuStatus::failure({PtuErrorCode::DriveFault, "simulated PTU: " + *pending_fault_, 0});
  }
  return ok();
}

}  // namespace saccade::pantilt
