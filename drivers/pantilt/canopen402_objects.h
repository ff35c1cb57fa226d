// CANopen (CiA 301) and CiA 402 drive-profile constants used by the master and the node simulator:
// COB-IDs, NMT commands, SDO command specifiers, abort codes, object indices, controlword and
// statusword bits. Constants only; safe from any thread.
#pragma once

#include <cstdint>

namespace saccade::pantilt::canopen {

// ---- COB-IDs (predefined connection set, 11-bit identifiers; add the node id 1..127) ----------
inline constexpr uint32_t kCobNmt = 0x000;
inline constexpr uint32_t kCobSync = 0x080;
inline constexpr uint32_t kCobEmcyBase = 0x080;
inline constexpr uint32_t kCobTpdo1Base = 0x180;
inline constexpr uint32_t kCobRpdo1Base = 0x200;
inline constexpr uint32_t kCobSdoTxBase = 0x580;  // server -> client (the node answers)
inline constexpr uint32_t kCobSdoRxBase = 0x600;  // client -> server (the master asks)
inline constexpr uint32_t kCobHeartbeatBase = 0x700;
inline constexpr uint32_t kFunctionMask = 0x780;  // function code part of an 11-bit COB-ID
inline constexpr uint32_t kNodeMask = 0x07F;

// ---- NMT ---------------------------------------------------------------------------------------
enum class NmtCommand : uint8_t {
  Start = 0x01,
  Stop = 0x02,
  EnterPreOperational = 0x80,
  ResetNode = 0x81,
  ResetCommunication = 0x82,
};
// The state byte of a heartbeat (and boot-up) message.
enum class NmtState : uint8_t {
  BootUp = 0x00,
  Stopped = 0x04,
  Operational = 0x05,
  PreOperational = 0x7F,
};

// ---- SDO command specifiers (byte 0 of an SDO frame) -------------------------------------------
inline constexpr uint8_t kSdoCcsDownloadInitiate = 0x20;  // | n<<2 | e<<1 | s
inline constexpr uint8_t kSdoCcsUploadInitiate = 0x40;
inline constexpr uint8_t kSdoScsDownloadResponse = 0x60;
inline constexpr uint8_t kSdoScsUploadResponse = 0x40;  // | n<<2 | e<<1 | s
inline constexpr uint8_t kSdoAbort = 0x80;
inline constexpr uint8_t kSdoCommandMask = 0xE0;
inline constexpr uint8_t kSdoExpedited = 0x02;
inline constexpr uint8_t kSdoSizeIndicated = 0x01;
// Expedited initiate byte for `size` (1..4) data bytes: the n field counts the unused bytes.
constexpr uint8_t sdoExpeditedDownload(unsigned size) {
  return static_cast<uint8_t>(kSdoCcsDownloadInitiate | ((4 - size) << 2) | kSdoExpedited |
                              kSdoSizeIndicated);
}
constexpr uint8_t sdoExpeditedUploadResponse(unsigned size) {
  return static_cast<uint8_t>(kSdoScsUploadResponse | ((4 - size) << 2) | kSdoExpedited |
                              kSdoSizeIndicated);
}

// ---- SDO abort codes (CiA 301, table 22) -------------------------------------------------------
inline constexpr uint32_t kAbortToggleBit = 0x05030000;
inline constexpr uint32_t kAbortTimeout = 0x05040000;
inline constexpr uint32_t kAbortCommandSpecifier = 0x05040001;
inline constexpr uint32_t kAbortOutOfMemory = 0x05040005;
inline constexpr uint32_t kAbortUnsupportedAccess = 0x06010000;
inline constexpr uint32_t kAbortWriteOnly = 0x06010001;
inline constexpr uint32_t kAbortReadOnly = 0x06010002;
inline constexpr uint32_t kAbortNoObject = 0x06020000;
inline constexpr uint32_t kAbortParameterIncompatible = 0x06040043;
inline constexpr uint32_t kAbortInternalIncompatible = 0x06040047;
inline constexpr uint32_t kAbortHardware = 0x06060000;
inline constexpr uint32_t kAbortLengthMismatch = 0x06070010;
inline constexpr uint32_t kAbortLengthTooHigh = 0x06070012;
inline constexpr uint32_t kAbortLengthTooLow = 0x06070013;
inline constexpr uint32_t kAbortNoSubIndex = 0x06090011;
inline constexpr uint32_t kAbortInvalidValue = 0x06090030;
inline constexpr uint32_t kAbortValueTooHigh = 0x06090031;
inline constexpr uint32_t kAbortValueTooLow = 0x06090032;
inline constexpr uint32_t kAbortGeneral = 0x08000000;
inline constexpr uint32_t kAbortCannotStore = 0x08000020;
inline constexpr uint32_t kAbortLocalControl = 0x08000021;
inline constexpr uint32_t kAbortDeviceState = 0x08000022;
inline constexpr uint32_t kAbortNoData = 0x08000024;

// The CiA 301 text for an abort code; "unknown SDO abort code" for others.
constexpr const char* sdoAbortText(uint32_t code) {
  switch (code) {
    case kAbortToggleBit: return "toggle bit not alternated";
    case kAbortTimeout: return "SDO protocol timed out";
    case kAbortCommandSpecifier: return "client/server command specifier not valid or unknown";
    case kAbortOutOfMemory: return "out of memory";
    case kAbortUnsupportedAccess: return "unsupported access to an object";
    case kAbortWriteOnly: return "attempt to read a write only object";
    case kAbortReadOnly: return "attempt to write a read only object";
    case kAbortNoObject: return "object does not exist in the object dictionary";
    case kAbortParameterIncompatible: return "general parameter incompatibility";
    case kAbortInternalIncompatible: return "general internal incompatibility in the device";
    case kAbortHardware: return "access failed due to a hardware error";
    case kAbortLengthMismatch: return "data type does not match, length of service parameter does not match";
    case kAbortLengthTooHigh: return "data type does not match, length of service parameter too high";
    case kAbortLengthTooLow: return "data type does not match, length of service parameter too low";
    case kAbortNoSubIndex: return "sub-index does not exist";
    case kAbortInvalidValue: return "invalid value for parameter";
    case kAbortValueTooHigh: return "value of parameter written too high";
    case kAbortValueTooLow: return "value of parameter written too low";
    case kAbortGeneral: return "general error";
    case kAbortCannotStore: return "data cannot be transferred or stored to the application";
    case kAbortLocalControl: return "data cannot be transferred or stored because of local control";
    case kAbortDeviceState: return "data cannot be transferred or stored because of the present device state";
    case kAbortNoData: return "no data available";
    default: return "unknown SDO abort code";
  }
}

// ---- Object dictionary indices -----------------------------------------------------------------
inline constexpr uint16_t kDeviceType = 0x1000;
inline constexpr uint16_t kErrorRegister = 0x1001;
inline constexpr uint16_t kConsumerHeartbeatTime = 0x1016;
inline constexpr uint16_t kProducerHeartbeatTime = 0x1017;  // u16, milliseconds; 0 = off
inline constexpr uint16_t kErrorCode = 0x603F;
inline constexpr uint16_t kControlword = 0x6040;     // u16
inline constexpr uint16_t kStatusword = 0x6041;      // u16
inline constexpr uint16_t kModesOfOperation = 0x6060;         // i8
inline constexpr uint16_t kModesOfOperationDisplay = 0x6061;  // i8
inline constexpr uint16_t kPositionActual = 0x6064;  // i32, position units (counts)
inline constexpr uint16_t kTargetPosition = 0x607A;  // i32
inline constexpr uint16_t kSoftwarePositionLimit = 0x607D;  // sub 1 min, sub 2 max, i32
inline constexpr uint16_t kProfileVelocity = 0x6081;        // u32, counts/s
inline constexpr uint16_t kProfileAcceleration = 0x6083;    // u32, counts/s^2
inline constexpr uint16_t kProfileDeceleration = 0x6084;    // u32, counts/s^2

inline constexpr uint32_t kDeviceTypeServoDrive = 0x00020192;  // profile 402, servo drive
inline constexpr int8_t kModeProfilePosition = 1;

// ---- Controlword (0x6040) bits and the commands of the power state machine -------------------
inline constexpr uint16_t kCwSwitchOn = 1u << 0;
inline constexpr uint16_t kCwEnableVoltage = 1u << 1;
inline constexpr uint16_t kCwQuickStop = 1u << 2;  // active low: 0 requests a quick stop
inline constexpr uint16_t kCwEnableOperation = 1u << 3;
inline constexpr uint16_t kCwNewSetPoint = 1u << 4;        // profile position mode
inline constexpr uint16_t kCwChangeSetImmediately = 1u << 5;
inline constexpr uint16_t kCwRelative = 1u << 6;
inline constexpr uint16_t kCwFaultReset = 1u << 7;         // acts on the rising edge
inline constexpr uint16_t kCwHalt = 1u << 8;

inline constexpr uint16_t kCmdShutdown = 0x0006;
inline constexpr uint16_t kCmdSwitchOn = 0x0007;
inline constexpr uint16_t kCmdDisableVoltage = 0x0000;
inline constexpr uint16_t kCmdQuickStop = 0x0002;
inline constexpr uint16_t kCmdDisableOperation = 0x0007;
inline constexpr uint16_t kCmdEnableOperation = 0x000F;
inline constexpr uint16_t kCmdFaultReset = 0x0080;

// ---- Statusword (0x6041) bits ------------------------------------------------------------------
inline constexpr uint16_t kSwReadyToSwitchOn = 1u << 0;
inline constexpr uint16_t kSwSwitchedOn = 1u << 1;
inline constexpr uint16_t kSwOperationEnabled = 1u << 2;
inline constexpr uint16_t kSwFault = 1u << 3;
inline constexpr uint16_t kSwVoltageEnabled = 1u << 4;
inline constexpr uint16_t kSwQuickStop = 1u << 5;
inline constexpr uint16_t kSwSwitchOnDisabled = 1u << 6;
inline constexpr uint16_t kSwWarning = 1u << 7;
inline constexpr uint16_t kSwRemote = 1u << 9;
inline constexpr uint16_t kSwTargetReached = 1u << 10;
inline constexpr uint16_t kSwInternalLimit = 1u << 11;
inline constexpr uint16_t kSwSetPointAcknowledge = 1u << 12;
inline constexpr uint16_t kSwFollowingError = 1u << 13;

// The power states of the CiA 402 drive state machine, decoded from statusword bits 0-3, 5, 6.
enum class DriveState {
  NotReadyToSwitchOn,
  SwitchOnDisabled,
  ReadyToSwitchOn,
  SwitchedOn,
  OperationEnabled,
  QuickStopActive,
  FaultReactionActive,
  Fault,
};

constexpr DriveState decodeDriveState(uint16_t sw) {
  if ((sw & 0x4F) == 0x00) return DriveState::NotReadyToSwitchOn;
  if ((sw & 0x4F) == 0x40) return DriveState::SwitchOnDisabled;
  if ((sw & 0x6F) == 0x21) return DriveState::ReadyToSwitchOn;
  if ((sw & 0x6F) == 0x23) return DriveState::SwitchedOn;
  if ((sw & 0x6F) == 0x27) return DriveState::OperationEnabled;
  if ((sw & 0x6F) == 0x07) return DriveState::QuickStopActive;
  if ((sw & 0x4F) == 0x0F) return DriveState::FaultReactionActive;
  if ((sw & 0x4F) == 0x08) return DriveState::Fault;
  return DriveState::NotReadyToSwitchOn;  // reserved patterns: treat as not ready
}

// Statusword bits 0-3, 5, 6 that encode each state (the inverse of decodeDriveState).
constexpr uint16_t driveStateBits(DriveState s) {
  switch (s) {
    case DriveState::NotReadyToSwitchOn: return 0x00;
    case DriveState::SwitchOnDisabled: return 0x40;
    case DriveState::ReadyToSwitchOn: return 0x21;
    case DriveState::SwitchedOn: return 0x23;
    case DriveState::OperationEnabled: return 0x27;
    case DriveState::QuickStopActive: return 0x07;
    case DriveState::FaultReactionActive: return 0x0F;
    case DriveState::Fault: return 0x08;
  }
  return 0;
}

constexpr const char* toString(DriveState s) {
  switch (s) {
    case DriveState::NotReadyToSwitchOn: return "not ready to switch on";
    case DriveState::SwitchOnDisabled: return "switch on disabled";
    case DriveState::ReadyToSwitchOn: return "ready to switch on";
    case DriveState::SwitchedOn: return "switched on";
    case DriveState::OperationEnabled: return "operation enabled";
    case DriveState::QuickStopActive: return "quick stop active";
    case DriveState::FaultReactionActive: return "fault reaction active";
    case DriveState::Fault: return "fault";
  }
  return "?";
}

// ---- EMCY (emergency) error codes, CiA 301 / 402 (the high byte names the class) ---------------
inline constexpr uint16_t kEmcyNoError = 0x0000;  // "error reset or no error"
inline constexpr uint16_t kEmcyGeneric = 0x1000;
inline constexpr uint16_t kEmcyOverCurrent = 0x2310;
inline constexpr uint16_t kEmcyOverVoltage = 0x3210;
inline constexpr uint16_t kEmcyDriveTemperature = 0x4310;
inline constexpr uint16_t kEmcyDeviceHardware = 0x5000;
inline constexpr uint16_t kEmcyMotorBlocked = 0x7121;
inline constexpr uint16_t kEmcyHeartbeat = 0x8130;
inline constexpr uint16_t kEmcyFollowingError = 0x8611;

constexpr const char* emcyText(uint16_t code) {
  switch (code) {
    case kEmcyNoError: return "error reset or no error";
    case kEmcyOverCurrent: return "continuous over-current";
    case kEmcyOverVoltage: return "DC link over-voltage";
    case kEmcyDriveTemperature: return "excess drive temperature";
    case kEmcyMotorBlocked: return "motor blocked";
    case kEmcyHeartbeat: return "life guard or heartbeat error";
    case kEmcyFollowingError: return "following error";
    default: break;
  }
  switch (code & 0xF000) {
    case 0x1000: return "generic error";
    case 0x2000: return "current";
    case 0x3000: return "voltage";
    case 0x4000: return "temperature";
    case 0x5000: return "device hardware";
    case 0x6000: return "device software";
    case 0x7000: return "additional modules";
    case 0x8000: return "monitoring";
    case 0x9000: return "external error";
    case 0xF000: return "additional functions";
    default: return "unknown emergency code";
  }
}

}  // namespace saccade::pantilt::canopen
