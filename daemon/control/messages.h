// The messages between saccaded's threads. Values; moved through the queues of queues.h.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include <sys/types.h>

#include "config/config.h"
#include "control/protocol.h"
#include "control/unique_fd.h"

namespace saccade::daemon {

// control server -> controller: one validated request from one client.
struct ControlRequest {
  std::uint64_t client = 0;
  std::uint64_t seq = 0;  // the server's number for this request; echoed in the reply
  protocol::Request request;
  bool privileged = false;  // root or the configured group (already checked for mutating ones)
  uid_t uid = 0;            // the peer's credentials (SO_PEERCRED, SO_PEERGROUPS)
  gid_t gid = 0;
  std::vector<gid_t> groups;
  // The descriptor that came with the request ("fd": true): the sample or the snapshot folder,
  // opened by the client with its own rights.
  std::shared_ptr<const UniqueFd> fd;
};

// main thread -> controller: lifecycle.
struct Lifecycle {
  enum class Kind { Shutdown, Reloaded } kind = Kind::Shutdown;
  std::string detail;
  std::shared_ptr<const Config> config;  // Reloaded: the new configuration
};

// A pipeline thread (through EngineSink::wake) or the sample-prep thread has something for the
// controller: it drains the engine's events (or finishes the start) at once, not at its next tick.
struct Wake {};

// Events into the controller's inbox (several producers): the one inbox it waits on.
using ControllerEvent = std::variant<ControlRequest, Lifecycle, Wake>;

// controller -> control server: a reply for one client, or an event for every watcher (client 0).
struct ServerMessage {
  std::uint64_t client = 0;
  std::uint64_t seq = 0;  // ControlRequest::seq of the request answered; 0 for events
  std::string line;       // newline-terminated JSON
};

}  // namespace saccade::daemon
