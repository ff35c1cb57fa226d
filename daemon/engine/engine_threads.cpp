// The one engine's pipeline threads: grab, saliency pool, tele-grab, ptu (PTU and base), verifier;
// and the pipeline benchmark. Each talks to its device through devices.h only, bounds every wait,
// and turns every failure into a search::Fault naming the device (the controller's recovery
// policy decides what follows).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <thread>

#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include "common/angles.h"
#include "engine/engine_impl.h"
#include "engine/engine_params.h"
#include "engine/verifier_faults.h"
#include "runtime/threads.h"
#include "runtime/workers.h"
#include "sim/world.h"

namespace saccade::daemon::engine {

using nlohmann::json;

namespace {

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

// ---- waits for world time ----

bool Engine::pause(Worker& w, double s) {
  if (lockstep_) {
    dev_.clock->advance(s);
    return !w.stopping();
  }
  // On the threads, s is real time (the recovery policy's delays: faults.recovery.*, verifier_slow's delay).
  const auto until =
      SteadyClk::now() + std::chrono::duration_cast<SteadyClk::duration>(std::chrono::duration<double>(s));
  while (!w.stopping() && SteadyClk::now() < until) {
    w.beat();
    std::this_thread::sleep_for(std::min<SteadyClk::duration>(Ms(20), until - SteadyClk::now()));
  }
  return !w.stopping();
}

bool Engine::idleTick(Preempt& preempt, double world_s) {
  if (!lockstep_) return nextJob(preempt);
  dev_.clock->advance(world_s);  // nothing else can queue a job while this one runs
  return false;
}

// ---- any thread -> controller ----

bool Engine::post(EngineEvent&& ev) {
  ev.posted_ns = steadyNowNs();
  if (!events_.push(std::move(ev))) {
    bump(counters_.controller_queue_full);
    return false;
  }
  if (sink_.wake) sink_.wake();
  return true;
}

void Engine::push(std::uint64_t search, search::Event e, std::uint64_t job, cv::Mat view) {
  EngineEvent ev;
  ev.search = search;
  ev.event = std::move(e);
  ev.job = job;
  ev.view = std::move(view);
  post(std::move(ev));
}

void Engine::pushFault(std::uint64_t search, search::Device d, std::string message, bool recoverable, const char* kind,
                       std::uint64_t job) {
  EngineEvent ev;
  ev.search = search;
  ev.event = search::Fault{d, std::move(message), recoverable};
  ev.fault_kind = kind;
  ev.job = job;
  post(std::move(ev));
}

void Engine::pushReport(std::uint64_t search, FaultReport r) {
  EngineEvent ev;
  ev.search = search;
  ev.report = std::move(r);
  post(std::move(ev));
}

// ptu thread, from ExternalBase::rotateBy(): the outside controller is asked on watch.
void Engine::rotateRequested(const pantilt::RotateRequest& r) {
  EngineEvent ev;
  ev.search = rotate_search_;
  ev.kind = "rotate_request";
  ev.fields = {
      {"request", r.id}, {"heading", r.target_heading_deg}, {"delta", r.delta_deg}, {"timeout_s", r.timeout_s}};
  char line[200];
  std::snprintf(
      line, sizeof(line),
      "rotate request %llu: turn the base by %+.1f deg to heading %.1f; confirm with base_confirm within %.0f s",
      static_cast<unsigned long long>(r.id), r.delta_deg, r.target_heading_deg, r.timeout_s);
  ev.line = line;
  post(std::move(ev));
}

// ---- grab thread ----

void Engine::grabLoop(Worker& w) {
  cv::Mat scratch_l, scratch_r;
  std::int64_t delivered = 0;  // the stamp of the last pair read: a pair that repeats it is frozen
  bool reported = false, disconnected = false;
  auto& wide = *dev_.wide;
  while (!w.stopping()) {
    w.beat();
    GrabJob job;
    if (grab_q_.wait_dequeue_timed(job, wide.continuous() ? Ms(0) : Ms(50))) {
      grabFor(w, job, delivered);
      continue;
    }
    if (!wide.continuous()) continue;
    // Keep the stream moving between requests; these frames are nobody's.
    if (scratch_l.empty()) {
      scratch_l.create(wide.size(), CV_8UC3);
      scratch_r.create(wide.size(), CV_8UC3);
    }
    std::int64_t stamp = 0;
    const auto r = wide.grab(scratch_l, scratch_r, stamp, heading_deg_.load(), Ms(100));
    if (r == camera::GrabResult::Ok) {
      delivered = std::max(delivered, stamp);
      reported = disconnected = false;
    } else if (r == camera::GrabResult::Disconnected && !disconnected) {
      // Between requests: nobody's frame is lost, but the operator sees it (once per outage);
      // the driver recovers.
      disconnected = true;
      pushReport(0, {"cameras", "camera_disconnect", wide.lastError() + " (between requests)", "continue"});
    } else if (r == camera::GrabResult::Failed) {
      if (!reported) spdlog::error("wide cameras failed: {}", wide.lastError());
      reported = true;
      (void)pause(w, RecoveryPolicy(pipelineConfig()->faults.recovery).cameraFailedWaitS());
    }
  }
  wide.requestStop();
}

// One requested pair. The thread reports each grab's outcome to the recovery policy and does
// what it says: deliver, grab again for a fresh pair, re-grab after a delay (reported), or put the
// cameras at fault (faults.recovery: camera_retries, camera_retry_delay_s, camera_fresh_timeout_s).
bool Engine::grabFor(Worker& w, const GrabJob& job, std::int64_t& delivered) {
  const auto cfg = pipelineConfig();
  const RecoveryPolicy policy(cfg->faults.recovery);
  using O = RecoveryPolicy::GrabOutcome;
  using A = RecoveryPolicy::GrabAct;
  auto& wide = *dev_.wide;
  FrameHandle l = pool_->acquire(), r = pool_->acquire();
  auto release = [&] {
    pool_->release(l);
    pool_->release(r);
  };
  if (!l.valid() || !r.valid()) {
    release();
    bump(counters_.frames_dropped);
    pushFault(job.search, search::Device::Cameras, "frame pool exhausted", true, "frame_pool_exhausted");
    return false;
  }
  const auto taken = SteadyClk::now();
  std::int64_t stamp = 0;
  for (int regrabs = 0;;) {
    w.beat();
    if (w.stopping()) {
      release();
      return false;
    }
    const auto got = wide.grab(pool_->at(l), pool_->at(r), stamp, heading_deg_.load(), Ms(100));
    O outcome = O::NoFrame;
    switch (got) {
      case camera::GrabResult::Ok:
        if (stamp > delivered) {
          delivered = stamp;
          outcome = stamp >= job.not_before_ns ? O::Fresh : O::Stale;
        } else {
          outcome = O::Frozen;
        }
        break;
      case camera::GrabResult::Timeout:
        outcome = O::NoFrame;
        break;
      case camera::GrabResult::Disconnected:
        outcome = O::Disconnected;
        break;
      case camera::GrabResult::Failed:
        outcome = O::Failed;
        break;
      case camera::GrabResult::Stopped:
        outcome = O::Stopped;
        break;
    }
    const double waited_s = std::chrono::duration<double>(SteadyClk::now() - taken).count();
    const bool says = outcome == O::Disconnected || outcome == O::Failed;  // the source's own words
    const auto d = policy.onGrab(outcome, regrabs, waited_s, says ? wide.lastError() : std::string());
    if (d.act == A::Deliver) break;
    if (d.act == A::GrabAgain) continue;
    if (d.act == A::Abandon) {
      release();
      return false;
    }
    if (d.act == A::GiveUp) {
      release();
      pushFault(job.search, search::Device::Cameras, d.message, false, d.kind);
      return false;
    }
    ++regrabs;  // A::ReGrab
    pushReport(job.search, {"cameras", d.kind, d.message, "retry"});
    if (!pause(w, d.delay_s)) {
      release();
      return false;
    }
  }
  l.sequence = r.sequence = ++frame_seq_;
  l.stamp_ns = r.stamp_ns = stamp;
  if (recorder_.on())
    recorder_.wide(pool_->at(l), pool_->at(r), dev_.clock->fromSteadyNs(stamp), static_cast<std::uint32_t>(frame_seq_),
                   job.heading_deg);
  bump(counters_.frames_grabbed);
  if (!saliency_q_.push(SaliencyJob{job.search, l, r, job.heading_deg, job.weights, job.locator})) {
    release();
    bump(counters_.frames_dropped);
    pushFault(job.search, search::Device::Cameras, "saliency queue full", true, "queue_full");
    return false;
  }
  return true;
}

// ---- saliency-N threads ----

void Engine::saliencyLoop(Worker& w) {
  saliency::SaliencyEngine engine(saliency_params_);
  SaliencyJob job;
  while (!w.stopping()) {
    w.beat();
    if (saliency_q_.pop(job, Ms(50))) computeMaps(engine, job);
  }
}

void Engine::computeMaps(saliency::SaliencyEngine& engine, SaliencyJob& job) {
  const auto t0 = SteadyClk::now();
  const std::int64_t grab_ns = job.left.stamp_ns;
  auto maps = std::make_shared<saliency::SaliencyMaps>();
  saliency::SaliencyError err{};
  const bool ok = engine.compute(pool_->at(job.left), job.weights, *maps, &err);
  search::MapsReady ready;
  ready.maps = maps;
  cv::cvtColor(pool_->at(job.left), ready.left_grey, cv::COLOR_BGR2GRAY);
  cv::cvtColor(pool_->at(job.right), ready.right_grey, cv::COLOR_BGR2GRAY);
  cv::Mat view = pool_->at(job.left).clone();
  pool_->release(job.left);
  pool_->release(job.right);
  if (!ok) {
    pushFault(job.search, search::Device::Cameras, "saliency: " + saliency::toString(err), false, "saliency_error");
    return;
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
  EngineEvent out;
  out.search = job.search;
  out.event = std::move(ready);
  out.view = std::move(view);
  out.grab_ns = grab_ns;
  out.saliency_start_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t0.time_since_epoch()).count();
  out.saliency_end_ns = steadyNowNs();
  if (!post(std::move(out))) bench_drops_.fetch_add(1, std::memory_order_relaxed);
}

// ---- tele-grab thread ----

void Engine::teleLoop(Worker& w) {
  cv::Mat buf;
  bool reported = false;
  auto& tele = *dev_.tele;
  while (!w.stopping()) {
    w.beat();
    if (!tele.continuous() && tele_demand_.load() == 0) {
      std::this_thread::sleep_for(Ms(5));
      continue;
    }
    std::int64_t stamp = 0;
    const auto r = tele.grab(buf, stamp, Ms(100));
    if (r == camera::GrabResult::Ok) {
      {
        MutexLock lock(tele_slot_.mutex);
        std::swap(tele_slot_.image, buf);  // the old slot buffer is grabbed into next: no copy
        tele_slot_.stamp_ns = stamp;
        ++tele_slot_.seq;
        tele_slot_.error.clear();
      }
      tele_slot_.changed.notify_all();
      reported = false;
      continue;
    }
    if (r == camera::GrabResult::Timeout || r == camera::GrabResult::Stopped) continue;
    {
      MutexLock lock(tele_slot_.mutex);
      tele_slot_.error = tele.lastError().empty() ? std::string(camera::toString(r)) : tele.lastError();
    }
    if (r == camera::GrabResult::Failed) {
      if (!reported) spdlog::error("telephoto camera failed: {}", tele.lastError());
      reported = true;
      (void)pause(w, RecoveryPolicy(pipelineConfig()->faults.recovery).cameraFailedWaitS());
    }
  }
  tele.requestStop();
}

// The next telephoto frame after seq `after` exposed at or after not_before_ns, copied into out;
// its seq, or nullopt after timeout (beating meanwhile).
std::optional<std::uint64_t> Engine::waitTele(Worker& w, std::uint64_t after, std::int64_t not_before_ns, cv::Mat& out,
                                              Ms timeout, std::int64_t* stamp_ns) {
  if (lockstep_) {
    // The camera's next frame, 1/30 s of world time on, where the drive is then.
    (void)after, (void)not_before_ns;
    w.beat();
    dev_.clock->advance(1.0 / 30);
    samplePose();
    std::int64_t stamp = 0;
    if (dev_.tele->grab(out, stamp, timeout) != camera::GrabResult::Ok) {
      MutexLock lock(tele_slot_.mutex);
      tele_slot_.error = dev_.tele->lastError().empty() ? std::string("no frame") : dev_.tele->lastError();
      return std::nullopt;
    }
    if (stamp_ns) *stamp_ns = stamp;
    MutexLock lock(tele_slot_.mutex);
    return ++tele_slot_.seq;
  }
  const auto deadline = SteadyClk::now() + timeout;
  MutexLock lock(tele_slot_.mutex);
  while (!(tele_slot_.seq > after && tele_slot_.stamp_ns >= not_before_ns)) {
    if (w.stopping() || SteadyClk::now() > deadline) return std::nullopt;
    tele_slot_.changed.wait_for(lock.native(), Ms(50));
    w.beat();
  }
  tele_slot_.image.copyTo(out);
  if (stamp_ns) *stamp_ns = tele_slot_.stamp_ns;
  return tele_slot_.seq;
}

std::string Engine::teleError(double timeout_s) {
  MutexLock lock(tele_slot_.mutex);
  // The source's own reason (a camera error, a recording without this pose) says more than a wait.
  if (!tele_slot_.error.empty()) return "telephoto: " + tele_slot_.error;
  char buf[64];
  std::snprintf(buf, sizeof buf, "no telephoto frame within %g s", timeout_s);
  return buf;
}

// ---- ptu thread: the Ptu and the base belong to it ----

void Engine::samplePose() {
  auto& ptu = *dev_.ptu;
  auto p = ptu.position();
  if (!p) return;
  const double now = dev_.clock->now();
  const double dt = now - last_pose_t_;
  sim::PtuSample s{p.value().pan_deg, p.value().tilt_deg, 0, 0, ptu.state() == pantilt::PtuState::Moving, false};
  if (last_pose_t_ > 0 && dt > 1e-4 && dt < 0.5) {
    s.pan_velocity_dps = (s.pan_deg - last_pose_.pan_deg) / dt;
    s.tilt_velocity_dps = (s.tilt_deg - last_pose_.tilt_deg) / dt;
  }
  last_pose_ = p.value();
  last_pose_t_ = now;
  if (recorder_.on())
    recorder_.panTilt(topics::kPtuJoints, now, 0, s.pan_deg, s.tilt_deg, s.pan_velocity_dps, s.tilt_velocity_dps);
  if (!dev_.pose) return;
  // The simulated telephoto sees the simulated drive as it is, ringing included.
  if (dev_.sim_pose) s = dev_.sim_pose();
  MutexLock lock(dev_.pose->mutex);
  dev_.pose->sample = s;
}

void Engine::publishPtu() {
  MutexLock lock(ptu_status_mutex_);
  ptu_status_.state = lower(pantilt::toString(dev_.ptu->state()));
  ptu_status_.counters = dev_.ptu->counters();
  if (auto f = dev_.ptu->lastFault()) ptu_status_.last_fault = f->message();
  ptu_status_.pose = last_pose_;
}

// Brings a faulted or powered-off PTU back to Active; "" or why not.
std::string Engine::ensureActive(Worker& w) {
  using S = pantilt::PtuState;
  auto& ptu = *dev_.ptu;
  if (ptu.state() == S::Fault) {
    // The recovery policy says whether (and when) a failed recover() is tried again: a lost link
    // for faults.recovery.ptu_reconnect_s, every ptu_reconnect_interval_s.
    const RecoveryPolicy policy(pipelineConfig()->faults.recovery);
    auto r = ptu.recover();
    const auto t0 = SteadyClk::now();  // the first try's own time is not counted
    while (!r) {
      const double elapsed_s = std::chrono::duration<double>(SteadyClk::now() - t0).count();
      const auto d = policy.onRecoverFailed(r.error().code, elapsed_s);
      if (!d.again) break;
      if (!pause(w, d.delay_s)) return "stopping";
      r = ptu.recover();
    }
    if (!r) return "recover: " + r.error().message();
    spdlog::warn("{}: recovered from fault", ptu_name_);
  }
  if (ptu.state() == S::Inactive) {
    if (auto r = ptu.activate(); !r) return "activate: " + r.error().message();
  }
  if (ptu.state() == S::Unconfigured) return "not configured";
  return "";
}

// A PTU error during job, reported as the recovery policy classifies it (whether a retry may
// clear it: RecoveryPolicy::classify); the controller's policy then decides about the move.
void Engine::ptuFault(const MechJob& job, const pantilt::PtuError& e, const std::string& what) {
  publishPtu();
  const auto c = RecoveryPolicy::classify(e.code);
  pushFault(job.search, search::Device::Ptu, what, c.recoverable, c.kind, job.job);
}

// Waits up to 5 ms for the next job; true (and the job in preempt) when one came.
bool Engine::nextJob(Preempt& preempt) {
  if (mech_q_.wait_dequeue_timed(preempt.job, Ms(5))) {
    preempt.has = true;
    return true;
  }
  return false;
}

void Engine::moveJob(Worker& w, const MechJob& job, Preempt& preempt) {
  auto& ptu = *dev_.ptu;
  const auto& clock = *dev_.clock;
  if (auto e = ensureActive(w); !e.empty())
    return ptuFault(job, ptu.lastFault().value_or(pantilt::PtuError{pantilt::PtuErrorCode::WrongState, e}),
                    ptu_name_ + ": " + e);
  const double t0 = clock.now();
  auto cmd = ptu.moveTo(job.target.pan_deg, job.target.tilt_deg);
  if (!cmd) return ptuFault(job, cmd.error(), ptu_name_ + ": " + cmd.error().message());
  if (recorder_.on())
    recorder_.panTilt(topics::kPtuCommand, t0, static_cast<std::uint32_t>(job.job), cmd.value().pan_deg,
                      cmd.value().tilt_deg);
  const double deadline = t0 + move_timeout_s_;
  for (;;) {
    w.beat();
    if (w.stopping()) return;
    auto reached = ptu.targetReached();
    samplePose();
    if (!reached) return ptuFault(job, reached.error(), ptu_name_ + ": " + reached.error().message());
    if (reached.value()) break;
    if (clock.now() > deadline) {
      ptu.stop();
      char buf[220];
      std::snprintf(buf, sizeof buf,
                    "%s: move to pan %.2f tilt %.2f not acknowledged as reached within %.1f s (at pan %.2f tilt %.2f)",
                    ptu_name_.c_str(), cmd.value().pan_deg, cmd.value().tilt_deg, move_timeout_s_, last_pose_.pan_deg,
                    last_pose_.tilt_deg);
      return ptuFault(job, {pantilt::PtuErrorCode::Timeout, buf}, buf);
    }
    if (idleTick(preempt)) return;  // a new target or a stop replaces this move
  }
  const double arrived = clock.now();
  publishPtu();
  if (recorder_.on())
    recorder_.panTilt(topics::kPtuArrived, arrived, static_cast<std::uint32_t>(job.job), last_pose_.pan_deg,
                      last_pose_.tilt_deg);
  push(job.search, search::PtuArrived{{last_pose_.pan_deg, last_pose_.tilt_deg}, arrived - t0}, job.job);

  // Stabilisation: the configured upper bound, ended early on steady telephoto frames when
  // ptu.stabilisation_early_exit is on.
  pantilt::StabilisationConfig sc = job.stabilisation;
  sc.max_wait_s = job.stabilisation_s;
  sc.min_wait_s = std::min(sc.min_wait_s, sc.max_wait_s);
  pantilt::Stabiliser st(sc);
  st.start(arrived);
  std::optional<Demand> demand;
  if (sc.early_exit) demand.emplace(tele_demand_);
  std::uint64_t seq = 0;
  cv::Mat frame, grey;
  while (st.poll(clock.now()) == pantilt::Stabiliser::Outcome::Waiting) {
    w.beat();
    if (w.stopping()) return;
    samplePose();
    if (sc.early_exit) {
      std::int64_t stamp = 0;
      if (auto s = waitTele(w, seq, 0, frame, Ms(5), &stamp)) {
        seq = *s;
        cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
        st.feed({grey.data, grey.cols, grey.rows, grey.step[0]}, clock.fromSteadyNs(stamp));
        continue;
      }
    }
    if (idleTick(preempt)) return;
  }
  samplePose();
  const double ended = st.endedAt().value_or(clock.now());
  push(job.search, search::PtuSettled{ended - arrived}, job.job);
}

void Engine::rotateJob(Worker& w, const MechJob& job, Preempt& preempt) {
  const double t0 = dev_.clock->now();
  auto* base = dev_.base.get();
  if (!base) {
    // Without a base the head faces one way: the search's one view (engine.cpp asks for the
    // heading it has) needs no turn; any other heading cannot be reached.
    const double here = heading_deg_.load();
    if (std::fabs(wrap180(job.heading_deg - here)) <= 1e-6) {
      push(job.search, search::BaseRotated{here, 0.0}, job.job);
      return;
    }
    pushFault(job.search, search::Device::Base, "no robot base (drivers.base: none)", false, "no_base", job.job);
    return;
  }
  const double delta = wrap180(job.heading_deg - base->headingDeg());
  if (std::fabs(delta) > 1e-6) {
    rotate_search_ = job.search;
    if (auto r = base->rotateBy(delta); !r) {
      pushFault(job.search, search::Device::Base, r.error().message(), false, "base_error", job.job);
      return;
    }
    // The base turns whatever happens to the search: a stop does not end the wait (later jobs
    // queue behind it); shutdown does.
    for (;;) {
      w.beat();
      if (w.stopping()) return;
      auto done = base->done();
      if (!done) {
        pushFault(job.search, search::Device::Base, done.error().message(), false, "base_error", job.job);
        return;
      }
      if (done.value()) break;
      if (lockstep_) {
        dev_.clock->advance(0.005);
      } else if (!preempt.has && mech_q_.wait_dequeue_timed(preempt.job, Ms(2))) {
        preempt.has = true;
        if (preempt.job.kind == MechJob::Kind::Halt) return;
      } else if (preempt.has) {
        std::this_thread::sleep_for(Ms(2));
      }
    }
  }
  heading_deg_.store(base->headingDeg());
  if (recorder_.on())
    recorder_.baseYaw(topics::kBaseJoints, dev_.clock->now(), static_cast<std::uint32_t>(job.job), base->headingDeg());
  if (dev_.pose) {
    MutexLock lock(dev_.pose->mutex);
    dev_.pose->heading_deg = heading_deg_.load();
  }
  push(job.search, search::BaseRotated{base->headingDeg(), dev_.clock->now() - t0}, job.job);
}

void Engine::runMech(Worker& w, const MechJob& job, Preempt& preempt) {
  switch (job.kind) {
    case MechJob::Kind::Stop:
    case MechJob::Kind::Halt:
      if (dev_.ptu->state() == pantilt::PtuState::Moving) dev_.ptu->stop();
      publishPtu();
      break;
    case MechJob::Kind::Move:
      moveJob(w, job, preempt);
      break;
    case MechJob::Kind::Rotate:
      rotateJob(w, job, preempt);
      break;
  }
}

void Engine::mechLoop(Worker& w) {
  Preempt pending;
  SteadyClk::time_point last_update{};
  auto& ptu = *dev_.ptu;
  while (!w.stopping()) {
    w.beat();
    MechJob job;
    if (pending.has) {
      job = pending.job;
      pending.has = false;
    } else if (!mech_q_.wait_dequeue_timed(job, Ms(20))) {
      // Idle: keep the link and the heartbeats serviced, and the pose current.
      if (SteadyClk::now() - last_update > Ms(50)) {
        last_update = SteadyClk::now();
        if (ptu.state() != pantilt::PtuState::Unconfigured && ptu.state() != pantilt::PtuState::Fault) {
          ptu.update();
          samplePose();
        }
        publishPtu();
      }
      continue;
    }
    runMech(w, job, pending);
  }
  // Shutdown: stop, power off (brakes engage), close the link.
  ptu.stop();
  ptu.deactivate();
  ptu.cleanup();
  publishPtu();
}

// ---- verifier thread ----

void Engine::verifierLoop(Worker& w) {
  VerifyJob job;
  cv::Mat tele;
  while (!w.stopping()) {
    w.beat();
    if (verify_q_.wait_dequeue_timed(job, Ms(50))) runVerify(w, job, tele);
  }
}

void Engine::runVerify(Worker& w, const VerifyJob& job, cv::Mat& tele) {
  if (!job.verifier) return;
  verifyOne(w, job, tele);
}

// Up to job.attempts fresh telephoto frames, each exposed after the PTU settled. The frame source
// is decorated with the verifier fault kinds (verifier_faults.h) when any is configured.
bool Engine::verifyOne(Worker& w, const VerifyJob& job, cv::Mat& tele) {
  const auto t0 = SteadyClk::now();
  const auto cfg = pipelineConfig();
  const RecoveryPolicy policy(cfg->faults.recovery);
  const Ms tele_timeout(static_cast<Ms::rep>(std::lround(policy.teleFrameTimeoutS() * 1000.0)));
  auto cancelled = [&] { return job.job <= verify_cancelled_.load(std::memory_order_acquire); };
  if (cancelled()) return false;
  Demand demand(tele_demand_);
  std::uint64_t seq = 0;
  int frames = 0;
  verify::FrameSource source = [&](cv::Mat& out) {
    w.beat();
    if (cancelled()) return false;  // no more frames: the attempts stop
    std::int64_t stamp = 0;
    auto s = waitTele(w, seq, job.not_before_ns, tele, tele_timeout, &stamp);
    if (!s) return false;
    seq = *s;
    ++frames;
    out = tele;
    if (recorder_.on()) {
      pantilt::PtuPose pose;
      {
        MutexLock lock(ptu_status_mutex_);
        pose = ptu_status_.pose;
      }
      recorder_.tele(tele, dev_.clock->fromSteadyNs(stamp), static_cast<std::uint32_t>(job.move), pose.pan_deg,
                     pose.tilt_deg);
    }
    MutexLock lock(tele_mutex_);
    tele.copyTo(last_tele_);
    return true;
  };
  const auto& vf = cfg->faults;
  if (vf[FaultKind::VerifierSlow].active() || vf[FaultKind::VerifierThrows].active()) {
    const VerifierFaultHooks hooks{[this](FaultKind k) { return fire(k); }, [&](double s) { return pause(w, s); }};
    source = withVerifierFaults(std::move(source), hooks, vf[FaultKind::VerifierSlow].delay_s);
  }
  verify::AttemptsVerdict v;
  try {
    if (job.affine) {
      // A near miss's second look: one fresh frame, with affine simulation (search::Verify::affine).
      cv::Mat frame;
      if (source(frame)) {
        v.verdict = job.verifier->verifyAffine(frame, job.hint);
        v.attempts = 1;
      }
    } else {
      v = job.verifier->verifyAttempts(source, job.attempts, job.hint);
    }
  } catch (const std::exception& ex) {
    pushFault(job.search, search::Device::Verifier, std::string("verifier threw: ") + ex.what(), true,
              "verifier_throws", job.job);
    return false;
  }
  bump(counters_.verifications);
  releaseFreeMemory();
  if (frames == 0) {
    if (!cancelled() && !w.stopping())
      pushFault(job.search, search::Device::Verifier, teleError(policy.teleFrameTimeoutS()), true, "tele_timeout",
                job.job);
    return false;
  }
  search::VerdictReady ready;
  ready.is_target = v.verdict.is_target;
  ready.near_miss = v.verdict.near_miss;
  ready.inliers = v.verdict.inliers;
  ready.attempts = v.attempts;
  ready.quad = v.verdict.quad;
  ready.compute_ms = std::chrono::duration<double, std::milli>(SteadyClk::now() - t0).count();
  push(job.search, ready, job.job);
  return true;
}

}  // namespace saccade::daemon::engine
