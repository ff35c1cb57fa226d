// The ptu: and base: sections: config/robot.yaml parses into the driver configurations, and bad
// values are refused naming line, column and key.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "pantilt/ptu_config.h"

namespace saccade::pantilt {
namespace {

const std::string kRobot = std::string(SACCADE_SOURCE_DIR) + "/config/robot.yaml";

TEST(PtuConfig, RobotTemplateParsesForEveryDriver) {
  const YAML::Node root = YAML::LoadFile(kRobot);
  EXPECT_EQ(root["drivers"]["ptu"].as<std::string>(), "canopen");
  for (const char* driver : {"canopen", "modbus", "sim"}) {
    const PtuDriverConfig c = parsePtuConfig(root["ptu"], driver, "robot.yaml");
    EXPECT_EQ(c.driver, driver);
    EXPECT_EQ(c.limits.tilt.max_deg, 60.0);
    EXPECT_EQ(c.limits.policy, LimitPolicy::Reject);
    EXPECT_TRUE(c.stabilisation.early_exit);
    EXPECT_DOUBLE_EQ(c.stabilisation.max_wait_s, 1.0);
    EXPECT_EQ(c.canopen.interface, "can0");
    EXPECT_EQ(c.canopen.tilt.node_id, 2);
    EXPECT_DOUBLE_EQ(c.canopen.tilt.counts_per_degree, -1137.778);
    EXPECT_EQ(c.canopen.timing.heartbeat_consumer_ms, 350);
    EXPECT_EQ(c.modbus.link.kind, ModbusLinkConfig::Kind::Rtu);
    EXPECT_EQ(c.modbus.link.parity, 'N');
    EXPECT_EQ(c.modbus.registers.tilt.status.address, 5);
    ASSERT_TRUE(c.modbus.registers.pan.halt);
    EXPECT_EQ(c.modbus.registers.pan.halt->address, 2);
    auto ptu = makePtu(c, SteadyClock{});  // built, not configured: no hardware touched
    if (std::string(driver) == "sim") {
      EXPECT_FALSE(ptu) << "the simulated PTU is drivers/sim's (sim::SimPtu), not the driver factory's";
      continue;
    }
    ASSERT_TRUE(ptu);
    EXPECT_EQ(ptu->state(), PtuState::Unconfigured);
  }
  const BaseDriverConfig b = parseBaseConfig(root["base"], root["drivers"]["base"].as<std::string>(), "robot.yaml");
  EXPECT_EQ(b.driver, "external");
  EXPECT_DOUBLE_EQ(b.external_timeout_s, 60.0);
  EXPECT_DOUBLE_EQ(b.sim.settle_s, 0.5);
}

TEST(PtuConfig, TheTemplatesModbusMapIsTheSimulatorsMap) {
  const YAML::Node root = YAML::LoadFile(kRobot);
  const auto m = parsePtuConfig(root["ptu"], "modbus", "robot.yaml").modbus.registers;
  const auto d = modbus::defaultRegisterMap();
  for (auto [a, b] : {std::pair{&m.pan, &d.pan}, std::pair{&m.tilt, &d.tilt}}) {
    EXPECT_EQ(a->enable.address, b->enable.address);
    EXPECT_EQ(a->target, b->target);
    EXPECT_EQ(a->actual.address, b->actual.address);
    EXPECT_EQ(a->status.address, b->status.address);
    EXPECT_EQ(a->velocity, b->velocity);
    EXPECT_EQ(a->counts_per_degree, b->counts_per_degree);
  }
  EXPECT_EQ(m.fault_reset.address, d.fault_reset.address);
}

std::string errorOf(const std::string& yaml, const std::string& driver = "canopen") {
  try {
    parsePtuConfig(YAML::Load(yaml), driver, "t.yaml");
  } catch (const PtuConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(PtuConfig, BadValuesNameTheirPlace) {
  EXPECT_EQ(errorOf("pan_min_deg: -10\nspeed: 3\n"), "t.yaml:2:1: ptu.speed: unknown key");
  EXPECT_EQ(errorOf("tilt_max_deg: 500\n"), "t.yaml:1:15: ptu.tilt_max_deg: must be in [-180, 180]");
  EXPECT_EQ(errorOf("pan_min_deg: 10\npan_max_deg: 5\n"), "t.yaml:1:1: ptu.pan_min_deg: must be below pan_max_deg");
  EXPECT_EQ(errorOf("limit_policy: maybe\n"), "t.yaml:1:15: ptu.limit_policy: 'maybe' is not one of reject, clamp");
  EXPECT_EQ(errorOf("canopen:\n  pan: {node_id: 0}\n"), "t.yaml:2:18: ptu.canopen.pan.node_id: must be in [1, 127]");
  EXPECT_EQ(errorOf("canopen:\n  tilt: {node_id: 1}\n"),
            "t.yaml:2:3: ptu.canopen.tilt.node_id: must differ from pan.node_id");
  EXPECT_EQ(errorOf("modbus:\n  pan:\n    enable: {table: input}\n"),
            "t.yaml:3:21: ptu.modbus.pan.enable.table: 'input' is not one of coil, holding");
  EXPECT_EQ(errorOf("modbus:\n  pan: {counts_per_degree: 0}\n"),
            "t.yaml:2:28: ptu.modbus.pan.counts_per_degree: must not be 0");
  EXPECT_EQ(errorOf("stabilisation_s: fast\n"), "t.yaml:1:18: ptu.stabilisation_s: wrong type");
  EXPECT_NE(errorOf("", "stepper").find("drivers.ptu: 'stepper' is not one of"), std::string::npos);
}

TEST(PtuConfig, NullHaltMeansNone) {
  const auto c = parsePtuConfig(YAML::Load("modbus:\n  pan: {halt: null, velocity: null}\n"), "modbus", "t");
  EXPECT_FALSE(c.modbus.registers.pan.halt);
  EXPECT_FALSE(c.modbus.registers.pan.velocity);
  EXPECT_TRUE(c.modbus.registers.tilt.halt);
}

TEST(PtuConfig, EmptySectionKeepsDefaults) {
  const auto c = parsePtuConfig(YAML::Node(), "sim", "t");
  EXPECT_DOUBLE_EQ(c.stabilisation.max_wait_s, 1.0);
  EXPECT_FALSE(c.stabilisation.early_exit);
  const auto b = parseBaseConfig(YAML::Node(), "sim", "t");
  EXPECT_DOUBLE_EQ(b.sim.seconds_per_90_deg, 5.0);
}

}  // namespace
}  // namespace saccade::pantilt
