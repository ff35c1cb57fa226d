// The register map of a register-mapped pan-tilt servo drive on Modbus (RTU or TCP): where the
// enable, halt, target, actual position and status bits of each axis live, and the scale. Filled
// from configuration; defaultRegisterMap() is the map saccade-ptu-sim serves. Plain values.
#pragma once

#include <cstdint>
#include <optional>

namespace saccade::pantilt::modbus {

// The four Modbus data tables. Addresses are 0-based protocol addresses (coil 0 is "00001").
enum class Table { Coil, DiscreteInput, HoldingRegister, InputRegister };
const char* toString(Table t);

// A one-bit output: a coil, or a holding register written 1 / 0.
struct BitOutput {
  Table table = Table::Coil;  // Coil or HoldingRegister
  uint16_t address = 0;
};

// A 16-bit or 32-bit input value: an input register or a holding register.
struct ValueInput {
  Table table = Table::InputRegister;  // InputRegister or HoldingRegister
  uint16_t address = 0;
};

enum class WordOrder { HighFirst, LowFirst };  // of 32-bit values across two registers

struct AxisRegisters {
  BitOutput enable;                  // 1 = power stage on, brake released
  std::optional<BitOutput> halt;     // 1 = decelerate and hold; without it stop() re-targets
  uint16_t target = 0;               // holding registers: int32 target position (2 registers)
  ValueInput actual;                 // int32 actual position (2 registers)
  ValueInput status;                 // 16 status bits (see StatusBits)
  std::optional<uint16_t> velocity;  // holding registers: uint32 profile velocity, counts/s
  double counts_per_degree = 100.0;  // negative flips the direction
  int32_t zero_offset_counts = 0;    // counts at 0 degrees
};

// Bit numbers (0..15) in each axis' status register.
struct StatusBits {
  int enabled = 0;  // power stage on
  int moving = 1;
  int reached = 2;  // at the target, standstill
  int fault = 3;
};

struct RegisterMap {
  AxisRegisters pan;
  AxisRegisters tilt;
  StatusBits bits;
  BitOutput fault_reset;  // writing 1 clears drive faults (the drive clears it back to 0)
  WordOrder word_order = WordOrder::HighFirst;
};

// The map of saccade-ptu-sim (and a common layout):
//   coils             0 pan enable, 1 tilt enable, 2 pan halt, 3 tilt halt, 4 fault reset
//   holding registers 0-1 pan target, 2-3 tilt target, 4-5 pan velocity, 6-7 tilt velocity
//   input registers   0-1 pan actual, 2-3 tilt actual, 4 pan status, 5 tilt status
//   status bits       0 enabled, 1 moving, 2 target reached, 3 fault; 100 counts per degree
RegisterMap defaultRegisterMap();

// Splits / joins a 32-bit value over two registers in the map's word order.
inline void putInt32(int32_t v, uint16_t* regs, WordOrder order) {
  const auto u = static_cast<uint32_t>(v);
  const auto hi = static_cast<uint16_t>(u >> 16), lo = static_cast<uint16_t>(u & 0xFFFF);
  regs[0] = order == WordOrder::HighFirst ? hi : lo;
  regs[1] = order == WordOrder::HighFirst ? lo : hi;
}
inline int32_t getInt32(const uint16_t* regs, WordOrder order) {
  const uint32_t hi = order == WordOrder::HighFirst ? regs[0] : regs[1];
  const uint32_t lo = order == WordOrder::HighFirst ? regs[1] : regs[0];
  return static_cast<int32_t>(hi << 16 | lo);
}

}  // namespace saccade::pantilt::modbus
