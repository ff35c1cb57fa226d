#include "can/socketpair_transport.h"

#include <sys/socket.h>

#include <cerrno>

namespace saccade::can {

Result<TransportPair, int> makeSocketPairBus() {
  int fds[2];
  if (::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC | SOCK_NONBLOCK, 0, fds) != 0) {
    return Result<TransportPair, int>::failure(-errno);
  }
  TransportPair pair;
  pair.master = std::make_unique<FdTransport>(fds[0]);
  pair.nodes = std::make_unique<FdTransport>(fds[1]);
  return pair;
}

}  // namespace saccade::can
