// The controller thread: owns the daemon's state (idle, searching, paused, ...), answers the
// control requests the server forwards, runs the search engine and publishes events to watchers,
// the journal and sd_notify. Thread-bound to the controller thread; the inbox is thread-safe.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/mutex.h"
#include "config/config.h"
#include "control/messages.h"
#include "engine/counters.h"
#include "engine/search_engine.h"
#include "output/live_stream.h"
#include "output/output_dir.h"
#include "runtime/queues.h"
#include "saliency/weights.h"

namespace saccade::daemon {

class Worker;
class ThreadGroup;
namespace logging {
enum class Level;  // logging.h
}

class Controller {
 public:
  struct Hooks {
    std::function<void()> wake_server;        // after pushing to the outbox
    std::function<nlohmann::json()> threads;  // heartbeat ages for status
  };

  Controller(const Config& config, Counters& counters, SpscQueue<ServerMessage>& outbox, Hooks hooks,
             std::unique_ptr<SearchEngine> engine);
  ~Controller();

  MpscInbox<ControllerEvent>& inbox() { return inbox_; }
  // Connects the engine's events; call before the thread starts.
  void start();
  void startEngineThreads(ThreadGroup& threads);
  void run(Worker& w);

  // Set once the controller has halted the search and the PTU after Lifecycle::Shutdown.
  bool halted() const { return halted_.load(std::memory_order_acquire); }
  // Set when a search ended (found all, searched every view, stopped, failed) since start.
  bool searchEnded() const { return ended_.load(std::memory_order_acquire); }
  // When a search ends, write its pictures here (saccaded --output); call before the thread starts.
  void setPicturesDir(std::string dir) { pictures_dir_ = std::move(dir); }
  // The live stream it offers frames to while someone subscribes; call before the thread starts.
  void setLive(LiveStream* live) { live_ = live; }
  // The status of the search that ended last, and its final state (thread-safe).
  std::pair<nlohmann::json, std::string> lastResult() const;

 private:
  void handle(ControlRequest& r);
  void handleSearch(ControlRequest& r);
  void handleSnapshot(ControlRequest& r);
  void handleRecord(ControlRequest& r);
  void noEngine(ControlRequest& r);
  void result(ControlRequest& r, const Status& status, const nlohmann::json& ok);
  void handle(Lifecycle& l);
  void handle(Wake&) {}  // the loop polls the engine and the pending start after every event
  void reply(const ControlRequest& r, std::string line);
  static bool daemonMayOpenFor(const ControlRequest& r);
  void refusePath(const ControlRequest& r, const char* what);
  void emit(const std::string& kind, nlohmann::json fields, const std::string& line, bool warning = false);
  void emit(const std::string& kind, nlohmann::json fields, const std::string& line, logging::Level level);
  void setState(const std::string& state, const std::string& detail);
  void writeMetrics();
  void offerLive();
  nlohmann::json statusJson() const;
  nlohmann::json weightsJson() const;
  // A search request whose sample is being prepared on a thread of its own (the SIFT features of
  // a large sample take seconds, during which the controller keeps serving requests and beating).
  struct PendingStart;
  void finishStart();

  Config config_;
  Counters& counters_;
  SpscQueue<ServerMessage>& outbox_;
  Hooks hooks_;
  std::unique_ptr<SearchEngine> engine_;
  // Where the sample-prep thread starts (threads.h): main's group from startEngineThreads() on,
  // else one of the controller's own (tests that run no ThreadGroup).
  ThreadGroup* threads_ = nullptr;
  std::unique_ptr<ThreadGroup> own_threads_;
  ThreadGroup& threads();
  std::unique_ptr<PendingStart> pending_;
  MpscInbox<ControllerEvent> inbox_;
  saccade::saliency::Weights weights_;
  std::string state_ = "idle";
  std::string state_detail_;
  std::uint64_t event_seq_ = 0;
  std::chrono::steady_clock::time_point started_;
  std::atomic<bool> halted_{false};
  std::atomic<bool> ended_{false};
  std::string pictures_dir_;
  LiveStream* live_ = nullptr;
  std::chrono::steady_clock::time_point next_metrics_{};
  std::string metrics_error_;
  mutable saccade::Mutex result_mutex_;
  nlohmann::json last_result_ SACCADE_GUARDED_BY(result_mutex_);
  std::string last_state_ SACCADE_GUARDED_BY(result_mutex_);
};

}  // namespace saccade::daemon
