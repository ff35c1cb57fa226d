#include "sim/sim_ptu.h"

#include <algorithm>

namespace saccade::sim {

using pantilt::PtuErrorCode;
using pantilt::PtuStatus;

namespace {
PtuStatus ok() { return pantilt::Done{}; }
}  // namespace

PtuLimits toModelLimits(const pantilt::PtuLimits& l) {
  PtuLimits m;
  m.pan_min_deg = l.pan.min_deg;
  m.pan_max_deg = l.pan.max_deg;
  m.tilt_min_deg = l.tilt.min_deg;
  m.tilt_max_deg = l.tilt.max_deg;
  m.max_velocity_dps = std::min(l.pan.max_velocity_dps, l.tilt.max_velocity_dps);
  m.max_accel_dps2 = std::min(l.pan.acceleration_dps2, l.tilt.acceleration_dps2);
  return m;
}

SimPtu::SimPtu(pantilt::PtuLimits limits, const pantilt::Clock& clock, PtuRinging ringing)
    : pantilt::PtuBase(limits), clock_(clock), own_(std::in_place, toModelLimits(limits), ringing), model_(&*own_) {}

SimPtu::SimPtu(pantilt::PtuLimits limits, const pantilt::Clock& clock, PtuModel& external)
    : pantilt::PtuBase(limits), clock_(clock), model_(&external) {}

void SimPtu::holdHere() {
  const double now = clock_.now();
  const PtuSample s = model_->at(now);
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

PtuStatus SimPtu::doMoveTo(pantilt::PtuPose target) {
  model_->commandTarget(target.pan_deg, target.tilt_deg, clock_.now());
  return ok();
}

PtuStatus SimPtu::doStop() {
  model_->stop(clock_.now());
  return ok();
}

Result<pantilt::PtuPose, pantilt::PtuError> SimPtu::doPosition() {
  const PtuSample s = model_->at(clock_.now());
  return pantilt::PtuPose{s.pan_deg, s.tilt_deg};
}

Result<bool, pantilt::PtuError> SimPtu::doTargetReached() { return model_->targetReached(clock_.now()); }

PtuStatus SimPtu::doUpdate() {
  if (pending_fault_ && state() != pantilt::PtuState::Fault) {
    holdHere();  // a faulted drive stops
    return PtuStatus::failure({PtuErrorCode::DriveFault, "simulated PTU: " + *pending_fault_, 0});
  }
  return ok();
}

}  // namespace saccade::sim
