// A FrameTransport over a file descriptor that carries one struct can_frame per read()/write():
// a SocketCAN raw socket or one end of a SOCK_SEQPACKET socketpair. Thread-bound.
#pragma once

#include "can/frame_transport.h"

namespace saccade::can {

class FdTransport : public FrameTransport {
 public:
  explicit FdTransport(int fd) : fd_(fd) {}  // takes ownership of fd
  ~FdTransport() override;
  FdTransport(const FdTransport&) = delete;
  FdTransport& operator=(const FdTransport&) = delete;

  int send(const struct can_frame& frame, int timeout_ms) override;
  int receive(struct can_frame& frame, int timeout_ms) override;
  int fd() const { return fd_; }

 private:
  // Waits for `events` on fd_, retrying on EINTR with the remaining time. 0, -ETIMEDOUT or -errno.
  int waitFor(short events, int timeout_ms);
  int fd_;
};

}  // namespace saccade::can
