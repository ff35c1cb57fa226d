// The CAN frame-transport seam: CANopen code talks to a bus only through send()/receive(), so the
// same master runs over SocketCAN on a robot and over a socketpair in tests. Thread-bound: one
// thread per transport object (the two ends of a socketpair may live on different threads).
#pragma once

#include <linux/can.h>

namespace saccade::can {

class FrameTransport {
 public:
  virtual ~FrameTransport() = default;

  // Sends one classic CAN frame. timeout_ms < 0 waits forever, 0 does not wait.
  // Returns 0, -ETIMEDOUT when the bus did not accept it in time, or another -errno.
  virtual int send(const struct can_frame& frame, int timeout_ms) = 0;

  // Receives one frame. Returns 0, -ETIMEDOUT when none arrived in time, -EPIPE when the other
  // end is gone, -EBADMSG for a datagram that is not one struct can_frame, or another -errno.
  virtual int receive(struct can_frame& frame, int timeout_ms) = 0;
};

}  // namespace saccade::can
