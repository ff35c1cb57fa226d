#include "pantilt/modbus_registers.h"

namespace saccade::pantilt::modbus {

const char* toString(Table t) {
  switch (t) {
    case Table::Coil: return "coil";
    case Table::DiscreteInput: return "discrete input";
    case Table::HoldingRegister: return "holding register";
    case Table::InputRegister: return "input register";
  }
  return "?";
}

RegisterMap defaultRegisterMap() {
  RegisterMap m;
  m.pan.enable = {Table::Coil, 0};
  m.tilt.enable = {Table::Coil, 1};
  m.pan.halt = BitOutput{Table::Coil, 2};
  m.tilt.halt = BitOutput{Table::Coil, 3};
  m.fault_reset = {Table::Coil, 4};
  m.pan.target = 0;
  m.tilt.target = 2;
  m.pan.velocity = 4;
  m.tilt.velocity = 6;
  m.pan.actual = {Table::InputRegister, 0};
  m.tilt.actual = {Table::InputRegister, 2};
  m.pan.status = {Table::InputRegister, 4};
  m.tilt.status = {Table::InputRegister, 5};
  m.pan.counts_per_degree = m.tilt.counts_per_degree = 100.0;
  return m;
}

}  // namespace saccade::pantilt::modbus
