// The one engine's pipeline benchmark (saccade-bench perf pipeline): the engine's grab -> saliency
// pool -> controller edge with the stereo camera free-running at o.fps: the same frame pool,
// queues, saliency workers (saliencyLoop) and threads; a controller thread woken as saccaded's
// controller is computes the object map's candidates from every MapsReady.
#include <algorithm>
#include <thread>

#include "attention/object_map.h"
#include "camera/rectifier.h"
#include "engine/engine_impl.h"
#include "engine/engine_params.h"
#include "runtime/threads.h"
#include "runtime/workers.h"
#include "sim/world.h"

namespace saccade::daemon::engine {

namespace {

std::int64_t ns(SteadyClk::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

SteadyClk::duration seconds(double s) {
  return std::chrono::duration_cast<SteadyClk::duration>(std::chrono::duration<double>(s));
}

}  // namespace

// What the bench's grab and controller threads share.
struct Engine::BenchRun {
  static constexpr int kFrames = 8;
  std::vector<std::pair<cv::Mat, cv::Mat>> frames{kFrames};
  SteadyClk::time_point t_start, t_measure, t_end;
  SteadyClk::duration period;
  std::atomic<std::uint64_t> delivered{0}, delivered_measured{0}, drops_measured{0};
  std::atomic<bool> finished{false};
  MpscInbox<int> wakes{256};
  std::unique_ptr<camera::StereoRectifier> rectifier;  // PipelineBenchOptions::rectification
};

// The camera: a pair every period into pool frames stamped with its capture time; a pair taken a
// whole period late or more was replaced by the camera's newer ones (drops).
void Engine::benchGrab(Worker& w, BenchRun& b) {
  std::uint64_t i = 0;
  auto drop = [&](bool measured, std::uint64_t n) {
    if (measured) b.drops_measured.fetch_add(n, std::memory_order_relaxed);
  };
  while (!w.stopping()) {
    auto due = b.t_start + b.period * static_cast<long>(i);
    if (due >= b.t_end) break;
    while (!w.stopping() && SteadyClk::now() < due) {
      w.beat();
      std::this_thread::sleep_until(std::min(due, SteadyClk::now() + Ms(20)));
    }
    const bool measured = due >= b.t_measure;
    const auto latest = static_cast<std::uint64_t>((SteadyClk::now() - b.t_start) / b.period);
    if (latest > i) {
      drop(measured, latest - i);
      b.delivered.fetch_add(latest - i, std::memory_order_relaxed);
      if (measured) b.delivered_measured.fetch_add(latest - i, std::memory_order_relaxed);
      i = latest;
      due = b.t_start + b.period * static_cast<long>(i);
    }
    b.delivered.fetch_add(1, std::memory_order_relaxed);
    if (measured) b.delivered_measured.fetch_add(1, std::memory_order_relaxed);
    const auto& f = b.frames[i % BenchRun::kFrames];
    ++i;
    FrameHandle l = pool_->acquire(), r = pool_->acquire();
    if (!l.valid() || !r.valid()) {
      pool_->release(l);
      pool_->release(r);
      bump(counters_.frames_dropped);
      drop(measured, 1);
      continue;
    }
    if (b.rectifier) {  // into the pool frames, as the StereoGrabber does
      b.rectifier->apply(0, f.first, pool_->at(l));
      b.rectifier->apply(1, f.second, pool_->at(r));
    } else {
      f.first.copyTo(pool_->at(l));
      f.second.copyTo(pool_->at(r));
    }
    l.sequence = r.sequence = i;
    l.stamp_ns = r.stamp_ns = ns(due);
    bump(counters_.frames_grabbed);
    // As grabFor() does in saccaded: a copy for the recorder thread, never a wait.
    if (recorder_.on())
      recorder_.wide(pool_->at(l), pool_->at(r), static_cast<double>(ns(due)) * 1e-9, static_cast<std::uint32_t>(i),
                     0.0);
    if (!saliency_q_.push(SaliencyJob{search_id_, l, r, 0.0, saliency::Weights{}, nullptr})) {
      pool_->release(l);
      pool_->release(r);
      bump(counters_.frames_dropped);
      drop(measured, 1);
    }
  }
}

// The controller: woken through an inbox of its own as saccaded's controller is
// (EngineSink::wake), it drains the events, computes the candidates from every map, and measures
// latency from the frame's capture and each event's hop.
void Engine::benchController(Worker& w, BenchRun& b, PipelineBenchResult& res) {
  attention::ObjectMap object_map(config_.search.params.attention);
  EngineEvent e;
  const std::int64_t measure_ns = ns(b.t_measure);
  const auto t_drain = b.t_end + Ms(500);
  int wake = 0;
  while (!w.stopping() && SteadyClk::now() < t_drain) {
    w.beat();
    if (!events_.pop(e, Ms(0))) {
      if (SteadyClk::now() > b.t_end && pool_->inUse() == 0) break;
      b.wakes.pop(wake, Ms(20));
      continue;
    }
    const std::int64_t hand_ns = steadyNowNs();
    const auto* m = e.event ? std::get_if<search::MapsReady>(&*e.event) : nullptr;
    if (!m || !m->maps) continue;
    object_map.setSaliency(*m->maps);
    const auto candidates = object_map.allCandidates();
    const std::int64_t done_ns = steadyNowNs();
    if (e.grab_ns < measure_ns) continue;
    res.hop_ms.push_back(static_cast<double>(hand_ns - e.posted_ns) * 1e-6);
    res.latency_ms.push_back(static_cast<double>(done_ns - e.grab_ns) * 1e-6);
    res.queue_ms.push_back(static_cast<double>(e.saliency_start_ns - e.grab_ns) * 1e-6);
    res.saliency_ms.push_back(static_cast<double>(e.saliency_end_ns - e.saliency_start_ns) * 1e-6);
    res.controller_ms.push_back(static_cast<double>(done_ns - e.saliency_end_ns) * 1e-6);
    res.candidates += static_cast<int>(candidates.size());
    ++res.processed;
  }
  b.finished.store(true, std::memory_order_release);
}

PipelineBenchResult Engine::runPipeline(const PipelineBenchOptions& o) {
  // The simulated camera's frames are rendered before the clock starts: a real camera's
  // exposure and transfer cost the host nothing; delivery is a copy into a pool frame.
  BenchRun b;
  for (int i = 0; i < BenchRun::kFrames; ++i) {
    auto& f = b.frames[static_cast<std::size_t>(i)];
    std::int64_t stamp_ns = 0;
    (void)dev_.wide->grab(f.first, f.second, stamp_ns, 0.0, Ms(1000));  // the simulated camera always delivers
  }
  if (o.rectification) b.rectifier = std::make_unique<camera::StereoRectifier>(*o.rectification);
  PipelineBenchResult res;
  b.period = seconds(1.0 / o.fps);
  b.t_start = SteadyClk::now() + Ms(200);
  b.t_measure = b.t_start + seconds(o.warmup_s);
  b.t_end = b.t_measure + seconds(o.seconds);
  bench_drops_.store(0);
  if (!o.record.empty()) {
    RecordTarget t;
    t.path = t.shown = o.record;
    if (auto e = recorder_.start(std::move(t)); !e.empty()) res.record.error = e;
  }
  sink_.wake = [&b] { b.wakes.push(1); };  // b outlives the threads
  {
    ThreadGroup threads({config_.threads.realtime, config_.threads.cpus, "", 0});
    for (int i = 0; i < config_.threads.saliency_workers; ++i)
      threads.start("saliency-" + std::to_string(i), threadSpec("saliency").priority,
                    [this](Worker& w) { saliencyLoop(w); });
    threads.start("grab", threadSpec("grab").priority, [&](Worker& w) { benchGrab(w, b); });
    threads.start("controller", threadSpec("controller").priority, [&](Worker& w) { benchController(w, b, res); });
    while (!b.finished.load(std::memory_order_acquire)) std::this_thread::sleep_for(Ms(20));
    threads.requestStop();
  }
  sink_.wake = nullptr;
  if (recorder_.on()) res.record = recorder_.stop();
  res.delivered = b.delivered_measured.load();
  res.drops = b.drops_measured.load() + bench_drops_.load();
  res.seconds = o.seconds;
  return res;
}

}  // namespace saccade::daemon::engine
