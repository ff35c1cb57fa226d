// The one engine (issue 15): core/search driven by threads and queues over the device interfaces
// of devices.h, whether the world behind them is the simulated one or a robot's. Private to
// engine.cpp (the controller side) and engine_threads.cpp (the pipeline threads).
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "common/mutex.h"
#include "devices/devices.h"
#include "engine/counters.h"
#include "engine/engine.h"
#include "engine/faults.h"
#include "engine/frame_pool.h"
#include "engine/recovery.h"
#include "engine/search_engine.h"
#include "output/picture_log.h"
#include "output/search_log.h"
#include "pantilt/stabiliser.h"
#include "recording/recorder.h"
#include "runtime/queues.h"
#include "saliency/saliency.h"
#include "search/search.h"
#include "verify/locator.h"
#include "verify/verifier.h"

namespace saccade::daemon {

class Worker;

namespace engine {

using SteadyClk = std::chrono::steady_clock;

// Work for the pipeline threads; `search` tags every job and event so that the leftovers of a
// stopped search are dropped, and `job` numbers moves and verifications so that a reply to one
// that a retry or a timeout replaced is stale.
struct GrabJob {
  std::uint64_t search = 0;
  double heading_deg = 0;
  saliency::Weights weights;
  std::int64_t not_before_ns = 0;                  // only a pair exposed after the request is fresh
  std::shared_ptr<const verify::Locator> locator;  // set: compute the sample evidence too
};
struct SaliencyJob {
  std::uint64_t search = 0;
  FrameHandle left, right;
  double heading_deg = 0;
  saliency::Weights weights;
  std::shared_ptr<const verify::Locator> locator;
};
struct MechJob {
  enum class Kind { Move, Stop, Rotate, Halt } kind = Kind::Stop;
  std::uint64_t search = 0;
  geometry::PanTilt target;
  double stabilisation_s = 0;
  double heading_deg = 0;
  std::uint64_t job = 0;
  // Move: ptu.stabilisation_* as configured when the move was sent (reloadable on SIGHUP, so the
  // ptu thread never reads the controller's Config).
  pantilt::StabilisationConfig stabilisation;
};
struct VerifyJob {
  std::uint64_t search = 0;
  std::shared_ptr<verify::Verifier> verifier;
  int attempts = 10;
  std::optional<cv::Rect> hint;
  std::int64_t not_before_ns = 0;  // frames after the PTU settled
  std::uint64_t job = 0;
  std::uint64_t move = 0;  // the move it verifies after (the recording tags its frames with it)
  bool affine = false;     // a near miss's second look (search::Verify::affine)
};
struct EngineEvent {
  std::uint64_t search = 0;
  std::optional<search::Event> event;  // for the machine
  cv::Mat view;                        // MapsReady: the left wide image, for pictures
  std::string kind;                    // else a notice for watchers (rotate_request)
  nlohmann::json fields;
  std::string line;
  const char* fault_kind = nullptr;   // a Fault's kind for its report (default "device_fault")
  std::uint64_t job = 0;              // the move or verification this answers
  std::optional<FaultReport> report;  // set: only a report (a retry inside a pipeline thread)
  // MapsReady: steady-clock ns at grab (the frame's capture), saliency start and end.
  std::int64_t grab_ns = 0, saliency_start_ns = 0, saliency_end_ns = 0;
  std::int64_t posted_ns = 0;  // when post() queued it (the hop to the controller starts)
};

// A job that arrived while the ptu thread waited on another (a new target replaces a move).
// Not std::optional: GCC 12 warns maybe-uninitialized through it.
struct Preempt {
  bool has = false;
  MechJob job;
};

// What `status` shows of the PTU; written by the ptu thread.
struct PtuSnapshot {
  std::string state = "unconfigured";
  pantilt::PtuCounters counters;
  std::optional<std::string> last_fault;
  pantilt::PtuPose pose;
};

// The latest telephoto frame (tele-grab thread -> ptu and verifier threads).
struct TeleSlot {
  saccade::Mutex mutex;
  std::condition_variable changed;
  cv::Mat image SACCADE_GUARDED_BY(mutex);
  std::int64_t stamp_ns SACCADE_GUARDED_BY(mutex) = 0;
  std::uint64_t seq SACCADE_GUARDED_BY(mutex) = 0;
  std::string error SACCADE_GUARDED_BY(mutex);  // why the camera gives nothing, while it does not
};

// Counts a consumer of telephoto frames while it lives (sim cameras render only on demand).
class Demand {
 public:
  explicit Demand(std::atomic<int>& d) : d_(d) { d_.fetch_add(1); }
  ~Demand() { d_.fetch_sub(1); }
  Demand(const Demand&) = delete;
  Demand& operator=(const Demand&) = delete;

 private:
  std::atomic<int>& d_;
};

class Engine final : public SearchEngine {
 public:
  // virtual_time: the simulated devices run on a virtual clock and runVirtual() drives the
  // search on its caller's thread (saccade-bench search).
  Engine(const Config& config, Counters& counters, bool virtual_time = false);
  ~Engine() override;

  // Builds and opens every device; "" or the first failure. Cameras first: they do not move.
  Status open();

  void attach(EngineSink sink) override;
  Status recordStart(RecordTarget target) override;
  Status recordStop(RecordStats& out) override;
  nlohmann::json recordStatus() const override;
  bool liveFrame(LiveFrame& out) override;  // engine_live.cpp
  // The lockstep bench's recording: waits for room rather than dropping (no real time to keep).
  Status recordLossless(const std::string& path);
  void startThreads(ThreadGroup& threads) override;
  Status check(const SearchRequest& r, std::string& sample) const override;
  bool sampleIsGrey(const std::string& sample) const override;
  Status start(const SearchRequest& r, const PreparedSample& prepared) override;
  Status stop() override;
  Status pause() override;
  Status resume() override;
  void poll() override;
  void halt() override;
  nlohmann::json status() const override;
  nlohmann::json devices() const override;
  nlohmann::json faultsSinceStart() const override { return faultsJson(true); }
  Status snapshot(const OutputDir& dir, nlohmann::json& files) override;
  void reconfigure(const Config& config) override;
  Status baseConfirm(std::uint64_t request, bool ok, std::optional<double> heading_deg,
                     const std::string& reason) override;

  PipelineBenchResult runPipeline(const PipelineBenchOptions& o);
  cv::Size wideSize() const { return dev_.wide->size(); }  // after open()
  // One whole search in lockstep (engine_virtual.cpp): the pipeline threads' jobs run one at a
  // time on this thread, the virtual clock advancing by each device's modelled duration.
  VirtualSearchResult runVirtual(const VirtualSearchOptions& o);

 private:
  // ---- the pipeline benchmark (engine_bench.cpp) ----
  struct BenchRun;
  void benchGrab(Worker& w, BenchRun& b);
  void benchController(Worker& w, BenchRun& b, PipelineBenchResult& res);

  // ---- controller thread (engine.cpp) ----
  bool active() const;
  geometry::PanTiltKinematics ptuKinematics(cv::Size wide) const;  // the head model's, the PTU's limits
  void execute(const std::vector<search::Action>& actions);
  void fault(search::Device d, const std::string& message);
  bool accept(EngineEvent& e);
  bool carryOut(const RecoveryPolicy::Decision& d);
  bool resendMove();
  void checkDeadlines();
  bool fire(FaultKind k);
  nlohmann::json faultsJson(bool since_start) const;
  nlohmann::json hopsJson() const;
  std::shared_ptr<const Config> pipelineConfig() const;
  // ---- recording (engine_record.cpp) ----
  void recordSearch(const search::SearchRequest& req, const PreparedSample& prepared);
  void recordHeader();
  void finishAutoRecording();

  // ---- any thread -> controller (engine_threads.cpp) ----
  bool post(EngineEvent&& ev);  // into events_, then wakes the controller; false when full
  void push(std::uint64_t search, search::Event e, std::uint64_t job = 0, cv::Mat view = {});
  void pushFault(std::uint64_t search, search::Device d, std::string message, bool recoverable, const char* kind,
                 std::uint64_t job = 0);
  void pushReport(std::uint64_t search, FaultReport r);
  void rotateRequested(const pantilt::RotateRequest& r);

  // ---- pipeline threads (engine_threads.cpp) ----
  void grabLoop(Worker& w);
  bool grabFor(Worker& w, const GrabJob& job, std::int64_t& delivered_stamp);
  void saliencyLoop(Worker& w);
  // One saliency job: the maps (and the sample evidence), posted to the controller.
  void computeMaps(saliency::SaliencyEngine& engine, SaliencyJob& job);
  // The pipeline threads' waits for world time: a real wait (on the ptu queue, so that a new job
  // preempts) or, in lockstep, the virtual clock's advance. True when a job came.
  bool idleTick(Preempt& preempt, double world_s = 0.005);
  // Waits s seconds (real on the threads, world in lockstep); false when the thread is stopping.
  bool pause(Worker& w, double s);
  void teleLoop(Worker& w);
  std::optional<std::uint64_t> waitTele(Worker& w, std::uint64_t after, std::int64_t not_before_ns, cv::Mat& out,
                                        Ms timeout, std::int64_t* stamp_ns = nullptr);
  std::string teleError(double timeout_s);  // why no telephoto frame came within timeout_s
  void samplePose();
  void publishPtu();
  std::string ensureActive(Worker& w);
  void ptuFault(const MechJob& job, const pantilt::PtuError& e, const std::string& what);
  bool nextJob(Preempt& preempt);
  void moveJob(Worker& w, const MechJob& job, Preempt& preempt);
  void rotateJob(Worker& w, const MechJob& job, Preempt& preempt);
  void runMech(Worker& w, const MechJob& job, Preempt& preempt);
  void mechLoop(Worker& w);
  void verifierLoop(Worker& w);
  void runVerify(Worker& w, const VerifyJob& job, cv::Mat& tele);
  bool verifyOne(Worker& w, const VerifyJob& job, cv::Mat& tele);

  const bool lockstep_;  // virtual time: runVirtual() is the only thread
  Config config_;        // controller thread only
  mutable saccade::Mutex pipeline_config_mutex_;
  std::shared_ptr<const Config> pipeline_config_ SACCADE_GUARDED_BY(pipeline_config_mutex_);
  Counters& counters_;
  FaultInjector faults_;
  std::array<std::uint64_t, kNumFaultKinds> injected_before_{};  // faults_.injected() at search start
  FaultReporter reporter_{counters_};                            // controller thread
  RecoveryPolicy recovery_;                                      // controller thread
  EngineSink sink_;
  Devices dev_;
  std::string scene_sample_;
  int scene_targets_ = 0;
  std::vector<double> scene_views_;
  bool scene_grey_ = false;  // a replayed search's sample was searched for by its luminance
  Recorder recorder_;
  bool auto_recording_ = false;    // record.dir: this search's own recording (controller thread)
  void reserveRecorder();          // the recorder's slots sized for this head's wide and telephoto images
  std::string record_dir_error_;   // why the last search's record.dir recording did not start ("": it did)
  bool client_recording_ = false;  // record start
  nlohmann::json record_meta_;     // the last search's metadata, for a recording started during it
  std::shared_ptr<const std::vector<unsigned char>> record_sample_;
  saliency::SaliencyParams saliency_params_;  // read by the saliency workers
  std::string ptu_name_;                      // "ptu (modbus tcp host:port)", for messages
  double move_timeout_s_ = 5;                 // the ptu thread's bound on reaching a target (world s)
  std::unique_ptr<FramePool> pool_;
  geometry::StereoRig rig_;
  geometry::PanTiltKinematics kinematics_;
  // ptu thread (opened in open(), before the thread starts).
  bool ptu_thread_ran_ = false;
  pantilt::PtuPose last_pose_;
  double last_pose_t_ = 0;
  std::uint64_t rotate_search_ = 0;
  mutable saccade::Mutex ptu_status_mutex_;
  PtuSnapshot ptu_status_ SACCADE_GUARDED_BY(ptu_status_mutex_);
  std::atomic<double> heading_deg_{0};
  TeleSlot tele_slot_;
  std::atomic<int> tele_demand_{0};
  std::uint64_t frame_seq_ = 0;  // grab thread
  SpscQueue<GrabJob> grab_q_;
  MpscInbox<SaliencyJob> saliency_q_;  // one producer (grab), N workers
  SpscQueue<MechJob> mech_q_;
  SpscQueue<VerifyJob> verify_q_;
  MpscInbox<EngineEvent> events_;  // every pipeline thread -> controller
  saccade::Mutex tele_mutex_;
  cv::Mat last_tele_;
  std::atomic<std::uint64_t> bench_drops_{0};       // maps lost to a full controller queue
  std::atomic<std::uint64_t> verify_cancelled_{0};  // verifications up to this number are abandoned
  // Controller-thread state.
  std::unique_ptr<search::SearchMachine> machine_;
  std::shared_ptr<verify::Verifier> verifier_;
  std::shared_ptr<const verify::Locator> locator_;  // null: the search runs on saliency alone
  std::uint64_t search_id_ = 0;
  SearchLog log_;
  PictureLog pictures_;  // search.output_dir (picture_log.h)
  cv::Mat last_view_;
  SteadyClk::time_point started_at_ = SteadyClk::now();
  std::optional<SteadyClk::time_point> ended_at_;  // when the search was first seen ended
  // The move and verification numbers (replies carry them), the move to re-send, and the current
  // stage's start for its deadline.
  std::uint64_t move_id_ = 0, verify_id_ = 0;
  MechJob last_move_;
  VerifyJob last_verify_;
  // The hop of the last events from a pipeline thread's post() to poll() here, ms (a ring).
  std::vector<double> hops_ms_ = std::vector<double>(1024, 0.0);
  std::size_t hops_ = 0;
  search::State stage_state_ = search::State::Idle;
  SteadyClk::time_point stage_since_ = SteadyClk::now();
};

}  // namespace engine
}  // namespace saccade::daemon
