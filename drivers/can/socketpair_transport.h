// A simulated CAN bus for tests: socketpair(AF_UNIX, SOCK_SEQPACKET) carrying one struct can_frame
// per datagram through the real read/write/poll path. One end is the master, the other the node
// simulator (which serves every node on the bus). Each end is thread-bound.
#pragma once

#include <memory>
#include <utility>

#include "can/fd_transport.h"
#include "common/result.h"

namespace saccade::can {

struct TransportPair {
  std::unique_ptr<FdTransport> master;
  std::unique_ptr<FdTransport> nodes;
};

// Returns the two connected ends, or -errno from socketpair().
Result<TransportPair, int> makeSocketPairBus();

}  // namespace saccade::can
