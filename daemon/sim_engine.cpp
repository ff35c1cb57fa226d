// SimEngine: core/search driven by threads and queues over the simulated world.
#include "sim_engine.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include <fcntl.h>
#include <unistd.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include "attention/object_map.h"
#include "engine_params.h"
#include "faults.h"
#include "frame_pool.h"
#include "queues.h"
#include "saliency/saliency.h"
#include "search/search.h"
#include "sim/world.h"
#include "threads.h"
#include "verify/locator.h"
#include "verify/verifier.h"
#include "workers.h"

namespace saccade::daemon {
namespace {

using nlohmann::json;
using SteadyClk = std::chrono::steady_clock;

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

// Work for the pipeline threads; `search` tags every job and event so that the leftovers of a
// stopped search are dropped.
struct GrabJob {
  std::uint64_t search = 0;
  double heading_deg = 0;
  saliency::Weights weights;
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
  std::uint64_t job = 0;  // the controller's move number: replies to an older move are stale
};
struct VerifyJob {
  std::uint64_t search = 0;
  std::shared_ptr<verify::Verifier> verifier;
  int attempts = 10;
  std::optional<cv::Rect> hint;
  std::uint64_t job = 0;  // the controller's verification number
};
struct EngineEvent {
  std::uint64_t search = 0;
  search::Event event;
  cv::Mat view;  // MapsReady: the left wide image, for pictures
  std::uint64_t job = 0;
  std::optional<FaultReport> report;  // set: only a report, event is ignored
  const char* kind = nullptr;         // a Fault's kind for its report (default "device_fault")
  // MapsReady: steady-clock ns at grab (the frame's capture), saliency start and end.
  std::int64_t grab_ns = 0, saliency_start_ns = 0, saliency_end_ns = 0;
};

std::int64_t steadyNs(SteadyClk::time_point t = SteadyClk::now()) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

class SimEngine final : public SearchEngine {
 public:
  SimEngine(const Config& config, Counters& counters, sim::Scene scene)
      : config_(config),
        pipeline_config_(std::make_shared<const Config>(config)),
        time_scale_(config.sim.time_scale),
        counters_(counters),
        scene_sample_(scene.sample_path),
        scene_targets_(static_cast<int>(scene.targets.size())),
        scene_views_(scene.views),
        world_(std::move(scene)),
        ptu_(world_.head().ptu_limits, world_.head().ptu_ringing),
        base_(world_.head().base_rotation_dps, world_.head().base_settle_s, 0),
        pool_(config.camera.frame_pool * 2, world_.stereoRig().intrinsics.width, world_.stereoRig().intrinsics.height,
              CV_8UC3),
        grab_q_(static_cast<std::size_t>(threadSpec("grab").queue_depth)),
        saliency_q_(static_cast<unsigned>(threadSpec("saliency").queue_depth)),
        mech_q_(static_cast<std::size_t>(threadSpec("ptu").queue_depth)),
        verify_q_(static_cast<std::size_t>(threadSpec("verifier").queue_depth)),
        events_(256),
        t0_(SteadyClk::now()),
        faults_(config.faults) {
    ptu_.reset(0, 0, 0);
  }

  void attach(EngineSink sink) override { sink_ = std::move(sink); }

  void startThreads(ThreadGroup& threads) override {
    threads.start("verifier", threadSpec("verifier").priority, [this](Worker& w) { verifierLoop(w); });
    threads.start("ptu", threadSpec("ptu").priority, [this](Worker& w) { mechLoop(w); });
    for (int i = 0; i < pipelineConfig()->threads.saliency_workers; ++i)
      threads.start("saliency-" + std::to_string(i), threadSpec("saliency").priority,
                    [this](Worker& w) { saliencyLoop(w); });
    threads.start("grab", threadSpec("grab").priority, [this](Worker& w) { grabLoop(w); });
  }

  std::string check(const SearchRequest& r, std::string& sample) const override {
    if (machine_ && active()) return "a search is running; stop it first";
    if (!attention::parseStrategy(r.strategy.empty() ? config_.search.strategy : r.strategy))
      return "unknown strategy " + r.strategy;
    sample = r.sample.empty() ? scene_sample_ : r.sample;
    return "";
  }

  std::string start(const SearchRequest& r, const PreparedSample& prepared) override {
    std::string sample;
    if (std::string err = check(r, sample); !err.empty()) return err;
    if (!prepared.error.empty()) return prepared.error;
    if (prepared.path != sample || !prepared.verifier) return "internal: the prepared sample is not " + sample;
    const auto strategy = attention::parseStrategy(r.strategy.empty() ? config_.search.strategy : r.strategy);
    verifier_ = prepared.verifier;
    locator_ = prepared.locator;
    search::SearchParams params = searchParams();
    machine_ = std::make_unique<search::SearchMachine>(params, world_.stereoRig(), world_.ptuKinematics());
    ++search_id_;
    ptu_retries_used_ = 0;
    stage_since_ = SteadyClk::now();
    found_truth_.clear();
    false_positives_ = 0;
    detections_ = json::array();
    search::SearchRequest req;
    req.count = r.count > 0 ? r.count : std::max(1, scene_targets_);
    req.strategy = *strategy;
    req.views.clear();
    const int views = std::max(1, r.views);
    for (int i = 0; i < views; ++i) {
      req.views.push_back(i < static_cast<int>(scene_views_.size()) ? scene_views_[static_cast<std::size_t>(i)]
                                                                    : std::fmod(i * config_.search.rotate_deg, 360.0));
    }
    req.max_fixations = config_.search.max_fixations;
    request_ = {{"sample", sample},
                {"count", req.count},
                {"strategy", std::string(attention::toString(*strategy))},
                {"views", views}};
    started_at_ = SteadyClk::now();
    sink_.event("search", request_,
                "search for " + std::to_string(req.count) + " x " + sample + " (" +
                    std::string(attention::toString(*strategy)) + ", " + std::to_string(views) + " views)");
    execute(machine_->handle(search::Start{req}));
    return "";
  }

  std::string stop() override {
    if (!machine_ || !active()) return "no search is running";
    execute(machine_->handle(search::Stop{}));
    mech_q_.try_enqueue(MechJob{MechJob::Kind::Stop, search_id_, {}, 0, 0});
    return "";
  }

  std::string pause() override {
    if (!machine_ || !active()) return "no search is running";
    if (machine_->state() == search::State::Paused) return "already paused";
    execute(machine_->handle(search::Pause{}));
    return "";
  }

  std::string resume() override {
    if (!machine_ || machine_->state() != search::State::Paused) return "the search is not paused";
    execute(machine_->handle(search::Resume{}));
    return "";
  }

  void poll() override {
    EngineEvent e;
    // Bounded work per call so that control requests are served between events.
    for (int i = 0; i < 16 && events_.pop(e, std::chrono::milliseconds(0)); ++i) {
      if (e.report) {
        report(*e.report);
        continue;
      }
      if (!machine_ || e.search != search_id_) continue;
      if (!e.view.empty()) last_view_ = e.view;
      if (!accept(e)) continue;
      execute(machine_->handle(e.event));
    }
    if (machine_ && active()) checkDeadlines();
    if (machine_ && active() &&
        std::chrono::duration<double>(SteadyClk::now() - started_at_).count() > config_.search.timeout_s) {
      report({"search", "search_timeout", "search exceeded search.timeout_s; stopping", "fault"});
      execute(machine_->handle(search::Stop{}));
    }
  }

  void halt() override {
    if (machine_ && active()) execute(machine_->handle(search::Stop{}));
    ++search_id_;  // whatever is in flight is void now
    mech_q_.try_enqueue(MechJob{MechJob::Kind::Halt, search_id_, {}, 0, 0});
  }

  json status() const override {
    if (!machine_) return nullptr;
    const auto& st = machine_->stats();
    return {{"request", request_},
            {"machine_state", search::toString(machine_->state())},
            {"end_reason", search::toString(machine_->endReason())},
            {"view", machine_->view()},
            {"fixations", st.fixations},
            {"found", st.found},
            {"found_true", static_cast<int>(found_truth_.size())},
            {"false_positives", false_positives_},
            {"scene_targets", scene_targets_},
            {"sift_runs", st.sift_runs},
            {"recombinations", st.recombinations},
            {"views_searched", st.views_searched},
            {"modeled_time_s", st.modeledTimeS()},
            {"elapsed_s", std::chrono::duration<double>(SteadyClk::now() - started_at_).count()},
            {"detections", detections_},
            {"faults", faultsJson()}};
  }

  std::string snapshot(const OutputDir& dir, json& files) override {
    cv::Mat tele;
    {
      std::lock_guard lock(tele_mutex_);
      tele = last_tele_.clone();
    }
    return writeSnapshot(
        dir, snapshotImages(machine_.get(), last_view_, tele), files,
        [this] { return fire(FaultKind::SnapshotEnospc); },
        [&](const std::string& name, const std::string& err, bool injected) {
          report({"disk", injected ? "snapshot_enospc" : "snapshot_write",
                  "cannot write " + (std::filesystem::path(dir.shown) / name).string() + ": " + err +
                      "; the search goes on",
                  "continue"});
        });
  }

  // Controller thread. The pipeline threads never read config_: they take pipelineConfig(), a
  // snapshot swapped here (TSan: a SIGHUP reload assigned config_ while a saliency worker read it).
  void reconfigure(const Config& config) override {
    config_ = config;
    auto snapshot = std::make_shared<const Config>(config);
    time_scale_.store(config.sim.time_scale, std::memory_order_relaxed);
    std::lock_guard lock(pipeline_config_mutex_);
    pipeline_config_ = std::move(snapshot);
  }

 private:
  bool active() const {
    const auto s = machine_->state();
    return s != search::State::Idle && s != search::State::Done && s != search::State::Fault;
  }

  // Any thread.
  std::shared_ptr<const Config> pipelineConfig() const {
    std::lock_guard lock(pipeline_config_mutex_);
    return pipeline_config_;
  }

  double simNow() const {
    return time_scale_.load(std::memory_order_relaxed) * std::chrono::duration<double>(SteadyClk::now() - t0_).count();
  }

  verify::VerifierParams verifierParams() const { return daemon::verifierParams(config_); }

  search::SearchParams searchParams() const { return daemon::searchParams(config_); }

  // Controller thread: carries out the machine's actions.
  void execute(const std::vector<search::Action>& actions) {
    for (const auto& a : actions) {
      // Each request to a device starts its stage's deadline afresh (the machine may pass
      // through several states between two polls and come back to the same one).
      if (!std::holds_alternative<search::Notice>(a) && !std::holds_alternative<search::StopPtu>(a))
        stage_since_ = SteadyClk::now();
      std::visit(
          Overloaded{
              [&](const search::RequestMaps& m) {
                if (!grab_q_.try_enqueue(
                        GrabJob{search_id_, m.heading_deg, m.weights, m.evidence ? locator_ : nullptr}))
                  fault(search::Device::Cameras, "grab queue full");
              },
              [&](const search::MovePtu& m) {
                bump(counters_.ptu_moves);
                ptu_retries_used_ = 0;
                last_move_ = MechJob{MechJob::Kind::Move, search_id_, m.target, m.stabilisation_s, 0, ++move_id_};
                if (!mech_q_.try_enqueue(MechJob(last_move_))) fault(search::Device::Ptu, "PTU queue full");
              },
              [&](const search::StopPtu&) {
                mech_q_.try_enqueue(MechJob{MechJob::Kind::Stop, search_id_, {}, 0, 0});
              },
              [&](const search::Verify& v) {
                if (!verify_q_.try_enqueue(VerifyJob{search_id_, verifier_, v.attempts, v.hint, ++verify_id_}))
                  fault(search::Device::Verifier, "verifier queue full");
              },
              [&](const search::RotateBase& r) {
                if (!mech_q_.try_enqueue(MechJob{MechJob::Kind::Rotate, search_id_, {}, 0, r.heading_deg, ++move_id_}))
                  fault(search::Device::Base, "PTU queue full");
              },
              [&](const search::Notice& n) { notice(n); },
          },
          a);
    }
  }

  void fault(search::Device d, const std::string& message) {
    events_.push(EngineEvent{search_id_, search::Fault{d, message, false}, {}});
  }

  // ---- faults: injection, reports, recovery (docs/config.md "faults:") ----

  // One opportunity of kind k (any thread).
  bool fire(FaultKind k) {
    if (!faults_.fire(k)) return false;
    bump(counters_.faults_injected);
    return true;
  }

  // Controller thread: every fault becomes a watch event, a journal/stderr line and a counter.
  void report(const FaultReport& r) { reporter_.report(sink_, r); }

  json faultsJson() const {
    json injected = json::object();
    for (int k = 0; k < kNumFaultKinds; ++k) {
      const auto n = faults_.injected(static_cast<FaultKind>(k));
      if (n > 0) injected[toString(static_cast<FaultKind>(k))] = n;
    }
    json reported = json::object();
    for (const auto& [kind, n] : reporter_.reported()) reported[kind] = n;
    return {{"injected", injected}, {"reported", reported}};
  }

  // Re-sends the current move after a timeout or a refusal while retries are left; false when
  // the policy gives up (the caller then hands the fault to the machine).
  bool retryMove(const std::string& kind, const std::string& what) {
    const int retries = config_.faults.recovery.ptu_retries;
    if (ptu_retries_used_ >= retries) {
      report({"ptu", kind, what + "; " + std::to_string(retries) + " retries spent", "fault"});
      return false;
    }
    ++ptu_retries_used_;
    report({"ptu", kind,
            what + "; re-sending the move (retry " + std::to_string(ptu_retries_used_) + " of " +
                std::to_string(retries) + ")",
            "retry"});
    last_move_.job = ++move_id_;
    stage_since_ = SteadyClk::now();
    if (!mech_q_.try_enqueue(MechJob(last_move_))) return false;
    return true;
  }

  // Controller thread: filters one pipeline event before the machine sees it. Replies to an
  // older move or verification are stale (a retry or a timeout replaced them); device faults the
  // engine can absorb are retried here. Returns true to pass e.event to the machine.
  bool accept(EngineEvent& e) {
    if (auto* f = std::get_if<search::Fault>(&e.event)) {
      const bool ptu = f->device == search::Device::Ptu || f->device == search::Device::Base;
      if (ptu && e.job != 0 && e.job != move_id_) return false;
      if (f->device == search::Device::Verifier && e.job != 0 && e.job != verify_id_) return false;
      if (!active()) {
        // The search already ended (stopped meanwhile): reported, but it ends nothing.
        report({search::toString(f->device), e.kind ? e.kind : "device_fault", f->message + " (no search running)",
                "ignored"});
        return false;
      }
      if (f->device == search::Device::Ptu && f->recoverable) {
        if (retryMove("ptu_refused", f->message)) return false;
        f->recoverable = false;
        return true;
      }
      if (f->device == search::Device::Verifier && f->recoverable) {
        report({"verifier", e.kind ? e.kind : "verifier_error", f->message + "; the candidate is skipped", "skip"});
        return true;
      }
      report({search::toString(f->device), e.kind ? e.kind : "device_fault", f->message, "fault"});
      f->recoverable = false;
      return true;
    }
    if (std::holds_alternative<search::PtuArrived>(e.event) || std::holds_alternative<search::PtuSettled>(e.event) ||
        std::holds_alternative<search::BaseRotated>(e.event))
      return e.job == move_id_;
    if (const auto* v = std::get_if<search::VerdictReady>(&e.event); v && e.job != verify_id_) {
      if (v->is_target)
        report({"verifier", "late_verdict",
                "a verification that had timed out found a target (" + std::to_string(v->inliers) +
                    " inliers) after its candidate was skipped; not counted",
                "continue"});
      return false;
    }
    return true;
  }

  // Controller thread: the per-stage deadlines; a stage that overruns is a device timeout.
  void checkDeadlines() {
    const auto now = SteadyClk::now();
    const search::State st = machine_->state();
    if (st != stage_state_) {
      stage_state_ = st;
      stage_since_ = now;
      return;
    }
    const double in_stage = std::chrono::duration<double>(now - stage_since_).count();
    const auto& rc = config_.faults.recovery;
    const double scale = config_.sim.time_scale;
    switch (st) {
      case search::State::Saccading:
      case search::State::Stabilising: {
        // move_timeout_s is in the world's time (the simulated drive's); at a high time_scale keep a floor of real time
        // so that a loaded machine's scheduling is not taken for a drive fault.
        const double limit = std::max(0.5, (rc.move_timeout_s + config_.ptu.stabilisation_s) / scale);
        if (in_stage <= limit) return;
        char what[128];
        std::snprintf(what, sizeof(what), "move not acknowledged within %.2f s", limit);
        if (retryMove("ptu_timeout", what)) return;
        execute(machine_->handle(search::Timeout{search::Device::Ptu}));
        return;
      }
      case search::State::Verifying: {
        if (in_stage <= rc.verify_timeout_s) return;
        char what[160];
        std::snprintf(what, sizeof(what), "verification took longer than %.2f s; the candidate is skipped",
                      rc.verify_timeout_s);
        report({"verifier", "verify_timeout", what, "skip"});
        // Cancelled: the verifier abandons it before its next frame, so nothing it verifies is
        // thrown away; a verdict already on its way is stale.
        verify_cancelled_.store(verify_id_, std::memory_order_release);
        ++verify_id_;
        stage_since_ = now;
        execute(machine_->handle(search::Timeout{search::Device::Verifier}));
        return;
      }
      case search::State::Predicting:
      case search::State::Rotating: {
        if (in_stage <= rc.maps_timeout_s) return;
        const bool cams = st == search::State::Predicting;
        char what[128];
        std::snprintf(what, sizeof(what), "%s within %.2f s", cams ? "no saliency maps" : "base rotation not finished",
                      rc.maps_timeout_s);
        report({cams ? "cameras" : "base", cams ? "maps_timeout" : "base_timeout", what, "fault"});
        execute(machine_->handle(search::Timeout{cams ? search::Device::Cameras : search::Device::Base}));
        return;
      }
      default:
        return;
    }
  }

  void notice(const search::Notice& n) {
    using K = search::Notice::Kind;
    switch (n.kind) {
      case K::StateChanged: {
        std::string state = "searching";
        if (n.state == search::State::Paused)
          state = "paused";
        else if (n.state == search::State::Idle)
          state = "idle";
        else if (n.state == search::State::Done)
          state = machine_ && machine_->endReason() == search::EndReason::Stopped ? "stopped" : "done";
        else if (n.state == search::State::Fault)
          state = "failed";
        const std::string detail = state == "searching" ? lower(search::toString(n.state)) : n.message;
        sink_.state(state, detail);
        return;
      }
      case K::Fixation: {
        if (!n.fixation) return;
        const auto& f = *n.fixation;
        const sim::Sighting truth = world_.telephotoSees(f.pan_tilt, f.heading_deg);
        // A verified view counts as the target its outline's centre lies on; otherwise the axis
        // hit or the target mostly in frame.
        const int truth_target = f.is_target ? world_.judgeVerified(f.pan_tilt, f.heading_deg, f.quadCentre())
                                             : world_.targetSeen(f.pan_tilt, f.heading_deg);
        char line[256];
        std::snprintf(line, sizeof(line),
                      "fixation %d: view %d band %d rank %d, pan %.2f tilt %.2f -> %s (%d inliers, %d tries)%s",
                      f.number, f.view, f.band, f.rank, f.pan_tilt.pan_deg, f.pan_tilt.tilt_deg,
                      f.is_target ? (f.duplicate ? "target again" : "TARGET") : "no target", f.inliers, f.attempts,
                      truth_target >= 0       ? " [truth: target]"
                      : truth.distractor >= 0 ? " [truth: distractor]"
                                              : "");
        sink_.event("fixation",
                    {{"fixation", f.number},
                     {"pass", search::toString(f.pass)},
                     {"view", f.view},
                     {"band", f.band},
                     {"rank", f.rank},
                     {"pan", f.pan_tilt.pan_deg},
                     {"tilt", f.pan_tilt.tilt_deg},
                     {"target", f.is_target ? 1 : 0},
                     {"duplicate", f.duplicate},
                     {"inliers", f.inliers},
                     {"attempts", f.attempts},
                     {"truth_target", truth_target}},
                    line);
        if (f.is_target && !f.duplicate) {
          if (truth_target >= 0)
            found_truth_.insert(truth_target);
          else
            ++false_positives_;
        }
        return;
      }
      case K::Detection: {
        if (!n.detection) return;
        const auto& d = *n.detection;
        detections_.push_back({{"fixation", d.fixation},
                               {"azimuth", d.direction.azimuth_deg},
                               {"elevation", d.direction.elevation_deg},
                               {"heading", d.heading_deg},
                               {"inliers", d.inliers}});
        char line[192];
        std::snprintf(line, sizeof(line), "detection %d at azimuth %.1f elevation %.1f (fixation %d, %d inliers)",
                      static_cast<int>(detections_.size()), d.direction.azimuth_deg, d.direction.elevation_deg,
                      d.fixation, d.inliers);
        sink_.event("detection",
                    {{"target", static_cast<int>(detections_.size())},
                     {"fixation", d.fixation},
                     {"azimuth", d.direction.azimuth_deg},
                     {"elevation", d.direction.elevation_deg},
                     {"inliers", d.inliers}},
                    line);
        return;
      }
      case K::Verdict:
        sink_.event("verdict", {{"detail", n.message}}, n.message.empty() ? "verdict" : n.message);
        return;
      case K::WeightsUpdated:
        sink_.event("weights", {{"detail", n.message}}, n.message.empty() ? "weights updated" : n.message);
        return;
      case K::ViewStarted:
        sink_.event("view", {{"view", machine_ ? machine_->view() : 0}},
                    n.message.empty() ? "view started" : n.message);
        return;
      case K::Done: {
        const auto& st = machine_->stats();
        char line[256];
        std::snprintf(line, sizeof(line),
                      "search done (%s): %d of %d found (%d true, %d false) in %d fixations, modelled %.1f s",
                      search::toString(machine_->endReason()), st.found, request_.value("count", 0),
                      static_cast<int>(found_truth_.size()), false_positives_, st.fixations, st.modeledTimeS());
        sink_.event("done",
                    {{"found", st.found},
                     {"found_true", static_cast<int>(found_truth_.size())},
                     {"fixations", st.fixations},
                     {"end_reason", search::toString(machine_->endReason())}},
                    line);
        return;
      }
      case K::Fault:
        sink_.event("fault", {{"message", n.message}}, "fault: " + n.message);
        return;
    }
  }

  // ---- pipeline threads ----

  // Sleeps up to s seconds of real time, beating; false when the thread is stopping.
  static bool nap(Worker& w, double s) {
    const auto until =
        SteadyClk::now() + std::chrono::duration_cast<SteadyClk::duration>(std::chrono::duration<double>(s));
    while (!w.stopping() && SteadyClk::now() < until) {
      w.beat();
      std::this_thread::sleep_for(
          std::min<SteadyClk::duration>(std::chrono::milliseconds(20), until - SteadyClk::now()));
    }
    return !w.stopping();
  }

  void reportFrom(std::uint64_t search, FaultReport r) {
    EngineEvent e;
    e.search = search;
    e.report = std::move(r);
    events_.push(std::move(e));
  }

  // The simulated stereo camera: renders a fresh pair (the sequence number advances), or, when a
  // fault is injected, fails with ENODEV or re-delivers its last buffers (a frozen stream: the
  // sequence number does not advance). 0 or -errno.
  int cameraGrab(double heading_deg, FrameHandle& l, FrameHandle& r) {
    if (fire(FaultKind::CameraDisconnect)) return -ENODEV;
    if (fire(FaultKind::CameraFrozen)) {
      l.sequence = r.sequence = camera_sequence_;
      return 0;
    }
    l.sequence = r.sequence = ++camera_sequence_;
    world_.renderStereo(heading_deg, camera_sequence_, pool_.at(l), pool_.at(r));
    return 0;
  }

  void grabLoop(Worker& w) {
    GrabJob job;
    std::uint64_t delivered = 0;  // the last sequence number handed on
    while (!w.stopping()) {
      w.beat();
      if (!grab_q_.wait_dequeue_timed(job, std::chrono::milliseconds(50))) continue;
      const auto cfg = pipelineConfig();
      const auto& rc = cfg->faults.recovery;
      FrameHandle l = pool_.acquire(), r = pool_.acquire();
      if (!l.valid() || !r.valid()) {
        pool_.release(l);
        pool_.release(r);
        bump(counters_.frames_dropped);
        events_.push(EngineEvent{job.search, search::Fault{search::Device::Cameras, "frame pool exhausted", true}, {}});
        continue;
      }
      // A failed or frozen grab is re-tried camera_retries times, then the cameras are at fault.
      bool ok = false;
      for (int attempt = 0; !w.stopping(); ++attempt) {
        const int rc_grab = cameraGrab(job.heading_deg, l, r);
        std::string kind, what;
        if (rc_grab < 0) {
          kind = "camera_disconnect";
          what = std::string("stereo grab failed: ") + std::strerror(-rc_grab) + " (camera disconnected)";
        } else if (l.sequence <= delivered) {
          kind = "camera_frozen";
          what = "frozen stream: frame sequence " + std::to_string(l.sequence) + " repeated";
        } else {
          ok = true;
          break;
        }
        if (attempt >= rc.camera_retries) {
          events_.push(EngineEvent{
              job.search,
              search::Fault{search::Device::Cameras, what + " after " + std::to_string(attempt) + " re-grabs", false},
              {},
              0,
              std::nullopt,
              rc_grab < 0 ? "camera_disconnect" : "camera_frozen"});
          break;
        }
        reportFrom(job.search, {"cameras", kind, what + "; re-grabbing", "retry"});
        if (!nap(w, rc.camera_retry_delay_s)) break;
      }
      if (!ok) {
        pool_.release(l);
        pool_.release(r);
        continue;
      }
      delivered = l.sequence;
      l.stamp_ns = r.stamp_ns = steadyNs();
      bump(counters_.frames_grabbed);
      if (!saliency_q_.push(SaliencyJob{job.search, l, r, job.heading_deg, job.weights, job.locator})) {
        pool_.release(l);
        pool_.release(r);
        bump(counters_.frames_dropped);
        events_.push(EngineEvent{job.search, search::Fault{search::Device::Cameras, "saliency queue full", true}, {}});
      }
    }
  }

  void saliencyLoop(Worker& w) {
    saliency::SaliencyParams sp;
    const auto cfg = pipelineConfig();
    sp.output_level = cfg->saliency.output_level;
    sp.gabor_wavelength = cfg->saliency.gabor_wavelength;
    sp.gabor_sigma = cfg->saliency.gabor_sigma;
    sp.gabor_size = cfg->saliency.gabor_size;
    sp.joint_orientation = cfg->saliency.orientation_cm == "joint";
    saliency::SaliencyEngine engine(sp);
    SaliencyJob job;
    while (!w.stopping()) {
      w.beat();
      if (!saliency_q_.pop(job, std::chrono::milliseconds(50))) continue;
      const auto t0 = SteadyClk::now();
      const std::int64_t grab_ns = job.left.stamp_ns;
      auto maps = std::make_shared<saliency::SaliencyMaps>();
      saliency::SaliencyError err{};
      const bool ok = engine.compute(pool_.at(job.left), job.weights, *maps, &err);
      search::MapsReady ready;
      ready.maps = maps;
      cv::cvtColor(pool_.at(job.left), ready.left_grey, cv::COLOR_BGR2GRAY);
      cv::cvtColor(pool_.at(job.right), ready.right_grey, cv::COLOR_BGR2GRAY);
      cv::Mat view = pool_.at(job.left).clone();
      pool_.release(job.left);
      pool_.release(job.right);
      if (!ok) {
        events_.push(EngineEvent{
            job.search, search::Fault{search::Device::Cameras, "saliency: " + saliency::toString(err), false}, {}});
        continue;
      }
      // The sample-evidence and appearance maps (RequestMaps::evidence).
      if (job.locator) {
        verify::Evidence ev = job.locator->locate(view, maps->saliency.size());
        ready.evidence = std::move(ev.votes);
        ready.appearance = std::move(ev.appearance);
        releaseFreeMemory();
      }
      bump(counters_.maps_computed);
      ready.heading_deg = job.heading_deg;
      ready.compute_ms = std::chrono::duration<double, std::milli>(SteadyClk::now() - t0).count();
      EngineEvent out{job.search, std::move(ready), std::move(view)};
      out.grab_ns = grab_ns;
      out.saliency_start_ns = steadyNs(t0);
      out.saliency_end_ns = steadyNs();
      if (!events_.push(std::move(out))) {
        bump(counters_.controller_queue_full);
        bench_drops_.fetch_add(1, std::memory_order_relaxed);
      }
    }
  }

 public:
  // ---- the pipeline benchmark (saccade-bench perf pipeline) ----
  // The daemon's grab -> saliency pool -> controller edge with the stereo camera free-running at
  // o.fps: the same frame pool, queues, saliency workers (saliencyLoop) and threads; the calling
  // thread is the controller and computes the object map's candidates from every MapsReady.
  PipelineBenchResult runPipeline(const PipelineBenchOptions& o) {
    // The simulated camera's frames are rendered before the clock starts: a real camera's
    // exposure and transfer cost the host nothing; delivery is a copy into a pool frame.
    constexpr int kFrames = 8;
    std::vector<std::pair<cv::Mat, cv::Mat>> frames(kFrames);
    for (int i = 0; i < kFrames; ++i)
      world_.renderStereo(0.0, static_cast<std::uint64_t>(i + 1), frames[static_cast<std::size_t>(i)].first,
                          frames[static_cast<std::size_t>(i)].second);
    PipelineBenchResult res;
    attention::AttentionParams ap = searchParams().attention;
    attention::ObjectMap object_map(ap);
    const auto t_start = SteadyClk::now() + std::chrono::milliseconds(200);
    const auto t_measure =
        t_start + std::chrono::duration_cast<SteadyClk::duration>(std::chrono::duration<double>(o.warmup_s));
    const auto t_end =
        t_measure + std::chrono::duration_cast<SteadyClk::duration>(std::chrono::duration<double>(o.seconds));
    std::atomic<std::uint64_t> delivered{0}, delivered_measured{0}, drops_measured{0};
    bench_drops_.store(0);
    {
      ThreadGroup threads({config_.threads.realtime, config_.threads.cpus, "", 0});
      for (int i = 0; i < config_.threads.saliency_workers; ++i)
        threads.start("saliency-" + std::to_string(i), threadSpec("saliency").priority,
                      [this](Worker& w) { saliencyLoop(w); });
      threads.start("grab", threadSpec("grab").priority, [&](Worker& w) {
        const auto period = std::chrono::duration_cast<SteadyClk::duration>(std::chrono::duration<double>(1.0 / o.fps));
        std::uint64_t i = 0;
        while (!w.stopping()) {
          auto due = t_start + period * static_cast<long>(i);
          if (due >= t_end) break;
          while (!w.stopping() && SteadyClk::now() < due) {
            w.beat();
            std::this_thread::sleep_until(std::min(due, SteadyClk::now() + std::chrono::milliseconds(20)));
          }
          const auto now = SteadyClk::now();
          const bool measured = due >= t_measure;
          // Late by a whole period or more: the camera's newer frames replaced the ones not taken.
          const auto latest = static_cast<std::uint64_t>((now - t_start) / period);
          if (latest > i) {
            if (measured) drops_measured.fetch_add(latest - i, std::memory_order_relaxed);
            delivered.fetch_add(latest - i, std::memory_order_relaxed);
            if (measured) delivered_measured.fetch_add(latest - i, std::memory_order_relaxed);
            i = latest;
            due = t_start + period * static_cast<long>(i);
          }
          delivered.fetch_add(1, std::memory_order_relaxed);
          if (measured) delivered_measured.fetch_add(1, std::memory_order_relaxed);
          const auto& f = frames[i % kFrames];
          ++i;
          FrameHandle l = pool_.acquire(), r = pool_.acquire();
          if (!l.valid() || !r.valid()) {
            pool_.release(l);
            pool_.release(r);
            bump(counters_.frames_dropped);
            if (measured) drops_measured.fetch_add(1, std::memory_order_relaxed);
            continue;
          }
          f.first.copyTo(pool_.at(l));
          f.second.copyTo(pool_.at(r));
          l.sequence = r.sequence = i;
          l.stamp_ns = r.stamp_ns = steadyNs(due);
          bump(counters_.frames_grabbed);
          if (!saliency_q_.push(SaliencyJob{search_id_, l, r, 0.0, saliency::Weights{}})) {
            pool_.release(l);
            pool_.release(r);
            bump(counters_.frames_dropped);
            if (measured) drops_measured.fetch_add(1, std::memory_order_relaxed);
          }
        }
      });
      // The controller (its own thread, with the table's priority): candidates from every map,
      // latency from the frame's capture.
      std::atomic<bool> finished{false};
      threads.start("controller", threadSpec("controller").priority, [&](Worker& w) {
        EngineEvent e;
        const std::int64_t measure_ns = steadyNs(t_measure);
        const auto t_drain = t_end + std::chrono::milliseconds(500);
        while (!w.stopping() && SteadyClk::now() < t_drain) {
          w.beat();
          if (!events_.pop(e, std::chrono::milliseconds(20))) {
            if (SteadyClk::now() > t_end && pool_.inUse() == 0) break;
            continue;
          }
          const auto* m = std::get_if<search::MapsReady>(&e.event);
          if (!m || !m->maps) continue;
          object_map.setSaliency(*m->maps);
          const auto candidates = object_map.allCandidates();
          const std::int64_t done_ns = steadyNs();
          if (e.grab_ns < measure_ns) continue;
          res.latency_ms.push_back(static_cast<double>(done_ns - e.grab_ns) * 1e-6);
          res.queue_ms.push_back(static_cast<double>(e.saliency_start_ns - e.grab_ns) * 1e-6);
          res.saliency_ms.push_back(static_cast<double>(e.saliency_end_ns - e.saliency_start_ns) * 1e-6);
          res.controller_ms.push_back(static_cast<double>(done_ns - e.saliency_end_ns) * 1e-6);
          res.candidates += static_cast<int>(candidates.size());
          ++res.processed;
        }
        finished.store(true, std::memory_order_release);
      });
      while (!finished.load(std::memory_order_acquire)) std::this_thread::sleep_for(std::chrono::milliseconds(20));
      threads.requestStop();
    }
    res.delivered = delivered_measured.load();
    res.drops = drops_measured.load() + bench_drops_.load();
    res.seconds = o.seconds;
    return res;
  }

 private:
  // Waits in real time until the simulated clock reaches t_sim, or a new job preempts the wait.
  bool waitUntil(Worker& w, double t_sim, std::optional<MechJob>& preempt) {
    while (!w.stopping()) {
      w.beat();
      const double left = t_sim - simNow();
      if (left <= 0) return true;
      MechJob next;
      if (mech_q_.wait_dequeue_timed(
              next,
              std::chrono::microseconds(
                  static_cast<long>(std::min(left / time_scale_.load(std::memory_order_relaxed), 0.02) * 1e6) + 1))) {
        preempt = next;
        return false;
      }
    }
    return false;
  }

  void mechLoop(Worker& w) {
    std::optional<MechJob> pending;
    while (!w.stopping()) {
      w.beat();
      MechJob job;
      if (pending) {
        job = *pending;
        pending.reset();
      } else if (!mech_q_.wait_dequeue_timed(job, std::chrono::milliseconds(50))) {
        continue;
      }
      const double now = simNow();
      switch (job.kind) {
        case MechJob::Kind::Stop:
        case MechJob::Kind::Halt: {
          std::lock_guard lock(mech_mutex_);
          ptu_.stop(now);
          break;
        }
        case MechJob::Kind::Move: {
          if (fire(FaultKind::PtuHeartbeatLost)) {
            // The drive goes silent: after heartbeat_loss_s without its heartbeat the move is
            // abandoned and the PTU is at fault (a drive that lost its heartbeat holds no pose).
            const double loss_s = pipelineConfig()->faults.recovery.heartbeat_loss_s;
            if (!nap(w, loss_s)) break;
            char what[128];
            std::snprintf(what, sizeof(what), "heartbeat lost: the drive was silent for %.2f s during a move", loss_s);
            events_.push(EngineEvent{job.search,
                                     search::Fault{search::Device::Ptu, what, false},
                                     {},
                                     job.job,
                                     std::nullopt,
                                     "ptu_heartbeat_lost"});
            break;
          }
          if (fire(FaultKind::PtuRefused)) {
            events_.push(EngineEvent{job.search,
                                     search::Fault{search::Device::Ptu, "the drive refused the move (NACK)", true},
                                     {},
                                     job.job,
                                     std::nullopt,
                                     "ptu_refused"});
            break;
          }
          if (fire(FaultKind::PtuTimeout)) break;  // never acknowledged: the controller's deadline sees it
          double arrive = now;
          std::pair<double, double> target;
          double settled = now;
          {
            std::lock_guard lock(mech_mutex_);
            target = ptu_.commandTarget(job.target.pan_deg, job.target.tilt_deg, now);
            arrive = std::max(now, ptu_.arrivalTime());
            settled = std::max(arrive, ptu_.settledTime());
          }
          if (!waitUntil(w, arrive, pending)) break;
          events_.push(
              EngineEvent{job.search, search::PtuArrived{{target.first, target.second}, arrive - now}, {}, job.job});
          // The stabilisation wait is the configured upper bound, ended early once the ringing
          // has died down.
          const double until = std::min(arrive + job.stabilisation_s, settled);
          if (!waitUntil(w, until, pending)) break;
          events_.push(EngineEvent{job.search, search::PtuSettled{until - arrive}, {}, job.job});
          break;
        }
        case MechJob::Kind::Rotate: {
          double arrive = now;
          {
            std::lock_guard lock(mech_mutex_);
            arrive = std::max(now, base_.rotateTo(job.heading_deg, now));
          }
          if (!waitUntil(w, arrive, pending)) break;
          events_.push(EngineEvent{job.search, search::BaseRotated{job.heading_deg, arrive - now}, {}, job.job});
          break;
        }
      }
    }
  }

  void verifierLoop(Worker& w) {
    VerifyJob job;
    std::uint64_t frame = 0;
    cv::Mat tele;
    while (!w.stopping()) {
      w.beat();
      if (!verify_q_.wait_dequeue_timed(job, std::chrono::milliseconds(50))) continue;
      if (!job.verifier) continue;
      const auto t0 = SteadyClk::now();
      if (fire(FaultKind::VerifierSlow) && !nap(w, pipelineConfig()->faults[FaultKind::VerifierSlow].delay_s)) break;
      auto cancelled = [&] { return job.job <= verify_cancelled_.load(std::memory_order_acquire); };
      if (cancelled()) continue;
      bool throw_now = fire(FaultKind::VerifierThrows);
      // Each attempt renders a fresh telephoto frame at the PTU's pose now.
      auto source = [&](cv::Mat& out) {
        w.beat();
        // Thrown from inside the SIFT code's frame source, so it unwinds through the verifier.
        if (throw_now) {
          throw_now = false;
          throw std::runtime_error("injected fault: the verifier threw");
        }
        if (cancelled()) return false;  // no more frames: the attempts stop
        sim::PtuSample pose;
        double heading = 0;
        const double now = simNow();
        {
          std::lock_guard lock(mech_mutex_);
          pose = ptu_.at(now);
          heading = base_.headingAt(now);
        }
        world_.renderTelephoto(pose, heading, ++frame, tele);
        out = tele;
        std::lock_guard lock(tele_mutex_);
        tele.copyTo(last_tele_);
        return true;
      };
      verify::AttemptsVerdict v;
      try {
        v = job.verifier->verifyAttempts(source, job.attempts, job.hint);
      } catch (const std::exception& ex) {
        events_.push(
            EngineEvent{job.search,
                        search::Fault{search::Device::Verifier, std::string("verifier threw: ") + ex.what(), true},
                        {},
                        job.job,
                        std::nullopt,
                        "verifier_throws"});
        continue;
      }
      bump(counters_.verifications);
      releaseFreeMemory();
      search::VerdictReady ready;
      ready.is_target = v.verdict.is_target;
      ready.inliers = v.verdict.inliers;
      ready.attempts = v.attempts;
      ready.quad = v.verdict.quad;
      ready.compute_ms = std::chrono::duration<double, std::milli>(SteadyClk::now() - t0).count();
      events_.push(EngineEvent{job.search, ready, {}, job.job});
    }
  }

  Config config_;  // controller thread only
  mutable std::mutex pipeline_config_mutex_;
  std::shared_ptr<const Config> pipeline_config_;  // guarded by pipeline_config_mutex_
  std::atomic<double> time_scale_;                 // sim.time_scale, for simNow() on any thread
  Counters& counters_;
  EngineSink sink_;
  std::string scene_sample_;
  int scene_targets_ = 0;
  std::vector<double> scene_views_;
  const sim::World world_;
  std::mutex mech_mutex_;  // guards ptu_ and base_ (ptu thread moves, verifier samples)
  sim::PtuModel ptu_;
  sim::RobotBase base_;
  FramePool pool_;
  SpscQueue<GrabJob> grab_q_;
  MpscInbox<SaliencyJob> saliency_q_;  // one producer (grab), N workers
  SpscQueue<MechJob> mech_q_;
  SpscQueue<VerifyJob> verify_q_;
  MpscInbox<EngineEvent> events_;  // every pipeline thread -> controller
  SteadyClk::time_point t0_;
  FaultInjector faults_;
  std::uint64_t camera_sequence_ = 0;  // grab thread: the simulated camera's frame counter
  std::mutex tele_mutex_;
  cv::Mat last_tele_;
  // Controller-thread state.
  std::unique_ptr<search::SearchMachine> machine_;
  std::shared_ptr<verify::Verifier> verifier_;
  std::shared_ptr<const verify::Locator> locator_;  // null: the search runs on saliency alone
  std::uint64_t search_id_ = 0;
  json request_;
  json detections_ = json::array();
  std::set<int> found_truth_;
  int false_positives_ = 0;
  cv::Mat last_view_;
  SteadyClk::time_point started_at_ = SteadyClk::now();
  // Controller-thread fault state: the move and verification numbers (replies carry them), the
  // move to re-send, retries spent on it, and the current stage's start for its deadline.
  std::uint64_t move_id_ = 0, verify_id_ = 0;
  MechJob last_move_;
  int ptu_retries_used_ = 0;
  search::State stage_state_ = search::State::Idle;
  SteadyClk::time_point stage_since_ = SteadyClk::now();
  FaultReporter reporter_{counters_};
  std::atomic<std::uint64_t> bench_drops_{0};       // maps lost to a full controller queue
  std::atomic<std::uint64_t> verify_cancelled_{0};  // verifications up to this number are abandoned
};

}  // namespace

bool runPipelineBench(const Config& config, const PipelineBenchOptions& options, PipelineBenchResult& result,
                      std::string& error) {
  Counters counters;
  try {
    sim::Scene scene = sim::loadScene(config.sim.scene);
    SimEngine engine(config, counters, std::move(scene));
    result = engine.runPipeline(options);
    return true;
  } catch (const std::exception& e) {
    error = "scene " + config.sim.scene + ": " + e.what();
  }
  return false;
}

std::unique_ptr<SearchEngine> makeSimEngine(const Config& config, Counters& counters, std::string& error) {
  try {
    sim::Scene scene = sim::loadScene(config.sim.scene);
    return std::make_unique<SimEngine>(config, counters, std::move(scene));
  } catch (const sim::SceneError& e) {
    error = e.what();
  } catch (const std::exception& e) {
    error = "scene " + config.sim.scene + ": " + e.what();
  }
  return nullptr;
}

}  // namespace saccade::daemon
