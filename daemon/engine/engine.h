// The one search engine (issue 15): core/search over the device interfaces of devices.h. The
// same engine runs the robot's drivers and the simulated world (mock hardware behind the same
// interfaces); sim.time_scale speeds the simulated world up.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "calib/stereo_calibration.h"
#include "common/error.h"
#include "config/config.h"
#include "engine/counters.h"
#include "engine/search_engine.h"
#include "output/search_log.h"

namespace saccade::daemon {

// Builds the devices the configuration names, opens them and returns the engine; io_error when a
// device (or the scene) fails.
Result<std::unique_ptr<SearchEngine>, Error> makeSearchEngine(const Config& config, Counters& counters);

struct PipelineBenchOptions {
  double seconds = 5;   // measured
  double warmup_s = 1;  // before the measured window (not counted)
  double fps = 60;
  // Set: the grab thread undistorts and rectifies every pair into its pool frames with the maps
  // of this calibration (camera::StereoRectifier, as the V4L2 StereoGrabber does with
  // camera.rectification); its image size must be the simulated camera's.
  std::shared_ptr<const calib::StereoCalibration> rectification;
  std::string record;  // set: every pair the camera delivers is recorded into this bag as it runs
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
  RecordStats record;  // options.record: what the recorder wrote and dropped
};
// saccade-bench perf pipeline: the engine's grab -> saliency pool -> controller edge with the
// simulated stereo camera free-running at options.fps (drivers.camera: sim).
Result<PipelineBenchResult, Error> runPipelineBench(const Config& config, const PipelineBenchOptions& options);

// saccade-bench search and experiment: one search of the simulated world (every driver sim)
// through this engine, on the caller's thread with a virtual clock: the jobs the pipeline
// threads would run run one at a time, each device advancing the clock by its modelled duration
// (moves, stabilisation, 30 fps telephoto frames, base turns). The same configuration, scene and
// seed give the same fixations on every run, and the same as saccaded's (which runs the same
// jobs on its threads in scaled real time).
struct VirtualSearchOptions {
  int count = 0;         // M; 0: the scene's targets
  std::string strategy;  // "": search.strategy
  int views = 0;         // 0: every view of the scene
  // After each fixation (the last telephoto frame it verified), and when a view is done (its
  // left wide image; the machine's maps and object map as they are then).
  std::function<void(const JudgedFixation&, const cv::Mat& tele)> on_fixation;
  std::function<void(int view, const cv::Mat& left, const search::SearchMachine& machine,
                     const std::vector<JudgedFixation>& log)>
      on_view_done;
  std::string record;  // set: record the search into this bag (docs/recording.md), losslessly
};
struct VirtualSearchResult {
  std::string error;  // not empty: no search ran (a device, the scene or the sample), or it stuck
  std::string strategy;
  int targets = 0;  // M
  int found_true = 0, false_positives = 0;
  search::SearchStats stats;
  std::string end_reason, last_fault;
  std::vector<JudgedFixation> log;
  double wall_s = 0;
  RecordStats record;  // options.record: what was written
};
VirtualSearchResult runVirtualSearch(const Config& config, const VirtualSearchOptions& options);

}  // namespace saccade::daemon
