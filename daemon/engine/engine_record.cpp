// The engine's recordings (docs/recording.md): `record start|stop` into a client's descriptor,
// record.dir's own bag per search, and what each search's start writes into a running recording
// (the configuration, the request with the head's geometry, the sample). The pipeline threads'
// frames and poses go to the recorder from engine_threads.cpp.
#include <ctime>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "config/config_json.h"
#include "engine/engine_impl.h"
#include "engine/engine_params.h"
#include "recording/replay.h"

namespace saccade::daemon::engine {

using nlohmann::json;

#ifndef SACCADE_VERSION
#define SACCADE_VERSION "0"
#endif

namespace {

std::string sampleFormat(const std::vector<unsigned char>& b) {
  if (b.size() > 8 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') return "png";
  if (b.size() > 3 && b[0] == 0xFF && b[1] == 0xD8) return "jpeg";
  return "unknown";  // another format OpenCV reads (BMP, PPM, TIFF, ...): the bytes as they were
}

std::string utcStamp() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%dT%H%M%SZ", &tm);
  return buf;
}

}  // namespace

void Engine::attach(EngineSink sink) {
  sink_ = std::move(sink);
  // Every event and state change of the engine also goes into a running recording.
  auto event = sink_.event;
  sink_.event = [this, event](const std::string& kind, const json& fields, const std::string& line) {
    if (recorder_.on() && dev_.clock) {
      json j = fields.is_object() ? fields : json::object();
      j["event"] = kind;
      j["message"] = line;
      const double t = dev_.clock->now();
      j["t"] = t;
      recorder_.text(topics::kEvents, t, j.dump());
    }
    if (event) event(kind, fields, line);
  };
  auto state = sink_.state;
  sink_.state = [this, state](const std::string& s, const std::string& detail) {
    if (recorder_.on() && dev_.clock) {
      const double t = dev_.clock->now();
      recorder_.text(topics::kEvents, t, json{{"event", "state"}, {"state", s}, {"detail", detail}, {"t", t}}.dump());
    }
    if (state) state(s, detail);
  };
}

void Engine::reserveRecorder() {
  recorder_.reserve({rig_.intrinsics.width, rig_.intrinsics.height},
                    {kinematics_.telephoto.width, kinematics_.telephoto.height});
}

Status Engine::recordStart(RecordTarget target) {
  if (client_recording_)
    return fail(ErrorCode::InvalidState, "a recording is running (" + recorder_.status().file + "); stop it first");
  if (auto_recording_) finishAutoRecording();  // the client's recording takes over this search
  target.max_bytes = static_cast<std::uint64_t>(config_.record.max_bytes);
  reserveRecorder();
  // The bag not started (its spool file, the writer's thread): invalid_state, as it always was.
  if (auto e = recorder_.start(std::move(target), lockstep_); !e.empty()) return fail(ErrorCode::InvalidState, e);
  client_recording_ = true;
  if (machine_ && active()) recordHeader();
  return Ok{};
}

Status Engine::recordLossless(const std::string& path) {
  RecordTarget t;
  t.path = path;
  t.shown = path;
  reserveRecorder();
  if (auto e = recorder_.start(std::move(t), true); !e.empty()) return fail(ErrorCode::IoError, e);
  client_recording_ = true;
  return Ok{};
}

Status Engine::recordStop(RecordStats& out) {
  if (!client_recording_) return fail(ErrorCode::InvalidState, "no recording is running (record start starts one)");
  client_recording_ = false;
  out = recorder_.stop();
  if (!out.error.empty())
    return fail(ErrorCode::IoError, "recording " + out.file + ": " + out.error + " (" + std::to_string(out.messages) +
                                        " messages written)");
  return Ok{};
}

json Engine::recordStatus() const {
  json j = recorder_.status().toJson();
  j["auto"] = auto_recording_;
  j["dir"] = config_.record.dir;
  j["dropped_total"] = recorder_.droppedTotal();
  j["dir_error"] = record_dir_error_.empty() ? json() : json(record_dir_error_);
  return j;
}

void Engine::recordSearch(const search::SearchRequest& req, const PreparedSample& prepared) {
  record_meta_ = {{"saccade", SACCADE_VERSION},
                  {"request", log_.request()},
                  {"views_deg", req.views},
                  {"sample_grey", prepared.grey},
                  {"search", search_id_},
                  {"world_time_s", dev_.clock->now()},
                  {"wall_time", utcStamp()},
                  {"drivers", {{"camera", config_.drivers.camera}, {"ptu", ptu_name_}, {"base", config_.base.driver}}},
                  {"geometry", geometryJson(rig_, kinematics_, dev_.ptu->limits())}};
  record_meta_["request"]["count"] = req.count;
  record_sample_ = prepared.bytes;
  if (!config_.record.dir.empty() && !recorder_.on()) {
    const std::string dir = config_.record.dir;
    // The folder is made as a log folder would be (the packaged /var/lib/saccade is the daemon's).
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    std::string e = ec ? "record.dir " + dir + ": cannot create it: " + ec.message() : std::string();
    if (e.empty()) {
      const auto path =
          (std::filesystem::path(dir) / ("saccade-" + utcStamp() + "-" + std::to_string(search_id_) + ".bag")).string();
      for (const auto& gone : pruneRecordings(dir, static_cast<std::uint64_t>(config_.record.max_bytes), ""))
        spdlog::info("record.dir: removed {} (record.max_bytes)", gone);
      RecordTarget t;
      t.path = path;
      t.shown = path;
      t.max_bytes = static_cast<std::uint64_t>(config_.record.max_bytes);
      reserveRecorder();
      e = recorder_.start(std::move(t), lockstep_);
    }
    record_dir_error_ = e;
    if (!e.empty())
      reporter_.report(sink_, {"recorder", "record_error", e + "; the search goes on unrecorded", "continue"});
    else
      auto_recording_ = true;
  }
  if (recorder_.on()) recordHeader();
}

void Engine::recordHeader() {
  const double t = dev_.clock->now();
  // The `config` reply's form, which the loader reads back (JSON is YAML) less the file's name.
  json config = toJson(config_);
  config.erase("path");
  recorder_.text(topics::kConfig, t, config.dump(2));
  recorder_.text(topics::kMetadata, t, record_meta_.dump());
  if (record_sample_) recorder_.compressed(topics::kSample, t, sampleFormat(*record_sample_), *record_sample_);
}

void Engine::finishAutoRecording() {
  auto_recording_ = false;
  const RecordStats s = recorder_.stop();
  if (!s.error.empty()) reporter_.report(sink_, {"recorder", "record_error", s.file + ": " + s.error, "continue"});
  for (const auto& gone :
       pruneRecordings(config_.record.dir, static_cast<std::uint64_t>(config_.record.max_bytes), s.file))
    spdlog::info("record.dir: removed {} (record.max_bytes)", gone);
}

}  // namespace saccade::daemon::engine
