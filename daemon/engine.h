// The one search engine (issue 15): core/search over the device interfaces of devices.h. The
// same engine runs the robot's drivers and the simulated world (mock hardware behind the same
// interfaces); sim.time_scale speeds the simulated world up.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "config.h"
#include "counters.h"
#include "search_engine.h"

namespace saccade::daemon {

// Builds the devices the configuration names, opens them and returns the engine; null and error
// when a device (or the scene) fails.
std::unique_ptr<SearchEngine> makeSearchEngine(const Config& config, Counters& counters, std::string& error);

struct PipelineBenchOptions {
  double seconds = 5;   // measured
  double warmup_s = 1;  // before the measured window (not counted)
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
  // Per event: its hop from the pipeline thread's post to the controller's hand, ms (the wake
  // through the controller's inbox, as in saccaded).
  std::vector<double> hop_ms;
};
// saccade-bench perf pipeline: the engine's grab -> saliency pool -> controller edge with the
// simulated stereo camera free-running at options.fps (drivers.camera: sim).
bool runPipelineBench(const Config& config, const PipelineBenchOptions& options, PipelineBenchResult& result,
                      std::string& error);

}  // namespace saccade::daemon
