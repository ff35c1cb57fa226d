// The pan-tilt unit (PTU) contract the daemon drives: a lifecycle whose states say what the
// hardware is doing physically, moves that never leave the configured limits, stop mid-move,
// faults as values with context, and counters. Implementations are thread-bound: one thread (the
// daemon's "ptu" thread) owns a Ptu and calls every method.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "common/result.h"

namespace saccade::pantilt {

// Lifecycle. What each state means physically (every driver documents its own mapping too):
//  Unconfigured  no connection to the hardware; nothing is known about it.
//  Inactive      the bus/serial link is open and the drives answer, but their power stages are
//                off: motors unpowered, holding brakes engaged. Safe to touch.
//  Active        power stages on, brakes released, the axes hold position at standstill.
//  Moving        Active with a set-point in progress (target not yet reached).
//  Fault         a drive reported a fault, a heartbeat or the link was lost, or the link failed
//                repeatedly. Drives are expected to have braked; moves are refused until
//                recover() (which clears drive faults and returns to Inactive).
enum class PtuState { Unconfigured, Inactive, Active, Moving, Fault };
const char* toString(PtuState s);

enum class PtuErrorCode {
  WrongState,     // the call is not allowed in the current lifecycle state
  OutOfLimits,    // a target outside the limits with LimitPolicy::Reject (nothing was sent)
  Timeout,        // the device did not answer in time (after the configured retries)
  Link,           // bus or serial I/O error, or corrupted replies (CRC, framing) after retries
  Protocol,       // the device refused a request (SDO abort, Modbus exception) or a CANopen
                  // reply made no sense
  DriveFault,     // the drive itself reports a fault (EMCY, statusword or status register)
  HeartbeatLost,  // a CANopen node's heartbeat did not arrive within the consumer time
  Config,         // inconsistent configuration
};
const char* toString(PtuErrorCode c);

struct PtuError {
  PtuErrorCode code = PtuErrorCode::Protocol;
  std::string context;  // what was being done and the device's words, e.g. "tilt (node 2): SDO ..."
  int errno_value = 0;  // for Link and Timeout, when known
  std::string message() const;  // "<code>: <context>[ (<strerror>)]"
};

struct Done {};  // the value of an operation that only succeeds or fails
using PtuStatus = Result<Done, PtuError>;

struct PtuPose {
  double pan_deg = 0.0;
  double tilt_deg = 0.0;
};

struct AxisLimits {
  double min_deg = -90.0;
  double max_deg = 90.0;
  double max_velocity_dps = 60.0;    // profile velocity commanded to the drive
  double acceleration_dps2 = 240.0;  // profile acceleration and deceleration
};

// What moveTo() does with a target outside [min_deg, max_deg] of either axis.
enum class LimitPolicy {
  Reject,  // return OutOfLimits and command nothing (the default: a bad target is a bug upstream)
  Clamp,   // command the nearest in-limit pose and count it in clamped_moves
};

struct PtuLimits {
  AxisLimits pan{-170.0, 170.0, 90.0, 360.0};
  AxisLimits tilt{-30.0, 60.0, 60.0, 240.0};
  LimitPolicy policy = LimitPolicy::Reject;
  double target_tolerance_deg = 0.05;  // |actual - target| under which a driver may call it reached
};

// Checks limits for consistency (min < max, positive velocity and acceleration).
Result<Done, PtuError> validate(const PtuLimits& limits);

// Applies the limit policy: the pose to command, or OutOfLimits naming the axis and the range.
// `clamped` is set when Clamp changed the pose. Non-finite targets are always rejected.
Result<PtuPose, PtuError> applyLimits(const PtuLimits& limits, PtuPose target, bool* clamped);

// Hot-path events are counted here rather than logged each time; `saccadectl status` shows them.
struct PtuCounters {
  uint64_t moves = 0;           // moveTo() calls that commanded a set-point
  uint64_t rejected_moves = 0;  // refused by the limits (Reject) or the state
  uint64_t clamped_moves = 0;   // changed by the limits (Clamp)
  uint64_t stops = 0;
  uint64_t faults = 0;          // transitions into Fault
  uint64_t recoveries = 0;      // successful recover()
  uint64_t timeouts = 0;        // requests that timed out (each try)
  uint64_t retries = 0;         // requests repeated after a timeout or CRC error
  uint64_t link_errors = 0;     // I/O errors and malformed frames
  uint64_t protocol_errors = 0; // SDO aborts, Modbus exceptions
  uint64_t emergencies = 0;     // CANopen EMCY frames received (including "error reset")
};

class Ptu {
 public:
  virtual ~Ptu() = default;

  // Unconfigured -> Inactive: open the link, check the drives answer, set modes and profiles.
  virtual PtuStatus configure() = 0;
  // Inactive -> Active: power the drives and release the brakes. The set-point is the current
  // position, so nothing moves.
  virtual PtuStatus activate() = 0;
  // Active/Moving -> Inactive: stop, then power off (brakes engage).
  virtual PtuStatus deactivate() = 0;
  // Any state -> Unconfigured: power off if possible and close the link.
  virtual PtuStatus cleanup() = 0;
  // Fault -> Inactive: clear drive faults (CiA 402 fault reset, Modbus fault-reset coil) and check
  // the link answers again. activate() then powers up.
  virtual PtuStatus recover() = 0;

  // Active/Moving -> Moving: command a new target (replacing any move in progress). Returns the
  // pose actually commanded (clamped under LimitPolicy::Clamp). Never commands outside the limits.
  virtual Result<PtuPose, PtuError> moveTo(double pan_deg, double tilt_deg) = 0;
  // Moving -> Active: decelerate to standstill where the axes are now. A no-op when Active.
  virtual PtuStatus stop() = 0;

  // The measured pose (Inactive, Active, Moving).
  virtual Result<PtuPose, PtuError> position() = 0;
  // True once both axes report the target reached; moves Moving -> Active.
  virtual Result<bool, PtuError> targetReached() = 0;
  // Processes pending bus traffic and timers (heartbeats). Call at least every few ms while
  // configured; position() and targetReached() call it too.
  virtual PtuStatus update() = 0;

  virtual PtuState state() const = 0;
  virtual const PtuLimits& limits() const = 0;
  virtual const PtuCounters& counters() const = 0;
  // The error that caused the current (or last) Fault.
  virtual std::optional<PtuError> lastFault() const = 0;
};

}  // namespace saccade::pantilt
