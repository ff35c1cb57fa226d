#include "can/fd_transport.h"

#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <chrono>

namespace saccade::can {

FdTransport::~FdTransport() {
  if (fd_ >= 0) ::close(fd_);
}

int FdTransport::waitFor(short events, int timeout_ms) {
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::milliseconds(timeout_ms < 0 ? 0 : timeout_ms);
  for (;;) {
    int wait_ms = -1;
    if (timeout_ms >= 0) {
      const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now());
      wait_ms = left.count() > 0 ? static_cast<int>(left.count()) : 0;
    }
    struct pollfd p{fd_, events, 0};
    const int n = ::poll(&p, 1, wait_ms);
    if (n < 0) {
      if (errno == EINTR) continue;
      return -errno;
    }
    if (n == 0) return -ETIMEDOUT;
    if (p.revents & POLLNVAL) return -EBADF;
    // POLLHUP with data still queued: let read() drain it first; read() returns 0 once empty.
    if (p.revents & (events | POLLHUP | POLLERR)) return 0;
  }
}

int FdTransport::send(const struct can_frame& frame, int timeout_ms) {
  if (const int rc = waitFor(POLLOUT, timeout_ms); rc < 0) return rc;
  for (;;) {
    const ssize_t n = ::write(fd_, &frame, sizeof frame);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return errno == EAGAIN ? -ETIMEDOUT : -errno;
    return n == static_cast<ssize_t>(sizeof frame) ? 0 : -EIO;
  }
}

int FdTransport::receive(struct can_frame& frame, int timeout_ms) {
  if (const int rc = waitFor(POLLIN, timeout_ms); rc < 0) return rc;
  for (;;) {
    // One datagram per frame; a longer one is truncated by read(), so read one byte more to see it.
    unsigned char buf[sizeof(struct can_frame) + 1];
    const ssize_t n = ::read(fd_, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return errno == EAGAIN ? -ETIMEDOUT : -errno;
    if (n == 0) return -EPIPE;
    if (n != static_cast<ssize_t>(sizeof frame)) return -EBADMSG;
    std::memcpy(&frame, buf, sizeof frame);
    if (frame.can_dlc > CAN_MAX_DLEN) return -EBADMSG;
    return 0;
  }
}

}  // namespace saccade::can
