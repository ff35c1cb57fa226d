// Runs one search of core/search against the simulated world in one thread with a virtual clock:
// mechanics advance the clock by their modeled durations, computation by its measured wall time.
// Deterministic for a scene and seed (the decisions, not the measured milliseconds).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "attention/strategy.h"
#include "saliency/saliency.h"
#include "search/search.h"
#include "sim/scene.h"
#include "verify/locator.h"
#include "verify/verifier.h"

namespace saccade::bench {

struct RunOptions {
  search::SearchParams search;
  saliency::SaliencyParams saliency;
  verify::VerifierParams verify;
  verify::LocatorParams locate;
  attention::Strategy strategy = attention::kDefaultStrategy;
  int max_fixations = -1;  // -1: search.max_fixations
  // Stop retrying a candidate after a frame with fewer ratio-test matches than this (a clear
  // negative, since verification starts after the stabilisation wait; 0 retries up to
  // verify_attempts as the paper does).
  int early_negative_matches = 0;
  std::string out_dir;  // when set: per-view pictures like the paper's Fig. 5
};

struct FixationRecord {
  search::Fixation fixation;
  int truth_target = -1;  // ground truth: target index the telephoto saw (-1: none)
  int truth_distractor = -1;
};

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
  std::vector<FixationRecord> log;
  std::vector<std::string> pictures;  // files written under out_dir
};

using FixationPrinter = std::function<void(const FixationRecord&)>;

// Throws nothing; a verifier that cannot be built from the sample is reported in end_reason.
RunResult runSearch(const sim::Scene& scene, const RunOptions& options, const FixationPrinter& print = {});

}  // namespace saccade::bench
