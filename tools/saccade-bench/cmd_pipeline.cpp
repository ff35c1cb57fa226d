// saccade-bench perf pipeline: the daemon's grabber -> saliency pool -> controller pipeline (its
// frame pool, queues and threads, daemon/engine/engine_threads.cpp) with the simulated stereo camera
// delivering 2 x 640x480 at 60 frames per second; latency from a frame's capture to the object
// map's candidates on the controller thread.
#include <cstdio>
#include <fstream>
#include <memory>

#include <time.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include "bench_paths.h"
#include "camera/camera_yaml.h"
#include "config/config.h"
#include "engine/engine.h"
#include "registry.h"
#include "timing.h"

namespace saccade::bench {
namespace {

using nlohmann::json;

double loadAverage1() {
  std::ifstream f("/proc/loadavg");
  double l = -1;
  f >> l;
  return l;
}

double processCpuS() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

struct Opts {
  std::string config = bench::defaultFile("config/sim.yaml", "sim.yaml");
  double seconds = 5;
  double warmup_s = 1;
  double fps = 60;
  int workers = 0;  // 0: the configuration's threads.saliency_workers
  bool realtime = false;
  bool json = false;
  std::string rectification;  // a YAML file with camera.rectification (saccade-calib stereo -o)
  std::string record;         // record every delivered pair into this bag while it runs
};

// The measurement as JSON (--json) or as text lines.
void printPipeline(const Opts& o, const json& j, const daemon::PipelineBenchResult& r, double load_before,
                   double cpu_s) {
  if (o.json) {
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("pipeline at %.0f fps for %.1f s: %llu delivered, %llu processed, %llu drops, %.1f fps\n", o.fps,
                r.seconds, static_cast<unsigned long long>(r.delivered), static_cast<unsigned long long>(r.processed),
                static_cast<unsigned long long>(j["drops"].get<std::uint64_t>()), j["fps"].get<double>());
    std::printf(
        "grab -> candidates: p50 %.2f ms, p99 %.2f ms, max %.2f ms (queue p50 %.2f, saliency p50 %.2f, "
        "controller p50 %.2f, event hop p99 %.3f)\n",
        j["latency_p50_ms"].get<double>(), j["latency_p99_ms"].get<double>(), j["latency_max_ms"].get<double>(),
        j["queue_wait_p50_ms"].get<double>(), j["saliency_p50_ms"].get<double>(), j["controller_p50_ms"].get<double>(),
        j["event_hop_p99_ms"].get<double>());
    std::printf("load average %.2f -> %.2f, process CPU %.2f s\n", load_before, loadAverage1(), cpu_s);
    if (!o.record.empty())
      std::printf("recorded %s: %llu messages, %llu bytes, %llu dropped by the recorder%s%s\n", r.record.file.c_str(),
                  static_cast<unsigned long long>(r.record.messages), static_cast<unsigned long long>(r.record.bytes),
                  static_cast<unsigned long long>(r.record.dropped), r.record.error.empty() ? "" : ": ",
                  r.record.error.c_str());
  }
}

void perfPipeline(const Opts& o) {
  daemon::Config config;
  try {
    config = daemon::loadConfig(o.config);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "perf pipeline: %s\n", e.what());
    setExitCode(78);
    return;
  }
  if (o.workers > 0) config.threads.saliency_workers = o.workers;
  if (o.realtime) config.threads.realtime = true;
  daemon::PipelineBenchOptions bo;
  bo.seconds = o.seconds;
  bo.warmup_s = o.warmup_s;
  bo.fps = o.fps;
  if (!o.rectification.empty()) {
    try {
      const YAML::Node root = YAML::LoadFile(o.rectification);
      const YAML::Node n = root["camera"] ? root["camera"]["rectification"] : root["rectification"];
      bo.rectification = std::make_shared<const calib::StereoCalibration>(
          camera::parseRectification(n, o.rectification + ": camera.rectification"));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "perf pipeline: --rectification %s\n", e.what());
      setExitCode(78);
      return;
    }
  }
  bo.record = o.record;
  // The engine logs through spdlog; stdout is this command's (its --json).
  spdlog::set_default_logger(spdlog::stderr_logger_mt("perf-pipeline"));
  const double load_before = loadAverage1();
  const double cpu0 = processCpuS();
  auto ran = daemon::runPipelineBench(config, bo);
  if (!ran) {
    std::fprintf(stderr, "perf pipeline: %s\n", ran.error().message.c_str());
    setExitCode(66);
    return;
  }
  const daemon::PipelineBenchResult& r = ran.value();
  const double cpu_s = processCpuS() - cpu0;
  const double lost =
      static_cast<double>(r.delivered) - static_cast<double>(r.drops) - static_cast<double>(r.processed);
  json j = {{"fps_offered", o.fps},
            {"fps", static_cast<double>(r.processed) / r.seconds},
            {"seconds", r.seconds},
            {"frames_delivered", r.delivered},
            {"frames_processed", r.processed},
            {"drops", r.drops + static_cast<std::uint64_t>(lost > 0 ? lost : 0)},
            {"latency_p50_ms", percentile(r.latency_ms, 0.5)},
            {"latency_p99_ms", percentile(r.latency_ms, 0.99)},
            {"latency_max_ms", percentile(r.latency_ms, 1.0)},
            {"queue_wait_p50_ms", percentile(r.queue_ms, 0.5)},
            {"queue_wait_p99_ms", percentile(r.queue_ms, 0.99)},
            {"saliency_p50_ms", percentile(r.saliency_ms, 0.5)},
            {"saliency_p99_ms", percentile(r.saliency_ms, 0.99)},
            {"controller_p50_ms", percentile(r.controller_ms, 0.5)},
            {"controller_p99_ms", percentile(r.controller_ms, 0.99)},
            {"event_hop_p50_ms", percentile(r.hop_ms, 0.5)},
            {"event_hop_p99_ms", percentile(r.hop_ms, 0.99)},
            {"event_hop_max_ms", percentile(r.hop_ms, 1.0)},
            {"candidates_per_frame",
             r.processed ? static_cast<double>(r.candidates) / static_cast<double>(r.processed) : 0.0},
            {"saliency_workers", config.threads.saliency_workers},
            {"realtime", config.threads.realtime},
            {"image", "2 x 640x480 BGR (scene's wide stereo pair)"},
            {"rectified", static_cast<bool>(bo.rectification)},
            {"process_cpu_s", cpu_s},
            {"load_average_1min", {load_before, loadAverage1()}},
            {"config", o.config}};
  if (!o.record.empty()) {
    j["record"] = r.record.toJson();
    j["record"]["recorder_cpu_note"] = "process_cpu_s includes the recorder thread";
  }
  printPipeline(o, j, r, load_before, cpu_s);
  setExitCode(!o.record.empty() && !r.record.error.empty() ? 74 : 0);
}

const Registrar perf_pipeline{
    {"perf", "pipeline", "the daemon's grab -> saliency pool -> controller pipeline at 60 fps: drops, latency, fps",
     [](CLI::App& sub) {
       auto o = std::make_shared<Opts>();
       sub.add_option("--config", o->config, "saccaded configuration (its sim.scene, saliency:, attention:, threads:)");
       sub.add_option("--seconds", o->seconds, "measured seconds")->check(CLI::Range(0.5, 3600.0));
       sub.add_option("--warmup", o->warmup_s, "seconds before the measured window")->check(CLI::Range(0.0, 60.0));
       sub.add_option("--fps", o->fps, "stereo frames per second from the simulated cameras")
           ->check(CLI::Range(1.0, 1000.0));
       sub.add_option("--workers", o->workers, "saliency workers (default: threads.saliency_workers)")
           ->check(CLI::Range(0, 16));
       sub.add_flag("--realtime", o->realtime,
                    "threads.realtime: SCHED_FIFO with the priorities of daemon/runtime/threads.h");
       sub.add_option("--rectification", o->rectification,
                      "rectify every pair with this camera.rectification (saccade-calib stereo's -o file)");
       sub.add_flag("--json", o->json, "print one JSON object");
       sub.add_option("--record", o->record,
                      "record every delivered pair into this ROS bag while it runs (the recorder's cost)");
       sub.callback([o] { perfPipeline(*o); });
     }}};

}  // namespace
}  // namespace saccade::bench
