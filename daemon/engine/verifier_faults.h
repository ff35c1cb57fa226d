// The verifier fault kinds (faults.verifier_slow, faults.verifier_throws) as a decorator over one
// verification's telephoto frame source, as withFaults() (devices/devices.h) is over the devices:
// the verifier thread has no fault code of its own, and an injected fault reaches the verifier
// through the same seam (the frame source the SIFT code pulls from) and the same report
// (search::Fault, then the recovery policy) as a real one.
#pragma once

#include <functional>

#include "engine/faults.h"
#include "verify/verifier.h"

namespace saccade::daemon {

// fire: one opportunity of a kind, true when it fires now (Engine::fire: it counts it). wait:
// waits so many seconds (real, or world seconds in lockstep), false when the thread is stopping.
struct VerifierFaultHooks {
  std::function<bool(FaultKind)> fire;
  std::function<bool(double)> wait;
};

// One verification's source, decorated. Draws the verification's one opportunity of
// verifier_slow, then of verifier_throws, now; on the first frame asked for, waits slow_delay_s
// when verifier_slow fired (no frame, i.e. false, when the wait was cut short by shutdown), then
// throws std::runtime_error from inside the frame source when verifier_throws fired, so that it
// unwinds through the SIFT code as an error of the verifier would. Neither fired: inner itself.
verify::FrameSource withVerifierFaults(verify::FrameSource inner, const VerifierFaultHooks& hooks, double slow_delay_s);

}  // namespace saccade::daemon
