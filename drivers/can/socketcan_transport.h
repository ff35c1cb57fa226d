// SocketCAN: a raw AF_CAN socket bound to one interface (e.g. "can0"), with CAN_RAW_FILTER so the
// kernel drops frames the master does not care about. Thread-bound.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "can/fd_transport.h"
#include "common/result.h"

namespace saccade::can {

struct CanFilter {
  canid_t id;
  canid_t mask;
};

class SocketCanTransport : public FdTransport {
 public:
  // Opens and binds the socket. Errors are -errno: -EAFNOSUPPORT where the kernel has no AF_CAN,
  // -ENODEV for an unknown interface, -ENAMETOOLONG for a name longer than IFNAMSIZ-1.
  // An empty filter list receives every frame.
  static Result<std::unique_ptr<SocketCanTransport>, int> open(const std::string& ifname,
                                                                const std::vector<CanFilter>& filters);

  const std::string& ifname() const { return ifname_; }

 private:
  SocketCanTransport(int fd, std::string ifname) : FdTransport(fd), ifname_(std::move(ifname)) {}
  std::string ifname_;
};

// True when this kernel can create AF_CAN raw sockets (the can and can_raw modules); otherwise
// `why` says what failed, for a test's skip message.
bool socketCanAvailable(std::string* why);

}  // namespace saccade::can
