#include "engine/verifier_faults.h"

#include <memory>
#include <stdexcept>
#include <utility>

namespace saccade::daemon {

verify::FrameSource withVerifierFaults(verify::FrameSource inner, const VerifierFaultHooks& hooks,
                                       double slow_delay_s) {
  const bool slow = hooks.fire && hooks.fire(FaultKind::VerifierSlow);
  const bool throws = hooks.fire && hooks.fire(FaultKind::VerifierThrows);
  if (!slow && !throws) return inner;
  struct State {
    bool slow, throws;
  };
  auto state = std::make_shared<State>(State{slow, throws});
  return [state, inner = std::move(inner), wait = hooks.wait, slow_delay_s](cv::Mat& frame) -> bool {
    if (state->slow) {
      state->slow = false;
      if (wait && !wait(slow_delay_s)) return false;
    }
    if (state->throws) {
      state->throws = false;
      throw std::runtime_error("injected fault: the verifier threw");
    }
    return inner(frame);
  };
}

}  // namespace saccade::daemon
