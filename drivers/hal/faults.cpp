// The fault decorators (faults.h).
#include "hal/faults.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

namespace saccade::hal {

using nlohmann::json;

namespace {

// camera_disconnect: the grab fails as a vanished device does (Disconnected, ENODEV);
// camera_frozen: the stream re-delivers its last pair (the stamp does not advance).
class FaultyWide final : public WideSource {
 public:
  FaultyWide(std::unique_ptr<WideSource> inner, WideFaults fire) : inner_(std::move(inner)), fire_(std::move(fire)) {}
  std::string open() override { return inner_->open(); }
  cv::Size size() const override { return inner_->size(); }
  bool continuous() const override { return inner_->continuous(); }
  camera::GrabResult grab(cv::Mat& left, cv::Mat& right, std::int64_t& stamp_ns, double heading_deg,
                          Ms timeout) override {
    // Every kind gets its opportunity on every grab (a kind's `at:` counts grabs), then the first
    // that fired applies.
    const bool disconnect = fire_.disconnect();
    const bool frozen = fire_.frozen();
    injected_ = disconnect;
    if (disconnect) return camera::GrabResult::Disconnected;
    if (frozen && !last_left_.empty()) {
      last_left_.copyTo(left);
      last_right_.copyTo(right);
      stamp_ns = last_stamp_;
      return camera::GrabResult::Ok;
    }
    const auto r = inner_->grab(left, right, stamp_ns, heading_deg, timeout);
    if (r == camera::GrabResult::Ok) {
      // Frozen from the first grab: this pair is the one that repeats, its stamp never advances.
      if (!frozen) last_stamp_ = stamp_ns;
      stamp_ns = frozen ? last_stamp_ : stamp_ns;
      left.copyTo(last_left_);
      right.copyTo(last_right_);
    }
    return r;
  }
  void requestStop() override { inner_->requestStop(); }
  std::string lastError() const override {
    return injected_ ? std::string("stereo grab failed: ") + std::strerror(ENODEV) + " (camera disconnected)"
                     : inner_->lastError();
  }
  json counters() const override { return inner_->counters(); }

 private:
  std::unique_ptr<WideSource> inner_;
  WideFaults fire_;
  bool injected_ = false;
  cv::Mat last_left_, last_right_;
  std::int64_t last_stamp_ = 0;
};

// ptu_node_reset: the drive reboots as the move is sent (reset_drive); ptu_refused: moveTo is refused (Protocol, as a
// NACK or an SDO abort); ptu_timeout: the move is never acknowledged (never reached); ptu_heartbeat_lost: the drive
// goes silent, and after heartbeat_loss_s the move ends in HeartbeatLost and the PTU is at fault until recover().
class FaultyPtu final : public pantilt::Ptu {
 public:
  FaultyPtu(std::unique_ptr<pantilt::Ptu> inner, PtuFaults fire, const pantilt::Clock& clock, double heartbeat_loss_s,
            std::function<void()> reset_drive)
      : inner_(std::move(inner)),
        fire_(std::move(fire)),
        clock_(clock),
        loss_s_(heartbeat_loss_s),
        reset_drive_(std::move(reset_drive)) {}

  pantilt::PtuStatus configure() override { return inner_->configure(); }
  pantilt::PtuStatus activate() override { return inner_->activate(); }
  pantilt::PtuStatus deactivate() override {
    mode_ = Mode::None;
    return inner_->deactivate();
  }
  pantilt::PtuStatus cleanup() override {
    mode_ = Mode::None;
    fault_.reset();
    return inner_->cleanup();
  }
  pantilt::PtuStatus recover() override {
    if (fault_ && inner_->state() != pantilt::PtuState::Fault) {
      fault_.reset();
      mode_ = Mode::None;
      return pantilt::Done{};
    }
    return inner_->recover();
  }
  Result<pantilt::PtuPose, pantilt::PtuError> moveTo(double pan_deg, double tilt_deg) override {
    using R = Result<pantilt::PtuPose, pantilt::PtuError>;
    if (fault_) return R::failure({pantilt::PtuErrorCode::WrongState, "moveTo in state Fault"});
    mode_ = Mode::None;
    // Every kind gets its opportunity on every move (a kind's `at:` counts moves), then the first
    // that fired applies.
    const bool reset = reset_drive_ && fire_.node_reset();
    const bool silent = fire_.heartbeat_lost();
    const bool refused = fire_.refused();
    const bool never = fire_.timeout();
    // The drive itself reboots; the driver below has to notice (boot-up) and recover.
    if (reset) reset_drive_();
    if (silent) {
      mode_ = Mode::Silent;
      silent_since_ = clock_.now();
      return commanded(pan_deg, tilt_deg);
    }
    if (refused) return R::failure({pantilt::PtuErrorCode::Protocol, "the drive refused the move (NACK)"});
    if (never) {
      mode_ = Mode::NeverAcknowledged;
      return commanded(pan_deg, tilt_deg);
    }
    return inner_->moveTo(pan_deg, tilt_deg);
  }
  pantilt::PtuStatus stop() override {
    if (mode_ != Mode::Silent) mode_ = Mode::None;
    return inner_->stop();
  }
  Result<pantilt::PtuPose, pantilt::PtuError> position() override { return inner_->position(); }
  Result<bool, pantilt::PtuError> targetReached() override {
    if (mode_ == Mode::NeverAcknowledged) return false;
    if (mode_ == Mode::Silent) {
      if (clock_.now() - silent_since_ < loss_s_) return false;
      char what[128];
      std::snprintf(what, sizeof(what), "heartbeat lost: the drive was silent for %.2f s during a move", loss_s_);
      mode_ = Mode::None;
      fault_ = pantilt::PtuError{pantilt::PtuErrorCode::HeartbeatLost, what};
      return Result<bool, pantilt::PtuError>::failure(*fault_);
    }
    return inner_->targetReached();
  }
  pantilt::PtuStatus update() override { return inner_->update(); }
  pantilt::PtuState state() const override {
    if (fault_) return pantilt::PtuState::Fault;
    if (mode_ != Mode::None) return pantilt::PtuState::Moving;
    return inner_->state();
  }
  const pantilt::PtuLimits& limits() const override { return inner_->limits(); }
  const pantilt::PtuCounters& counters() const override { return inner_->counters(); }
  std::optional<pantilt::PtuError> lastFault() const override { return fault_ ? fault_ : inner_->lastFault(); }

 private:
  enum class Mode { None, NeverAcknowledged, Silent };
  Result<pantilt::PtuPose, pantilt::PtuError> commanded(double pan_deg, double tilt_deg) {
    bool clamped = false;
    return pantilt::applyLimits(inner_->limits(), {pan_deg, tilt_deg}, &clamped);
  }

  std::unique_ptr<pantilt::Ptu> inner_;
  PtuFaults fire_;
  const pantilt::Clock& clock_;
  double loss_s_;
  std::function<void()> reset_drive_;
  Mode mode_ = Mode::None;
  double silent_since_ = 0;
  std::optional<pantilt::PtuError> fault_;
};

}  // namespace

std::unique_ptr<WideSource> withFaults(std::unique_ptr<WideSource> inner, WideFaults faults) {
  return std::make_unique<FaultyWide>(std::move(inner), std::move(faults));
}

std::unique_ptr<Ptu> withFaults(std::unique_ptr<Ptu> inner, PtuFaults faults, const Clock& clock,
                                double heartbeat_loss_s, std::function<void()> reset_drive) {
  return std::make_unique<FaultyPtu>(std::move(inner), std::move(faults), clock, heartbeat_loss_s,
                                     std::move(reset_drive));
}

}  // namespace saccade::hal
