#include "can/socketcan_transport.h"

#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace saccade::can {

namespace {
using OpenResult = Result<std::unique_ptr<SocketCanTransport>, int>;
}

OpenResult SocketCanTransport::open(const std::string& ifname, const std::vector<CanFilter>& filters) {
  if (ifname.empty()) return OpenResult::failure(-EINVAL);
  if (ifname.size() >= IFNAMSIZ) return OpenResult::failure(-ENAMETOOLONG);
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC | SOCK_NONBLOCK, CAN_RAW);
  if (fd < 0) return OpenResult::failure(-errno);
  auto fail = [fd](int err) {
    ::close(fd);
    return OpenResult::failure(-err);
  };

  struct ifreq ifr{};
  std::memcpy(ifr.ifr_name, ifname.c_str(), ifname.size() + 1);
  if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0) return fail(errno);

  if (!filters.empty()) {
    std::vector<struct can_filter> raw(filters.size());
    for (size_t i = 0; i < filters.size(); ++i) raw[i] = {filters[i].id, filters[i].mask};
    if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, raw.data(),
                     static_cast<socklen_t>(raw.size() * sizeof(struct can_filter))) < 0) {
      return fail(errno);
    }
  }

  struct sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (::bind(fd, reinterpret_cast<struct sockaddr*>(&addr), sizeof addr) < 0) return fail(errno);
  return std::unique_ptr<SocketCanTransport>(new SocketCanTransport(fd, ifname));
}

bool socketCanAvailable(std::string* why) {
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    if (why) *why = std::string("socket(PF_CAN, SOCK_RAW, CAN_RAW) failed: ") + std::strerror(errno);
    return false;
  }
  ::close(fd);
  return true;
}

}  // namespace saccade::can
