#include "pantilt/ptu_config.h"

#include <cmath>
#include <cstdio>
#include <exception>
#include <functional>
#include <set>

#include <yaml-cpp/yaml.h>

namespace saccade::pantilt {

namespace {

using modbus::BitOutput;
using modbus::Table;
using modbus::ValueInput;

// Reads one mapping, remembering which keys were used so the rest can be refused by name.
class Reader {
 public:
  Reader(const YAML::Node& node, std::string path, const std::string& where)
      : node_(node), path_(std::move(path)), where_(where) {
    if (node_ && !node_.IsNull() && !node_.IsMap()) fail(node_, "must be a mapping");
  }
  ~Reader() noexcept(false) {
    if (std::uncaught_exceptions() > 0 || !node_ || !node_.IsMap()) return;
    for (auto it = node_.begin(); it != node_.end(); ++it) {
      const auto key = it->first.as<std::string>();
      if (!used_.count(key)) fail(it->first, key, "unknown key");
    }
  }
  [[noreturn]] void fail(const YAML::Node& at, const std::string& key, const std::string& why) const {
    const auto m = at.Mark();
    throw PtuConfigError(where_ + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1) + ": " + path_ +
                         (key.empty() ? "" : "." + key) + ": " + why);
  }
  [[noreturn]] void fail(const YAML::Node& at, const std::string& why) const { fail(at, "", why); }

  template <typename T>
  void get(const std::string& key, T& out) {
    used_.insert(key);
    if (!node_ || !node_.IsMap()) return;
    const YAML::Node v = node_[key];
    if (!v) return;
    try {
      out = v.as<T>();
    } catch (const YAML::Exception&) {
      fail(v, key, "wrong type");
    }
  }
  void number(const std::string& key, double& out, double lo, double hi) {
    get(key, out);
    if (!(out >= lo && out <= hi) && node_ && node_[key]) {
      fail(node_[key], key, "must be in [" + fmt(lo) + ", " + fmt(hi) + "]");
    }
  }
  template <typename I>
  void integer(const std::string& key, I& out, long lo, long hi) {
    long v = static_cast<long>(out);
    get(key, v);
    if ((v < lo || v > hi) && node_ && node_[key]) {
      fail(node_[key], key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    out = static_cast<I>(v);
  }
  void choice(const std::string& key, std::string& out, std::initializer_list<const char*> allowed) {
    get(key, out);
    for (const char* a : allowed) {
      if (out == a) return;
    }
    std::string list;
    for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
    fail(node_ && node_[key] ? node_[key] : node_, key, "'" + out + "' is not one of " + list);
  }
  void section(const std::string& key, const std::function<void(Reader&)>& fn) {
    used_.insert(key);
    const YAML::Node sub = node_ && node_.IsMap() ? node_[key] : YAML::Node();
    Reader r(sub, path_ + "." + key, where_);
    fn(r);
  }
  bool has(const std::string& key) const { return node_ && node_.IsMap() && node_[key]; }
  bool isNull(const std::string& key) const { return has(key) && node_[key].IsNull(); }
  void skip(const std::string& key) { used_.insert(key); }
  YAML::Node at(const std::string& key) const { return has(key) ? node_[key] : node_; }

 private:
  static std::string fmt(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return b;
  }
  YAML::Node node_;
  std::string path_;
  const std::string& where_;
  std::set<std::string> used_;
};

Table table(Reader& r, const std::string& key, Table def, bool output) {
  std::string t = def == Table::Coil ? "coil" : def == Table::HoldingRegister ? "holding" : "input";
  if (output) {
    r.choice(key, t, {"coil", "holding"});
  } else {
    r.choice(key, t, {"input", "holding"});
  }
  return t == "coil" ? Table::Coil : t == "holding" ? Table::HoldingRegister : Table::InputRegister;
}

void bitOutput(Reader& r, const std::string& key, BitOutput& out) {
  r.section(key, [&](Reader& s) {
    out.table = table(s, "table", out.table, true);
    s.integer("address", out.address, 0, 65535);
  });
}

void valueInput(Reader& r, const std::string& key, ValueInput& in) {
  r.section(key, [&](Reader& s) {
    in.table = table(s, "table", in.table, false);
    s.integer("address", in.address, 0, 65535);
  });
}

void modbusAxis(Reader& r, const std::string& key, modbus::AxisRegisters& a) {
  r.section(key, [&](Reader& s) {
    bitOutput(s, "enable", a.enable);
    // Absent keeps the default; null removes the output (stop() then re-targets the actual).
    if (s.isNull("halt")) {
      s.skip("halt");
      a.halt.reset();
    } else if (s.has("halt")) {
      BitOutput h = a.halt.value_or(BitOutput{});
      bitOutput(s, "halt", h);
      a.halt = h;
    }
    s.integer("target", a.target, 0, 65534);
    valueInput(s, "actual", a.actual);
    valueInput(s, "status", a.status);
    if (s.isNull("velocity")) {
      s.skip("velocity");
      a.velocity.reset();
    } else if (s.has("velocity")) {
      uint16_t v = a.velocity.value_or(0);
      s.integer("velocity", v, 0, 65534);
      a.velocity = v;
    }
    s.number("counts_per_degree", a.counts_per_degree, -1e9, 1e9);
    if (a.counts_per_degree == 0) s.fail(s.at("counts_per_degree"), "counts_per_degree", "must not be 0");
    s.integer("zero_offset_counts", a.zero_offset_counts, INT32_MIN, INT32_MAX);
  });
}

void canAxis(Reader& r, const std::string& key, CanOpenAxisConfig& a) {
  r.section(key, [&](Reader& s) {
    s.integer("node_id", a.node_id, 1, 127);
    s.number("counts_per_degree", a.counts_per_degree, -1e9, 1e9);
    if (a.counts_per_degree == 0) s.fail(s.at("counts_per_degree"), "counts_per_degree", "must not be 0");
    s.integer("zero_offset_counts", a.zero_offset_counts, INT32_MIN, INT32_MAX);
  });
}

}  // namespace

PtuDriverConfig parsePtuConfig(const YAML::Node& ptu, const std::string& driver, const std::string& where) {
  PtuDriverConfig c;
  c.driver = driver;
  if (driver != "sim" && driver != "canopen" && driver != "modbus") {
    throw PtuConfigError(where + ": drivers.ptu: '" + driver + "' is not one of sim, canopen, modbus");
  }
  Reader r(ptu, "ptu", where);
  auto& st = c.stabilisation;
  r.number("stabilisation_s", st.max_wait_s, 0, 10);
  r.get("stabilisation_early_exit", st.early_exit);
  r.number("stabilisation_min_s", st.min_wait_s, 0, 10);
  r.number("stabilisation_threshold", st.diff_threshold, 0, 1);
  r.integer("stabilisation_steady_pairs", st.steady_pairs, 1, 100);
  if (st.min_wait_s > st.max_wait_s)
    r.fail(ptu["stabilisation_min_s"], "stabilisation_min_s", "must not exceed stabilisation_s");
  auto& l = c.limits;
  r.number("pan_min_deg", l.pan.min_deg, -360, 360);
  r.number("pan_max_deg", l.pan.max_deg, -360, 360);
  r.number("tilt_min_deg", l.tilt.min_deg, -180, 180);
  r.number("tilt_max_deg", l.tilt.max_deg, -180, 180);
  if (l.pan.min_deg >= l.pan.max_deg) r.fail(ptu, "pan_min_deg", "must be below pan_max_deg");
  if (l.tilt.min_deg >= l.tilt.max_deg) r.fail(ptu, "tilt_min_deg", "must be below tilt_max_deg");
  double speed = l.pan.max_velocity_dps, accel = l.pan.acceleration_dps2;
  r.number("max_speed_deg_s", speed, 0.1, 3600);
  r.number("accel_deg_s2", accel, 0.1, 100000);
  l.pan.max_velocity_dps = l.tilt.max_velocity_dps = speed;
  l.pan.acceleration_dps2 = l.tilt.acceleration_dps2 = accel;
  std::string policy = "reject";
  r.choice("limit_policy", policy, {"reject", "clamp"});
  l.policy = policy == "clamp" ? LimitPolicy::Clamp : LimitPolicy::Reject;
  r.number("target_tolerance_deg", l.target_tolerance_deg, 1e-6, 10);
  r.number("move_timeout_s", c.move_timeout_s, 0.1, 120);

  r.section("canopen", [&](Reader& s) {
    auto& k = c.canopen;
    s.get("interface", k.interface);
    if (k.interface.empty() || k.interface.size() > 15) s.fail(ptu["canopen"], "interface", "must be 1..15 characters");
    canAxis(s, "pan", k.pan);
    canAxis(s, "tilt", k.tilt);
    if (k.pan.node_id == k.tilt.node_id) s.fail(ptu["canopen"], "tilt.node_id", "must differ from pan.node_id");
    s.integer("sdo_timeout_ms", k.timing.sdo_timeout_ms, 1, 10000);
    s.integer("sdo_retries", k.timing.sdo_retries, 0, 10);
    s.integer("state_timeout_ms", k.timing.state_timeout_ms, 1, 60000);
    s.integer("heartbeat_producer_ms", k.timing.heartbeat_producer_ms, 0, 65535);
    s.integer("heartbeat_consumer_ms", k.timing.heartbeat_consumer_ms, 0, 600000);
    if (k.timing.heartbeat_consumer_ms > 0 && k.timing.heartbeat_consumer_ms <= k.timing.heartbeat_producer_ms) {
      s.fail(ptu["canopen"], "heartbeat_consumer_ms", "must exceed heartbeat_producer_ms (or be 0: off)");
    }
    s.get("use_tpdo", k.timing.use_tpdo);
  });

  r.section("modbus", [&](Reader& s) {
    auto& m = c.modbus;
    std::string transport = m.link.kind == ModbusLinkConfig::Kind::Rtu ? "rtu" : "tcp";
    s.choice("transport", transport, {"rtu", "tcp"});
    m.link.kind = transport == "rtu" ? ModbusLinkConfig::Kind::Rtu : ModbusLinkConfig::Kind::Tcp;
    s.get("device", m.link.device);
    s.integer("baud", m.link.baud, 1200, 4000000);
    std::string parity(1, m.link.parity);
    s.choice("parity", parity, {"N", "E", "O"});
    m.link.parity = parity[0];
    s.integer("data_bits", m.link.data_bits, 7, 8);
    s.integer("stop_bits", m.link.stop_bits, 1, 2);
    s.get("host", m.link.host);
    s.integer("port", m.link.port, 1, 65535);
    s.integer("slave_id", m.link.slave_id, 1, 247);
    s.integer("response_timeout_ms", m.link.response_timeout_ms, 1, 10000);
    s.integer("retries", m.link.retries, 0, 10);
    s.integer("state_timeout_ms", m.state_timeout_ms, 1, 60000);
    s.integer("status_poll_interval_ms", m.status_poll_interval_ms, 0, 10000);
    auto& reg = m.registers;
    std::string order = reg.word_order == modbus::WordOrder::HighFirst ? "high_first" : "low_first";
    s.choice("word_order", order, {"high_first", "low_first"});
    reg.word_order = order == "high_first" ? modbus::WordOrder::HighFirst : modbus::WordOrder::LowFirst;
    bitOutput(s, "fault_reset", reg.fault_reset);
    s.section("status_bits", [&](Reader& b) {
      b.integer("enabled", reg.bits.enabled, 0, 15);
      b.integer("moving", reg.bits.moving, 0, 15);
      b.integer("reached", reg.bits.reached, 0, 15);
      b.integer("fault", reg.bits.fault, 0, 15);
    });
    modbusAxis(s, "pan", reg.pan);
    modbusAxis(s, "tilt", reg.tilt);
  });
  if (auto v = validate(c.limits); !v) throw PtuConfigError(where + ": ptu: " + v.error().context);
  return c;
}

BaseDriverConfig parseBaseConfig(const YAML::Node& base, const std::string& driver, const std::string& where) {
  BaseDriverConfig c;
  c.driver = driver;
  if (driver != "sim" && driver != "external" && driver != "none") {
    throw PtuConfigError(where + ": drivers.base: '" + driver + "' is not one of sim, external, none");
  }
  Reader r(base, "base", where);
  r.number("seconds_per_90_deg", c.sim.seconds_per_90_deg, 0.01, 3600);
  r.number("settle_s", c.sim.settle_s, 0, 600);
  r.number("start_heading_deg", c.sim.start_heading_deg, -360, 360);
  r.number("external_timeout_s", c.external_timeout_s, 0.1, 3600);
  return c;
}

std::unique_ptr<Ptu> makePtu(const PtuDriverConfig& config, const Clock& clock) {
  if (config.driver == "canopen") {
    return std::make_unique<CanOpenPtu>(config.canopen, config.limits, socketCanOpener(config.canopen), clock);
  }
  if (config.driver == "modbus") return std::make_unique<ModbusPtu>(config.modbus, config.limits, clock);
  return nullptr;
}

}  // namespace saccade::pantilt
