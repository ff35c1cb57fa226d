// Config -> JSON, with the same section and key names as the YAML file.
#include "config_json.h"

#include <cstdio>

namespace saccade::daemon {

nlohmann::json toJson(const Config& c) {
  using nlohmann::json;
  char mode[8];
  std::snprintf(mode, sizeof(mode), "%04o", c.control.socket_mode);
  json bands = json::array();
  for (const auto& b : c.attention.bands) bands.push_back({b.min, b.max});
  return {
      {"path", c.path},
      {"control", {{"socket", c.control.socket}, {"group", c.control.group}, {"socket_mode", mode},
                   {"max_clients", c.control.max_clients}, {"max_line_bytes", c.control.max_line_bytes},
                   {"idle_timeout_s", c.control.idle_timeout_s}, {"max_output_bytes", c.control.max_output_bytes},
                   {"reply_timeout_s", c.control.reply_timeout_s}}},
      {"threads", {{"saliency_workers", c.threads.saliency_workers}, {"realtime", c.threads.realtime},
                   {"cpus", c.threads.cpus}, {"heartbeat_timeout_s", c.threads.heartbeat_timeout_s}}},
      {"drivers", {{"camera", c.drivers.camera}, {"ptu", c.drivers.ptu}, {"base", c.drivers.base}}},
      {"sim", {{"scene", c.sim.scene}, {"time_scale", c.sim.time_scale}, {"seed", c.sim.seed}}},
      {"camera", {{"wide_width", c.camera.wide_width}, {"wide_height", c.camera.wide_height}, {"wide_fps", c.camera.wide_fps},
                  {"tele_width", c.camera.tele_width}, {"tele_height", c.camera.tele_height},
                  {"left_device", c.camera.left_device}, {"right_device", c.camera.right_device},
                  {"tele_device", c.camera.tele_device}, {"frame_pool", c.camera.frame_pool}}},
      {"ptu", {{"stabilisation_s", c.ptu.stabilisation_s}, {"pan_min_deg", c.ptu.pan_min_deg}, {"pan_max_deg", c.ptu.pan_max_deg},
               {"tilt_min_deg", c.ptu.tilt_min_deg}, {"tilt_max_deg", c.ptu.tilt_max_deg},
               {"max_speed_deg_s", c.ptu.max_speed_deg_s}, {"device", c.ptu.device}, {"node_id", c.ptu.node_id},
               {"move_timeout_s", c.ptu.move_timeout_s}}},
      {"saliency", {{"output_level", c.saliency.output_level}, {"gabor_wavelength", c.saliency.gabor_wavelength},
                    {"gabor_sigma", c.saliency.gabor_sigma}, {"gabor_size", c.saliency.gabor_size},
                    {"normalisation_iterations", c.saliency.normalisation_iterations}}},
      {"attention", {{"bands", bands}, {"min_region_px", c.attention.min_region_px}, {"max_candidates", c.attention.max_candidates}}},
      {"kalman", {{"q", c.kalman.q}, {"r", c.kalman.r}, {"p0", c.kalman.p0}}},
      {"verify", {{"min_inliers", c.verify.min_inliers}, {"max_attempts", c.verify.max_attempts}, {"ratio", c.verify.ratio},
                  {"max_features", c.verify.max_features}, {"ransac_px", c.verify.ransac_px}}},
      {"search", {{"strategy", c.search.strategy}, {"views", c.search.views}, {"rotate_deg", c.search.rotate_deg},
                  {"max_fixations", c.search.max_fixations}, {"timeout_s", c.search.timeout_s}, {"output_dir", c.search.output_dir}}},
      {"logging", {{"level", c.logging.level}, {"sink", c.logging.sink}}},
      {"debug", {{"hang_thread", c.debug.hang_thread}, {"hang_after_s", c.debug.hang_after_s}}},
  };
}

}  // namespace saccade::daemon
