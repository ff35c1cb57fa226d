// saccade-calib head end to end on the simulated world (tests/scenes/calib/head-off.yaml: boards
// in the room, a head off saccaded's defaults): it drives the simulated PTU through saccaded's own
// devices, recovers the head within the stated tolerances, writes a head: block that saccaded
// --check-config accepts, and a search aimed with that block finds what the true head finds.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <sys/wait.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "config/config.h"
#include "engine/engine.h"
#include "sim/scene.h"

namespace saccade {
namespace {

namespace fs = std::filesystem;
constexpr double kDeg = M_PI / 180.0;

const std::string kScenes = std::string(SACCADE_SOURCE_DIR) + "/tests/scenes/calib/";

struct Calibrated {
  nlohmann::json report;
  std::string yaml;
};

// Runs the tool once for every test here.
const Calibrated& calibrated() {
  static const Calibrated c = [] {
    Calibrated out;
    const fs::path dir = fs::temp_directory_path() / ("saccade-head-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const std::string yaml = (dir / "head.yaml").string(), report = (dir / "report.txt").string();
    const std::string cmd = std::string(SACCADE_BIN_DIR) + "/saccade-calib head -c " + kScenes +
                            "head-off-sim.yaml --square 0.04 --json -o " + yaml + " > " + report;
    const int rc = std::system(cmd.c_str());
    EXPECT_EQ(WEXITSTATUS(rc), 0) << cmd;
    std::ifstream r(report), y(yaml);
    std::stringstream ys;
    ys << y.rdbuf();
    out.yaml = ys.str();
    if (r) out.report = nlohmann::json::parse(r, nullptr, false);
    fs::remove_all(dir);
    return out;
  }();
  return c;
}

double get(const nlohmann::json& j, const char* key, int i) { return j.at(key).at(static_cast<std::size_t>(i)); }

TEST(SaccadeCalibHead, RecoversTheSimulatedHead) {
  const auto& c = calibrated();
  ASSERT_TRUE(c.report.is_object());
  const sim::Scene scene = sim::loadScene(kScenes + "head-off.yaml");
  const geometry::PanTiltKinematics& t = scene.head.ptu;
  const auto& r = c.report;
  EXPECT_GE(r.at("boards").get<int>(), 6);
  EXPECT_GE(r.at("views").get<int>(), 40);
  EXPECT_LT(r.at("rms_tele_px").get<double>(), 0.1);
  EXPECT_LT(r.at("rms_wide_px").get<double>(), 0.3);
  std::printf("origin error [%.2f %.2f %.2f] mm, offset error [%.2f %.2f %.2f] mm, zero error %.3f %.3f deg\n",
              1e3 * (get(r, "origin_m", 0) - t.base_in_head.translation().x()),
              1e3 * (get(r, "origin_m", 1) - t.base_in_head.translation().y()),
              1e3 * (get(r, "origin_m", 2) - t.base_in_head.translation().z()),
              1e3 * (get(r, "offset_m", 0) - t.camera_offset.x()), 1e3 * (get(r, "offset_m", 1) - t.camera_offset.y()),
              1e3 * (get(r, "offset_m", 2) - t.camera_offset.z()), get(r, "zero_deg", 0) - t.zero.pan_deg,
              get(r, "zero_deg", 1) - t.zero.tilt_deg);
  // Translations within 4 mm (measured: 2.9 mm at most), angles within 0.15 degrees (measured
  // 0.075), the field of view within 0.5 % (measured 0.006 %): docs/calibration.md. Most of the
  // error is the simulated world's: it draws a minified plate's texture up to half a pixel off its
  // outline (0.34 px at 120 px wide), known and not fixed here (issue 29); with that fixed the
  // errors were 0.54 mm and 0.012 deg at most.
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(get(r, "origin_m", i), t.base_in_head.translation()[i], 0.004) << i;
    EXPECT_NEAR(get(r, "offset_m", i), t.camera_offset[i], 0.004) << i;
  }
  EXPECT_NEAR(get(r, "zero_deg", 0), t.zero.pan_deg, 0.15);
  EXPECT_NEAR(get(r, "zero_deg", 1), t.zero.tilt_deg, 0.15);
  const Eigen::Vector3d rb(get(r, "ptu_rotation_deg", 0), get(r, "ptu_rotation_deg", 1), get(r, "ptu_rotation_deg", 2));
  const Eigen::Vector3d rc(get(r, "tele_rotation_deg", 0), get(r, "tele_rotation_deg", 1),
                           get(r, "tele_rotation_deg", 2));
  EXPECT_LT(
      Eigen::AngleAxisd(geometry::rotationFromVectorDeg(rb).transpose() * t.base_in_head.rotation()).angle() / kDeg,
      0.15);
  EXPECT_LT(Eigen::AngleAxisd(geometry::rotationFromVectorDeg(rc).transpose() * t.camera_rotation).angle() / kDeg,
            0.15);
  EXPECT_NEAR(r.at("tele_hfov_deg").get<double>(), t.telephoto.horizontalFovDeg(),
              0.005 * t.telephoto.horizontalFovDeg());
}

// Issue 29: the standard deviations the tool reports cover its error against the world's truth
// (within 3 sd, each value). The covariance alone, which holds every corner's error independent,
// gives 0.02-0.10 mm for errors of 0.1-2.9 mm; the leave-one-board-out spread holds what a board's
// corners share (measured: every error within 2.1 sd of it).
TEST(SaccadeCalibHead, TheReportedDeviationsCoverTheErrorAgainstTheTruth) {
  const auto& c = calibrated();
  ASSERT_TRUE(c.report.is_object());
  const sim::Scene scene = sim::loadScene(kScenes + "head-off.yaml");
  const geometry::PanTiltKinematics& t = scene.head.ptu;
  const auto& r = c.report;
  EXPECT_EQ(r.at("jackknife_boards").get<int>(), r.at("boards").get<int>());
  auto covers = [&](const char* name, double error, double sd) {
    std::printf("%s: error %.4g, sd %.4g (%.2f sd)\n", name, error, sd, std::abs(error) / sd);
    EXPECT_GT(sd, 0) << name;
    EXPECT_LE(std::abs(error), 3 * sd) << name;
  };
  const char* axes[] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    covers((std::string("origin ") + axes[i]).c_str(), get(r, "origin_m", i) - t.base_in_head.translation()[i],
           get(r, "sd_origin_m", i));
    covers((std::string("offset ") + axes[i]).c_str(), get(r, "offset_m", i) - t.camera_offset[i],
           get(r, "sd_offset_m", i));
  }
  covers("zero pan", get(r, "zero_deg", 0) - t.zero.pan_deg, get(r, "sd_zero_deg", 0));
  covers("zero tilt", get(r, "zero_deg", 1) - t.zero.tilt_deg, get(r, "sd_zero_deg", 1));
  covers("hfov", r.at("tele_hfov_deg").get<double>() - t.telephoto.horizontalFovDeg(),
         r.at("sd_tele_hfov_deg").get<double>());
  // Not inflated past use: below half the tolerance RecoversTheSimulatedHead holds each value to,
  // 2 mm and 0.075 degrees (measured 1.44 mm and 0.032 deg at most).
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(get(r, "sd_origin_m", i), 0.002) << i;
    EXPECT_LT(get(r, "sd_offset_m", i), 0.002) << i;
  }
  EXPECT_LT(get(r, "sd_zero_deg", 0), 0.075);
  EXPECT_LT(get(r, "sd_zero_deg", 1), 0.075);
}

// A configuration on the same world that aims with the given head: block.
std::string writeConfig(const std::string& name, const std::string& head_block, bool from_config) {
  const fs::path p = fs::temp_directory_path() / (name + "-" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(p) << "drivers: {camera: sim, ptu: sim, base: sim}\nsim:\n  scene: " << kScenes
                   << "head-off.yaml\n  head_from_config: " << (from_config ? "true" : "false") << "\n"
                   << head_block;
  return p.string();
}

TEST(SaccadeCalibHead, TheWrittenBlockPassesCheckConfig) {
  const auto& c = calibrated();
  ASSERT_NE(c.yaml.find("head:"), std::string::npos);
  const std::string cfg = writeConfig("head-check", c.yaml, true);
  const int rc = std::system((std::string(SACCADE_BIN_DIR) + "/saccaded --check-config -c " + cfg).c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 0);
  const daemon::Config config = daemon::loadConfig(cfg);
  EXPECT_TRUE(config.sim.head_from_config);
  EXPECT_NE(config.head.ptu_zero_deg[0], 0);
  EXPECT_NE(config.head.tele_rotation_deg[1], 0);
  fs::remove(cfg);
  // The new keys are checked like the others.
  const std::string bad = writeConfig("head-bad", "head:\n  ptu: {zero_deg: [1, 2, 3]}\n", true);
  EXPECT_THROW(daemon::loadConfig(bad), daemon::ConfigError);
  fs::remove(bad);
  const std::string far = writeConfig("head-far", "head:\n  telephoto: {rotation_deg: [0, 45, 0]}\n", true);
  EXPECT_THROW(daemon::loadConfig(far), daemon::ConfigError);
  fs::remove(far);
}

daemon::VirtualSearchResult searchWith(const std::string& name, const std::string& head_block, bool from_config) {
  const std::string cfg = writeConfig(name, head_block, from_config);
  const daemon::Config config = daemon::loadConfig(cfg);
  fs::remove(cfg);
  daemon::VirtualSearchOptions o;
  o.views = 1;  // the first view: the boards' and its one target's
  o.count = 1;
  return daemon::runVirtualSearch(config, o);
}

// The search on the first view (one target) with the true head, the calibrated block and the
// defaults: the calibrated head must find what the true one finds.
TEST(SaccadeCalibHead, ASearchAfterCalibrationFindsWhatTheTrueHeadFinds) {
  const auto& c = calibrated();
  const auto truth = searchWith("head-truth", "", false);
  const auto calib = searchWith("head-calibrated", c.yaml, true);
  const auto defaults = searchWith("head-defaults", "", true);
  for (const auto* r : {&truth, &calib, &defaults}) ASSERT_TRUE(r->error.empty()) << r->error;
  std::printf("found (fixations): true head %d (%zu), calibrated %d (%zu), defaults %d (%zu)\n", truth.found_true,
              truth.log.size(), calib.found_true, calib.log.size(), defaults.found_true, defaults.log.size());
  EXPECT_EQ(truth.found_true, 1);
  EXPECT_EQ(calib.found_true, truth.found_true);
  EXPECT_LE(calib.log.size(), truth.log.size() + 1);
  EXPECT_EQ(calib.false_positives, 0);
  // The defaults find it too (a 2.5 degree aiming error leaves the 8 degree box inside the 12 x 9
  // degree frame), but off-centre: where the verified outline's centre lands in the telephoto
  // frame, against where it lands with the true head.
  auto centreOf = [](const daemon::VirtualSearchResult& r) {
    for (const auto& f : r.log)
      if (f.fixation.is_target) return f.fixation.quadCentre();
    return cv::Point2f(-1e4f, -1e4f);
  };
  const double calib_px = cv::norm(centreOf(calib) - centreOf(truth));
  const double default_px = cv::norm(centreOf(defaults) - centreOf(truth));
  std::printf("verified target centre from the true head's: calibrated %.1f px, defaults %.1f px (f = %.0f px)\n",
              calib_px, default_px, geometry::PanTiltKinematics{}.telephoto.fx);
  // Measured 9.0 px (7.9 px with the masked right-image search before issue 29; 0.3 px with the
  // world's minified-plate offset fixed as well, which is not in this change).
  EXPECT_LT(calib_px, 15);
  EXPECT_GT(default_px, 100);
}

}  // namespace
}  // namespace saccade
