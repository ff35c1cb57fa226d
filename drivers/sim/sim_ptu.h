// The simulated PTU: the pantilt::Ptu contract over the dynamics model saccade::sim::PtuModel (trapezoidal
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

namespace saccade::sim {

// The model's limits for a pantilt::PtuLimits (PtuModel has one speed and acceleration for both axes:
// the lower of the two is used).
PtuLimits toModelLimits(const pantilt::PtuLimits& l);

class SimPtu : public pantilt::PtuBase {
 public:
  // Owns its model.
  SimPtu(pantilt::PtuLimits limits, const pantilt::Clock& clock, PtuRinging ringing = {});
  // Drives an external model (e.g. SimHead::ptu(), so the world renders what the PTU does).
  SimPtu(pantilt::PtuLimits limits, const pantilt::Clock& clock, PtuModel& external);

  // The next update() reports a DriveFault with this text (the simulated drive "faults").
  void injectFault(std::string why) { pending_fault_ = std::move(why); }
  // Pose, velocity and ringing now, for rendering and stabilisation.
  PtuSample sample() const { return model_->at(clock_.now()); }
  const PtuModel& model() const { return *model_; }

 protected:
  pantilt::PtuStatus doConfigure() override;
  pantilt::PtuStatus doActivate() override;
  pantilt::PtuStatus doDeactivate() override;
  void doCleanup() override {}
  pantilt::PtuStatus doRecover() override;
  pantilt::PtuStatus doMoveTo(pantilt::PtuPose target) override;
  pantilt::PtuStatus doStop() override;
  Result<pantilt::PtuPose, pantilt::PtuError> doPosition() override;
  Result<bool, pantilt::PtuError> doTargetReached() override;
  pantilt::PtuStatus doUpdate() override;

 private:
  void holdHere();

  const pantilt::Clock& clock_;
  std::optional<PtuModel> own_;
  PtuModel* model_;
  std::optional<std::string> pending_fault_;
};

}  // namespace saccade::sim
