// The one recovery policy (issues 15 and 28): what the engine does about a device fault, injected
// or real, about a stage that overran its deadline, about a failed camera grab (re-grab, wait for
// a fresh pair, give up) and about a PTU that does not come back (reconnect again, give up), and
// which PTU errors may clear on a retry. Pure, beside the search machine: no thread, clock or
// device; the pipeline threads and the controller report what happened and carry out what it
// decides. Every timing is a configuration key: faults.recovery (docs/config.md, "faults:").
#pragma once

#include <optional>
#include <string>

#include "engine/faults.h"
#include "pantilt/ptu.h"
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

  // ---- the pipeline threads' questions ----
  // These read the configuration only (const): a pipeline thread asks a policy of its own, built
  // from its job's configuration snapshot; the retry counts above are the controller's.

  // One requested stereo pair (the grab thread): what the last grab gave.
  enum class GrabOutcome {
    Fresh,         // a new pair exposed at or after the request
    Stale,         // a new pair, exposed before the request
    NoFrame,       // no pair within the grab's timeout
    Frozen,        // a pair whose stamp did not advance
    Disconnected,  // the source lost the camera and is recovering
    Failed,        // the source gave up
    Stopped,       // the source was stopped (shutdown)
  };
  enum class GrabAct {
    Deliver,    // hand the pair on
    GrabAgain,  // grab again at once (waiting for a fresh pair)
    ReGrab,     // report `kind` (action retry), wait delay_s, grab again
    GiveUp,     // the cameras are at fault: search::Fault{Cameras, message, false}, `kind`
    Abandon,    // nothing to report (shutdown)
  };
  struct GrabDecision {
    GrabAct act = GrabAct::GrabAgain;
    double delay_s = 0;  // ReGrab: real seconds (world seconds in lockstep)
    const char* kind = "";
    std::string message;  // ReGrab: the report's detail; GiveUp: the fault's message
  };
  // regrabs: re-grabs already made for this pair; waited_s: real seconds since the request was
  // taken; detail: the source's own words (lastError()), may be empty.
  GrabDecision onGrab(GrabOutcome outcome, int regrabs, double waited_s, const std::string& detail) const;
  // Real seconds the grab thread waits after a camera that gave up, between requests (grab and
  // tele-grab threads), before it grabs again.
  double cameraFailedWaitS() const { return config_.camera_failed_wait_s; }
  // How long the verifier waits for a fresh telephoto frame before tele_timeout (real seconds).
  double teleFrameTimeoutS() const { return config_.tele_frame_timeout_s; }

  // A PTU error (the ptu thread): its report kind and whether a retry may clear it (a link,
  // timeout, refusal or drive fault may; a lost heartbeat, a bad target or a wrong state ends the
  // search).
  struct PtuErrorClass {
    const char* kind;
    bool recoverable;
  };
  static PtuErrorClass classify(pantilt::PtuErrorCode code);

  // The faulted PTU's recover() failed with code after elapsed_s real seconds of trying (the ptu
  // thread, before a move): try again after delay_s, or give up (the move faults, and onFault()
  // decides about the move).
  struct ReconnectDecision {
    bool again = false;
    double delay_s = 0;  // real seconds (world seconds in lockstep)
  };
  ReconnectDecision onRecoverFailed(pantilt::PtuErrorCode code, double elapsed_s) const;

 private:
  Decision retryOrGiveUp(const std::string& kind, const std::string& what, search::Device device);

  RecoveryConfig config_;
  int retries_used_ = 0;
  int verify_retries_used_ = 0;
};

}  // namespace saccade::daemon
