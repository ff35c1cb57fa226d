// Config -> JSON, with the same section and key names as the YAML file.
#include "config/config_json.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "saliency/weights.h"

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

json cameraJson(const CameraConfig& c) {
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

const char* tableName(pantilt::modbus::Table t) {
  using pantilt::modbus::Table;
  return t == Table::Coil              ? "coil"
         : t == Table::HoldingRegister ? "holding"
         : t == Table::InputRegister   ? "input"
                                       : "discrete";
}

json ptuJson(const pantilt::PtuDriverConfig& p) {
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

// q, r (rho, in weight units) and p0: a number when every group has the same, else per group, as
// the kalman: section reads them.
json kalmanJson(const attention::KalmanParams& k) {
  auto perGroup = [](const std::array<double, saliency::kNumGroups>& v) -> json {
    auto same = [&](double x) { return std::abs(x - v[0]) <= 1e-12 * std::abs(v[0]); };
    if (same(v[1]) && same(v[2]) && same(v[3])) return v[0];
    return {{"cm", v[0]}, {"fm_i", v[1]}, {"fm_c", v[2]}, {"fm_o", v[3]}};
  };
  std::array<double, saliency::kNumGroups> rho{};
  for (std::size_t g = 0; g < rho.size(); ++g) {
    const double n = saliency::groupRange(static_cast<saliency::Group>(g)).size;
    rho[g] = k.r[g] * n * n;
  }
  return {{"q", perGroup(k.q)}, {"r", perGroup(rho)}, {"p0", perGroup(k.p0)}};
}

// The sections that fill the core's parameter structs (config.h).
json algorithmSections(const Config& c) {
  const search::SearchParams& s = c.search.params;
  const attention::AttentionParams& a = s.attention;
  const verify::VerifierParams& v = c.verify.params;
  json bands = json::array();
  for (const auto& b : a.bands) bands.push_back({static_cast<int>(b.tmin), static_cast<int>(b.tmax)});
  return {
      {"saliency",
       {{"output_level", c.saliency.output_level},
        {"gabor_wavelength", c.saliency.gabor_wavelength},
        {"gabor_sigma", c.saliency.gabor_sigma},
        {"gabor_size", c.saliency.gabor_size},
        {"orientation_cm", c.saliency.joint_orientation ? "joint" : "itti"}}},
      {"attention",
       {{"bands", bands},
        {"min_region_px", a.min_region_px},
        {"max_candidates", a.max_candidates},
        {"lower_bands", a.lower_bands},
        {"scale_to_unfixated", a.scale_to_unfixated},
        {"inhibition_radius", a.inhibition_radius},
        {"distractor_noise_scale", a.distractor_noise_scale}}},
      {"kalman", kalmanJson(a.kalman)},
      {"verify",
       {{"min_inliers", v.min_inliers},
        {"max_attempts", v.max_attempts},
        {"ratio", v.ratio},
        {"max_features", v.max_frame_features},
        {"ransac_px", v.ransac_reproj_px},
        {"max_sample_side", c.verify.max_sample_side},
        {"max_sample_pixels", c.verify.max_sample_pixels},
        {"early_negative_matches", v.early_negative_matches},
        {"near_miss_min_inliers", v.near_miss_min_inliers},
        {"affine_look", v.affine_look},
        {"affine_min_inliers", v.affine_min_inliers},
        {"affine_long_side", v.affine_long_side},
        {"affine_sample_side", v.affine_sample_side},
        {"affine_max_tilt_index", v.affine_max_tilt_index},
        {"affine_view_features", v.affine_view_features},
        {"affine_min_spread", v.affine_min_spread}}},
      {"search",
       {{"strategy", c.search.strategy},
        {"views", c.search.views},
        {"rotate_deg", c.search.rotate_deg},
        {"max_fixations", s.max_fixations},
        {"timeout_s", c.search.timeout_s},
        {"output_dir", c.search.output_dir},
        {"sample_evidence", s.sample_evidence},
        {"evidence_weight", s.evidence_weight},
        {"evidence_full", s.evidence_full},
        {"evidence_min", s.evidence_min},
        {"evidence_weak", s.evidence_weak},
        {"cues", s.cues},
        {"cue_min", s.cue_min},
        {"exemplar_min", s.exemplar_min},
        {"complete", s.complete},
        {"coverage_target_fraction", s.coverage.target_fraction},
        {"coverage_min_new", s.coverage.min_new},
        {"coverage_ptu_accuracy_deg", s.coverage.ptu_accuracy_deg},
        {"coverage_verify_attempts", s.coverage.verify_attempts},
        {"max_time_s", s.max_time_s},
        {"lap", search::toString(s.lap)},
        {"second_look", s.second_look},
        {"contribution_region", s.contributions_from_box ? "candidate_box" : "outline"},
        {"contribution_cms", s.contributions_measured_cms ? "measured" : "retuned"},
        {"verify_hint", s.verify_hint},
        {"contrast_contributions", s.contrast_contributions}}},
  };
}

}  // namespace

nlohmann::json toJson(const Config& c) {
  char mode[8];
  std::snprintf(mode, sizeof(mode), "%04o", c.control.socket_mode);
  json j = {
      {"path", c.path},
      {"control",
       {{"socket", c.control.socket},
        {"group", c.control.group},
        {"socket_mode", mode},
        {"max_clients", c.control.max_clients},
        {"max_line_bytes", c.control.max_line_bytes},
        {"idle_timeout_s", c.control.idle_timeout_s},
        {"max_output_bytes", c.control.max_output_bytes},
        {"unread_timeout_s", c.control.unread_timeout_s},
        {"drop_grace_s", c.control.drop_grace_s},
        {"reply_timeout_s", c.control.reply_timeout_s},
        {"search_reply_timeout_s", c.control.search_reply_timeout_s},
        {"max_requests_per_client", c.control.max_requests_per_client},
        {"max_connects_per_uid_s", c.control.max_connects_per_uid_s}}},
      {"threads",
       {{"saliency_workers", c.threads.saliency_workers},
        {"realtime", c.threads.realtime},
        {"cpus", c.threads.cpus},
        {"heartbeat_timeout_s", c.threads.heartbeat_timeout_s},
        {"malloc_arenas", c.threads.malloc_arenas},
        {"compute_nice", c.threads.compute_nice}}},
      {"drivers", {{"camera", c.drivers.camera}, {"ptu", c.drivers.ptu}, {"base", c.drivers.base}}},
      {"sim",
       {{"scene", c.sim.scene},
        {"time_scale", c.sim.time_scale},
        {"seed", c.sim.seed},
        {"mock_hardware", c.sim.mock_hardware},
        {"head_from_config", c.sim.head_from_config}}},
      {"camera", cameraJson(c.camera)},
      {"ptu", ptuJson(c.ptu.driver)},
      {"base",
       {{"seconds_per_90_deg", c.base.sim.seconds_per_90_deg},
        {"settle_s", c.base.sim.settle_s},
        {"start_heading_deg", c.base.sim.start_heading_deg},
        {"external_timeout_s", c.base.external_timeout_s}}},
      {"head",
       {{"wide", {{"hfov_deg", c.head.wide_hfov_deg}, {"baseline_m", c.head.baseline_m}}},
        {"telephoto",
         {{"hfov_deg", c.head.tele_hfov_deg},
          {"offset_m", c.head.tele_offset_m},
          {"rotation_deg", c.head.tele_rotation_deg}}},
        {"ptu",
         {{"origin_m", c.head.ptu_origin_m},
          {"rotation_deg", c.head.ptu_rotation_deg},
          {"zero_deg", c.head.ptu_zero_deg}}}}},
      {"logging", {{"level", c.logging.level}, {"sink", c.logging.sink}}},
      {"metrics", {{"textfile", c.metrics.textfile}, {"interval_s", c.metrics.interval_s}}},
      {"debug", {{"hang_thread", c.debug.hang_thread}, {"hang_after_s", c.debug.hang_after_s}}},
      {"record",
       {{"dir", c.record.dir},
        {"max_bytes", c.record.max_bytes},
        {"spool_dir", c.record.spool_dir},
        {"image_slots", c.record.image_slots}}},
      {"replay", {{"file", c.replay.file}}},
  };
  j.update(algorithmSections(c));
  return j;
}

}  // namespace saccade::daemon
