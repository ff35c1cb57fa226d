// The robot base that turns the whole head between views (the simulated one, sim::SimulatedBase,
// is drivers/sim's): here the interface and the external base, where an outside
// controller is asked to rotate (the daemon turns the request into an event on its control
// socket) and the rotation counts as done when that controller confirms, within a timeout.
// Thread-bound, except ExternalBase::confirm(), which is thread-safe (the control thread calls it).
#pragma once

#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>

#include "common/mutex.h"
#include "pantilt/clock.h"
#include "pantilt/ptu.h"

namespace saccade::pantilt {

class RobotBase {
 public:
  virtual ~RobotBase() = default;
  // Starts turning by delta_deg (positive: increasing heading, as the simulated base). WrongState while
  // a rotation is still in progress.
  virtual PtuStatus rotateBy(double delta_deg) = 0;
  // True once the rotation has finished (and, for the external base, been confirmed). Errors:
  // Timeout (no confirmation in time), DriveFault (the controller reported failure).
  virtual Result<bool, PtuError> done() = 0;
  virtual bool busy() const = 0;
  virtual double headingDeg() const = 0;  // [0, 360), the last confirmed heading
};

struct SimulatedBaseConfig {
  double seconds_per_90_deg = 5.0;  // the paper's T4: 20 s for 4 x 90 degrees
  double settle_s = 0.0;            // added after each rotation
  double start_heading_deg = 0.0;
};

// What the external base asks of the outside controller.
struct RotateRequest {
  uint64_t id = 0;       // echo it in confirm()
  double delta_deg = 0;  // turn by this much
  double target_heading_deg = 0;
  double timeout_s = 0;  // the base gives up after this
};

class ExternalBase : public RobotBase {
 public:
  // `emit` publishes a request (the daemon: a "rotate_request" event on the control socket).
  ExternalBase(double timeout_s, std::function<void(const RotateRequest&)> emit, const Clock& clock,
               double start_heading_deg = 0.0);

  PtuStatus rotateBy(double delta_deg) override;
  Result<bool, PtuError> done() override;
  bool busy() const override;
  double headingDeg() const override;

  // The outside controller's answer for request `id`: ok = rotated (heading_deg, if given,
  // replaces the computed target heading), or failed with a reason. Thread-safe. Errors for an
  // unknown, stale or already answered id.
  PtuStatus confirm(uint64_t id, bool ok, std::optional<double> heading_deg = std::nullopt, std::string reason = {});
  std::optional<RotateRequest> pending() const;

 private:
  double timeout_s_;
  std::function<void(const RotateRequest&)> emit_;
  const Clock& clock_;
  mutable saccade::Mutex mutex_;
  double heading_deg_ SACCADE_GUARDED_BY(mutex_);
  uint64_t next_id_ SACCADE_GUARDED_BY(mutex_) = 1;
  std::optional<RotateRequest> pending_ SACCADE_GUARDED_BY(mutex_);
  double deadline_s_ SACCADE_GUARDED_BY(mutex_) = 0;
  enum class Answer { None, Ok, Failed } answer_ SACCADE_GUARDED_BY(mutex_) = Answer::None;
  std::string reason_ SACCADE_GUARDED_BY(mutex_);
  double answered_heading_ SACCADE_GUARDED_BY(mutex_) = 0;
};

}  // namespace saccade::pantilt
