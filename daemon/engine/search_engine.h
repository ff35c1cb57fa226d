// The seam between the controller thread and a search engine (the core/search state machine and
// the pipeline that feeds it). The controller owns one engine and calls it from its own thread
// only: implementations are thread-bound to the controller.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "config/config.h"
#include "output/live_stream.h"
#include "output/output_dir.h"
#include "recording/recorder.h"

namespace saccade::daemon {

class ThreadGroup;
struct PreparedSample;  // engine_params.h

struct SearchRequest {
  std::string sample;    // path of the sample image
  int count = 1;         // M, the number of objects to find
  std::string strategy;  // Tab. 1
  int views = 4;
};

// What an engine reports back (each becomes a watch event, a journal record and, for state
// changes, an sd_notify STATUS line).
struct EngineSink {
  std::function<void(const std::string& kind, const nlohmann::json& fields, const std::string& line)> event;
  std::function<void(const std::string& state, const std::string& detail)> state;
  // Any thread: the engine has events for poll() (the controller wakes at once). Thread-safe.
  std::function<void()> wake;
};

class SearchEngine {
 public:
  virtual ~SearchEngine() = default;
  // Called once, before the controller thread starts.
  virtual void attach(EngineSink sink) = 0;
  // Starts the engine's pipeline threads (grabbers, saliency pool, PTU, verifier) on threads, with
  // the names and priorities of threads.h. Called after the controller thread has started.
  virtual void startThreads(ThreadGroup& threads) = 0;
  // The command methods return Status (common/error.h): on failure the code and the message the
  // client is answered with, chosen here (invalid_state for a command the engine's state refuses,
  // io_error for a file that could not be written).
  // check() tests a search request as start() will, without reading the sample image, and sets
  // sample to the image to prepare (the scene's own sample where the request names none).
  virtual Status check(const SearchRequest& request, std::string& sample) const = 0;
  // True where check()'s sample is to be searched for by its luminance (a simulated scene's
  // sample_grey), so that prepareSample() makes what the scene means.
  virtual bool sampleIsGrey(const std::string& sample) const {
    (void)sample;
    return false;
  }
  // Starts the search on the sample prepareSample() (engine_params.h) made from check()'s path.
  virtual Status start(const SearchRequest& request, const PreparedSample& sample) = 0;
  virtual Status stop() = 0;
  virtual Status pause() = 0;
  virtual Status resume() = 0;
  // Called every controller iteration (at least every 100 ms) to drain the engine's queues.
  virtual void poll() = 0;
  // Stops the search and the PTU and closes a running recording (shutdown path); returns within a
  // few hundred ms, or after the recorder has drained its queue.
  virtual void halt() = 0;
  virtual nlohmann::json status() const = 0;
  // Writes the current saliency map, object map, wide view and telephoto frame as PNGs into dir
  // (through its descriptor, with its peer's rights: output_dir.h), naming them in files (those
  // written before a failure too): io_error where a file could not be written, invalid_state
  // where there is nothing to write yet.
  virtual Status snapshot(const OutputDir& dir, nlohmann::json& files) = 0;
  virtual void reconfigure(const Config& config) = 0;
  // The outside controller's answer to a rotate_request event (drivers.base: external).
  // Engines without an external base refuse it (invalid_state).
  virtual Status baseConfirm(std::uint64_t request, bool ok, std::optional<double> heading_deg,
                             const std::string& reason) {
    (void)request, (void)ok, (void)heading_deg, (void)reason;
    return fail(ErrorCode::InvalidState, "this daemon's robot base is not external (drivers.base)");
  }
  // The devices' own state for `status` (PTU state, counters and last fault; cameras; base), or
  // null where the engine has none to show.
  virtual nlohmann::json devices() const { return nullptr; }
  // Faults by kind since start ({injected, reported}) for `status.faults` and the metrics;
  // status()'s search.faults has those of the current or last search only.
  virtual nlohmann::json faultsSinceStart() const { return nullptr; }
  // `record start|stop` (docs/recording.md); the stop's numbers in out (also where the bag could
  // not be written, the stop's io_error).
  virtual Status recordStart(RecordTarget target) {
    (void)target;
    return fail(ErrorCode::InvalidState, "this build has no search engine to record");
  }
  virtual Status recordStop(RecordStats& out) {
    (void)out;
    return fail(ErrorCode::InvalidState, "this build has no search engine to record");
  }
  // The recording's state for `status` (null: nothing to show).
  virtual nlohmann::json recordStatus() const { return nullptr; }
  // A frame of the live stream (live_stream.h): copies of the images and the search's state;
  // false where the engine has nothing to show.
  virtual bool liveFrame(LiveFrame& out) {
    (void)out;
    return false;
  }
};

}  // namespace saccade::daemon
