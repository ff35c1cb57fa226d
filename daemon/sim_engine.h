// The search engine over the simulated world (drivers: sim): core/search's SearchMachine on the
// controller thread, and the pipeline threads of threads.h around it: grab (renders the wide
// stereo pair into the frame pool), saliency-N (a pool sharing one job queue), ptu (PTU and base
// dynamics in scaled real time, the stabilisation wait) and verifier (SIFT on telephoto frames
// rendered at the PTU's pose). Public methods are controller-thread-bound (SearchEngine).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "config.h"
#include "counters.h"
#include "search_engine.h"

namespace saccade::daemon {

// Loads the scene; nullptr and error on failure (the scene loader's file:line message).
std::unique_ptr<SearchEngine> makeSimEngine(const Config& config, Counters& counters, std::string& error);

// The pipeline benchmark: the engine's grab thread free-running at fps (the simulated stereo
// camera delivering pre-rendered pairs into the frame pool), its saliency pool, and the calling
// thread as the controller computing the object map's candidates from every map.
struct PipelineBenchOptions {
  double seconds = 5;    // measured
  double warmup_s = 1;   // before the measured window (not counted)
  double fps = 60;
};
struct PipelineBenchResult {
  double seconds = 0;
  std::uint64_t delivered = 0;  // frames the camera delivered in the window
  std::uint64_t drops = 0;      // of those, not turned into candidates (pool, queue, late grab)
  std::uint64_t processed = 0;  // maps whose candidates the controller computed
  int candidates = 0;
  // Per processed frame, ms: capture -> candidates, and its parts.
  std::vector<double> latency_ms, queue_ms, saliency_ms, controller_ms;
};
// false and error when the scene does not load.
bool runPipelineBench(const Config& config, const PipelineBenchOptions& options, PipelineBenchResult& result, std::string& error);

}  // namespace saccade::daemon
