// The PTU and robot-base sections of the daemon's YAML ("ptu:", "base:") turned into the driver
// configurations, and factories that build the configured driver. Configuration loader: throws
// PtuConfigError naming line:column and key for every problem (unknown keys included). Reentrant.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

#include "pantilt/canopen_ptu.h"
#include "pantilt/modbus_ptu.h"
#include "pantilt/robot_base.h"
#include "pantilt/stabiliser.h"

namespace YAML {
class Node;
}

namespace saccade::pantilt {

class PtuConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct PtuDriverConfig {
  std::string driver = "sim";  // sim | canopen | modbus
  PtuLimits limits;
  StabilisationConfig stabilisation;
  double move_timeout_s = 5.0;
  CanOpenPtuConfig canopen;
  ModbusPtuConfig modbus;
};

struct BaseDriverConfig {
  std::string driver = "sim";  // sim | external | none
  SimulatedBaseConfig sim;
  double external_timeout_s = 60.0;
};

// `ptu` is the mapping under "ptu:"; `driver` the value of drivers.ptu. `where` prefixes messages
// (e.g. the file name).
PtuDriverConfig parsePtuConfig(const YAML::Node& ptu, const std::string& driver, const std::string& where);
BaseDriverConfig parseBaseConfig(const YAML::Node& base, const std::string& driver, const std::string& where);

// The configured hardware driver (Unconfigured): canopen or modbus; null for "sim", whose PTU is
// the simulated world's (sim::SimPtu, drivers/sim).
std::unique_ptr<Ptu> makePtu(const PtuDriverConfig& config, const Clock& clock);

}  // namespace saccade::pantilt
