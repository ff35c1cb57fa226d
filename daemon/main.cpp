// saccaded: loads the configuration, starts the threads of threads.h in dependency order, opens
// the control socket last, sends READY=1, then supervises heartbeats (WATCHDOG=1) and signals in
// the main thread; shuts down in reverse. Exit codes follow sysexits.h.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <string>

#include <grp.h>
#include <malloc.h>
#include <signal.h>
#include <sysexits.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include "attention/strategy.h"
#include "common/mutex.h"
#include "common/printable.h"
#include "config/config.h"
#include "config/config_json.h"
#include "control/control_server.h"
#include "control/controller.h"
#include "engine_factory.h"
#include "notify.h"
#include "output/logging.h"
#include "runtime/threads.h"
#include "runtime/workers.h"
#include "startup_check.h"

#ifndef SACCADE_VERSION
#define SACCADE_VERSION "0"
#endif
#ifndef SACCADE_DEFAULT_CONFIG
#define SACCADE_DEFAULT_CONFIG "/etc/saccade/saccaded.yaml"
#endif

namespace saccade::daemon {
namespace {

using Clock = std::chrono::steady_clock;

// The configuration the `config` command reports; replaced on SIGHUP.
class ConfigStore {
 public:
  explicit ConfigStore(Config c) : current_(std::make_shared<const Config>(std::move(c))) {}
  std::shared_ptr<const Config> get() const {
    MutexLock lock(mutex_);
    return current_;
  }
  void set(std::shared_ptr<const Config> c) {
    MutexLock lock(mutex_);
    current_ = std::move(c);
  }

 private:
  mutable saccade::Mutex mutex_;
  std::shared_ptr<const Config> current_ SACCADE_GUARDED_BY(mutex_);
};

gid_t lookupGroup(const std::string& name) {
  if (name.empty()) return static_cast<gid_t>(-1);
  std::vector<char> buf(16384);
  group gr{};
  group* found = nullptr;
  if (getgrnam_r(name.c_str(), &gr, buf.data(), buf.size(), &found) != 0 || !found) {
    spdlog::warn("control.group '{}' does not exist; only root and the daemon's own user may change anything", name);
    return static_cast<gid_t>(-1);
  }
  return gr.gr_gid;
}

std::string defaultConfigPath() {
  if (std::filesystem::exists(SACCADE_DEFAULT_CONFIG)) return SACCADE_DEFAULT_CONFIG;
#ifdef SACCADE_SOURCE_CONFIG
  if (std::filesystem::exists(SACCADE_SOURCE_CONFIG)) return SACCADE_SOURCE_CONFIG;
#endif
  return SACCADE_DEFAULT_CONFIG;
}

void reload(const std::string& path, ConfigStore& store, Controller& controller) {
  notify::reloading();
  Config next;
  try {
    next = loadConfig(path);
    if (const std::string err = controlGroupError(next.control); !err.empty()) throw ConfigError(err);
  } catch (const ConfigError& e) {
    spdlog::error("SIGHUP: configuration not reloaded: {}", e.what());
    notify::reloaded("running; reload failed: " + std::string(e.what()));
    return;
  }
  const auto running = store.get();
  const std::string unsafe = unsafeReloadDifferences(*running, next);
  if (!unsafe.empty()) spdlog::warn("SIGHUP: changes to {} need a restart and are ignored", unsafe);
  // Keep what cannot change at runtime (the schema's restart keys), take the rest.
  const Config applied = reloadedConfig(*running, next);
  logging::setLevel(applied.logging.level);
  auto shared = std::make_shared<const Config>(applied);
  store.set(shared);
  if (!controller.inbox().push(
          Lifecycle{Lifecycle::Kind::Reloaded, unsafe.empty() ? "" : "restart needed for " + unsafe, shared}))
    spdlog::warn("SIGHUP: controller queue full; it keeps the old configuration");
  spdlog::info("configuration reloaded from {}", path);
  notify::reloaded("running; configuration reloaded");
}

// What the command line asks for.
struct CommandLine {
  std::string config_path = defaultConfigPath();
  std::string socket_override;
  bool check_only = false;
  std::string search_sample;
  int search_count = 0;
  std::string search_strategy;
  bool exit_when_done = false;
  std::string output_dir;
  bool print_version = false;
};

// -1 to go on, else the exit code (--help, --version, a bad option).
int parseCommandLine(int argc, char** argv, CommandLine& cl) {
  CLI::App app{"saccaded: active multi-focal vision search daemon"};
  app.add_option("-c,--config", cl.config_path, "configuration file (YAML)");
  app.add_option("--socket", cl.socket_override, "control socket path (overrides control.socket)");
  app.add_flag("--check-config", cl.check_only, "validate the configuration and exit (0 good, 78 bad)");
  app.add_flag("--version", cl.print_version, "print the version and exit");
  app.add_option("--search", cl.search_sample,
                 "start a search at once for this sample image ('scene': the scene's sample)");
  app.add_option("--count", cl.search_count, "objects to find with --search (default: the scene's targets)")
      ->check(CLI::Range(0, 1000));
  app.add_option("--strategy", cl.search_strategy, "strategy for --search (default search.strategy)")
      ->check(CLI::IsMember(attention::strategyNames()));
  app.add_flag("--exit-when-done", cl.exit_when_done, "exit with a summary when the search ends");
  app.add_option("--output", cl.output_dir, "write the pictures of the search here when it ends");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? EX_OK : EX_USAGE;
  }
  if (cl.print_version) {
    std::printf("saccaded %s (protocol 1)\n", SACCADE_VERSION);
    return EX_OK;
  }
  return -1;
}

// --check-config: every check start-up runs before it opens a device.
int checkOnly(const Config& config, const std::string& path) {
  // Every check start-up runs before it opens a device (issue 18: an empty file, a socket path
  // too long to bind and a scene that is no scene passed here, then start-up refused them;
  // issue 16: a scene image missing under partly simulated drivers or mock hardware). What the
  // engine logs while it is built goes to stderr: stdout is the verdict's (issue 29).
  spdlog::set_default_logger(spdlog::stderr_logger_mt("check-config"));
  if (const Status checked = checkStartup(config); !checked) {
    std::fprintf(stderr, "saccaded: bad configuration: %s\n", checked.error().message.c_str());
    return kExitConfig;
  }
  std::printf("%s: configuration is valid\n", path.c_str());
  return EX_OK;
}

// SIGTERM, SIGINT and SIGHUP blocked in every thread (they inherit the mask), taken by the main
// thread with sigtimedwait; SIGPIPE ignored.
sigset_t blockSignals() {
  sigset_t signals;
  sigemptyset(&signals);
  for (int s : {SIGTERM, SIGINT, SIGHUP}) sigaddset(&signals, s);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  ::signal(SIGPIPE, SIG_IGN);
  return signals;
}

// --search: the same path as a client's request, from a client id no connection has.
void searchFromCommandLine(const CommandLine& cl, Controller& controller) {
  if (cl.search_sample.empty()) return;
  nlohmann::json body = {{"v", 1}, {"cmd", "search"}, {"count", cl.search_count}};
  body["sample"] = cl.search_sample == "scene" ? std::string() : std::filesystem::absolute(cl.search_sample).string();
  if (!cl.search_strategy.empty()) body["strategy"] = cl.search_strategy;
  protocol::Request r{protocol::Command::Search, nullptr, body};
  ControlRequest cr{~std::uint64_t{0}, 0, std::move(r), true};
  cr.uid = ::geteuid();
  cr.gid = ::getegid();
  if (!controller.inbox().push(std::move(cr))) spdlog::error("--search: controller queue full");
}

// The main thread until a signal or --exit-when-done: WATCHDOG=1 only while every heartbeat is
// fresh, SIGHUP reloads. The exit code.
int supervise(const CommandLine& cl, const sigset_t& signals, const Config& config, ThreadGroup& threads,
              ConfigStore& store, Controller& controller) {
  const auto wd = notify::watchdogInterval();
  const auto heartbeat_timeout = std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::duration<double>(config.threads.heartbeat_timeout_s));
  auto tick = std::chrono::milliseconds(200);
  if (wd.count() > 0) tick = std::min(tick, std::chrono::duration_cast<std::chrono::milliseconds>(wd / 4));
  if (tick.count() < 10) tick = std::chrono::milliseconds(10);
  bool stale_reported = false;
  int exit_code = EX_OK;
  for (;;) {
    timespec ts{static_cast<time_t>(tick.count() / 1000), static_cast<long>((tick.count() % 1000) * 1000000)};
    const int sig = sigtimedwait(&signals, nullptr, &ts);
    if (sig == SIGTERM || sig == SIGINT) {
      spdlog::info("{}: stopping", sig == SIGTERM ? "SIGTERM" : "SIGINT");
      break;
    }
    if (sig == SIGHUP) reload(cl.config_path, store, controller);
    if (cl.exit_when_done && controller.searchEnded()) {
      auto [result, state] = controller.lastResult();
      std::printf("%s\n", result.dump(2).c_str());
      spdlog::info("search ended ({}); exiting (--exit-when-done)", state);
      if (state == "failed") exit_code = EX_SOFTWARE;
      // --output asked for the pictures: a run that could not write them did not do its job
      // (a full disk once exited 0 here, issue 18).
      else if (result.contains("pictures_error"))
        exit_code = EX_CANTCREAT;
      break;
    }

    const auto stale = threads.stale(heartbeat_timeout);
    if (stale.empty()) {
      if (wd.count() > 0) notify::watchdog();
      if (stale_reported) spdlog::info("all thread heartbeats are fresh again");
      stale_reported = false;
    } else if (!stale_reported) {
      std::string names;
      for (const auto& n : stale) names += (names.empty() ? "" : ", ") + n;
      logging::event("fault", "thread heartbeat stale: " + names + "; withholding WATCHDOG=1", {{"threads", names}},
                     logging::Level::Error);
      stale_reported = true;
    }
  }
  return exit_code;
}

int run(int argc, char** argv) {
  CommandLine cl;
  if (int rc = parseCommandLine(argc, argv, cl); rc >= 0) return rc;

  Config config;
  try {
    config = loadConfig(cl.config_path);
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "saccaded: bad configuration: %s\n", e.what());
    return kExitConfig;
  }
  if (const std::string err = controlGroupError(config.control); !err.empty()) {
    std::fprintf(stderr, "saccaded: bad configuration: %s\n", err.c_str());
    return kExitConfig;
  }
  if (!cl.socket_override.empty()) config.control.socket = cl.socket_override;
  if (cl.check_only) return checkOnly(config, cl.config_path);

  // Before any thread: each thread that allocates would otherwise get a malloc arena of its own
  // (up to 8 per CPU), each holding the high-water mark of its SIFT scratch (docs/results.md, Soak).
  // MALLOC_ARENA_MAX in the environment wins.
  const bool arenas_set = config.threads.malloc_arenas > 0 && std::getenv("MALLOC_ARENA_MAX") == nullptr &&
                          ::mallopt(M_ARENA_MAX, config.threads.malloc_arenas) == 1;

  // OpenCV's own pixel limit, a second guard behind verify.max_sample_pixels (issue 27), read by
  // OpenCV at its first decode, before any thread; at least 8K UHD, so camera frames still decode.
  // OPENCV_IO_MAX_IMAGE_PIXELS in the environment wins.
  ::setenv("OPENCV_IO_MAX_IMAGE_PIXELS",
           std::to_string(std::max<long long>(config.verify.max_sample_pixels, 7680LL * 4320)).c_str(), 0);

  sigset_t signals = blockSignals();

  logging::setup(config.logging);
  spdlog::info("saccaded {} starting with {}", SACCADE_VERSION, config.path);
  if (arenas_set) spdlog::debug("malloc: at most {} arenas (threads.malloc_arenas)", config.threads.malloc_arenas);
  ConfigStore store(config);
  const gid_t group = lookupGroup(config.control.group);

  // Devices first: READY=1 means they are open.
  Counters counters;
  auto made = makeEngine(config, counters);
  if (!made) {
    spdlog::error("cannot open the devices: {}", made.error().message);
    notify::status("failed: " + made.error().message);
    logging::shutdown();
    return EX_UNAVAILABLE;
  }
  std::unique_ptr<SearchEngine> engine = std::move(made).value();
  if (!engine) spdlog::warn("no search engine built in: `search` will answer no_engine");

  // Replies to every client's quota of requests fit beside the events.
  SpscQueue<ServerMessage> outbox(static_cast<std::size_t>(
      threadSpec("control").queue_depth + config.control.max_clients * config.control.max_requests_per_client));
  ThreadGroup threads({config.threads.realtime, config.threads.cpus, config.debug.hang_thread,
                       config.debug.hang_after_s, config.threads.compute_nice});
  ControlServer* server_ptr = nullptr;
  Controller controller(config, counters, outbox,
                        Controller::Hooks{[&server_ptr] {
                                            if (server_ptr) server_ptr->wake();
                                          },
                                          [&threads] {
                                            nlohmann::json j = nlohmann::json::object();
                                            for (const auto& [name, age_ms] : threads.ages())
                                              j[name] = {{"heartbeat_age_ms", age_ms}};
                                            return j;
                                          }},
                        std::move(engine));
  controller.start();
  // The live stream (docs/live-view.md): the controller offers, the live thread encodes, the
  // server sends.
  LiveStream live(liveEncoder(), [&server_ptr] {
    if (server_ptr) server_ptr->wake();
  });
  controller.setLive(&live);
  if (!cl.output_dir.empty()) controller.setPicturesDir(std::filesystem::absolute(cl.output_dir).string());

  auto listener = openListener(config.control, group);
  if (!listener) {
    spdlog::error("control socket: {}", listener.error().message);
    notify::status("failed: " + listener.error().message);
    logging::shutdown();
    return EX_CANTCREAT;
  }
  ControlServer server(config.control, listener.value(), group, counters, controller.inbox(), outbox,
                       [&store] { return toJson(*store.get()); });
  server_ptr = &server;
  server.setLive(&live);

  threads.start("controller", threadSpec("controller").priority, [&controller](Worker& w) { controller.run(w); });
  controller.startEngineThreads(threads);
  threads.start("live", threadSpec("live").priority, [&live](Worker& w) { live.run(w); });
  // The control server starts last, as chrony opens its command socket last.
  threads.start("control", threadSpec("control").priority, [&server](Worker& w) { server.run(w); });

  spdlog::info("ready: control socket {}{}", config.control.socket, listener->from_systemd ? " (from systemd)" : "");
  notify::ready("idle");

  searchFromCommandLine(cl, controller);

  const int exit_code = supervise(cl, signals, config, threads, store, controller);

  // Shutdown in reverse: stop the search and the PTU, then the threads, then the log.
  notify::stopping();
  controller.inbox().push(Lifecycle{Lifecycle::Kind::Shutdown, "signal", nullptr});
  const auto deadline = Clock::now() + std::chrono::milliseconds(800);
  while (!controller.halted() && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  if (!controller.halted()) spdlog::warn("controller did not confirm the halt in time");
  threads.requestStop();
  threads.join();
  spdlog::info("saccaded stopped");
  logging::shutdown();
  return exit_code;
}

}  // namespace
}  // namespace saccade::daemon

int main(int argc, char** argv) { return saccade::daemon::run(argc, argv); }
