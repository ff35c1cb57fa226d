// A pan-tilt unit of register-mapped servo drives on Modbus RTU (serial) or TCP, through
// libmodbus. Thread-bound.
//
// Lifecycle, physically:
//  Unconfigured  no serial port / TCP connection.
//  Inactive      link open, status registers answer, both enable outputs written 0: power stage
//                off, brake engaged.
//  Active        enable outputs 1 and both status "enabled" bits set: powered, holding position.
//  Moving        target registers written; "reached" not yet set on both axes. stop() writes the
//                halt outputs (or, without them, re-targets the actual position).
//  Fault         a status "fault" bit, an "enabled" bit clear while powered (the drive restarted),
//                or timeouts / I/O errors (after the retries) while powered. recover() re-opens the link if it was lost
//                (a new libmodbus context: TCP connect to host:port, RTU re-opens the serial device, then the profile
//                velocities configure() wrote), writes the fault-reset output, waits for the
//                fault bits to clear and powers off (Inactive); activate() then powers up.
// Every failed request is reported with the function, the address, the slave and libmodbus's
// words ("pan: read input registers 4 x1 (slave 1): Response timed out after 3 tries"); link
// errors and timeouts are prefixed with the link ("Modbus TCP 10.0.0.5:502: link lost: ...").
// The retries (link.retries) are inside one transaction: the same request frame sent again after
// a timeout, a garbled reply (CRC, framing, another slave) or a serial I/O error. A lost link
// (connection reset or refused, EPIPE, EBADF, peer closed, timeouts past the retries) is never
// re-opened inside a request: it is not used again, and later requests fail at once until
// recover() or activate() re-opens it (the engine's recovery policy decides when and how often).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "pantilt/clock.h"
#include "pantilt/modbus_registers.h"
#include "pantilt/ptu_base.h"

typedef struct _modbus modbus_t;  // NOLINT(modernize-use-using): libmodbus's own declaration

namespace saccade::pantilt {

struct ModbusLinkConfig {
  enum class Kind { Rtu, Tcp };
  Kind kind = Kind::Rtu;
  std::string device = "/dev/ttyUSB0";  // RTU
  int baud = 115200;
  char parity = 'N';  // N, E or O
  int data_bits = 8;
  int stop_bits = 1;
  std::string host = "127.0.0.1";  // TCP
  int port = 502;
  int slave_id = 1;
  int response_timeout_ms = 100;  // per try
  int retries = 2;                // further tries after a timeout, CRC or framing error
};

struct ModbusPtuConfig {
  ModbusLinkConfig link;
  modbus::RegisterMap registers = modbus::defaultRegisterMap();
  int state_timeout_ms = 500;        // for enable / disable / fault reset to show in the status
  int status_poll_interval_ms = 20;  // update() reads the status registers at most this often
};

class ModbusPtu : public PtuBase {
 public:
  ModbusPtu(ModbusPtuConfig config, PtuLimits limits, const Clock& clock);
  ~ModbusPtu() override;

 protected:
  PtuStatus doConfigure() override;
  PtuStatus doActivate() override;
  PtuStatus doDeactivate() override;
  void doCleanup() override;
  PtuStatus doRecover() override;
  PtuStatus doMoveTo(PtuPose target) override;
  PtuStatus doStop() override;
  Result<PtuPose, PtuError> doPosition() override;
  Result<bool, PtuError> doTargetReached() override;
  PtuStatus doUpdate() override;

 private:
  struct Status {
    uint16_t pan = 0, tilt = 0;
  };
  // One request with retries; `op` returns libmodbus's rc (-1 with errno on failure).
  template <typename Op>
  PtuStatus transact(const char* axis, const char* function, uint16_t address, int count, Op op);
  PtuStatus writeBit(const char* axis, modbus::BitOutput out, bool value);
  PtuStatus writeInt32(const char* axis, uint16_t address, int32_t value);
  PtuStatus readInt32(const char* axis, modbus::ValueInput in, int32_t* value);
  PtuStatus readWord(const char* axis, modbus::ValueInput in, uint16_t* value);
  Result<Status, PtuError> readStatus();
  // Waits until both status words satisfy `want`; a fault bit ends it unless fault_ok.
  template <typename Pred>
  PtuStatus waitStatus(const char* what, Pred want, bool fault_ok = false);
  // A new libmodbus context for the configured link, connected; on failure nothing stays open.
  PtuStatus openLink(const char* what);
  void closeLink();
  // closeLink(), openLink() and the profile configure() wrote: a link lost is usable again.
  PtuStatus reopenLink();
  PtuStatus writeProfile();
  PtuError faultError(const Status& s) const;
  // Active or Moving, but a drive's "enabled" bit is clear: DriveFault.
  std::optional<PtuError> poweredMismatch(const Status& s) const;
  bool bit(uint16_t word, int n) const { return n >= 0 && n < 16 && ((word >> n) & 1u); }

  ModbusPtuConfig config_;
  const Clock& clock_;
  std::string where_;  // "Modbus TCP host:port" or "Modbus RTU /dev/ttyUSB0"
  modbus_t* ctx_ = nullptr;
  bool link_lost_ = false;  // a request failed on the link itself: re-open before the next one
  std::string link_lost_why_;
  double last_status_s_ = -1e9;
  bool dirty_ = false;  // a request failed: late replies may still come; flush before the next
};

}  // namespace saccade::pantilt
