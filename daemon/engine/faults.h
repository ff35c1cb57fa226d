// Fault injection for the simulated engine (the faults: section of the configuration), the
// recovery policy the engine applies to every fault, injected or real, and the one way both
// engines report a fault. FaultsConfig is a value; FaultInjector is thread-safe (one mutex; each
// kind draws from its own seeded generator so that one kind's draws never shift another's).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <mutex>
#include <random>
#include <string>
#include <vector>

#include "common/mutex.h"

namespace saccade::daemon {

struct Counters;
struct EngineSink;

enum class FaultKind {
  CameraDisconnect,  // a stereo grab fails with ENODEV (the camera is gone for `count` grabs)
  CameraFrozen,      // the stream repeats its last frame (the sequence number does not advance)
  PtuTimeout,        // a move is never acknowledged (no arrival, no settled)
  PtuRefused,        // the drive refuses a move (a NACK / SDO abort)
  PtuHeartbeatLost,  // the drive goes silent during a move (no heartbeat)
  VerifierSlow,      // a verification takes delay_s longer
  VerifierThrows,    // the verifier throws (an exception out of the SIFT code)
  SnapshotEnospc,    // a snapshot or picture file write fails with ENOSPC
  PtuNodeReset,      // a CANopen drive reboots during a move (mock hardware only: boot-up, state lost)
};
inline constexpr int kNumFaultKinds = 9;
const char* toString(FaultKind k);  // the configuration key, e.g. "camera_disconnect"

// When one kind fires. An "opportunity" is one chance for the fault: a grab (camera kinds), a
// move (PTU kinds), a verification (verifier kinds), a file write (snapshot_enospc), counted
// from 1 since the daemon started.
struct FaultSpec {
  double probability = 0;  // per opportunity, drawn from the kind's generator
  std::vector<int> at;     // and at these opportunities for certain (tests)
  int count = 1;           // once fired, this many consecutive opportunities fail
  double delay_s = 2.0;    // verifier_slow: extra time per verification (real seconds)
  bool active() const { return probability > 0 || !at.empty(); }
};

// How the engine answers faults (whether injected or not).
struct RecoveryConfig {
  int camera_retries = 3;  // re-grabs after a failed or frozen grab before Fault
  double camera_retry_delay_s = 0.05;
  int ptu_retries = 1;                     // re-sent moves after a timeout or a refusal before Fault
  double move_timeout_s = 5;               // world seconds a move may take to arrive and settle (on top of
                                           // stabilisation_s); at least 0.5 s of real time
  int verifier_retries = 1;                // re-sent verifications after a verifier error before the skip
  double verify_timeout_s = 30;            // a verification longer than this skips the candidate
  double maps_timeout_s = 20;              // no maps this long after a request: cameras Fault
  double heartbeat_loss_s = 0.2;           // how long a silent drive is waited for before Fault
  double ptu_reconnect_s = 3;              // real seconds a lost PTU link is re-tried before the move faults
  double ptu_reconnect_interval_s = 0.25;  // between those tries (real seconds)
  double camera_fresh_timeout_s = 3;       // real seconds a request waits for a pair exposed after it
  double camera_failed_wait_s = 0.1;       // after a camera that gave up, before its next grab (real s)
  double tele_frame_timeout_s = 2;         // the verifier's wait for a fresh telephoto frame (real s)
};

struct FaultsConfig {
  int seed = 1;
  std::array<FaultSpec, kNumFaultKinds> spec{};
  RecoveryConfig recovery;
  FaultSpec& operator[](FaultKind k) { return spec[static_cast<std::size_t>(k)]; }
  const FaultSpec& operator[](FaultKind k) const { return spec[static_cast<std::size_t>(k)]; }
  bool anyActive() const;
};

class FaultInjector {
 public:
  explicit FaultInjector(const FaultsConfig& config);

  // One opportunity of kind k: true when the fault fires now (counts it as injected).
  bool fire(FaultKind k);
  std::uint64_t injected(FaultKind k) const;
  std::uint64_t injectedTotal() const;
  const FaultsConfig& config() const { return config_; }

 private:
  struct State {
    std::mt19937_64 rng;
    std::uint64_t opportunity = 0;
    int remaining = 0;  // consecutive opportunities still to fail
    std::uint64_t injected = 0;
  };
  const FaultsConfig config_;
  const bool any_;
  mutable saccade::Mutex mutex_;
  std::array<State, kNumFaultKinds> state_ SACCADE_GUARDED_BY(mutex_);
};

// A fault as watchers, the journal and `status` see it (docs/config.md "faults:").
struct FaultReport {
  std::string device;  // cameras | ptu | verifier | base | disk | search
  std::string kind;    // a FaultKind name, or what was detected (e.g. "verify_timeout")
  std::string message;
  std::string action;  // retry | skip | continue | fault | ignored
};

// Reports faults for one engine: a `fault` watch event (device, fault, action, detail), a
// journal/stderr line "fault: <device>: <detail> [<action>]", counters.faults_reported (and
// faults_fatal for action "fault"), a count per kind for `search.faults.reported` (the current or
// last search) and one since start (`faults.reported`, the metrics). Controller thread only,
// like the status it feeds.
class FaultReporter {
 public:
  explicit FaultReporter(Counters& counters) : counters_(counters) {}
  void report(const EngineSink& sink, const FaultReport& r);
  // A new search: its own counts start from zero (issue 27: a search listed the faults of
  // searches long over).
  void beginSearch() { reported_.clear(); }
  const std::map<std::string, std::uint64_t>& reported() const { return reported_; }
  const std::map<std::string, std::uint64_t>& reportedSinceStart() const { return total_; }

 private:
  Counters& counters_;
  std::map<std::string, std::uint64_t> reported_;
  std::map<std::string, std::uint64_t> total_;
};

}  // namespace saccade::daemon
