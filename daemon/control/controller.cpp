// The controller thread.
#include "control/controller.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <future>
#include <system_error>

#include <unistd.h>

#include <spdlog/spdlog.h>

#include "common/printable.h"
#include "engine/engine_params.h"
#include "notify.h"
#include "output/logging.h"
#include "output/metrics.h"
#include "runtime/threads.h"
#include "runtime/workers.h"

namespace saccade::daemon {

using nlohmann::json;
using protocol::Command;
using protocol::ErrorCode;
namespace sal = saccade::saliency;

Controller::Controller(const Config& config, Counters& counters, SpscQueue<ServerMessage>& outbox, Hooks hooks,
                       std::unique_ptr<SearchEngine> engine)
    : config_(config),
      counters_(counters),
      outbox_(outbox),
      hooks_(std::move(hooks)),
      engine_(std::move(engine)),
      // Room for every client's quota of requests and the lifecycle messages: a full inbox can
      // only come from a stalled controller, never from one client's burst (issue 18).
      inbox_(static_cast<unsigned>(std::max(threadSpec("controller").queue_depth,
                                            config.control.max_clients * config.control.max_requests_per_client + 16))),
      started_(std::chrono::steady_clock::now()) {}

struct Controller::PendingStart {
  ControlRequest request;
  SearchRequest search;
  std::string sample;
  std::future<PreparedSample> prepared;
  std::chrono::steady_clock::time_point since;
  bool stopped = false;  // a stop came while the sample was being prepared
  // The sample-prep thread (threads.h) and its group: finished when the preparation is taken or
  // dropped, so that it is watched while it runs and never outlives the request.
  ThreadGroup* group = nullptr;
  Worker* worker = nullptr;
  ~PendingStart() {
    if (worker) group->finish(*worker);
  }
};

ThreadGroup& Controller::threads() {
  if (!threads_) {
    own_threads_ = std::make_unique<ThreadGroup>(ThreadGroup::Options{});
    threads_ = own_threads_.get();
  }
  return *threads_;
}

// Waits for a sample still being prepared (a bounded SIFT run) before the engine goes.
Controller::~Controller() {
  // First: its thread pushes a Wake into inbox_, which is destroyed before pending_ would be.
  pending_.reset();
}

// One inbox: control requests, lifecycle, and wakes from the engine's threads and the sample
// preparation. The timeout is only the tick of the engine's stage deadlines and the heartbeat.
void Controller::run(Worker& w) {
  ControllerEvent ev;
  while (!w.stopping()) {
    w.beat();
    if (inbox_.pop(ev, std::chrono::milliseconds(50))) {
      std::visit([this](auto& e) { handle(e); }, ev);
      ev = ControllerEvent{};
    }
    if (pending_ && pending_->prepared.wait_for(std::chrono::seconds(0)) == std::future_status::ready) finishStart();
    if (engine_ && !halted()) engine_->poll();
    writeMetrics();
    offerLive();
  }
}

// The live stream: copies only (tens of microseconds); the encoding is the live thread's.
void Controller::offerLive() {
  if (!live_ || !engine_ || !live_->due(std::chrono::steady_clock::now())) return;
  LiveFrame f;
  if (!engine_->liveFrame(f)) return;
  f.meta["state"] = state_;
  f.meta["detail"] = state_detail_;
  live_->offer(std::move(f));
}

// metrics.textfile: the Prometheus text rewritten (temporary file, then rename) every
// metrics.interval_s. A failure is logged when it first happens or changes, never fatal.
void Controller::writeMetrics() {
  if (config_.metrics.textfile.empty()) return;
  const auto now = std::chrono::steady_clock::now();
  if (now < next_metrics_) return;
  next_metrics_ = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(config_.metrics.interval_s));
  const std::string err = metrics::writeTextfile(config_.metrics.textfile, metrics::fromStatus(statusJson()));
  if (!err.empty() && err != metrics_error_)
    spdlog::warn("metrics.textfile: {}; trying again every {:g} s", err, config_.metrics.interval_s);
  if (err.empty() && !metrics_error_.empty())
    spdlog::info("metrics.textfile: {} written again", config_.metrics.textfile);
  metrics_error_ = err;
}

void Controller::finishStart() {
  std::unique_ptr<PendingStart> p = std::move(pending_);
  PreparedSample prepared;
  try {
    prepared = p->prepared.get();
  } catch (const std::exception& e) {
    prepared.error = "sample " + p->sample + ": " + e.what();
  }
  const json& id = p->request.request.id;
  if (prepared.error.empty()) spdlog::info("sample {}: prepared in {:.0f} ms", p->sample, prepared.ms);
  const double waited_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - p->since).count();
  const bool from_server = p->request.client != ~std::uint64_t{0};  // not saccaded --search, which waits
  if (from_server && waited_s > config_.control.search_reply_timeout_s) {
    // The server has answered the client `timeout`: a search it was told had failed must not run.
    emit("fault", {{"sample", p->sample}, {"prepare_s", waited_s}},
         fmt::format("sample {}: prepared after {:.1f} s, past control.search_reply_timeout_s ({:g} s); the search "
                     "was answered timeout and does not start",
                     p->sample, waited_s, config_.control.search_reply_timeout_s),
         true);
    return;
  }
  if (p->stopped || halted()) {
    reply(p->request, protocol::errorReply(id, ErrorCode::InvalidState,
                                           std::string(halted() ? "the daemon is shutting down" : "stopped") +
                                               " before the search started (while its sample was being prepared)"));
    return;
  }
  if (Status started = engine_->start(p->search, prepared); !started) {
    reply(p->request, protocol::errorReply(id, started.error()));
    return;
  }
  const SearchRequest& s = p->search;
  reply(
      p->request,
      protocol::okReply(
          id,
          {{"started", true}, {"sample", s.sample}, {"count", s.count}, {"strategy", s.strategy}, {"views", s.views}}));
}

void Controller::reply(const ControlRequest& r, std::string line) {
  if (r.client == ~std::uint64_t{0}) {
    // saccaded --search: no connection to answer; a refusal ends the run.
    auto j = json::parse(line, nullptr, false);
    if (j.is_object() && !j.value("ok", false)) {
      spdlog::error("--search refused: {}", j["error"].value("message", line));
      MutexLock lock(result_mutex_);
      last_result_ = j;
      last_state_ = "failed";
      ended_.store(true, std::memory_order_release);
    }
    return;
  }
  if (!outbox_.try_enqueue(ServerMessage{r.client, r.seq, std::move(line)})) {
    bump(counters_.outbox_full);  // the server answers the client with a timeout instead
    return;
  }
  if (hooks_.wake_server) hooks_.wake_server();
}

// A device fault is never logged at info: a fault that ends the search (or the machine's own
// fault event) at error, one that was retried, skipped or survived at warning.
void Controller::emit(const std::string& kind, json fields, const std::string& line, bool warning) {
  logging::Level level = warning ? logging::Level::Warning : logging::Level::Info;
  if (kind == "fault" && !warning)
    level = fields.value("action", "fault") == "fault" ? logging::Level::Error : logging::Level::Warning;
  emit(kind, std::move(fields), line, level);
}

void Controller::emit(const std::string& kind, json fields, const std::string& line, logging::Level level) {
  // Journal first (every scalar field becomes SACCADE_<KEY>): the record exists even when no
  // watcher is connected.
  std::vector<logging::Field> journal;
  for (auto it = fields.begin(); it != fields.end(); ++it) {
    if (it.value().is_string())
      journal.emplace_back(it.key(), it.value().get<std::string>());
    else if (it.value().is_primitive() && !it.value().is_null())
      journal.emplace_back(it.key(), it.value().dump());
  }
  logging::event(kind, line, journal, level);
  fields["v"] = protocol::kVersion;
  fields["event"] = kind;
  fields["seq"] = ++event_seq_;
  fields["t"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  // The human line is printable for raw watchers too; structured fields stay exact (JSON
  // escapes their control characters, saccadectl escapes what it shows).
  fields["message"] = printable(line);
  if (!outbox_.try_enqueue(ServerMessage{0, 0, protocol::eventLine(fields)})) {
    bump(counters_.outbox_full);
    return;
  }
  if (hooks_.wake_server) hooks_.wake_server();
}

void Controller::setState(const std::string& state, const std::string& detail) {
  if (state == state_ && detail == state_detail_) return;
  state_ = state;
  state_detail_ = detail;
  const std::string status = detail.empty() ? state : state + ": " + detail;
  notify::status(status);
  emit("state", {{"state", state}, {"detail", detail}}, "state " + status);
  if (state == "done" || state == "stopped" || state == "failed") {
    // The pictures first: a file that could not be written is a fault the summary must count.
    json files = json::object();
    std::string pictures_error;
    if (engine_ && !pictures_dir_.empty()) {
      UniqueFd dirfd;
      if (Status opened = openOwnDir(pictures_dir_, dirfd); !opened) pictures_error = opened.error().message;
      // Nothing to write (invalid_state: no maps or frames yet) is no fault here.
      if (pictures_error.empty()) {
        if (Status st = engine_->snapshot(OutputDir{dirfd.get(), pictures_dir_, Peer::self()}, files);
            !st && st.error().code != ErrorCode::InvalidState)
          pictures_error = st.error().message;
      }
      if (!pictures_error.empty()) {
        bump(counters_.faults_reported);
        emit("fault",
             {{"device", "disk"}, {"fault", "pictures_write"}, {"action", "continue"}, {"detail", pictures_error}},
             "fault: disk: pictures not written to " + pictures_dir_ + ": " + pictures_error + " [continue]", true);
      }
    }
    json result = statusJson();
    if (engine_ && !pictures_dir_.empty()) {
      result["pictures"] = files;
      if (!pictures_error.empty()) result["pictures_error"] = pictures_error;
    }
    {
      MutexLock lock(result_mutex_);
      last_result_ = std::move(result);
      last_state_ = state;
    }
    ended_.store(true, std::memory_order_release);
  }
}

std::pair<json, std::string> Controller::lastResult() const {
  MutexLock lock(result_mutex_);
  return {last_result_, last_state_};
}

json Controller::statusJson() const {
  json j = {{"state", state_},
            {"detail", state_detail_},
            {"engine", engine_ != nullptr},
            {"uptime_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count()},
            {"counters", counters_.toJson()}};
  if (pending_) {
    j["preparing"] = {
        {"sample", pending_->sample},
        {"for_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - pending_->since).count()}};
  }
  if (engine_) {
    j["search"] = engine_->status();
    if (json d = engine_->devices(); !d.is_null()) j["devices"] = std::move(d);
    if (json f = engine_->faultsSinceStart(); !f.is_null()) j["faults"] = std::move(f);
    if (json rec = engine_->recordStatus(); !rec.is_null()) j["record"] = std::move(rec);
  }
  if (hooks_.threads) j["threads"] = hooks_.threads();
  return j;
}

json Controller::weightsJson() const {
  json names = json::array();
  json values = json::array();
  for (int i = 0; i < sal::kNumWeights; ++i) {
    names.push_back(sal::Weights::name(i));
    values.push_back(weights_[i]);
  }
  return {{"names", names}, {"values", values}};
}

// A path a client names is opened by the daemon only for a client whose rights include the
// daemon's (root, or the daemon's own user): for anyone else the daemon would read or write with
// rights the client may not have (issue 18). They pass the descriptor, as saccadectl does.
bool Controller::daemonMayOpenFor(const ControlRequest& r) { return r.uid == 0 || r.uid == ::geteuid(); }

void Controller::refusePath(const ControlRequest& r, const char* what) {
  reply(r, protocol::errorReply(r.request.id, ErrorCode::PermissionDenied,
                                std::string("the daemon opens a ") + what +
                                    " by its path only for root and its own user; send its descriptor with the "
                                    "request (\"fd\": true and SCM_RIGHTS), as saccadectl does"));
}

void Controller::noEngine(ControlRequest& r) {
  reply(r, protocol::errorReply(r.request.id, ErrorCode::NoEngine,
                                "this saccaded has no search engine built in (core/search is not linked); "
                                "status, weights, watch, config and version work"));
}

// A command method's Status: ok with the given result, else its error with the engine's code.
void Controller::result(ControlRequest& r, const Status& status, const json& ok) {
  if (status)
    reply(r, protocol::okReply(r.request.id, ok));
  else
    reply(r, protocol::errorReply(r.request.id, status.error()));
}

void Controller::handle(ControlRequest& r) {
  const json& b = r.request.body;
  const json& id = r.request.id;
  switch (r.request.cmd) {
    case Command::Status:
      reply(r, protocol::okReply(id, statusJson()));
      return;
    case Command::Weights: {
      if (b.contains("set")) {
        for (int i = 0; i < sal::kNumWeights; ++i) weights_[i] = b["set"][static_cast<std::size_t>(i)].get<double>();
        // The group sums of eq. (4) hold for every weight vector the daemon uses.
        weights_.enforceGroupSums();
        emit("weights", {{"values", weights_.values()}}, "weights set by a client");
      }
      reply(r, protocol::okReply(id, weightsJson()));
      return;
    }
    case Command::Search:
      if (!engine_) return noEngine(r);
      return handleSearch(r);
    case Command::Stop:
      if (!engine_) return noEngine(r);
      if (pending_ && !pending_->stopped) {
        pending_->stopped = true;
        reply(r, protocol::okReply(id, {{"stopped", true}}));
        return;
      }
      result(r, engine_->stop(), {{"stopped", true}});
      return;
    case Command::Pause:
      if (!engine_) return noEngine(r);
      result(r, engine_->pause(), {{"paused", true}});
      return;
    case Command::Resume:
      if (!engine_) return noEngine(r);
      result(r, engine_->resume(), {{"resumed", true}});
      return;
    case Command::Metrics:
      reply(r, protocol::okReply(
                   id, {{"content_type", metrics::kContentType}, {"text", metrics::fromStatus(statusJson())}}));
      return;
    case Command::Snapshot:
    case Command::View:
      if (!engine_) return noEngine(r);
      return handleSnapshot(r);
    case Command::Record:
      if (!engine_) return noEngine(r);
      return handleRecord(r);
    case Command::BaseConfirm: {
      if (!engine_) return noEngine(r);
      const auto request = b["request"].get<std::uint64_t>();
      const bool ok = b["ok"].get<bool>();
      std::optional<double> heading;
      if (b.contains("heading")) heading = b["heading"].get<double>();
      result(r, engine_->baseConfirm(request, ok, heading, b.value("reason", std::string())),
             {{"request", request}, {"ok", ok}});
      return;
    }
    default:
      reply(r, protocol::errorReply(id, ErrorCode::Internal, "the server should have answered this command"));
      return;
  }
}

// search: checked here, the sample prepared on a thread of its own; answered when it is ready.
void Controller::handleSearch(ControlRequest& r) {
  const json& b = r.request.body;
  const json& id = r.request.id;
  SearchRequest s;
  s.sample = b["sample"].get<std::string>();
  s.count = b["count"].get<int>();
  s.strategy = b.value("strategy", config_.search.strategy);
  s.views = b.value("views", config_.search.views);
  const bool by_fd = b.value("fd", false);
  if (by_fd && !r.fd) {
    reply(r, protocol::errorReply(id, ErrorCode::BadRequest, "\"fd\": true, but no descriptor came with the request"));
    return;
  }
  if (!by_fd && !s.sample.empty()) {
    if (!daemonMayOpenFor(r)) return refusePath(r, "sample");
    // The error_code form: a symlink loop, a name too long or a directory the daemon may not
    // search throws from the other (issue 18), which ended the daemon.
    std::error_code exists_ec;
    if (!std::filesystem::exists(s.sample, exists_ec)) {
      reply(r, protocol::errorReply(id, ErrorCode::NotFound, "sample image not found: " + s.sample));
      return;
    }
  }
  if (pending_) {
    reply(r, protocol::errorReply(id, ErrorCode::Busy,
                                  "the sample of an earlier search request (" + pending_->sample +
                                      ") is still being prepared; try again when it has started"));
    return;
  }
  std::string sample;
  if (Status checked = engine_->check(s, sample); !checked) return result(r, checked, nullptr);
  ended_.store(false, std::memory_order_release);
  // SIFT on the sample runs on a thread of its own; the run loop answers when it is done.
  auto p = std::make_unique<PendingStart>();
  p->request = r;
  p->search = s;
  p->sample = sample;
  p->since = std::chrono::steady_clock::now();
  try {
    // The descriptor lives as long as the thread that reads through it.
    std::shared_ptr<const UniqueFd> fd = by_fd ? r.fd : nullptr;
    const bool grey = engine_->sampleIsGrey(sample);
    auto promise = std::make_shared<std::promise<PreparedSample>>();
    p->prepared = promise->get_future();
    p->group = &threads();
    p->worker =
        &p->group->start("sample-prep", threadSpec("sample-prep").priority,
                         [this, promise, config = config_, sample, fd, grey](Worker& w) {
                           // One SIFT run it cannot interrupt: threads.h gives it max_silence_s beyond the heartbeat.
                           w.beat();
                           try {
                             promise->set_value(prepareSample(config, sample, fd ? fd->get() : -1, grey));
                           } catch (...) {
                             promise->set_exception(std::current_exception());
                           }
                           inbox_.push(Wake{});  // the controller outlives this thread: ~PendingStart finishes it
                         });
  } catch (const std::system_error& e) {  // no thread to be had (TasksMax, RLIMIT_NPROC)
    spdlog::error("cannot start a sample-prep thread: {}", e.what());
    reply(r, protocol::errorReply(id, ErrorCode::Busy,
                                  std::string("cannot start a thread to prepare the sample: ") + e.what()));
    return;
  }
  pending_ = std::move(p);
  return;
}

// snapshot and view: pictures into the client's folder, with the client's rights.
void Controller::handleSnapshot(ControlRequest& r) {
  const json& b = r.request.body;
  const json& id = r.request.id;
  const std::string dir = b["dir"].get<std::string>();
  UniqueFd own;
  int dirfd = -1;
  if (b.value("fd", false)) {
    if (!r.fd) {
      reply(r,
            protocol::errorReply(id, ErrorCode::BadRequest, "\"fd\": true, but no descriptor came with the request"));
      return;
    }
    dirfd = r.fd->get();
  } else {
    if (!daemonMayOpenFor(r)) return refusePath(r, "folder");
    if (Status opened = openOwnDir(dir, own); !opened) {
      reply(r, protocol::errorReply(id, opened.error()));
      return;
    }
    dirfd = own.get();
  }
  OutputDir out{dirfd, dir, Peer{r.uid, r.gid, r.groups}, {}};
  out.client = true;
  // view: the live pictures only (pictures.h).
  if (r.request.cmd == Command::View) out.only = {"wide_overlay.png", "telephoto_outline.png"};
  if (Status may = peerMayWrite(dirfd, out.peer, dir); !may) {
    reply(r, protocol::errorReply(id, may.error()));
    return;
  }
  json files = json::object();
  const Status written = engine_->snapshot(out, files);
  result(r, written, {{"dir", dir}, {"files", files}});
}

// record start|stop (docs/recording.md): the bag goes into the client's descriptor, checked
// here; the daemon writes it into an unnamed spool file of its own and copies it over at stop.
void Controller::handleRecord(ControlRequest& r) {
  const json& b = r.request.body;
  const json& id = r.request.id;
  if (b["action"] == "stop") {
    RecordStats s;
    if (Status stopped = engine_->recordStop(s); !stopped) return reply(r, protocol::errorReply(id, stopped.error()));
    return reply(r, protocol::okReply(id, s.toJson()));
  }
  const std::string file = b["file"].get<std::string>();
  if (!r.fd) return reply(r, protocol::errorReply(id, ErrorCode::BadRequest, "\"fd\": true, but no descriptor came"));
  if (Status usable = recordDescriptorProblem(r.fd->get(), file); !usable)
    return reply(r, protocol::errorReply(id, usable.error()));
  RecordTarget t;
  t.shown = file;
  t.copy_to = r.fd;
  if (Status spooled = makeSpool(recordSpoolDir(config_.record.spool_dir), t); !spooled) {
    Error e = spooled.error();
    e.message = "record " + file + ": " + e.message;
    return reply(r, protocol::errorReply(id, e));
  }
  if (Status started = engine_->recordStart(std::move(t)); !started)
    return reply(r, protocol::errorReply(id, started.error()));
  reply(r, protocol::okReply(id, {{"recording", true}, {"file", file}}));
}

void Controller::handle(Lifecycle& l) {
  switch (l.kind) {
    case Lifecycle::Kind::Shutdown:
      if (engine_) engine_->halt();
      setState("stopping", l.detail);
      halted_.store(true, std::memory_order_release);
      return;
    case Lifecycle::Kind::Reloaded:
      if (l.config) {
        config_ = *l.config;
        if (engine_) engine_->reconfigure(config_);
      }
      emit("reload", {{"detail", l.detail}},
           "configuration reloaded" + (l.detail.empty() ? std::string() : ": " + l.detail));
      return;
  }
}

void Controller::start() {
  if (engine_) {
    EngineSink sink;
    sink.event = [this](const std::string& kind, const json& fields, const std::string& line) {
      emit(kind, fields, line);
    };
    sink.state = [this](const std::string& state, const std::string& detail) { setState(state, detail); };
    // A full inbox already wakes the controller: a lost Wake loses nothing.
    sink.wake = [this] { inbox_.push(Wake{}); };
    engine_->attach(std::move(sink));
  }
}

}  // namespace saccade::daemon

namespace saccade::daemon {
void Controller::startEngineThreads(ThreadGroup& threads) {
  threads_ = &threads;
  if (engine_) engine_->startThreads(threads);
}
}  // namespace saccade::daemon
