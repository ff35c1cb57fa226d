// One search of the simulated world through the daemon's one engine (daemon/engine/engine.h,
// runVirtualSearch): the same controller, jobs, devices, recovery policy and ground truth as
// saccaded's, on this thread with a virtual clock. Deterministic for a configuration, scene and
// seed (the decisions, not the measured milliseconds).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "config/config.h"
#include "engine/engine.h"
#include "search/search.h"

namespace saccade::bench {

struct RunOptions {
  // The daemon's configuration: every driver sim; sim.scene and sim.seed name the room and its
  // noise. saccade-bench's flags are keys of it (docs/config.md).
  daemon::Config config;
  std::string strategy;  // Tab. 1
  std::string out_dir;   // when set: per-view pictures like the paper's Fig. 5
  std::string record;    // when set: the search is recorded into this bag
};

using FixationRecord = daemon::JudgedFixation;

struct RunResult {
  std::string scene;
  std::uint64_t seed = 0;  // the scene's noise seed this run used
  std::string strategy;
  int targets = 0;          // M
  int found = 0;            // distinct true targets among the verified detections
  int false_positives = 0;  // verified detections of no target
  int fixations = 0;
  int saliency_maps = 0;  // n1 + 1 per view: full computations + re-combinations
  int recombinations = 0;
  int sift_runs = 0;
  double modeled_time_s = 0;
  search::SearchStats stats;
  double wall_s = 0;
  std::string end_reason;
  std::string error;  // not empty: no search ran (the scene, the sample, a device)
  std::vector<FixationRecord> log;
  std::vector<std::string> pictures;  // files written under out_dir
  daemon::RecordStats record;         // options.record: what was written
};

using FixationPrinter = std::function<void(const FixationRecord&)>;

// Throws nothing; what kept a search from running is in error.
RunResult runSearch(const std::string& scene_name, std::uint64_t seed, const RunOptions& options,
                    const FixationPrinter& print = {});

// saccade-bench search --replay FILE: the configuration the recorded search ran with, its
// devices replaced by the recording's (drivers.camera: replay), and its strategy; "" or what is
// wrong.
std::string replayConfig(const std::string& file, daemon::Config& out, std::string& strategy);

}  // namespace saccade::bench
