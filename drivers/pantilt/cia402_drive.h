// One CiA 402 drive (one PTU axis) on a CANopen bus, in profile position mode: configuration,
// the power state machine, set-points with the new-set-point handshake, halt, fault reset, and
// heartbeat/EMCY supervision. Thread-bound (shares the owner's CanOpenMaster).
#pragma once

#include <cstdint>
#include <string>

#include "pantilt/canopen_master.h"
#include "pantilt/ptu.h"

namespace saccade::pantilt {

struct CanOpenAxisConfig {
  uint8_t node_id = 1;
  double counts_per_degree = 1000.0;  // drive position units per degree; negative flips direction
  int32_t zero_offset_counts = 0;     // drive position at 0 degrees
};

// Timing of the CANopen conversation, shared by both axes.
struct CanOpenTiming {
  int sdo_timeout_ms = 100;  // per SDO try
  // Further tries after a timeout, inside one transaction: the same expedited SDO request frame
  // sent again (the master aborts the timed-out transfer first); an abort, a protocol error or a
  // bus error is not retried, and a lost or rebooted node is recover()'s (the engine's policy).
  int sdo_retries = 2;
  int state_timeout_ms = 500;            // per power-state transition and set-point acknowledge
  uint16_t heartbeat_producer_ms = 100;  // written to each node's 0x1017
  int heartbeat_consumer_ms = 350;       // a node silent for longer is lost (-> Fault)
  bool use_tpdo = true;                  // statusword + position from TPDO1, else SDO polls
};

class Cia402Drive {
 public:
  Cia402Drive(canopen::CanOpenMaster& master, std::string axis, CanOpenAxisConfig cfg, AxisLimits limits,
              const CanOpenTiming& timing);

  // Checks the device type, sets heartbeat, mode 1 and the profile, and leaves the drive in
  // "ready to switch on" (power stage off). A drive in fault gives DriveFault.
  PtuStatus configure();
  PtuStatus enable();            // -> operation enabled, set-point = current position
  PtuStatus disable();           // -> ready to switch on
  PtuStatus moveTo(double deg);  // target + new set-point handshake (change immediately)
  PtuStatus halt();              // controlword bit 8: decelerate and hold
  PtuStatus faultReset();        // rising edge of bit 7, then back to ready to switch on
  Result<bool, PtuError> targetReached();
  Result<double, PtuError> positionDeg();
  // Boot-up, heartbeat, EMCY, NMT state and statusword fault bit seen in background traffic;
  // with `powered`, a drive that left "operation enabled" too (it lost its state).
  PtuStatus supervise(bool powered = false);
  // Heartbeat clock starts now (after NMT start); a boot-up from now on is a node reset.
  void startSupervision();
  // Before recover() re-configures the node: a reset seen is acknowledged (and the TPDO1 it made
  // stale forgotten), supervision pauses until startSupervision().
  void beginRecovery();

  const std::string& name() const { return name_; }
  uint8_t node() const { return cfg_.node_id; }
  int32_t toCounts(double deg) const;
  double toDeg(int32_t counts) const;

 private:
  PtuError sdoError(const canopen::SdoError& e, bool upload, uint16_t index, uint8_t sub) const;
  Result<uint32_t, PtuError> read(uint16_t index, uint8_t sub);
  PtuStatus write(uint16_t index, uint8_t sub, uint32_t value, unsigned size);
  PtuStatus controlword(uint16_t cw);
  Result<uint16_t, PtuError> statusword();
  // Waits until (statusword & mask) == want; a fault bit ends the wait with DriveFault.
  PtuStatus waitStatus(uint16_t mask, uint16_t want, const char* what, bool fault_ok = false);
  PtuError driveFault(uint16_t sw) const;
  bool rebooted() const;  // a boot-up since startSupervision()
  PtuError resetError() const;

  canopen::CanOpenMaster& master_;
  std::string name_;  // "pan (node 1)"
  CanOpenAxisConfig cfg_;
  AxisLimits limits_;
  const CanOpenTiming& timing_;
  double supervise_since_s_ = 0.0;
  uint64_t emcy_seen_ = 0;
  bool supervising_ = false;
  uint64_t boot_ups_seen_ = 0;
};

}  // namespace saccade::pantilt
