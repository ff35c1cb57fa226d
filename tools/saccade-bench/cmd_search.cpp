// saccade-bench search (one search in the simulated world) and experiment (every strategy on every
// scene: the paper's Tab. 1, Fig. 9 and Tab. 2).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include "bench_paths.h"
#include "registry.h"
#include "sim/scene.h"
#include "sim/world.h"
#include "sim_runner.h"
#include "verify/locator.h"

namespace saccade::bench {
namespace {

namespace fs = std::filesystem;
using attention::Strategy;

struct CommonOptions {
  int attempts = 10;
  int early_negative = 0;
  int max_fixations = -1;
  double max_time_s = -1;  // < 0: the configured search.max_time_s
  std::string lap;         // "": the configured search.lap
  bool no_second_look = false;
  int threads = 2;
  bool contrast_contributions = false;
  bool no_evidence = false;
  bool no_cues = false;
  bool no_coverage = false;
  int seeds = 1;                        // experiment: runs per scene, noise seeds scene.seed + 1000 k
  int output_level = -1;                // saliency map level; < 0: the default (4)
  std::vector<std::string> deviations;  // with --no-evidence: keep these deviations from the paper
  bool verify_hint = false;
  double kalman_p0 = -1;    // < 0: the configured default
  int max_candidates = -1;  // per band; < 0: the default
  int lowest_band = -1;     // > 0: add a band [this, lowest Tmin) below the default ones
  std::string config_file;  // the daemon configuration to start from (default: built-in defaults)
  std::string record;       // search: record the search into this bag (docs/recording.md)
  std::string replay;       // search: run the search of this recording instead of a scene
};

void addCommon(CLI::App& sub, CommonOptions& o) {
  sub.add_option("--attempts", o.attempts, "SIFT attempts per candidate (the paper: up to 10)")
      ->check(CLI::Range(1, 100));
  sub.add_option("--early-negative", o.early_negative,
                 "stop retrying after a sharp frame with fewer ratio-test matches than this (0: never)")
      ->check(CLI::Range(0, 1000));
  sub.add_option("--max-fixations", o.max_fixations, "fixation budget (-1: none)");
  sub.add_option("--max-time-s", o.max_time_s, "robot-time budget, modelled s (search.max_time_s; 0: none)")
      ->check(CLI::Range(0.0, 1e6));
  sub.add_option("--lap", o.lap, "search.lap: the passes of the first visit of each view (docs/model.md, \"One lap\")")
      ->check(CLI::IsMember(search::lapNames()));
  sub.add_flag("--no-second-look", o.no_second_look, "search.second_look false: a near miss is a miss");
  sub.add_option("--threads", o.threads, "OpenCV threads for the verifier")->check(CLI::Range(1, 64));
  sub.add_option("--kalman-p0", o.kalman_p0, "initial Kalman covariance for every group (default: configured)");
  sub.add_option("--max-candidates", o.max_candidates, "candidates per band (default: configured)");
  sub.add_option("--lowest-band", o.lowest_band, "add a band from this value up to the lowest band")
      ->check(CLI::Range(1, 254));
  sub.add_option("--config", o.config_file,
                 "a saccaded configuration to run (its drivers become sim; default: the built-in defaults)");
  sub.add_flag("--verify-hint", o.verify_hint, "verify on a crop around where the candidate should appear");
  sub.add_flag("--no-evidence", o.no_evidence,
               "the paper's search: no sample evidence, no appearance cues, no coverage pass (docs/model.md)");
  sub.add_flag("--no-cues", o.no_cues, "no appearance cues (sample NCC, in-room exemplars)");
  sub.add_option("--output-level", o.output_level, "saliency map pyramid level (default 4: 40 x 30 for 640 x 480)")
      ->check(CLI::Range(2, 6));
  sub.add_option("--deviation", o.deviations,
                 "with --no-evidence, keep one of the code's deviations from the paper's reading: p0 (P0 = 1), "
                 "candidates (5 per band), orientation (Itti's per-orientation N), contributions (outline, "
                 "retuned CMs), bands (lowering the bands) (docs/model.md)")
      ->check(CLI::IsMember({"p0", "candidates", "orientation", "contributions", "bands"}));
  sub.add_flag("--no-coverage", o.no_coverage, "no coverage pass: end views_exhausted after the candidate passes");
  sub.add_flag("--contrast-contributions", o.contrast_contributions,
               "eqs. 2, 3 on target-to-view contrast instead of the plain map means (docs/model.md)");
}

// The daemon's configuration this run uses: --config's file (or the built-in defaults) with the
// scene, its noise seed and saccade-bench's flags applied, each a key of docs/config.md.
RunOptions makeOptions(const CommonOptions& c, Strategy s, const std::string& out, const std::string& scene_path,
                       std::uint64_t seed) {
  RunOptions o;
  daemon::Config& cfg = o.config;
  if (!c.config_file.empty()) cfg = daemon::loadConfig(c.config_file);  // checked in checkConfig()
  cfg.drivers = {};                                                     // every driver sim
  cfg.sim.mock_hardware = false;
  cfg.sim.scene = scene_path;
  cfg.sim.seed = static_cast<int>(seed);
  cfg.search.timeout_s = 86400;  // real seconds; the virtual clock decides, not the machine's speed
  o.record = c.record;
  o.strategy = std::string(attention::toString(s));
  o.out_dir = out;
  cfg.verify.params.max_attempts = c.attempts;
  cfg.verify.params.early_negative_matches = c.early_negative;
  if (c.max_fixations > 0) cfg.search.params.max_fixations = c.max_fixations;
  if (c.max_time_s >= 0) cfg.search.params.max_time_s = c.max_time_s;
  if (auto lap = search::lapFromString(c.lap)) cfg.search.params.lap = *lap;
  if (c.no_second_look) cfg.search.params.second_look = false;
  cfg.search.params.contrast_contributions = c.contrast_contributions;
  cfg.search.params.sample_evidence = !c.no_evidence;
  cfg.search.params.cues = !c.no_evidence && !c.no_cues;
  cfg.search.params.complete = !c.no_evidence && !c.no_coverage;
  cfg.search.params.verify_hint = c.verify_hint;
  if (c.no_evidence) {
    // The paper's search as the paper reads (docs/model.md, "The paper's search"), less the
    // deviations asked to be kept.
    auto keep = [&](const char* d) {
      return std::find(c.deviations.begin(), c.deviations.end(), d) != c.deviations.end();
    };
    if (!keep("p0")) cfg.search.params.attention.kalman.p0.fill(100.0);          // P0 >> R: a first full eq.-5 step
    if (!keep("candidates")) cfg.search.params.attention.max_candidates = 1000;  // every region of a band
    if (!keep("orientation")) cfg.saliency.joint_orientation = true;             // one N(.) over 24 FM-O
    if (!keep("contributions")) {
      cfg.search.params.contributions_from_box = true;      // Fig. 4's rectangle
      cfg.search.params.contributions_measured_cms = true;  // the current CMs
    }
    if (!keep("bands")) cfg.search.params.attention.lower_bands = false;  // Tmin, Tmax fixed (Fig. 9)
    if (c.max_time_s < 0) cfg.search.params.max_time_s = 0;               // the paper's search has no time budget
  }
  if (c.output_level > 0) cfg.saliency.output_level = c.output_level;
  if (c.kalman_p0 >= 0) cfg.search.params.attention.kalman.p0.fill(c.kalman_p0);
  if (c.max_candidates > 0) cfg.search.params.attention.max_candidates = c.max_candidates;
  auto& bands = cfg.search.params.attention.bands;
  if (c.lowest_band > 0 && !bands.empty() && c.lowest_band < bands.back().tmin)
    bands.push_back({static_cast<double>(c.lowest_band), bands.back().tmin});
  return o;
}

// The engine logs through spdlog; stdout is this command's (its table or --json). Warnings only:
// an experiment runs hundreds of searches.
void logToStderr() {
  static const bool once = [] {
    spdlog::set_default_logger(spdlog::stderr_logger_mt("saccade-bench"));
    spdlog::set_level(spdlog::level::warn);
    return true;
  }();
  (void)once;
}

// --config's file, read once up front so that a bad file is one clear error (exit 78).
bool checkConfig(const CommonOptions& c) {
  logToStderr();
  if (c.config_file.empty()) return true;
  try {
    const daemon::Config cfg = daemon::loadConfig(c.config_file);
    (void)cfg;
    return true;
  } catch (const std::exception& e) {
    std::cerr << "saccade-bench: " << e.what() << "\n";
    return false;
  }
}

std::optional<sim::Scene> loadOrReport(const std::string& path) {
  try {
    return sim::loadScene(path);
  } catch (const sim::SceneError& e) {
    std::cerr << "saccade-bench: " << e.what() << "\n";
    return std::nullopt;
  }
}

// Tab. 2's time model: T0 + T1 (6 s), T2 = 0.033 s per saliency map and SIFT run, T3 = 1 s per
// saccade and T4 = 5 s per view turned to (20 s for the paper's 4 x 90 degrees).
double paperTimeS(const RunResult& r) {
  return 6.0 + 0.033 * (r.saliency_maps + r.sift_runs) + 1.0 * r.fixations + 5.0 * (r.stats.rotations + 1);
}

// The physical limit of a search for M targets (issue 26): one lap at the base's 18 deg/s, 20 s,
// and 1.4 s a target for its saccade and the stabilisation.
double lapLimitS(int targets) { return 20.0 + 1.4 * targets; }

nlohmann::json toJson(const RunResult& r) {
  nlohmann::json j;
  j["scene"] = r.scene;
  j["strategy"] = r.strategy;
  j["targets"] = r.targets;
  j["found"] = r.found;
  j["false_positives"] = r.false_positives;
  j["fixations"] = r.fixations;
  j["candidates"] = r.fixations;
  j["saliency_maps"] = r.saliency_maps;
  j["recombinations"] = r.recombinations;
  j["sift_runs"] = r.sift_runs;
  j["modeled_time_s"] = r.modeled_time_s;
  j["paper_time_s"] = paperTimeS(r);
  j["seed"] = r.seed;
  j["tiles"] = r.stats.tiles;
  j["cue_fixations"] = r.stats.cue_fixations;
  j["time"] = {{"compute_s", r.stats.compute_s},
               {"saccade_s", r.stats.saccade_s},
               {"stabilise_s", r.stats.stabilise_s},
               {"rotate_s", r.stats.rotate_s}};
  j["views_searched"] = r.stats.views_searched;
  j["returns"] = r.stats.returns;
  j["second_looks"] = r.stats.second_looks;
  j["tiles_planned"] = r.stats.tiles_planned;
  j["limit_ratio"] = r.modeled_time_s / lapLimitS(r.targets);
  j["end_reason"] = r.end_reason;
  j["wall_s"] = r.wall_s;
  nlohmann::json fx = nlohmann::json::array();
  for (const auto& f : r.log) {
    fx.push_back({{"n", f.fixation.number},
                  {"pass", search::toString(f.fixation.pass)},
                  {"view", f.fixation.view + 1},
                  {"band", f.fixation.band},
                  {"rank", f.fixation.rank},
                  {"pan_deg", f.fixation.pan_tilt.pan_deg},
                  {"tilt_deg", f.fixation.pan_tilt.tilt_deg},
                  {"verified", f.fixation.is_target},
                  {"duplicate", f.fixation.duplicate},
                  {"inliers", f.fixation.inliers},
                  {"attempts", f.fixation.attempts},
                  {"second_look", f.fixation.second_look},
                  {"first_inliers", f.fixation.first_inliers},
                  {"truth_target", f.truth_target},
                  {"cm_weights", f.fixation.cm_weights}});
  }
  j["fixation_log"] = fx;
  if (!r.pictures.empty()) j["pictures"] = r.pictures;
  return j;
}

void printFixation(const FixationRecord& r) {
  const auto& f = r.fixation;
  std::printf(
      "fixation %3d  %-13s view %d  band %2d  rank %3d  pan %7.2f  tilt %6.2f  %-10s inliers %4d  attempts %2d"
      "  truth %-10s  w_CM I %.2f C %.2f O %.2f\n",
      f.number, search::toString(f.pass), f.view + 1, f.band, f.rank, f.pan_tilt.pan_deg, f.pan_tilt.tilt_deg,
      f.is_target ? (f.duplicate ? "duplicate" : "TARGET") : "no", f.inliers, f.attempts,
      r.truth_target >= 0 ? ("target " + std::to_string(r.truth_target)).c_str()
                          : (r.truth_distractor >= 0 ? "distractor" : "background"),
      f.cm_weights[0], f.cm_weights[1], f.cm_weights[2]);
  std::fflush(stdout);
}

void printSummary(const RunResult& r) {
  std::printf(
      "summary: scene %s  strategy %s  found %d/%d  false positives %d  fixations %d  saliency maps %d"
      "  SIFT runs %d  modeled time %.1f s (compute %.1f, saccades %.1f, stabilisation %.1f, rotation %.1f;"
      " %.2f x the lap limit)  views %d (%d returns)  tiles %d of %d planned  second looks %d  end %s  wall %.1f s\n",
      r.scene.c_str(), r.strategy.c_str(), r.found, r.targets, r.false_positives, r.fixations, r.saliency_maps,
      r.sift_runs, r.modeled_time_s, r.stats.compute_s, r.stats.saccade_s, r.stats.stabilise_s, r.stats.rotate_s,
      r.modeled_time_s / lapLimitS(r.targets), r.stats.views_searched, r.stats.returns, r.stats.tiles,
      r.stats.tiles_planned, r.stats.second_looks, r.end_reason.c_str(), r.wall_s);
  for (const auto& p : r.pictures) std::printf("wrote %s\n", p.c_str());
}

// search --replay FILE: the recorded search again (its configuration, sample, request), every
// device the recording's. The recording has no ground truth: truth reads "background".
int runReplay(const std::string& file, bool json, const std::string& out, const FixationPrinter& print) {
  logToStderr();  // stdout is the result's (--json: one JSON object), the engine's log is not
  RunOptions o;
  if (auto e = replayConfig(file, o.config, o.strategy); !e.empty()) {
    std::cerr << "saccade-bench search --replay: " << e << "\n";
    return 66;  // EX_NOINPUT
  }
  o.out_dir = out;
  RunResult r = runSearch(file, 0, o, print);
  // No ground truth in a recording: "found" counts the verified, distinct detections.
  r.found = 0;
  for (const auto& f : r.log) r.found += f.fixation.is_target && !f.fixation.duplicate;
  if (!r.error.empty()) {
    std::cerr << "saccade-bench search --replay: " << file << ": " << r.error << "\n";
    return 65;
  }
  if (json) {
    nlohmann::json j = toJson(r);
    j["replay"] = file;
    std::cout << j.dump() << "\n";
  } else {
    printSummary(r);
  }
  return 0;
}

int runOne(const std::string& scene_path, const std::string& strategy_name, bool json, const std::string& out,
           const CommonOptions& common) {
  const auto strategy = attention::parseStrategy(strategy_name);
  if (!strategy) {
    std::cerr << "saccade-bench search: unknown strategy '" << strategy_name
              << "' (B0T0K0, B1T0K0, B1T1K0, B1T1K1, B1T1K1D)\n";
    return 64;  // EX_USAGE
  }
  if (!common.replay.empty()) {
    cv::setNumThreads(common.threads);
    return runReplay(common.replay, json, out, json ? FixationPrinter{} : printFixation);
  }
  auto scene = loadOrReport(scene_path);
  if (!scene || !checkConfig(common)) return 78;
  cv::setNumThreads(common.threads);
  const RunResult r = runSearch(scene->name, scene->seed, makeOptions(common, *strategy, out, scene_path, scene->seed),
                                json ? FixationPrinter{} : printFixation);
  if (!r.error.empty()) {
    std::cerr << "saccade-bench search: " << scene_path << ": " << r.error << "\n";
    return 65;
  }
  if (json) {
    nlohmann::json j = toJson(r);
    j["scene_file"] = scene_path;
    std::cout << j.dump() << "\n";
  } else {
    printSummary(r);
  }
  if (!r.record.file.empty())
    std::fprintf(stderr, "recorded %s: %llu messages, %llu bytes, %llu dropped\n", r.record.file.c_str(),
                 static_cast<unsigned long long>(r.record.messages), static_cast<unsigned long long>(r.record.bytes),
                 static_cast<unsigned long long>(r.record.dropped));
  return 0;
}

// ---- experiment ----

struct Cell {
  double detection = 0;   // found / targets, mean over scenes
  double fixations = 0;   // mean
  double per_target = 0;  // fixations per found target, mean over scenes with a find
  double time_s = 0;      // modeled, mean
  double paper_s = 0;     // Tab. 2's model, mean
  // Robot time against the physical limit of a search (issue 26): one lap of the room at the
  // base's 18 deg/s (20 s) plus 1.4 s a target for its saccade and stabilisation.
  std::vector<double> limit_ratios;
  double max_time_s = 0;
  int runs = 0;
  int found = 0, targets = 0, false_positives = 0;
};

void drawBars(const std::string& path, const std::vector<std::string>& names, const std::vector<Cell>& cells) {
  const int W = 1200, H = 460, panels = 3;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  const char* titles[panels] = {"detection rate", "fixations (mean)", "modeled time s (mean)"};
  // One colour per strategy (BGR), whichever strategies a chart shows: B0T0K0 grey, B1T0K0
  // orange, B1T1K0 green, B1T1K1 blue, B1T1K1D purple; other names black.
  auto colourOf = [](const std::string& name) {
    static const std::pair<const char*, cv::Scalar> table[] = {{"B0T0K0", {120, 120, 120}},
                                                               {"B1T0K0", {60, 160, 230}},
                                                               {"B1T1K0", {80, 190, 90}},
                                                               {"B1T1K1", {200, 110, 40}},
                                                               {"B1T1K1D", {160, 60, 160}}};
    for (const auto& [n, c] : table)
      if (name == n) return c;
    return cv::Scalar(0, 0, 0);
  };
  for (int p = 0; p < panels; ++p) {
    const int x0 = 50 + p * (W / panels), x1 = x0 + W / panels - 80, y0 = 60, y1 = H - 70;
    double vmax = 0;
    for (const auto& c : cells) vmax = std::max(vmax, p == 0 ? 1.0 : p == 1 ? c.fixations : c.time_s);
    vmax = vmax > 0 ? vmax * 1.1 : 1;
    cv::line(img, {x0, y1}, {x1, y1}, cv::Scalar(0, 0, 0), 1);
    cv::line(img, {x0, y0}, {x0, y1}, cv::Scalar(0, 0, 0), 1);
    cv::putText(img, titles[p], {x0, 35}, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    for (int tick = 0; tick <= 4; ++tick) {
      const int y = y1 - (y1 - y0) * tick / 4;
      char buf[32];
      std::snprintf(buf, sizeof buf, p == 0 ? "%.2f" : "%.0f", vmax * tick / 4);
      cv::line(img, {x0 - 4, y}, {x0, y}, cv::Scalar(0, 0, 0), 1);
      cv::putText(img, buf, {x0 - 48, y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
    const int n = static_cast<int>(cells.size());
    const int bw = (x1 - x0) / (n + 1);
    for (int i = 0; i < n; ++i) {
      const double v = p == 0   ? cells[static_cast<std::size_t>(i)].detection
                       : p == 1 ? cells[static_cast<std::size_t>(i)].fixations
                                : cells[static_cast<std::size_t>(i)].time_s;
      const int bx = x0 + bw / 2 + i * bw;
      const int by = y1 - static_cast<int>((y1 - y0) * v / vmax);
      cv::rectangle(img, {bx + 4, by}, {bx + bw - 4, y1}, colourOf(names[static_cast<std::size_t>(i)]), cv::FILLED);
      char buf[32];
      std::snprintf(buf, sizeof buf, p == 0 ? "%.2f" : "%.1f", v);
      cv::putText(img, buf, {bx + 2, by - 5}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
      cv::putText(img, names[static_cast<std::size_t>(i)], {bx, y1 + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.38,
                  cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
  }
  cv::imwrite(path, img);
}

// One run of the experiment: added to its strategy's cell (sums, averaged by averageCell()) and to
// the per-scene table's text ("found/M, fixations" of each seed), and logged.
void recordRun(const RunResult& r, Cell& c, int& with_find, std::string& cellText) {
  c.detection += r.targets ? static_cast<double>(r.found) / r.targets : 0;
  c.fixations += r.fixations;
  c.time_s += r.modeled_time_s;
  c.paper_s += paperTimeS(r);
  c.limit_ratios.push_back(r.modeled_time_s / lapLimitS(r.targets));
  c.max_time_s = std::max(c.max_time_s, r.modeled_time_s);
  c.found += r.found;
  c.targets += r.targets;
  c.false_positives += r.false_positives;
  cellText += (cellText.empty() ? "" : "; ") + std::to_string(r.found) + "/" + std::to_string(r.targets) + ", " +
              std::to_string(r.fixations) +
              (r.false_positives ? " (" + std::to_string(r.false_positives) + " false)" : "");
  if (r.found > 0) {
    c.per_target += static_cast<double>(r.fixations) / r.found;
    ++with_find;
  }
  ++c.runs;
  std::fprintf(
      stderr, "experiment: %-20s %-8s seed %llu found %d/%d false %d fixations %3d modeled %.1f s end %s wall %.1f s\n",
      r.scene.c_str(), r.strategy.c_str(), static_cast<unsigned long long>(r.seed), r.found, r.targets,
      r.false_positives, r.fixations, r.modeled_time_s, r.end_reason.c_str(), r.wall_s);
}

// A strategy's sums over its runs become means (per_target over the runs with a find).
double medianRatio(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}

void averageCell(Cell& c, int with_find) {
  if (c.runs) {
    c.detection /= c.runs;
    c.fixations /= c.runs;
    c.time_s /= c.runs;
    c.paper_s /= c.runs;
  }
  if (with_find) c.per_target /= with_find;
}

// The experiment's results on stdout: JSON (every run and the table), or Markdown tables (per
// strategy, then per scene).
void printExperiment(bool json, const nlohmann::json& runs, const std::vector<std::string>& names,
                     const std::vector<Cell>& cells, const std::vector<sim::Scene>& scenes,
                     const std::vector<std::vector<std::string>>& per_scene) {
  if (json) {
    nlohmann::json j;
    j["runs"] = runs;
    nlohmann::json table = nlohmann::json::array();
    for (std::size_t i = 0; i < cells.size(); ++i) {
      table.push_back({{"strategy", names[i]},
                       {"detection_rate", cells[i].detection},
                       {"fixations_mean", cells[i].fixations},
                       {"fixations_per_target", cells[i].per_target},
                       {"modeled_time_s_mean", cells[i].time_s},
                       {"paper_time_s_mean", cells[i].paper_s},
                       {"limit_ratio_median", medianRatio(cells[i].limit_ratios)},
                       {"modeled_time_s_max", cells[i].max_time_s},
                       {"found", cells[i].found},
                       {"targets", cells[i].targets},
                       {"false_positives", cells[i].false_positives},
                       {"runs", cells[i].runs}});
    }
    j["table"] = table;
    std::cout << j.dump() << "\n";
  } else {
    std::printf(
        "| strategy | found | detection rate | false | fixations (mean) | fixations per found target |"
        " modeled time s (mean) | time / lap limit (median) | modeled time s (max) | Tab. 2 time s (mean) |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
    for (std::size_t i = 0; i < cells.size(); ++i) {
      std::printf("| %s | %d/%d | %.2f | %d | %.1f | %.2f | %.1f | %.2f | %.1f | %.1f |\n", names[i].c_str(),
                  cells[i].found, cells[i].targets, cells[i].detection, cells[i].false_positives, cells[i].fixations,
                  cells[i].per_target, cells[i].time_s, medianRatio(cells[i].limit_ratios), cells[i].max_time_s,
                  cells[i].paper_s);
    }
    std::printf("\n| scene (found / M, fixations) |");
    for (const auto& n : names) std::printf(" %s |", n.c_str());
    std::printf("\n|---|");
    for (std::size_t i = 0; i < names.size(); ++i) std::printf("---|");
    std::printf("\n");
    for (std::size_t sc = 0; sc < scenes.size(); ++sc) {
      std::printf("| %s |", scenes[sc].name.c_str());
      for (const auto& t : per_scene[sc]) std::printf(" %s |", t.c_str());
      std::printf("\n");
    }
  }
}

int experiment(const std::vector<std::string>& scene_paths, const std::string& out, bool json,
               const CommonOptions& common, const std::vector<std::string>& strategy_names) {
  std::vector<Strategy> strategies;
  for (const auto& n : strategy_names) {
    auto s = attention::parseStrategy(n);
    if (!s) {
      std::cerr << "saccade-bench experiment: unknown strategy '" << n << "'\n";
      return 64;
    }
    strategies.push_back(*s);
  }
  std::vector<sim::Scene> scenes;
  for (const auto& p : scene_paths) {
    auto s = loadOrReport(p);
    if (!s) return 78;
    scenes.push_back(std::move(*s));
  }
  if (!checkConfig(common)) return 78;
  cv::setNumThreads(common.threads);
  std::vector<Cell> cells(strategies.size());
  nlohmann::json runs = nlohmann::json::array();
  // Per scene and strategy: "found/M, fixations" of each seed, for the per-scene table.
  std::vector<std::vector<std::string>> per_scene(scenes.size(), std::vector<std::string>(strategies.size()));
  for (std::size_t si = 0; si < strategies.size(); ++si) {
    int with_find = 0;
    for (std::size_t sc = 0; sc < scenes.size(); ++sc) {
      for (int k = 0; k < common.seeds; ++k) {
        const std::uint64_t seed = scenes[sc].seed + 1000u * static_cast<unsigned>(k);
        const std::string dir = out.empty() || k > 0
                                    ? ""
                                    : (fs::path(out) / scenes[sc].name / attention::toString(strategies[si])).string();
        const RunResult r =
            runSearch(scenes[sc].name, seed, makeOptions(common, strategies[si], dir, scene_paths[sc], seed));
        if (!r.error.empty()) {
          std::cerr << "saccade-bench experiment: " << scene_paths[sc] << ": " << r.error << "\n";
          return 65;
        }
        runs.push_back(toJson(r));
        recordRun(r, cells[si], with_find, per_scene[sc][si]);
      }
    }
    averageCell(cells[si], with_find);
  }
  std::vector<std::string> names;
  for (auto s : strategies) names.emplace_back(attention::toString(s));
  printExperiment(json, runs, names, cells, scenes, per_scene);
  if (!out.empty()) {
    std::error_code ec;
    fs::create_directories(out, ec);
    const std::string chart = (fs::path(out) / "experiment.png").string();
    drawBars(chart, names, cells);
    std::fprintf(stderr, "experiment: wrote %s\n", chart.c_str());
  }
  return 0;
}

const Registrar search_cmd{
    {"", "search", "one search in the simulated world through saccaded's engine (virtual clock)", [](CLI::App& sub) {
       auto scene = std::make_shared<std::string>(defaultScene());
       auto strategy = std::make_shared<std::string>("B1T1K1");
       auto json = std::make_shared<bool>(false);
       auto out = std::make_shared<std::string>();
       auto common = std::make_shared<CommonOptions>();
       sub.add_option("--scene", *scene, "scene file (YAML)");
       sub.add_option("--strategy", *strategy, "B0T0K0, B1T0K0, B1T1K0, B1T1K1 or B1T1K1D");
       sub.add_flag("--json", *json, "print one JSON object");
       sub.add_option("--out", *out, "write per-view pictures (Fig. 5) here");
       addCommon(sub, *common);
       sub.add_option("--record", common->record, "record the search into this ROS bag (docs/recording.md)");
       sub.add_option("--replay", common->replay,
                      "run the recorded search of this bag (its configuration, sample and frames) instead of a scene")
           ->excludes("--scene");
       sub.callback([=] { setExitCode(runOne(*scene, *strategy, *json, *out, *common)); });
     }}};

const Registrar experiment_cmd{
    {"", "experiment", "every strategy on every scene: a table like Fig. 9 and a bar chart", [](CLI::App& sub) {
       auto scenes = std::make_shared<std::vector<std::string>>();
       auto out = std::make_shared<std::string>();
       auto json = std::make_shared<bool>(false);
       auto common = std::make_shared<CommonOptions>();
       auto strategies = std::make_shared<std::vector<std::string>>(
           std::vector<std::string>{"B0T0K0", "B1T0K0", "B1T1K0", "B1T1K1", "B1T1K1D"});
       sub.add_option("scenes", *scenes, "scene files")->required();
       sub.add_option("--out", *out, "write the bar chart and per-run pictures here");
       sub.add_flag("--json", *json, "print one JSON object with every run");
       sub.add_option("--strategies", *strategies, "strategies to run");
       sub.add_option("--seeds", common->seeds, "runs per scene, noise seeds seed + 1000 k")->check(CLI::Range(1, 100));
       addCommon(sub, *common);
       sub.callback([=] { setExitCode(experiment(*scenes, *out, *json, *common, *strategies)); });
     }}};

// saccade-bench locate: the sample-evidence map (verify::Locator) on every view of each scene,
// scored against the ground truth: the evidence at each target and at each distractor, and
// where the strongest cells are.
int locate(const std::vector<std::string>& scenes, int map_div, const verify::LocatorParams& lp) {
  // Over every scene: the targets' votes and appearance scores, and the best of any other cell.
  int targets = 0, votes3 = 0, votes1 = 0, app50 = 0, app60 = 0, either = 0;
  double other_votes = 0, other_app = 0;
  for (const auto& file : scenes) {
    sim::Scene scene;
    try {
      scene = sim::loadScene(file);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "locate: %s\n", e.what());
      return 65;
    }
    auto loc = verify::Locator::create(scene.sample, lp);
    if (!loc) {
      std::fprintf(stderr, "locate: %s\n", loc.error().c_str());
      return 65;
    }
    sim::World world(scene);
    std::printf("%s (sample %d keypoints)\n", scene.name.c_str(), loc->sampleFeatures());
    for (std::size_t v = 0; v < scene.views.size(); ++v) {
      const double heading = scene.views[v];
      cv::Mat left, right;
      world.renderStereo(heading, v, left, right);
      const cv::Size out(left.cols / map_div, left.rows / map_div);
      const verify::Evidence ev = loc->locate(left, out);
      const cv::Mat app = ev.appearance.empty() ? cv::Mat::zeros(out, CV_32F) : ev.appearance;
      cv::Mat rest = ev.votes.clone(), rest_app = app.clone();
      std::string line;
      for (const auto& p : world.platesInWide(heading)) {
        if (p.visible_fraction < 0.5) continue;
        const cv::Point c(static_cast<int>(p.centre.x() / map_div), static_cast<int>(p.centre.y() / map_div));
        const cv::Rect cell = cv::Rect(c.x - 1, c.y - 1, 3, 3) & cv::Rect({0, 0}, out);
        if (cell.area() == 0) continue;
        double e = 0, a = 0;
        cv::minMaxLoc(ev.votes(cell), nullptr, &e);
        cv::minMaxLoc(app(cell), nullptr, &a);
        const bool target = p.kind == sim::PlateKind::kTarget;
        // Everything but the targets, for the best non-target cell.
        if (target) {
          rest(cell).setTo(0);
          rest_app(cell).setTo(0);
          ++targets;
          votes3 += e >= 3;
          votes1 += e >= 1;
          app50 += a >= 0.5;
          app60 += a >= 0.6;
          either += e >= 3 || a >= 0.5;
        }
        char buf[96];
        std::snprintf(buf, sizeof buf, " %s%d=%.1f/%.2f", target ? "T" : "d", p.index, e, a);
        line += buf;
      }
      double best_other = 0, best_app = 0;
      cv::Point at, at_app;
      cv::minMaxLoc(rest, nullptr, &best_other, nullptr, &at);
      cv::minMaxLoc(rest_app, nullptr, &best_app, nullptr, &at_app);
      other_votes = std::max(other_votes, best_other);
      other_app = std::max(other_app, best_app);
      std::printf(
          "  view %zu (%.0f deg): keypoints %d votes %d peak %.1f, best non-target %.1f at (%d,%d) px,"
          " appearance %.2f at (%d,%d) px, %.0f ms: votes/appearance%s\n",
          v, heading, ev.frame_keypoints, ev.matches, ev.peak, best_other, at.x * map_div, at.y * map_div, best_app,
          at_app.x * map_div, at_app.y * map_div, ev.ms, line.c_str());
    }
  }
  std::printf(
      "summary: %d targets (plates at least half in a view, counted per view): votes >= 3: %d, >= 1: %d;"
      " appearance >= 0.5: %d, >= 0.6: %d; votes >= 3 or appearance >= 0.5: %d; best non-target cell:"
      " votes %.1f, appearance %.2f\n",
      targets, votes3, votes1, app50, app60, either, other_votes, other_app);
  return 0;
}

const Registrar locate_cmd{
    {"", "locate", "the sample-evidence map on every view of scenes, against ground truth", [](CLI::App& sub) {
       auto scenes = std::make_shared<std::vector<std::string>>();
       auto div = std::make_shared<int>(16);
       auto lp = std::make_shared<verify::LocatorParams>();
       sub.add_option("scenes", *scenes, "scene files")->required();
       sub.add_option("--cell", *div, "evidence cell size in wide pixels")->check(CLI::Range(2, 64));
       sub.add_option("--ratio", lp->ratio, "ratio test")->check(CLI::Range(0.1, 0.99));
       sub.add_option("--contrast-threshold", lp->contrast_threshold, "SIFT contrast threshold")
           ->check(CLI::Range(0.001, 0.5));
       sub.callback([=] { setExitCode(locate(*scenes, *div, *lp)); });
     }}};

}  // namespace
}  // namespace saccade::bench
