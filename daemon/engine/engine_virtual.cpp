// The one engine in lockstep (saccade-bench search and experiment): the same controller, the same
// jobs and the same devices as saccaded's, but every job the pipeline threads would run runs on
// the caller's thread, one at a time, and the simulated world's clock is virtual: each device
// advances it by what it models (a move's profile, the stabilisation wait, a 30 fps telephoto
// frame, a base turn). Nothing depends on how fast this machine computes, so a configuration,
// scene and seed give the same fixations on every run.
#include <chrono>

#include <spdlog/spdlog.h>

#include "engine/engine_impl.h"
#include "engine/engine_params.h"
#include "runtime/workers.h"
#include "sim/world.h"

namespace saccade::daemon::engine {

VirtualSearchResult Engine::runVirtual(const VirtualSearchOptions& o) {
  const auto wall0 = SteadyClk::now();
  VirtualSearchResult res;
  res.targets = o.count > 0 ? o.count : scene_targets_;
  if (!lockstep_ || !dev_.head->task()) {
    res.error = "internal: runVirtual needs an engine on a virtual clock over the simulated world or a recording";
    return res;
  }
  SearchRequest r;
  r.count = res.targets;
  r.strategy = o.strategy;
  r.views = o.views > 0 ? o.views : static_cast<int>(scene_views_.size());
  std::string sample;
  if (Status st = check(r, sample); !st) {
    res.error = st.error().message;
    return res;
  }
  const PreparedSample prepared = prepareSample(config_, sample, -1, sampleIsGrey(sample));
  if (Status st = start(r, prepared); !st) {
    res.error = st.error().message;
    return res;
  }
  res.strategy = log_.request().value("strategy", "");

  std::atomic<bool> stop{false};
  Worker w("lockstep", stop);
  saliency::SaliencyEngine maps(saliency_params_);
  std::int64_t delivered = 0;
  Preempt preempt;
  cv::Mat tele;
  std::size_t judged = 0;
  int view = machine_->view(), shown_view = -1;
  auto viewDone = [&](int v) {
    if (o.on_view_done && v == shown_view) o.on_view_done(v, last_view_, *machine_, log_.fixations());
  };
  for (;;) {
    bool ran = false;
    if (GrabJob g; grab_q_.try_dequeue(g)) {
      grabFor(w, g, delivered);
      ran = true;
    }
    if (SaliencyJob j; saliency_q_.pop(j, Ms(0))) {
      computeMaps(maps, j);
      ran = true;
    }
    MechJob m;
    if (preempt.has || mech_q_.try_dequeue(m)) {
      if (preempt.has) {
        m = preempt.job;
        preempt.has = false;
      }
      runMech(w, m, preempt);
      ran = true;
    }
    if (VerifyJob v; verify_q_.try_dequeue(v)) {
      runVerify(w, v, tele);
      ran = true;
    }
    const std::size_t events_before = hops_;
    const uchar* view_before = last_view_.data;
    poll();
    if (last_view_.data != view_before) shown_view = machine_->view();
    const auto& log = log_.fixations();
    for (; judged < log.size(); ++judged) {
      if (o.on_fixation) {
        MutexLock lock(tele_mutex_);
        o.on_fixation(log[judged], last_tele_);
      }
    }
    if (machine_->view() != view) {
      viewDone(view);
      view = machine_->view();
    }
    if (!active()) break;
    if (!ran && hops_ == events_before) {
      // Every job has run and no event is left: the machine waits for something no device will
      // send (a bug, not a device fault).
      res.error = std::string("lockstep: the search stuck in state ") + search::toString(machine_->state());
      break;
    }
  }
  viewDone(view);
  const auto& st = machine_->stats();
  res.stats = st;
  res.end_reason = search::toString(machine_->endReason());
  res.last_fault = machine_->lastFault();
  res.log = log_.fixations();
  res.found_true = log_.foundTrue();
  res.false_positives = log_.falsePositives();
  res.wall_s = std::chrono::duration<double>(SteadyClk::now() - wall0).count();
  return res;
}

}  // namespace saccade::daemon::engine

namespace saccade::daemon {

VirtualSearchResult runVirtualSearch(const Config& config, const VirtualSearchOptions& options) {
  Counters counters;
  engine::Engine engine(config, counters, true);
  VirtualSearchResult res;
  if (Status opened = engine.open(); !opened) {
    res.error = opened.error().message;
    return res;
  }
  EngineSink sink;
  // Faults are shown (a replay's "no frame recorded at ..." is one); the rest is the debug log.
  sink.event = [](const std::string& kind, const nlohmann::json&, const std::string& line) {
    if (kind == "fault")
      spdlog::warn("{}", line);
    else
      spdlog::debug("{}", line);
  };
  sink.state = [](const std::string&, const std::string&) {};
  engine.attach(std::move(sink));
  if (!options.record.empty()) {
    if (Status st = engine.recordLossless(options.record); !st) {
      res.error = st.error().message;
      return res;
    }
  }
  res = engine.runVirtual(options);
  if (!options.record.empty()) {
    // The bag's own write error (recordStop's io_error) is named by the path it was given.
    if (Status st = engine.recordStop(res.record); !st && st.error().code != ErrorCode::IoError && res.error.empty())
      res.error = st.error().message;
    if (!res.record.error.empty() && res.error.empty())
      res.error = "recording " + options.record + ": " + res.record.error;
  }
  return res;
}

}  // namespace saccade::daemon
