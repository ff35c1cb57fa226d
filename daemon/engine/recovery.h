// The one recovery policy (issue 15): what the engine does about a device fault, injected or
// real, and about a stage that overran its deadline. Pure, beside the search machine: no thread,
// clock or device; the engine feeds it what happened and carries out what it decides.
// Configuration: faults.recovery (docs/config.md, "faults:").
#pragma once

#include <optional>
#include <string>

#include "engine/faults.h"
#include "search/search.h"

namespace saccade::daemon {

class RecoveryPolicy {
 public:
  explicit RecoveryPolicy(RecoveryConfig config = {}) : config_(config) {}
  void reconfigure(const RecoveryConfig& config) { config_ = config; }
  const RecoveryConfig& config() const { return config_; }

  enum class Act {
    Drop,         // the machine never sees it (stale, or no search to end)
    Pass,         // hand the event to the machine as it is (a recoverable verifier fault: skip)
    Fatal,        // hand it to the machine as unrecoverable: the search ends in Fault
    RetryMove,    // re-send the current move (a new move number); the machine does not see it
    RetryVerify,  // re-send the current verification (a new number); the machine does not see it
    Timeout,      // hand the machine search::Timeout{device}
  };
  struct Decision {
    Act act = Act::Pass;
    std::optional<FaultReport> report;
    search::Device device = search::Device::Ptu;  // Timeout: whose
    bool cancel_verification = false;             // Timeout of the verifier: abandon it
  };

  // The machine sent a new move or verification: its retries start afresh.
  void newMove() { retries_used_ = 0; }
  void newVerification() { verify_retries_used_ = 0; }
  int retriesUsed() const { return retries_used_; }

  // A device fault from a pipeline thread. kind: the report's kind ("ptu_refused", ...); active:
  // a search is running. Stale replies are the engine's to drop before asking.
  Decision onFault(const search::Fault& fault, const std::string& kind, bool active);

  // The machine has been in state for in_stage_s real seconds. stabilisation_s: the current
  // bound; time_scale: world seconds per real second (the PTU's deadline is in world time, with
  // at least 0.5 s of real time so that a loaded machine is not taken for a drive fault).
  std::optional<Decision> onStage(search::State state, double in_stage_s, double stabilisation_s, double time_scale);

  // Real seconds a move may take before its deadline.
  double moveDeadlineS(double stabilisation_s, double time_scale) const;

 private:
  Decision retryOrGiveUp(const std::string& kind, const std::string& what, search::Device device);

  RecoveryConfig config_;
  int retries_used_ = 0;
  int verify_retries_used_ = 0;
};

}  // namespace saccade::daemon
