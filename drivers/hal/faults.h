// Fault injection as decorators over any device (issue 28): an injected fault takes the same path
// through the device interfaces, the pipeline threads and the recovery policy as a real one. Each
// decorator is given one opportunity function per kind (daemon: FaultInjector::fire, counted);
// every kind gets its opportunity on every grab or move, in the order below, then the first that
// fired applies.
#pragma once

#include <functional>
#include <memory>

#include "hal/clock.h"
#include "hal/ptu.h"
#include "hal/wide_source.h"

namespace saccade::hal {

// camera_disconnect: the grab fails as a vanished device does (Disconnected, ENODEV);
// camera_frozen: the stream re-delivers its last pair (the stamp does not advance).
struct WideFaults {
  std::function<bool()> disconnect, frozen;
};
std::unique_ptr<WideSource> withFaults(std::unique_ptr<WideSource> inner, WideFaults faults);

// node_reset: the drive reboots as the move is sent (reset_drive; only when it is set);
// heartbeat_lost: the drive goes silent, and after heartbeat_loss_s (world seconds) the move ends
// in HeartbeatLost and the PTU is at fault until recover(); refused: moveTo is refused (Protocol,
// as a NACK or an SDO abort); timeout: the move is never acknowledged (never reached).
struct PtuFaults {
  std::function<bool()> node_reset, heartbeat_lost, refused, timeout;
};
std::unique_ptr<Ptu> withFaults(std::unique_ptr<Ptu> inner, PtuFaults faults, const Clock& clock,
                                double heartbeat_loss_s, std::function<void()> reset_drive = {});

}  // namespace saccade::hal
