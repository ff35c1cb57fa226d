// The simulated PTU: the Ptu contract over the dynamics model saccade::sim::PtuModel (trapezoidal
// profiles, limits, ringing), on a Clock. Thread-bound; when the model is shared with the
// simulated world (SimHead), the owner serialises access to it.
//
// Lifecycle, as simulated: Unconfigured (no model in use); Inactive (the model holds still,
// "braked": moves refused); Active (powered, holding); Moving (a profile in progress: until
// PtuModel::targetReached; the ringing that follows is the stabiliser's business); Fault (only
// when injected with injectFault(), for tests of the layers above).
#pragma once

#include <optional>
#include <string>

#include "pantilt/clock.h"
#include "pantilt/ptu_base.h"
#include "sim/ptu_model.h"

namespace saccade::pantilt {

// The model's limits for a PtuLimits (PtuModel has one speed and acceleration for both axes:
// the lower of the two is used).
sim::PtuLimits toModelLimits(const PtuLimits& l);

class SimPtu : public PtuBase {
 public:
  // Owns its model.
  SimPtu(PtuLimits limits, const Clock& clock, sim::PtuRinging ringing = {});
  // Drives an external model (e.g. SimHead::ptu(), so the world renders what the PTU does).
  SimPtu(PtuLimits limits, const Clock& clock, sim::PtuModel& external);

  // The next update() reports a DriveFault with this text (the simulated drive "faults").
  void injectFault(std::string why) { pending_fault_ = std::move(why); }
  // Pose, velocity and ringing now, for rendering and stabilisation.
  sim::PtuSample sample() const { return model_->at(clock_.now()); }
  const sim::PtuModel& model() const { return *model_; }

 protected:
  PtuStatus doConfigure() override;
  PtuStatus doActivate() override;
  PtuStatus doDeactivate() override;
  void doCleanup() override {}
  PtuStatus doRecover() override;
  PtuStatus doMoveTo(PtuPose target) override;
  PtuStatus doStop() override;
  Result<PtuPose, PtuError> doPosition() override;
  Result<bool, PtuError> doTargetReached() override;
  PtuStatus doUpdate() override;

 private:
  void holdHere();

  const Clock& clock_;
  std::optional<sim::PtuModel> own_;
  sim::PtuModel* model_;
  std::optional<std::string> pending_fault_;
};

}  // namespace saccade::pantilt
