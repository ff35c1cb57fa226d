// Config -> JSON, with the same section and key names as the YAML file.
#include "config/config_json.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "config/schema.h"

namespace saccade::daemon {
namespace {

using nlohmann::json;

json cameraJson(const camera::CameraConfig& c) {
  json j = {{"device", c.device},
            {"width", c.width},
            {"height", c.height},
            {"fps", c.fps},
            {"format", camera::toString(c.format)},
            {"buffers", c.buffers},
            {"accept_other_size", c.accept_other_size},
            {"watchdog_ms", c.watchdog_ms},
            {"reopen_backoff_ms", c.reopen_backoff_ms},
            {"reopen_backoff_max_ms", c.reopen_backoff_max_ms},
            {"usb_reset_after", c.usb_reset_after},
            {"max_recovery_attempts", c.max_recovery_attempts},
            {"max_timestamp_age_ms", c.max_timestamp_age_ms},
            {"mjpeg_strict", c.mjpeg_strict}};
  // Unset controls are left to the camera (automatic): shown as null.
  j["exposure"] = c.exposure ? json(*c.exposure) : json(nullptr);
  j["gain"] = c.gain ? json(*c.gain) : json(nullptr);
  j["white_balance"] = c.white_balance ? json(*c.white_balance) : json(nullptr);
  return j;
}

}  // namespace

json cameraSectionJson(const CameraConfig& c) {
  json j = {{"frame_pool", c.frame_pool}};
  if (!c.has_rig) return j;
  j["side_by_side"] = c.rig.side_by_side;
  j["left"] = cameraJson(c.rig.left);
  if (c.rig.right) j["right"] = cameraJson(*c.rig.right);
  if (c.rig.tele) j["tele"] = cameraJson(*c.rig.tele);
  if (const auto& r = c.rig.rectification) {
    auto flat = [](const double* v, int n) { return json(std::vector<double>(v, v + n)); };
    j["rectification"] = {{"image_size", {r->image_size.width, r->image_size.height}},
                          {"left",
                           {{"camera_matrix", flat(r->K1.val, 9)},
                            {"distortion", r->D1},
                            {"rectification", flat(r->R1.val, 9)},
                            {"projection", flat(r->P1.val, 12)}}},
                          {"right",
                           {{"camera_matrix", flat(r->K2.val, 9)},
                            {"distortion", r->D2},
                            {"rectification", flat(r->R2.val, 9)},
                            {"projection", flat(r->P2.val, 12)}}},
                          {"rotation", flat(r->R.val, 9)},
                          {"translation_m", flat(r->T.val, 3)}};
  }
  return j;
}

namespace {

const char* tableName(pantilt::modbus::Table t) {
  using pantilt::modbus::Table;
  return t == Table::Coil              ? "coil"
         : t == Table::HoldingRegister ? "holding"
         : t == Table::InputRegister   ? "input"
                                       : "discrete";
}

}  // namespace

json ptuSectionJson(const pantilt::PtuDriverConfig& p) {
  const auto& st = p.stabilisation;
  const auto& l = p.limits;
  const auto& k = p.canopen;
  const auto& m = p.modbus;
  auto canAxis = [](const pantilt::CanOpenAxisConfig& a) {
    return json{{"node_id", a.node_id},
                {"counts_per_degree", a.counts_per_degree},
                {"zero_offset_counts", a.zero_offset_counts}};
  };
  auto bit = [](const pantilt::modbus::BitOutput& b) {
    return json{{"table", tableName(b.table)}, {"address", b.address}};
  };
  auto in = [](const pantilt::modbus::ValueInput& v) {
    return json{{"table", tableName(v.table)}, {"address", v.address}};
  };
  auto mbAxis = [&](const pantilt::modbus::AxisRegisters& a) {
    return json{{"enable", bit(a.enable)},
                {"halt", a.halt ? bit(*a.halt) : json(nullptr)},
                {"target", a.target},
                {"actual", in(a.actual)},
                {"status", in(a.status)},
                {"velocity", a.velocity ? json(*a.velocity) : json(nullptr)},
                {"counts_per_degree", a.counts_per_degree},
                {"zero_offset_counts", a.zero_offset_counts}};
  };
  const bool rtu = m.link.kind == pantilt::ModbusLinkConfig::Kind::Rtu;
  return {
      {"stabilisation_s", st.max_wait_s},
      {"stabilisation_early_exit", st.early_exit},
      {"stabilisation_min_s", st.min_wait_s},
      {"stabilisation_threshold", st.diff_threshold},
      {"stabilisation_steady_pairs", st.steady_pairs},
      {"pan_min_deg", l.pan.min_deg},
      {"pan_max_deg", l.pan.max_deg},
      {"tilt_min_deg", l.tilt.min_deg},
      {"tilt_max_deg", l.tilt.max_deg},
      {"limit_policy", l.policy == pantilt::LimitPolicy::Clamp ? "clamp" : "reject"},
      {"max_speed_deg_s", l.pan.max_velocity_dps},
      {"accel_deg_s2", l.pan.acceleration_dps2},
      {"target_tolerance_deg", l.target_tolerance_deg},
      {"move_timeout_s", p.move_timeout_s},
      {"canopen",
       {{"interface", k.interface},
        {"pan", canAxis(k.pan)},
        {"tilt", canAxis(k.tilt)},
        {"sdo_timeout_ms", k.timing.sdo_timeout_ms},
        {"sdo_retries", k.timing.sdo_retries},
        {"state_timeout_ms", k.timing.state_timeout_ms},
        {"heartbeat_producer_ms", k.timing.heartbeat_producer_ms},
        {"heartbeat_consumer_ms", k.timing.heartbeat_consumer_ms},
        {"use_tpdo", k.timing.use_tpdo}}},
      {"modbus",
       {{"transport", rtu ? "rtu" : "tcp"},
        {"device", m.link.device},
        {"baud", m.link.baud},
        {"parity", std::string(1, m.link.parity)},
        {"data_bits", m.link.data_bits},
        {"stop_bits", m.link.stop_bits},
        {"host", m.link.host},
        {"port", m.link.port},
        {"slave_id", m.link.slave_id},
        {"response_timeout_ms", m.link.response_timeout_ms},
        {"retries", m.link.retries},
        {"state_timeout_ms", m.state_timeout_ms},
        {"status_poll_interval_ms", m.status_poll_interval_ms},
        {"word_order", m.registers.word_order == pantilt::modbus::WordOrder::HighFirst ? "high_first" : "low_first"},
        {"fault_reset", bit(m.registers.fault_reset)},
        {"status_bits",
         {{"enabled", m.registers.bits.enabled},
          {"moving", m.registers.bits.moving},
          {"reached", m.registers.bits.reached},
          {"fault", m.registers.bits.fault}}},
        {"pan", mbAxis(m.registers.pan)},
        {"tilt", mbAxis(m.registers.tilt)}}},
  };
}

json baseSectionJson(const BaseConfig& b) {
  return {{"seconds_per_90_deg", b.sim.seconds_per_90_deg},
          {"settle_s", b.sim.settle_s},
          {"start_heading_deg", b.sim.start_heading_deg},
          {"external_timeout_s", b.external_timeout_s}};
}

// Every key of the schema at its place: a driver's section whole, then the keys inside it.
nlohmann::json toJson(const Config& c) {
  json j = {{"path", c.path}};
  for (const Key& k : configSchema()) {
    if (!k.alias_of.empty()) continue;
    std::string pointer = "/" + k.name;
    for (auto& ch : pointer)
      if (ch == '.') ch = '/';
    j[json::json_pointer(pointer)] = k.get(c);
  }
  return j;
}

}  // namespace saccade::daemon
