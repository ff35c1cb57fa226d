// The schema's keys of the daemon's running: logging:, metrics:, debug:, faults:, record:,
// replay: (schema.h).
#include <string>

#include "config/map_reader.h"
#include "config/schema_build.h"
#include "runtime/threads.h"

namespace saccade::daemon::schema_detail {
namespace {

Key hangThread() {
  return custom(
      "debug.hang_thread", "a threads.h name, or \"\"", kRestart,
      "test fault knob: that thread stops its heartbeat (after hang_after_s)",
      [](MapReader& r, const YAML::Node& n, const std::string& f, Config& c) {
        if (!n.IsScalar()) fail(r.ctx(), n.Mark(), f, "expected a thread name, got " + typeName(n));
        if (!n.Scalar().empty() && !isThreadName(n.Scalar()))
          fail(r.ctx(), n.Mark(), f, "'" + n.Scalar() + "' is not a thread of threads.h");
        c.debug.hang_thread = n.Scalar();
      },
      [](const Config& c) { return json(c.debug.hang_thread); },
      [](Config& c, const json& v) { c.debug.hang_thread = v.get<std::string>(); });
}

void addFaultKeys(std::vector<Key>& out) {
  const auto add = [&](Key k) { out.push_back(std::move(k)); };
  add(integer("faults.seed", SACCADE_FIELD(faults.seed), 0, 1 << 30, kRestart,
              "each kind draws from its own generator seeded by (seed, kind)"));
  for (std::size_t i = 0; i < kNumFaultKinds; ++i) {
    const std::string kind = toString(static_cast<FaultKind>(i));
    const std::string p = "faults." + kind + ".";
    add(number(
        p + "probability", [i](auto& c) -> auto& { return c.faults.spec[i].probability; }, 0, 1, kRestart,
        "the chance that " + kind + " fires, per opportunity"));
    add(custom(
        p + "at", "opportunity numbers 1..1073741824", kRestart,
        "opportunities (counted from 1 since start) at which " + kind + " fires for certain (tests)",
        [i](MapReader& r, const YAML::Node& n, const std::string& f, Config& c) {
          if (!n.IsSequence()) fail(r.ctx(), n.Mark(), f, "expected a list of opportunity numbers, got " + typeName(n));
          auto& at = c.faults.spec[i].at;
          at.clear();
          for (std::size_t j = 0; j < n.size(); ++j)
            at.push_back(r.toInt(n[j], f + "[" + std::to_string(j) + "]", 1, 1 << 30));
        },
        [i](const Config& c) { return json(c.faults.spec[i].at); },
        [i](Config& c, const json& v) { c.faults.spec[i].at = v.get<std::vector<int>>(); }));
    add(integer(
        p + "count", [i](auto& c) -> auto& { return c.faults.spec[i].count; }, 1, 1000, kRestart,
        "once " + kind + " fired, this many consecutive opportunities fail"));
    add(number(
        p + "delay_s", [i](auto& c) -> auto& { return c.faults.spec[i].delay_s; }, 0, 600, kRestart,
        kind == "verifier_slow" ? "the extra time per verification (real seconds)" : "unused by " + kind));
  }
  const char* r = "faults.recovery.";
  add(integer(std::string(r) + "camera_retries", SACCADE_FIELD(faults.recovery.camera_retries), 0, 100, kLive,
              "re-grabs after a disconnected or frozen grab, then Fault"));
  add(number(std::string(r) + "camera_retry_delay_s", SACCADE_FIELD(faults.recovery.camera_retry_delay_s), 0, 10, kLive,
             "wait before each re-grab"));
  add(integer(std::string(r) + "ptu_retries", SACCADE_FIELD(faults.recovery.ptu_retries), 0, 100, kLive,
              "re-sent moves after a timeout, refusal, link or drive fault, then Fault"));
  add(integer(std::string(r) + "verifier_retries", SACCADE_FIELD(faults.recovery.verifier_retries), 0, 100, kLive,
              "re-sent verifications after a verifier error, then the candidate is skipped"));
  add(number(std::string(r) + "move_timeout_s", SACCADE_FIELD(faults.recovery.move_timeout_s), 0.01, 3600, kLive,
             "world seconds for a move to arrive and settle (+ stabilisation_s; at least 0.5 s real)"));
  add(number(std::string(r) + "verify_timeout_s", SACCADE_FIELD(faults.recovery.verify_timeout_s), 0.01, 3600, kLive,
             "real seconds; longer verifications are cancelled, the candidate skipped"));
  add(number(std::string(r) + "maps_timeout_s", SACCADE_FIELD(faults.recovery.maps_timeout_s), 0.01, 3600, kLive,
             "real seconds without maps (or a base rotation): Fault"));
  add(number(std::string(r) + "heartbeat_loss_s", SACCADE_FIELD(faults.recovery.heartbeat_loss_s), 0, 60, kLive,
             "how long a silent drive is waited for"));
  add(number(std::string(r) + "ptu_reconnect_s", SACCADE_FIELD(faults.recovery.ptu_reconnect_s), 0, 600, kLive,
             "how long a lost PTU link (a drive's server restarting, a re-plugged cable) is re-tried, every "
             "ptu_reconnect_interval_s, before the move faults (real s)"));
  add(number(std::string(r) + "ptu_reconnect_interval_s", SACCADE_FIELD(faults.recovery.ptu_reconnect_interval_s),
             0.001, 60, kLive, "wait between two tries to recover a lost PTU link (real s)"));
  add(number(std::string(r) + "camera_fresh_timeout_s", SACCADE_FIELD(faults.recovery.camera_fresh_timeout_s), 0.01,
             3600, kLive, "how long a request waits for a stereo pair exposed after it, then Fault (real s)"));
  add(number(std::string(r) + "camera_failed_wait_s", SACCADE_FIELD(faults.recovery.camera_failed_wait_s), 0, 60, kLive,
             "wait after a camera that gave up before it is grabbed again, between requests (real s)"));
  add(number(std::string(r) + "tele_frame_timeout_s", SACCADE_FIELD(faults.recovery.tele_frame_timeout_s), 0.01, 3600,
             kLive, "how long a verification waits for a fresh telephoto frame, then tele_timeout (real s)"));
}

}  // namespace

void addRunKeys(std::vector<Key>& out) {
  const auto add = [&](Key k) { out.push_back(std::move(k)); };
  add(choice("logging.level", SACCADE_FIELD(logging.level), {"trace", "debug", "info", "warn", "error"}, kLive,
             "the least severe messages written"));
  add(choice("logging.sink", SACCADE_FIELD(logging.sink), {"auto", "journal", "stderr"}, kRestart,
             "auto: the journal when JOURNAL_STREAM is set"));
  add(text("metrics.textfile", Type::Path, SACCADE_FIELD(metrics.textfile), true, "path or \"\"", kLive,
           "the Prometheus text of `metrics` (docs/protocol.md, \"Metrics\"), rewritten every interval for "
           "node_exporter's textfile collector, e.g. /var/lib/prometheus/node-exporter/saccade.prom: written beside "
           "it as `.saccade.prom.<pid>.tmp` (a name the collector skips), mode 0644, then renamed over it, so a "
           "scrape never reads half a file; a failure is logged (warning, once per distinct error), never fatal. "
           "\"\": off"));
  add(number("metrics.interval_s", SACCADE_FIELD(metrics.interval_s), 0.5, 3600, kLive,
             "how often metrics.textfile is rewritten"));
  add(hangThread());
  add(number("debug.hang_after_s", SACCADE_FIELD(debug.hang_after_s), 0, 3600, kRestart,
             "seconds after start that debug.hang_thread stops"));
  addFaultKeys(out);
  add(text("record.dir", Type::Path, SACCADE_FIELD(record.dir), true, "a folder, or \"\" (off)", kLive,
           "always-on recording: every search into a bag of its own there, `saccade-<UTC time>-<search>.bag`, "
           "written with the daemon's rights; the folder is made (with its parents) when a search starts; one that "
           "cannot be made or written is a `fault` event (recorder, record_error, continue) and "
           "`status.record.dir_error`, and the search goes on unrecorded"));
  add(number("record.max_bytes", SACCADE_FIELD(record.max_bytes), 1 << 20, 1e15, kLive,
             "every `*.bag` of `record.dir` together: past it the oldest are removed when a search starts and when "
             "its bag is closed (never the newest); also the cap of one bag (record.dir's or a client's), which it "
             "never passes: the recording stops before the message that could take it past (`status.record.error` "
             "says so; docs/recording.md)"));
  add(text("record.spool_dir", Type::Path, SACCADE_FIELD(record.spool_dir), true, "a folder, or \"\"", kLive,
           "where the unnamed spool file of a client's recording lives until `record stop` (`O_TMPFILE`; \"\" = "
           "`$STATE_DIRECTORY`, else `$TMPDIR`, else /tmp)"));
  add(integer("record.image_slots", SACCADE_FIELD(record.image_slots), 2, 1024, kRestart,
              "images (a wide pair counts once) queued for the recorder thread; more are dropped and counted, never "
              "waited for. Their memory is taken at the first recording and kept: slots x (the larger of a wide and "
              "a telephoto image + a wide image) x 3 bytes, 16 x (3.7 + 0.9) MB = 74 MB for 640x480 wide and "
              "1280x960 telephoto images"));
  add(text("replay.file", Type::Path, SACCADE_FIELD(replay.file), true, "a bag", kRestart,
           "with `drivers.camera: replay`, the recording the devices replay"));
}

}  // namespace saccade::daemon::schema_detail
