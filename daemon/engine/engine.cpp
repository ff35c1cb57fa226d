// The one engine, controller side: requests in, the machine's actions out to the pipeline
// threads, their events filtered by the recovery policy (recovery.h) into the machine, notices
// to watchers (search_log.h). The pipeline threads are in engine_threads.cpp.
#include <algorithm>
#include <cmath>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "common/angles.h"
#include "common/overloaded.h"
#include "engine/engine_impl.h"
#include "engine/engine_params.h"
#include "hal/head_model.h"
#include "pantilt/robot_base.h"
#include "runtime/threads.h"
#include "runtime/workers.h"
#include "sim/world.h"  // Devices owns the World

namespace saccade::daemon::engine {

using nlohmann::json;

Engine::Engine(const Config& config, Counters& counters, bool virtual_time)
    : lockstep_(virtual_time),
      config_(config),
      pipeline_config_(std::make_shared<const Config>(config)),
      counters_(counters),
      faults_(config.faults),
      recovery_(config.faults.recovery),
      recorder_(config.record.image_slots),
      grab_q_(static_cast<std::size_t>(threadSpec("grab").queue_depth)),
      saliency_q_(static_cast<unsigned>(threadSpec("saliency").queue_depth)),
      mech_q_(static_cast<std::size_t>(threadSpec("ptu").queue_depth)),
      verify_q_(static_cast<std::size_t>(threadSpec("verifier").queue_depth)),
      events_(256),
      log_(nullptr) {
  saliency_params_ = config.saliency;  // a copy: a reload cannot change it (unsafeReloadDifferences)
}

Engine::~Engine() {
  // The threads are joined by then (ThreadGroup lives in main); power off if they never ran.
  if (dev_.ptu && !ptu_thread_ran_) {
    dev_.ptu->stop();
    dev_.ptu->deactivate();
    dev_.ptu->cleanup();
  }
}

Status Engine::open() {
  // devices.h's functions answer "" or why: a device (or the scene) that cannot be opened.
  if (auto e = makeDevices(
          config_, dev_, [this](const pantilt::RotateRequest& r) { rotateRequested(r); }, lockstep_);
      !e.empty())
    return fail(ErrorCode::IoError, e);
  // The head model (hal/head_model.h) says what the world behind the devices knows: a scene's or
  // a recording's task (sample, count, views) and, where a simulated telephoto sees it, the
  // ground truth the search is scored against.
  if (const hal::SceneTask* task = dev_.head->task()) {
    scene_sample_ = task->sample;
    scene_targets_ = task->targets;
    scene_views_ = task->views;
    scene_grey_ = task->sample_grey;
  }
  log_ = SearchLog(dev_.head->truth());
  // Fault injection wraps the devices themselves, so that every fault takes the robot's path.
  const auto& f = config_.faults;
  auto fire = [this](FaultKind k) { return this->fire(k); };
  if (f[FaultKind::CameraDisconnect].active() || f[FaultKind::CameraFrozen].active())
    dev_.wide = withFaults(std::move(dev_.wide), fire);
  if (f[FaultKind::PtuNodeReset].active() && !dev_.reset_drive)
    return invalidArgument(
        "faults.ptu_node_reset: only the mock CAN drives can be reset (sim.mock_hardware with drivers.ptu: canopen)");
  if (f[FaultKind::PtuTimeout].active() || f[FaultKind::PtuRefused].active() ||
      f[FaultKind::PtuHeartbeatLost].active() || f[FaultKind::PtuNodeReset].active())
    dev_.ptu = withFaults(std::move(dev_.ptu), fire, *dev_.clock, f.recovery.heartbeat_loss_s, dev_.reset_drive);

  if (auto e = dev_.wide->open(); !e.empty()) return fail(ErrorCode::IoError, e);
  if (auto e = dev_.tele->open(); !e.empty()) return fail(ErrorCode::IoError, e);
  const cv::Size s = dev_.wide->size();
  pool_ = std::make_unique<FramePool>(config_.camera.frame_pool * 2, s.width, s.height, CV_8UC3);

  ptu_name_ = dev_.ptu_name;
  move_timeout_s_ = config_.ptu.driver.move_timeout_s;
  if (auto r = dev_.ptu->configure(); !r)
    return fail(ErrorCode::IoError, ptu_name_ + ": configure: " + r.error().message());
  if (auto r = dev_.ptu->activate(); !r) {
    dev_.ptu->cleanup();
    return fail(ErrorCode::IoError, ptu_name_ + ": activate: " + r.error().message());
  }
  pictures_.attach(config_.search.output_dir, {&tele_mutex_, &last_tele_, &reporter_, &sink_,
                                               [this] { return this->fire(FaultKind::SnapshotEnospc); }});
  rig_ = dev_.head->rig(s);
  kinematics_ = ptuKinematics(s);
  samplePose();
  publishPtu();
  heading_deg_.store(dev_.base ? dev_.base->headingDeg() : 0.0);
  if (dev_.pose) {
    MutexLock lock(dev_.pose->mutex);
    dev_.pose->heading_deg = heading_deg_.load();
  }
  spdlog::info("engine: cameras {} ({}x{} wide), {}, base {}{}", dev_.camera_name, s.width, s.height, ptu_name_,
               config_.base.driver,
               dev_.clock->scale() != 1.0 ? ", world time x" + std::to_string(dev_.clock->scale()) : "");
  return Ok{};
}

void Engine::startThreads(ThreadGroup& threads) {
  ptu_thread_ran_ = true;
  // Started on demand in the same group, so that the supervisor watches them while they run.
  recorder_.useThreads(threads);
  pictures_.useThreads(threads);
  threads.start("verifier", threadSpec("verifier").priority, [this](Worker& w) { verifierLoop(w); });
  threads.start("ptu", threadSpec("ptu").priority, [this](Worker& w) { mechLoop(w); });
  for (int i = 0; i < config_.threads.saliency_workers; ++i)
    threads.start("saliency-" + std::to_string(i), threadSpec("saliency").priority,
                  [this](Worker& w) { saliencyLoop(w); });
  threads.start("tele-grab", threadSpec("tele-grab").priority, [this](Worker& w) { teleLoop(w); });
  threads.start("grab", threadSpec("grab").priority, [this](Worker& w) { grabLoop(w); });
}

Status Engine::check(const SearchRequest& r, std::string& sample) const {
  if (machine_ && active()) return fail(ErrorCode::InvalidState, "a search is running; stop it first");
  if (!attention::parseStrategy(r.strategy.empty() ? config_.search.strategy : r.strategy))
    return fail(ErrorCode::InvalidState, "unknown strategy " + r.strategy);
  sample = r.sample.empty() ? scene_sample_ : r.sample;
  if (sample.empty()) return fail(ErrorCode::InvalidState, "no sample image given (real cameras have no scene sample)");
  return Ok{};
}

bool Engine::sampleIsGrey(const std::string& sample) const {
  if (!scene_grey_) return false;
  std::error_code e1, e2;
  const auto a = std::filesystem::weakly_canonical(sample, e1),
             b = std::filesystem::weakly_canonical(scene_sample_, e2);
  return e1 || e2 ? sample == scene_sample_ : a == b;
}

Status Engine::start(const SearchRequest& r, const PreparedSample& prepared) {
  std::string sample;
  if (Status checked = check(r, sample); !checked) return checked;
  // A sample that could not be read or prepared is answered invalid_state, as it always was.
  if (!prepared.error.empty()) return fail(ErrorCode::InvalidState, prepared.error);
  if (prepared.path != sample || !prepared.verifier)
    return fail(ErrorCode::InvalidState, "internal: the prepared sample is not " + sample);
  const auto strategy = attention::parseStrategy(r.strategy.empty() ? config_.search.strategy : r.strategy);
  verifier_ = prepared.verifier;
  locator_ = prepared.locator;
  machine_ = std::make_unique<search::SearchMachine>(machineParams(config_), rig_, kinematics_);
  ++search_id_;
  // search.faults counts this search's faults only; faultsSinceStart() keeps the rest.
  reporter_.beginSearch();
  for (int k = 0; k < kNumFaultKinds; ++k)
    injected_before_[static_cast<std::size_t>(k)] = faults_.injected(static_cast<FaultKind>(k));
  recovery_.newMove();
  stage_since_ = SteadyClk::now();
  search::SearchRequest req;
  req.count = r.count > 0 ? r.count : std::max(1, scene_targets_);
  req.strategy = *strategy;
  // Without a base the head cannot turn: one view, where it looks now.
  int views = std::max(1, r.views);
  if (!dev_.base) views = 1;
  req.views.clear();
  const double here = heading_deg_.load();
  const hal::SceneTask* task = dev_.head->task();
  for (int i = 0; i < views; ++i) {
    // The scene's (or recording's) headings; beyond them headings from 0 where the world is
    // simulated, else views around the current heading.
    if (task && i < static_cast<int>(scene_views_.size()))
      req.views.push_back(scene_views_[static_cast<std::size_t>(i)]);
    else if (task && task->simulated)
      req.views.push_back(std::fmod(i * config_.search.rotate_deg, 360.0));
    else
      req.views.push_back(wrap360(here + i * config_.search.rotate_deg));
  }
  req.max_fixations = config_.search.params.max_fixations;
  log_.begin({{"sample", sample},
              {"count", req.count},
              {"strategy", std::string(attention::toString(*strategy))},
              {"views", views}});
  pictures_.begin();
  recordSearch(req, prepared);
  started_at_ = SteadyClk::now();
  ended_at_.reset();
  sink_.event("search", log_.request(),
              "search for " + std::to_string(req.count) + " x " + sample + " (" +
                  std::string(attention::toString(*strategy)) + ", " + std::to_string(views) + " views" +
                  (!dev_.base && r.views > 1 ? "; drivers.base: none allows one" : "") + ")");
  execute(machine_->handle(search::Start{req}));
  return Ok{};
}

Status Engine::stop() {
  if (!machine_ || !active()) return fail(ErrorCode::InvalidState, "no search is running");
  execute(machine_->handle(search::Stop{}));
  mech_q_.try_enqueue(MechJob{MechJob::Kind::Stop, search_id_, {}, 0, 0});
  return Ok{};
}

Status Engine::pause() {
  if (!machine_ || !active()) return fail(ErrorCode::InvalidState, "no search is running");
  if (machine_->state() == search::State::Paused) return fail(ErrorCode::InvalidState, "already paused");
  execute(machine_->handle(search::Pause{}));
  return Ok{};
}

Status Engine::resume() {
  if (!machine_ || machine_->state() != search::State::Paused)
    return fail(ErrorCode::InvalidState, "the search is not paused");
  execute(machine_->handle(search::Resume{}));
  return Ok{};
}

void Engine::poll() {
  EngineEvent e;
  // Bounded work per call so that control requests are served between events.
  for (int i = 0; i < 16 && events_.pop(e, Ms(0)); ++i) {
    hops_ms_[hops_++ % hops_ms_.size()] = static_cast<double>(steadyNowNs() - e.posted_ns) * 1e-6;
    if (e.report) {
      reporter_.report(sink_, *e.report);
      continue;
    }
    if (!e.kind.empty()) sink_.event(e.kind, e.fields, e.line);
    if (!e.event || !machine_ || e.search != search_id_) continue;
    if (!e.view.empty()) last_view_ = e.view;
    if (!accept(e)) continue;
    execute(machine_->handle(*e.event));
  }
  // In lockstep every device answers before poll() runs (and moveJob bounds a move in world
  // time): a real-time deadline would only make the outcome depend on the machine's speed.
  if (machine_ && active() && !lockstep_) checkDeadlines();
  if (machine_ && active() &&
      std::chrono::duration<double>(SteadyClk::now() - started_at_).count() > config_.search.timeout_s) {
    reporter_.report(sink_, {"search", "search_timeout", "search exceeded search.timeout_s; stopping", "fault"});
    execute(machine_->handle(search::Stop{}));
    mech_q_.try_enqueue(MechJob{MechJob::Kind::Stop, search_id_, {}, 0, 0});
  }
  if (!(machine_ && active())) {
    if (machine_ && !ended_at_) ended_at_ = SteadyClk::now();  // elapsed_s stops there (issue 27)
    pictures_.end();
    if (auto_recording_) finishAutoRecording();
  }
}

void Engine::halt() {
  if (machine_ && active()) execute(machine_->handle(search::Stop{}));
  ++search_id_;  // whatever is in flight is void now
  mech_q_.try_enqueue(MechJob{MechJob::Kind::Halt, search_id_, {}, 0, 0});
  // A running recording is closed now, while the threads and the log still run: the bag keeps
  // what was written (and reaches the client's file). Left to the destructors it was stopped
  // after logging::shutdown(), and SIGTERM during a recording ended in a segfault at exit.
  pictures_.end();
  if (auto_recording_) finishAutoRecording();
  if (client_recording_) {
    client_recording_ = false;
    const RecordStats s = recorder_.stop();
    if (!s.error.empty()) spdlog::warn("recording {} at shutdown: {}", s.file, s.error);
  }
}

json Engine::status() const {
  if (!machine_) return nullptr;
  const auto& st = machine_->stats();
  json j = {{"request", log_.request()},
            {"machine_state", search::toString(machine_->state())},
            {"end_reason", search::toString(machine_->endReason())},
            {"view", machine_->view() + 1},
            {"fixations", st.fixations},
            {"found", st.found},
            {"sift_runs", st.sift_runs},
            {"recombinations", st.recombinations},
            {"views_searched", st.views_searched},
            {"modeled_time_s", st.modeledTimeS()},
            {"time_s", log_.timeSplit(*machine_)},
            {"coverage", log_.coverageReport(*machine_)},
            {"returns", st.returns},
            {"second_looks", st.second_looks},
            {"elapsed_s", std::chrono::duration<double>(ended_at_.value_or(SteadyClk::now()) - started_at_).count()},
            {"detections", log_.detections()},
            {"faults", faultsJson(false)},
            {"event_hop_ms", hopsJson()}};
  if (const hal::SceneTask* task = dev_.head->task(); task && task->simulated) {
    j["found_true"] = log_.foundTrue();
    j["false_positives"] = log_.falsePositives();
    j["scene_targets"] = scene_targets_;
  }
  if (!machine_->lastFault().empty()) j["last_fault"] = machine_->lastFault();
  return j;
}

json Engine::devices() const {
  json ptu;
  {
    MutexLock lock(ptu_status_mutex_);
    const auto& c = ptu_status_.counters;
    ptu = {{"driver", config_.ptu.driver.driver},
           {"state", ptu_status_.state},
           {"pan", ptu_status_.pose.pan_deg},
           {"tilt", ptu_status_.pose.tilt_deg},
           {"counters",
            {{"moves", c.moves},
             {"rejected_moves", c.rejected_moves},
             {"clamped_moves", c.clamped_moves},
             {"stops", c.stops},
             {"faults", c.faults},
             {"recoveries", c.recoveries},
             {"timeouts", c.timeouts},
             {"retries", c.retries},
             {"link_errors", c.link_errors},
             {"protocol_errors", c.protocol_errors},
             {"emergencies", c.emergencies}}},
           {"last_fault", ptu_status_.last_fault ? json(*ptu_status_.last_fault) : json(nullptr)}};
  }
  json base = {{"driver", config_.base.driver}, {"heading", heading_deg_.load()}};
  if (dev_.external) {
    const auto p = dev_.external->pending();
    base["pending"] = p ? json{{"request", p->id},
                               {"heading", p->target_heading_deg},
                               {"delta", p->delta_deg},
                               {"timeout_s", p->timeout_s}}
                        : json(nullptr);
  }
  return {{"ptu", ptu},
          {"cameras",
           {{"driver", config_.drivers.camera}, {"wide", dev_.wide->counters()}, {"tele", dev_.tele->counters()}}},
          {"base", base}};
}

Status Engine::snapshot(const OutputDir& dir, json& files) {
  cv::Mat tele;
  {
    MutexLock lock(tele_mutex_);
    tele = last_tele_.clone();
  }
  const std::string written = writeSnapshot(
      dir, snapshotImages(machine_.get(), last_view_, tele, pictures_.lastFixationFrame()), files,
      [this] { return fire(FaultKind::SnapshotEnospc); },
      [&](const std::string& name, const std::string& err, bool injected) {
        // A client's folder that cannot be written is the client's error, answered io_error: it
        // was logged as a disk fault and counted in faults_reported (issue 27).
        if (dir.client && !injected) {
          spdlog::info("snapshot: cannot write {} into the client's folder: {} (answered io_error)",
                       (std::filesystem::path(dir.shown) / name).string(), err);
          return;
        }
        reporter_.report(sink_, {"disk", injected ? "snapshot_enospc" : "snapshot_write",
                                 "cannot write " + (std::filesystem::path(dir.shown) / name).string() + ": " + err +
                                     "; the search goes on",
                                 "continue"});
      });
  if (!written.empty()) return fail(ErrorCode::IoError, written);
  // Not a write that failed: there is nothing to write before the first maps.
  if (files.empty())
    return fail(ErrorCode::InvalidState, "nothing to write yet: no search has produced maps or frames");
  return Ok{};
}

// The pipeline threads never read config_: they take pipelineConfig(), a snapshot swapped here
// (TSan: a SIGHUP reload assigned config_ while a saliency worker read it).
void Engine::reconfigure(const Config& config) {
  config_ = config;
  recovery_.reconfigure(config.faults.recovery);
  pictures_.setDir(config.search.output_dir);
  auto snapshot = std::make_shared<const Config>(config);
  MutexLock lock(pipeline_config_mutex_);
  pipeline_config_ = std::move(snapshot);
}

std::shared_ptr<const Config> Engine::pipelineConfig() const {
  MutexLock lock(pipeline_config_mutex_);
  return pipeline_config_;
}

Status Engine::baseConfirm(std::uint64_t request, bool ok, std::optional<double> heading_deg,
                           const std::string& reason) {
  if (!dev_.external)
    return fail(ErrorCode::InvalidState,
                "this daemon's robot base is not external (drivers.base: " + config_.base.driver + ")");
  // An answer the base does not expect (an unknown or stale request id): the driver's words.
  if (auto r = dev_.external->confirm(request, ok, heading_deg, reason); !r)
    return fail(ErrorCode::InvalidState, r.error().context);
  return Ok{};
}

bool Engine::active() const {
  const auto s = machine_->state();
  return s != search::State::Idle && s != search::State::Done && s != search::State::Fault;
}

// The machine clamps its targets to the PTU's own limits, so it never asks for a pose the driver
// would refuse. The chain itself is the head model's (the scene's, the recording's, the webcam's or
// the head: section's; makeDevices chooses).
geometry::PanTiltKinematics Engine::ptuKinematics(cv::Size wide) const {
  geometry::PanTiltKinematics k = dev_.head->kinematics(wide);
  const auto& l = dev_.ptu->limits();
  k.limits = {l.pan.min_deg, l.pan.max_deg, l.tilt.min_deg, l.tilt.max_deg};
  return k;
}

void Engine::execute(const std::vector<search::Action>& actions) {
  for (const auto& a : actions) {
    // Each request to a device starts its stage's deadline afresh (the machine may pass through
    // several states between two polls and come back to the same one).
    if (!std::holds_alternative<search::Notice>(a) && !std::holds_alternative<search::StopPtu>(a))
      stage_since_ = SteadyClk::now();
    std::visit(
        Overloaded{
            [&](const search::RequestMaps& m) {
              if (!grab_q_.try_enqueue(
                      GrabJob{search_id_, m.heading_deg, m.weights, steadyNowNs(), m.evidence ? locator_ : nullptr}))
                fault(search::Device::Cameras, "grab queue full");
            },
            [&](const search::MovePtu& m) {
              bump(counters_.ptu_moves);
              recovery_.newMove();
              last_move_ = MechJob{MechJob::Kind::Move,
                                   search_id_,
                                   m.target,
                                   m.stabilisation_s,
                                   0,
                                   ++move_id_,
                                   config_.ptu.driver.stabilisation};
              if (!mech_q_.try_enqueue(MechJob(last_move_))) fault(search::Device::Ptu, "PTU queue full");
            },
            [&](const search::StopPtu&) {
              mech_q_.try_enqueue(MechJob{MechJob::Kind::Stop, search_id_, {}, 0, 0});
            },
            [&](const search::Verify& v) {
              recovery_.newVerification();
              last_verify_ = VerifyJob{search_id_, verifier_, v.attempts, v.hint, steadyNowNs(), ++verify_id_};
              last_verify_.move = move_id_;
              last_verify_.affine = v.affine;
              if (!verify_q_.try_enqueue(VerifyJob(last_verify_)))
                fault(search::Device::Verifier, "verifier queue full");
            },
            [&](const search::RotateBase& r) {
              if (!mech_q_.try_enqueue(MechJob{MechJob::Kind::Rotate, search_id_, {}, 0, r.heading_deg, ++move_id_}))
                fault(search::Device::Base, "PTU queue full");
            },
            [&](const search::Notice& n) {
              log_.notice(n, *machine_, sink_);
              pictures_.notice(n, *machine_, last_view_);
            },
        },
        a);
  }
}

void Engine::fault(search::Device d, const std::string& message) {
  pushFault(search_id_, d, message, false, "queue_full");
}

// One opportunity of kind k (any thread).
bool Engine::fire(FaultKind k) {
  if (!faults_.fire(k)) return false;
  bump(counters_.faults_injected);
  return true;
}

// The hop of the last (up to 1024) engine events to the controller: p50, p99, max, how many.
json Engine::hopsJson() const {
  const std::size_t n = std::min(hops_, hops_ms_.size());
  if (n == 0) return {{"events", 0}};
  std::vector<double> v(hops_ms_.begin(), hops_ms_.begin() + static_cast<std::ptrdiff_t>(n));
  std::sort(v.begin(), v.end());
  auto at = [&](double q) {
    return v[std::min(n - 1, static_cast<std::size_t>(q * static_cast<double>(n - 1) + 0.5))];
  };
  return {{"p50", at(0.5)}, {"p99", at(0.99)}, {"max", v.back()}, {"events", n}};
}

json Engine::faultsJson(bool since_start) const {
  json injected = json::object();
  for (int k = 0; k < kNumFaultKinds; ++k) {
    auto n = faults_.injected(static_cast<FaultKind>(k));
    if (!since_start) n -= injected_before_[static_cast<std::size_t>(k)];
    if (n > 0) injected[toString(static_cast<FaultKind>(k))] = n;
  }
  json reported = json::object();
  for (const auto& [kind, n] : since_start ? reporter_.reportedSinceStart() : reporter_.reported()) reported[kind] = n;
  return {{"injected", injected}, {"reported", reported}};
}

// Re-sends the current move under a new number (replies to the old one are stale now).
bool Engine::resendMove() {
  last_move_.job = ++move_id_;
  stage_since_ = SteadyClk::now();
  return mech_q_.try_enqueue(MechJob(last_move_));
}

// Carries out the policy's decision; true to hand the event to the machine.
bool Engine::carryOut(const RecoveryPolicy::Decision& d) {
  if (d.report) reporter_.report(sink_, *d.report);
  switch (d.act) {
    case RecoveryPolicy::Act::Drop:
      return false;
    case RecoveryPolicy::Act::RetryMove:
      if (resendMove()) return false;
      execute(machine_->handle(search::Fault{search::Device::Ptu, "PTU queue full", false}));
      return false;
    case RecoveryPolicy::Act::RetryVerify:
      last_verify_.job = ++verify_id_;
      stage_since_ = SteadyClk::now();
      if (verify_q_.try_enqueue(VerifyJob(last_verify_))) return false;
      execute(machine_->handle(search::Fault{search::Device::Verifier, "verifier queue full", false}));
      return false;
    case RecoveryPolicy::Act::Timeout:
      if (d.cancel_verification) {
        // Cancelled: the verifier abandons it before its next frame; a verdict already on its
        // way is stale.
        verify_cancelled_.store(verify_id_, std::memory_order_release);
        ++verify_id_;
      }
      stage_since_ = SteadyClk::now();
      execute(machine_->handle(search::Timeout{d.device}));
      return false;
    case RecoveryPolicy::Act::Pass:
    case RecoveryPolicy::Act::Fatal:
      return true;
  }
  return true;
}

// Filters one pipeline event before the machine sees it: replies to an older move or
// verification are stale; device faults go through the recovery policy.
bool Engine::accept(EngineEvent& e) {
  if (auto* f = std::get_if<search::Fault>(&*e.event)) {
    const bool ptu = f->device == search::Device::Ptu || f->device == search::Device::Base;
    if (ptu && e.job != 0 && e.job != move_id_) return false;
    if (f->device == search::Device::Verifier && e.job != 0 && e.job != verify_id_) return false;
    const auto d = recovery_.onFault(*f, e.fault_kind ? e.fault_kind : "device_fault", active());
    if (d.act == RecoveryPolicy::Act::Fatal) f->recoverable = false;
    return carryOut(d);
  }
  if (std::holds_alternative<search::PtuArrived>(*e.event) || std::holds_alternative<search::PtuSettled>(*e.event) ||
      std::holds_alternative<search::BaseRotated>(*e.event))
    return e.job == move_id_;
  if (const auto* v = std::get_if<search::VerdictReady>(&*e.event); v && e.job != verify_id_) {
    if (v->is_target)
      reporter_.report(sink_, {"verifier", "late_verdict",
                               "a verification that had timed out found a target (" + std::to_string(v->inliers) +
                                   " inliers) after its candidate was skipped; not counted",
                               "continue"});
    return false;
  }
  return true;
}

// The per-stage deadlines; a stage that overruns is a device timeout. An external base bounds
// its own rotations (base.external_timeout_s).
void Engine::checkDeadlines() {
  const auto now = SteadyClk::now();
  const search::State st = machine_->state();
  if (st != stage_state_) {
    stage_state_ = st;
    stage_since_ = now;
    return;
  }
  if (st == search::State::Rotating && dev_.external) return;
  const double in_stage = std::chrono::duration<double>(now - stage_since_).count();
  const auto d = recovery_.onStage(st, in_stage, config_.ptu.stabilisation_s, dev_.clock->scale());
  if (d) carryOut(*d);
}

}  // namespace saccade::daemon::engine

namespace saccade::daemon {

Result<std::unique_ptr<SearchEngine>, Error> makeSearchEngine(const Config& config, Counters& counters) {
  auto engine = std::make_unique<engine::Engine>(config, counters);
  if (Status opened = engine->open(); !opened) return fail(opened.error());
  return std::unique_ptr<SearchEngine>(std::move(engine));
}

Result<PipelineBenchResult, Error> runPipelineBench(const Config& config, const PipelineBenchOptions& options) {
  if (config.drivers.camera != "sim")
    return invalidArgument("perf pipeline runs the simulated stereo camera (drivers.camera: sim)");
  Counters counters;
  engine::Engine engine(config, counters);
  if (Status opened = engine.open(); !opened) return fail(opened.error());
  if (const auto& r = options.rectification; r && r->image_size != engine.wideSize())
    return invalidArgument("the rectification's image size differs from the simulated wide camera's");
  return engine.runPipeline(options);
}

}  // namespace saccade::daemon
