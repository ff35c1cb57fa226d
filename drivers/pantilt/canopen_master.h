// The CANopen master subset saccade needs (Debian has no CANopen library): NMT, expedited SDO
// upload/download with timeouts and abort decoding, and monitors per node fed by the frames that
// arrive meanwhile (heartbeat, EMCY, TPDO1 = statusword + position actual). Thread-bound: the
// thread that owns the Ptu owns its master and the transport's master end.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include <linux/can.h>

#include "can/frame_transport.h"
#include "common/result.h"
#include "pantilt/canopen402_objects.h"
#include "pantilt/clock.h"
#include "pantilt/ptu.h"

namespace saccade::pantilt::canopen {

struct SdoError {
  enum class Kind { Timeout, Abort, Link, Protocol };
  Kind kind = Kind::Protocol;
  uint32_t abort_code = 0;  // Abort: the code the node sent (see sdoAbortText)
  int err = 0;              // Link: -errno from the transport
  std::string detail;       // what was wrong, in words
};

// "SDO upload 0x6041:00 from node 2: abort 0x06020000 (object does not exist ...)"
std::string describe(const SdoError& e, bool upload, uint8_t node, uint16_t index, uint8_t sub);

struct SdoData {
  uint32_t value = 0;  // little-endian bytes as received, zero-extended
  unsigned size = 4;   // data bytes (4 when the node did not indicate a size)
};

// Everything the master has heard from one node without asking.
struct NodeMonitor {
  bool heartbeat_seen = false;
  double last_heartbeat_s = 0.0;
  NmtState nmt_state = NmtState::PreOperational;
  uint64_t heartbeats = 0;
  uint64_t boot_ups = 0;

  uint64_t emergencies = 0;  // every EMCY frame, including "error reset"
  uint16_t last_emcy_code = 0;
  uint8_t last_emcy_register = 0;
  double last_emcy_s = 0.0;

  bool tpdo_seen = false;  // TPDO1: statusword (u16) + position actual (i32)
  uint16_t statusword = 0;
  int32_t position = 0;
  double last_tpdo_s = 0.0;
};

struct MasterCounters {
  uint64_t frames_received = 0;
  uint64_t frames_sent = 0;
  uint64_t sdo_requests = 0;
  uint64_t sdo_timeouts = 0;
  uint64_t sdo_aborts = 0;
  uint64_t link_errors = 0;  // transport errors other than timeouts
  uint64_t malformed = 0;    // frames too short or with a wrong command specifier
  uint64_t unexpected = 0;   // frames from unknown nodes or unused COB-IDs
};

class CanOpenMaster {
 public:
  CanOpenMaster(can::FrameTransport& bus, const Clock& clock) : bus_(bus), clock_(clock) {}

  // NMT command to one node (0 = every node). 0 or -errno.
  int sendNmt(NmtCommand cmd, uint8_t node);

  // Expedited SDO transfers. On a timeout the master sends the node an abort (0x05040000), as
  // CiA 301 asks of a client. Frames of other services that arrive meanwhile update the monitors.
  Result<SdoData, SdoError> sdoUpload(uint8_t node, uint16_t index, uint8_t sub, int timeout_ms);
  Result<Done, SdoError> sdoDownload(uint8_t node, uint16_t index, uint8_t sub, uint32_t value, unsigned size,
                                     int timeout_ms);

  // Handles every frame that arrives within timeout_ms (0: only those already queued).
  // Returns the number handled, or -errno for a transport error other than a timeout.
  int poll(int timeout_ms);

  // Monitors for node ids 1..127 (index 0 unused).
  const NodeMonitor& monitor(uint8_t node) const { return monitors_[node & kNodeMask]; }
  void resetMonitor(uint8_t node) { monitors_[node & kNodeMask] = NodeMonitor{}; }
  // The last TPDO1 is stale (the node rebooted since): read by SDO until a new one arrives.
  void forgetTpdo(uint8_t node) { monitors_[node & kNodeMask].tpdo_seen = false; }
  const MasterCounters& counters() const { return counters_; }
  const Clock& clock() const { return clock_; }

 private:
  // Sends `req` and waits for the node's SDO reply to the same index/sub. Returns the reply.
  Result<can_frame, SdoError> sdoTransfer(uint8_t node, const can_frame& req, uint16_t index, uint8_t sub,
                                          int timeout_ms);
  void dispatch(const can_frame& f);
  int send(const can_frame& f);

  can::FrameTransport& bus_;
  const Clock& clock_;
  std::array<NodeMonitor, 128> monitors_{};
  MasterCounters counters_;
};

}  // namespace saccade::pantilt::canopen
