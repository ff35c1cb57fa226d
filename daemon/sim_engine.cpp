// SimEngine: core/search driven by threads and queues over the simulated world.
#include "sim_engine.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include "frame_pool.h"
#include "queues.h"
#include "saliency/saliency.h"
#include "search/search.h"
#include "sim/world.h"
#include "threads.h"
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
};
struct SaliencyJob {
  std::uint64_t search = 0;
  FrameHandle left, right;
  double heading_deg = 0;
  saliency::Weights weights;
};
struct MechJob {
  enum class Kind { Move, Stop, Rotate, Halt } kind = Kind::Stop;
  std::uint64_t search = 0;
  geometry::PanTilt target;
  double stabilisation_s = 0;
  double heading_deg = 0;
};
struct VerifyJob {
  std::uint64_t search = 0;
  std::shared_ptr<verify::Verifier> verifier;
  int attempts = 10;
  std::optional<cv::Rect> hint;
};
struct EngineEvent {
  std::uint64_t search = 0;
  search::Event event;
  cv::Mat view;  // MapsReady: the left wide image, for pictures
};

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

class SimEngine final : public SearchEngine {
 public:
  SimEngine(const Config& config, Counters& counters, sim::Scene scene)
      : config_(config),
        counters_(counters),
        scene_sample_(scene.sample_path),
        scene_targets_(static_cast<int>(scene.targets.size())),
        scene_views_(scene.views),
        world_(std::move(scene)),
        ptu_(world_.head().ptu_limits, world_.head().ptu_ringing),
        base_(world_.head().base_rotation_dps, world_.head().base_settle_s, 0),
        pool_(config.camera.frame_pool * 2, world_.stereoRig().intrinsics.width, world_.stereoRig().intrinsics.height, CV_8UC3),
        grab_q_(static_cast<std::size_t>(threadSpec("grab").queue_depth)),
        saliency_q_(static_cast<unsigned>(threadSpec("saliency").queue_depth)),
        mech_q_(static_cast<std::size_t>(threadSpec("ptu").queue_depth)),
        verify_q_(static_cast<std::size_t>(threadSpec("verifier").queue_depth)),
        events_(256),
        t0_(SteadyClk::now()) {
    ptu_.reset(0, 0, 0);
  }

  void attach(EngineSink sink) override { sink_ = std::move(sink); }

  void startThreads(ThreadGroup& threads) override {
    threads.start("verifier", threadSpec("verifier").priority, [this](Worker& w) { verifierLoop(w); });
    threads.start("ptu", threadSpec("ptu").priority, [this](Worker& w) { mechLoop(w); });
    for (int i = 0; i < config_.threads.saliency_workers; ++i)
      threads.start("saliency-" + std::to_string(i), threadSpec("saliency").priority, [this](Worker& w) { saliencyLoop(w); });
    threads.start("grab", threadSpec("grab").priority, [this](Worker& w) { grabLoop(w); });
  }

  std::string start(const SearchRequest& r) override {
    if (machine_ && active()) return "a search is running; stop it first";
    const auto strategy = attention::parseStrategy(r.strategy.empty() ? config_.search.strategy : r.strategy);
    if (!strategy) return "unknown strategy " + r.strategy;
    const std::string sample = r.sample.empty() ? scene_sample_ : r.sample;
    auto made = verify::Verifier::fromFile(sample, verifierParams());
    if (!made) return "sample " + sample + ": " + made.error();
    verifier_ = std::make_shared<verify::Verifier>(std::move(made).value());
    search::SearchParams params = searchParams();
    machine_ = std::make_unique<search::SearchMachine>(params, world_.stereoRig(), world_.ptuKinematics());
    ++search_id_;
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
    request_ = {{"sample", sample}, {"count", req.count}, {"strategy", std::string(attention::toString(*strategy))}, {"views", views}};
    started_at_ = SteadyClk::now();
    sink_.event("search", request_, "search for " + std::to_string(req.count) + " x " + sample + " (" +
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
      if (!machine_ || e.search != search_id_) continue;
      if (!e.view.empty()) last_view_ = e.view;
      execute(machine_->handle(e.event));
    }
    if (machine_ && active() && std::chrono::duration<double>(SteadyClk::now() - started_at_).count() > config_.search.timeout_s) {
      sink_.event("fault", {{"message", "search timeout"}}, "search exceeded search.timeout_s; stopping");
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
            {"detections", detections_}};
  }

  std::string snapshot(const std::string& dir, json& files) override {
    auto write = [&](const std::string& name, const cv::Mat& img) {
      if (img.empty()) return;
      const std::string path = (std::filesystem::path(dir) / name).string();
      if (cv::imwrite(path, img)) files[name] = path;
    };
    if (machine_) {
      if (auto maps = machine_->maps(); maps && !maps->saliency.empty()) {
        cv::Mat s;
        cv::normalize(maps->saliency, s, 0, 255, cv::NORM_MINMAX, CV_8U);
        write("saliency.png", s);
      }
      cv::Mat om = machine_->objectMap();
      if (!om.empty()) {
        cv::Mat o;
        om.convertTo(o, CV_8U);
        write("object_map.png", o);
      }
    }
    write("wide_left.png", last_view_);
    {
      std::lock_guard lock(tele_mutex_);
      write("telephoto.png", last_tele_);
    }
    if (files.empty()) return "nothing to write yet: no search has produced maps or frames";
    return "";
  }

  void reconfigure(const Config& config) override { config_ = config; }

 private:
  bool active() const {
    const auto s = machine_->state();
    return s != search::State::Idle && s != search::State::Done && s != search::State::Fault;
  }

  double simNow() const { return config_.sim.time_scale * std::chrono::duration<double>(SteadyClk::now() - t0_).count(); }

  verify::VerifierParams verifierParams() const {
    verify::VerifierParams p;
    p.min_inliers = config_.verify.min_inliers;
    p.max_attempts = config_.verify.max_attempts;
    p.ratio = config_.verify.ratio;
    p.ransac_reproj_px = config_.verify.ransac_px;
    p.max_frame_features = config_.verify.max_features;
    p.max_sample_features = config_.verify.max_features;
    return p;
  }

  search::SearchParams searchParams() const {
    search::SearchParams p;
    p.attention.bands.clear();
    for (const auto& b : config_.attention.bands) p.attention.bands.push_back({static_cast<double>(b.min), static_cast<double>(b.max)});
    p.attention.min_region_px = config_.attention.min_region_px;
    p.attention.max_candidates = config_.attention.max_candidates;
    for (int g = 0; g < saliency::kNumGroups; ++g) {
      const double n = saliency::groupRange(static_cast<saliency::Group>(g)).size;
      p.attention.kalman.q[static_cast<std::size_t>(g)] = config_.kalman.q;
      p.attention.kalman.r[static_cast<std::size_t>(g)] = config_.kalman.r / (n * n);
      p.attention.kalman.p0[static_cast<std::size_t>(g)] = config_.kalman.p0;
    }
    p.stabilisation_s = config_.ptu.stabilisation_s;
    p.verify_attempts = config_.verify.max_attempts;
    p.max_fixations = config_.search.max_fixations;
    return p;
  }

  // Controller thread: carries out the machine's actions.
  void execute(const std::vector<search::Action>& actions) {
    for (const auto& a : actions) {
      std::visit(Overloaded{
                     [&](const search::RequestMaps& m) {
                       if (!grab_q_.try_enqueue(GrabJob{search_id_, m.heading_deg, m.weights})) fault(search::Device::Cameras, "grab queue full");
                     },
                     [&](const search::MovePtu& m) {
                       bump(counters_.ptu_moves);
                       if (!mech_q_.try_enqueue(MechJob{MechJob::Kind::Move, search_id_, m.target, m.stabilisation_s, 0}))
                         fault(search::Device::Ptu, "PTU queue full");
                     },
                     [&](const search::StopPtu&) { mech_q_.try_enqueue(MechJob{MechJob::Kind::Stop, search_id_, {}, 0, 0}); },
                     [&](const search::Verify& v) {
                       if (!verify_q_.try_enqueue(VerifyJob{search_id_, verifier_, v.attempts, v.hint})) fault(search::Device::Verifier, "verifier queue full");
                     },
                     [&](const search::RotateBase& r) {
                       if (!mech_q_.try_enqueue(MechJob{MechJob::Kind::Rotate, search_id_, {}, 0, r.heading_deg}))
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

  void notice(const search::Notice& n) {
    using K = search::Notice::Kind;
    switch (n.kind) {
      case K::StateChanged: {
        std::string state = "searching";
        if (n.state == search::State::Paused) state = "paused";
        else if (n.state == search::State::Idle) state = "idle";
        else if (n.state == search::State::Done) state = machine_ && machine_->endReason() == search::EndReason::Stopped ? "stopped" : "done";
        else if (n.state == search::State::Fault) state = "failed";
        const std::string detail = state == "searching" ? lower(search::toString(n.state)) : n.message;
        sink_.state(state, detail);
        return;
      }
      case K::Fixation: {
        if (!n.fixation) return;
        const auto& f = *n.fixation;
        const sim::Sighting truth = world_.telephotoSees(f.pan_tilt, f.heading_deg);
        char line[256];
        std::snprintf(line, sizeof(line), "fixation %d: view %d band %d rank %d, pan %.2f tilt %.2f -> %s (%d inliers, %d tries)%s",
                      f.number, f.view, f.band, f.rank, f.pan_tilt.pan_deg, f.pan_tilt.tilt_deg,
                      f.is_target ? (f.duplicate ? "target again" : "TARGET") : "no target", f.inliers, f.attempts,
                      truth.target >= 0 ? " [truth: target]" : truth.distractor >= 0 ? " [truth: distractor]" : "");
        sink_.event("fixation",
                    {{"fixation", f.number}, {"view", f.view}, {"band", f.band}, {"rank", f.rank}, {"pan", f.pan_tilt.pan_deg},
                     {"tilt", f.pan_tilt.tilt_deg}, {"target", f.is_target ? 1 : 0}, {"duplicate", f.duplicate},
                     {"inliers", f.inliers}, {"attempts", f.attempts}, {"truth_target", truth.target}},
                    line);
        if (f.is_target && !f.duplicate) {
          if (truth.target >= 0) found_truth_.insert(truth.target);
          else ++false_positives_;
        }
        return;
      }
      case K::Detection: {
        if (!n.detection) return;
        const auto& d = *n.detection;
        detections_.push_back({{"fixation", d.fixation}, {"azimuth", d.direction.azimuth_deg}, {"elevation", d.direction.elevation_deg},
                               {"heading", d.heading_deg}, {"inliers", d.inliers}});
        char line[192];
        std::snprintf(line, sizeof(line), "detection %d at azimuth %.1f elevation %.1f (fixation %d, %d inliers)",
                      static_cast<int>(detections_.size()), d.direction.azimuth_deg, d.direction.elevation_deg, d.fixation, d.inliers);
        sink_.event("detection", {{"target", static_cast<int>(detections_.size())}, {"fixation", d.fixation},
                                  {"azimuth", d.direction.azimuth_deg}, {"elevation", d.direction.elevation_deg}, {"inliers", d.inliers}},
                    line);
        return;
      }
      case K::Verdict: sink_.event("verdict", {{"detail", n.message}}, n.message.empty() ? "verdict" : n.message); return;
      case K::WeightsUpdated: sink_.event("weights", {{"detail", n.message}}, n.message.empty() ? "weights updated" : n.message); return;
      case K::ViewStarted: sink_.event("view", {{"view", machine_ ? machine_->view() : 0}}, n.message.empty() ? "view started" : n.message); return;
      case K::Done: {
        const auto& st = machine_->stats();
        char line[256];
        std::snprintf(line, sizeof(line), "search done (%s): %d of %d found (%d true, %d false) in %d fixations, modelled %.1f s",
                      search::toString(machine_->endReason()), st.found, request_.value("count", 0), static_cast<int>(found_truth_.size()),
                      false_positives_, st.fixations, st.modeledTimeS());
        sink_.event("done", {{"found", st.found}, {"found_true", static_cast<int>(found_truth_.size())}, {"fixations", st.fixations},
                             {"end_reason", search::toString(machine_->endReason())}},
                    line);
        return;
      }
      case K::Fault: sink_.event("fault", {{"message", n.message}}, "fault: " + n.message); return;
    }
  }

  // ---- pipeline threads ----

  void grabLoop(Worker& w) {
    GrabJob job;
    std::uint64_t frame = 0;
    while (!w.stopping()) {
      w.beat();
      if (!grab_q_.wait_dequeue_timed(job, std::chrono::milliseconds(50))) continue;
      FrameHandle l = pool_.acquire(), r = pool_.acquire();
      if (!l.valid() || !r.valid()) {
        pool_.release(l);
        pool_.release(r);
        bump(counters_.frames_dropped);
        events_.push(EngineEvent{job.search, search::Fault{search::Device::Cameras, "frame pool exhausted", true}, {}});
        continue;
      }
      l.sequence = r.sequence = ++frame;
      world_.renderStereo(job.heading_deg, frame, pool_.at(l), pool_.at(r));
      bump(counters_.frames_grabbed);
      if (!saliency_q_.push(SaliencyJob{job.search, l, r, job.heading_deg, job.weights})) {
        pool_.release(l);
        pool_.release(r);
        bump(counters_.frames_dropped);
        events_.push(EngineEvent{job.search, search::Fault{search::Device::Cameras, "saliency queue full", true}, {}});
      }
    }
  }

  void saliencyLoop(Worker& w) {
    saliency::SaliencyParams sp;
    sp.output_level = config_.saliency.output_level;
    sp.gabor_wavelength = config_.saliency.gabor_wavelength;
    sp.gabor_sigma = config_.saliency.gabor_sigma;
    sp.gabor_size = config_.saliency.gabor_size;
    sp.normalisation_iterations = config_.saliency.normalisation_iterations;
    saliency::SaliencyEngine engine(sp);
    SaliencyJob job;
    while (!w.stopping()) {
      w.beat();
      if (!saliency_q_.pop(job, std::chrono::milliseconds(50))) continue;
      const auto t0 = SteadyClk::now();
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
        events_.push(EngineEvent{job.search, search::Fault{search::Device::Cameras, "saliency: " + saliency::toString(err), false}, {}});
        continue;
      }
      bump(counters_.maps_computed);
      ready.heading_deg = job.heading_deg;
      ready.compute_ms = std::chrono::duration<double, std::milli>(SteadyClk::now() - t0).count();
      if (!events_.push(EngineEvent{job.search, std::move(ready), std::move(view)})) bump(counters_.controller_queue_full);
    }
  }

  // Waits in real time until the simulated clock reaches t_sim, or a new job preempts the wait.
  bool waitUntil(Worker& w, double t_sim, std::optional<MechJob>& preempt) {
    while (!w.stopping()) {
      w.beat();
      const double left = t_sim - simNow();
      if (left <= 0) return true;
      MechJob next;
      if (mech_q_.wait_dequeue_timed(next, std::chrono::microseconds(static_cast<long>(std::min(left / config_.sim.time_scale, 0.02) * 1e6) + 1))) {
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
          events_.push(EngineEvent{job.search, search::PtuArrived{{target.first, target.second}, arrive - now}, {}});
          // The stabilisation wait is the configured upper bound, ended early once the ringing
          // has died down.
          const double until = std::min(arrive + job.stabilisation_s, settled);
          if (!waitUntil(w, until, pending)) break;
          events_.push(EngineEvent{job.search, search::PtuSettled{until - arrive}, {}});
          break;
        }
        case MechJob::Kind::Rotate: {
          double arrive = now;
          {
            std::lock_guard lock(mech_mutex_);
            arrive = std::max(now, base_.rotateTo(job.heading_deg, now));
          }
          if (!waitUntil(w, arrive, pending)) break;
          events_.push(EngineEvent{job.search, search::BaseRotated{job.heading_deg, arrive - now}, {}});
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
      // Each attempt renders a fresh telephoto frame at the PTU's pose now.
      auto source = [&](cv::Mat& out) {
        w.beat();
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
      const verify::AttemptsVerdict v = job.verifier->verifyAttempts(source, job.attempts, job.hint);
      bump(counters_.verifications);
      search::VerdictReady ready;
      ready.is_target = v.verdict.is_target;
      ready.inliers = v.verdict.inliers;
      ready.attempts = v.attempts;
      ready.quad = v.verdict.quad;
      ready.compute_ms = std::chrono::duration<double, std::milli>(SteadyClk::now() - t0).count();
      events_.push(EngineEvent{job.search, ready, {}});
    }
  }

  Config config_;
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
  MpscInbox<EngineEvent> events_;      // every pipeline thread -> controller
  SteadyClk::time_point t0_;
  std::mutex tele_mutex_;
  cv::Mat last_tele_;
  // Controller-thread state.
  std::unique_ptr<search::SearchMachine> machine_;
  std::shared_ptr<verify::Verifier> verifier_;
  std::uint64_t search_id_ = 0;
  json request_;
  json detections_ = json::array();
  std::set<int> found_truth_;
  int false_positives_ = 0;
  cv::Mat last_view_;
  SteadyClk::time_point started_at_ = SteadyClk::now();
};

}  // namespace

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
