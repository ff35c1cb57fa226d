// Seeded fault injection.
#include "engine/faults.h"

#include <algorithm>

#include "engine/counters.h"
#include "engine/search_engine.h"

namespace saccade::daemon {

const char* toString(FaultKind k) {
  switch (k) {
    case FaultKind::CameraDisconnect:
      return "camera_disconnect";
    case FaultKind::CameraFrozen:
      return "camera_frozen";
    case FaultKind::PtuTimeout:
      return "ptu_timeout";
    case FaultKind::PtuRefused:
      return "ptu_refused";
    case FaultKind::PtuHeartbeatLost:
      return "ptu_heartbeat_lost";
    case FaultKind::VerifierSlow:
      return "verifier_slow";
    case FaultKind::VerifierThrows:
      return "verifier_throws";
    case FaultKind::SnapshotEnospc:
      return "snapshot_enospc";
    case FaultKind::PtuNodeReset:
      return "ptu_node_reset";
  }
  return "?";
}

bool FaultsConfig::anyActive() const {
  return std::any_of(spec.begin(), spec.end(), [](const FaultSpec& s) { return s.active(); });
}

FaultInjector::FaultInjector(const FaultsConfig& config) : config_(config), any_(config.anyActive()) {
  for (int i = 0; i < kNumFaultKinds; ++i) {
    // Distinct, reproducible streams per kind (seed_seq mixes the pair well).
    std::seed_seq seq{static_cast<std::uint32_t>(config.seed), static_cast<std::uint32_t>(i), 0x5acc4deu};
    state_[static_cast<std::size_t>(i)].rng.seed(seq);
  }
}

bool FaultInjector::fire(FaultKind k) {
  if (!any_) return false;
  const FaultSpec& spec = config_[k];
  if (!spec.active()) return false;
  MutexLock lock(mutex_);
  State& s = state_[static_cast<std::size_t>(k)];
  ++s.opportunity;
  // Always draw, so that the random sequence does not depend on the scheduled ones.
  const double u = std::uniform_real_distribution<double>(0.0, 1.0)(s.rng);
  if (s.remaining > 0) {
    --s.remaining;
    ++s.injected;
    return true;
  }
  const bool scheduled = std::find(spec.at.begin(), spec.at.end(), static_cast<int>(s.opportunity)) != spec.at.end();
  if (!scheduled && !(u < spec.probability)) return false;
  s.remaining = std::max(0, spec.count - 1);
  ++s.injected;
  return true;
}

std::uint64_t FaultInjector::injected(FaultKind k) const {
  MutexLock lock(mutex_);
  return state_[static_cast<std::size_t>(k)].injected;
}

std::uint64_t FaultInjector::injectedTotal() const {
  MutexLock lock(mutex_);
  std::uint64_t n = 0;
  for (const auto& s : state_) n += s.injected;
  return n;
}

void FaultReporter::report(const EngineSink& sink, const FaultReport& r) {
  bump(counters_.faults_reported);
  if (r.action == "fault") bump(counters_.faults_fatal);
  ++reported_[r.kind];
  ++total_[r.kind];
  sink.event("fault", {{"device", r.device}, {"fault", r.kind}, {"action", r.action}, {"detail", r.message}},
             "fault: " + r.device + ": " + r.message + " [" + r.action + "]");
}

}  // namespace saccade::daemon
