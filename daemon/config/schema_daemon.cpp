// The schema's keys of the daemon's own plumbing: control:, threads:, drivers:, sim:, and the
// drivers' sections (camera:, ptu:, base:) and head: (schema.h).
#include <cstdio>
#include <string>

#include <sys/un.h>

#include "config/config_json.h"
#include "config/map_reader.h"
#include "config/schema_build.h"
#include "runtime/threads.h"

namespace saccade::daemon::schema_detail {
namespace {

constexpr std::size_t kMaxSocketPath = sizeof(sockaddr_un{}.sun_path) - 1;

Key socketMode() {
  return custom(
      "control.socket_mode", "octal, no bits for others; the owner reads and writes", kRestart,
      "mode of the socket file",
      [](MapReader& r, const YAML::Node& n, const std::string& f, Config& c) {
        // Written as an octal string ("0660") or a number; only owner and group bits make sense.
        if (!n.IsScalar()) fail(r.ctx(), n.Mark(), f, "expected an octal mode such as \"0660\", got " + typeName(n));
        std::size_t used = 0;
        int mode = 0;
        try {
          mode = std::stoi(n.Scalar(), &used, 8);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used != n.Scalar().size()) fail(r.ctx(), n.Mark(), f, "'" + n.Scalar() + "' is not an octal mode");
        if (mode & ~0770) fail(r.ctx(), n.Mark(), f, "other users must get no access (mode " + n.Scalar() + ")");
        if ((mode & 0600) != 0600)
          fail(r.ctx(), n.Mark(), f, "the owner needs read and write (mode " + n.Scalar() + ")");
        c.control.socket_mode = mode;
      },
      [](const Config& c) {
        char mode[8];
        std::snprintf(mode, sizeof(mode), "%04o", c.control.socket_mode);
        return json(mode);
      },
      [](Config& c, const json& v) { c.control.socket_mode = std::stoi(v.get<std::string>(), nullptr, 8); });
}

Key cpus() {
  return custom(
      "threads.cpus", "CPU numbers 0..1023", kRestart, "affinity for every thread ([]: no pinning)",
      [](MapReader& r, const YAML::Node& n, const std::string& f, Config& c) {
        if (!n.IsSequence()) fail(r.ctx(), n.Mark(), f, "expected a list of CPU numbers, got " + typeName(n));
        c.threads.cpus.clear();
        for (std::size_t i = 0; i < n.size(); ++i)
          c.threads.cpus.push_back(r.toInt(n[i], f + "[" + std::to_string(i) + "]", 0, 1023));
      },
      [](const Config& c) { return json(c.threads.cpus); },
      [](Config& c, const json& v) { c.threads.cpus = v.get<std::vector<int>>(); });
}

// [x, y, z] (or [pan, tilt]) within [lo, hi].
template <std::size_t N, typename F>
Key fixed(std::string name, F field, double lo, double hi, std::string what, std::string doc) {
  Key k = custom(
      std::move(name), std::to_string(N) + " numbers, " + numberText(lo) + ".." + numberText(hi), kRestart,
      std::move(doc),
      [field, lo, hi, what](MapReader& r, const YAML::Node& n, const std::string& f, Config& c) {
        if (!n.IsSequence() || n.size() != N) fail(r.ctx(), n.Mark(), f, "expected " + what + ", got " + typeName(n));
        for (std::size_t i = 0; i < N; ++i) field(c)[i] = r.toDouble(n[i], f + "[" + std::to_string(i) + "]", lo, hi);
      },
      [field](const Config& c) { return json(field(c)); },
      [field](Config& c, const json& v) { field(c) = v.get<std::array<double, N>>(); });
  k.lo = lo;
  k.hi = hi;
  return k;
}

// A driver's section: dumped and compared whole, read by the driver's parser in config.cpp.
template <typename F, typename G>
Key section(std::string name, std::string range_note, std::string doc, F get, G keep) {
  Key k = base(std::move(name), Type::Section, kRestart, std::move(doc));
  k.range_note = std::move(range_note);
  k.get = get;
  k.keep = keep;
  return k;
}

// ptu.stabilisation_*: the driver's keys that a SIGHUP applies (the bound goes with every move).
template <typename T, typename F>
Key stabilisation(std::string name, F field) {
  Key k = plain<T>(std::move(name), Type::Driver, field, kLive, "");
  return k;
}

}  // namespace

void addDaemonKeys(std::vector<Key>& out) {
  const auto add = [&](Key k) { out.push_back(std::move(k)); };
  // control:
  Key socket = text("control.socket", Type::Path, SACCADE_FIELD(control.socket), false,
                    "path of at most " + std::to_string(kMaxSocketPath) + " bytes (sun_path)", kRestart,
                    "control socket (ignored when systemd passes one)");
  socket.check = [](const Config& c) -> std::string {
    // sun_path holds 108 bytes with the terminating NUL; start-up cannot bind a longer one.
    if (c.control.socket.size() <= kMaxSocketPath) return "";
    return "the path has " + std::to_string(c.control.socket.size()) + " bytes; a UNIX socket path may have at most " +
           std::to_string(kMaxSocketPath);
  };
  add(socket);
  Key group =
      text("control.group", Type::String, SACCADE_FIELD(control.group), true,
           "\"\" or an existing group (no NUL, at most 256 bytes)", kRestart,
           "members may change things (root and the daemon's user always may); \"\": no group. A group this "
           "system does not have is refused (`FILE:LINE:COL: control.group: no group 'X' on this system`, exit 78) "
           "by `--check-config`, start-up and a reload. config/sim.yaml names none; the installed "
           "/etc/saccade/saccaded.yaml names `saccade`, the group the package creates");
  group.check = [](const Config& c) -> std::string {
    // getgrnam() would see the name cut at a NUL; no system takes names longer than 256 bytes.
    if (c.control.group.find('\0') != std::string::npos) return "the group name contains a NUL character";
    if (c.control.group.size() > 256)
      return "a group name of " + std::to_string(c.control.group.size()) + " bytes; at most 256 are allowed";
    return "";
  };
  add(group);
  add(socketMode());
  add(integer("control.max_clients", SACCADE_FIELD(control.max_clients), 1, 4096, kRestart, "connections at once"));
  add(integer("control.max_line_bytes", SACCADE_FIELD(control.max_line_bytes), 64, 1 << 20, kRestart,
              "longest request line; a longer one is refused and the client dropped"));
  add(number("control.idle_timeout_s", SACCADE_FIELD(control.idle_timeout_s), 0.1, 86400, kRestart,
             "idle connections are closed (watchers exempt)"));
  add(integer("control.max_output_bytes", SACCADE_FIELD(control.max_output_bytes), 4096, 64 << 20, kRestart,
              "unread output: at half of it the client's further requests wait in its socket (back-pressure); "
              "past it (events a watcher does not read, one reply larger than half) the client gets a last "
              "`slow_reader` line saying why and is closed"));
  add(number("control.unread_timeout_s", SACCADE_FIELD(control.unread_timeout_s), 0.1, 86400, kRestart,
             "half of `max_output_bytes` unread and not a byte of it taken for this long: the backlog is "
             "discarded, the client gets a last `slow_reader` line saying why and is closed (docs/protocol.md, "
             "Limits)"));
  add(number("control.drop_grace_s", SACCADE_FIELD(control.drop_grace_s), 0.1, 60, kRestart,
             "a client dropped for not reading has this long to take its last line before it is closed"));
  add(number("control.reply_timeout_s", SACCADE_FIELD(control.reply_timeout_s), 0.1, 600, kRestart,
             "controller answer deadline"));
  add(number("control.search_reply_timeout_s", SACCADE_FIELD(control.search_reply_timeout_s), 0.1, 600, kRestart,
             "the same for `search`, which is answered once the sample is prepared (SIFT on its own thread)"));
  add(integer("control.max_requests_per_client", SACCADE_FIELD(control.max_requests_per_client), 1, 64, kRestart,
              "requests of one client read and not yet answered; further lines wait unread in its socket, so one "
              "client pipelining hundreds neither fills the controller's queue for others nor loses a reply; "
              "replies keep the order of the requests"));
  add(number("control.max_connects_per_uid_s", SACCADE_FIELD(control.max_connects_per_uid_s), 1, 100000, kRestart,
             "new connections a second from one uid (a burst of twice that is allowed); more are answered "
             "`too_many_clients`"));
  // threads:
  add(integer("threads.saliency_workers", SACCADE_FIELD(threads.saliency_workers), 1, kMaxSaliencyWorkers, kRestart,
              "saliency pool size"));
  add(boolean("threads.realtime", SACCADE_FIELD(threads.realtime), kRestart,
              "SCHED_FIFO with threads.h priorities (warning where denied)"));
  add(cpus());
  add(number("threads.heartbeat_timeout_s", SACCADE_FIELD(threads.heartbeat_timeout_s), 0.1, 600, kRestart,
             "a silent thread withholds WATCHDOG=1"));
  add(integer("threads.malloc_arenas", SACCADE_FIELD(threads.malloc_arenas), 0, 64, kRestart,
              "glibc malloc arenas (M_ARENA_MAX), set at start; 0 keeps glibc's default (8 per CPU); "
              "`MALLOC_ARENA_MAX` in the environment wins. Fewer arenas keep the RSS from holding each thread's "
              "SIFT high-water mark"));
  add(integer("threads.compute_nice", SACCADE_FIELD(threads.compute_nice), 0, 19, kRestart,
              "without `realtime`, the nice value of the CPU-bound threads (saliency-N, verifier, and the OpenCV "
              "threads they start), so that the controller, PTU, grab and control threads get a CPU as soon as "
              "they wake (issue 15: the event hop to the controller; docs/results.md). 0: every thread alike"));
  // drivers:
  add(choice("drivers.camera", SACCADE_FIELD(drivers.camera), {"sim", "v4l2", "webcam", "replay"}, kRestart,
             "which cameras the one engine drives (\"Devices and the engine\" below); webcam: one V4L2 camera "
             "(camera.left) with a virtual telephoto turned by ptu sim, base none (docs/webcam.md); replay: the "
             "whole head from replay.file (docs/recording.md)"));
  add(choice("drivers.ptu", SACCADE_FIELD(drivers.ptu), {"sim", "canopen", "modbus"}, kRestart,
             "which pan-tilt unit driver; only its block of `ptu:` is used"));
  add(choice("drivers.base", SACCADE_FIELD(drivers.base), {"sim", "external", "none"}, kRestart,
             "the robot base: simulated, turned by an outside controller (`rotate_request`), or none (one view)"));
  // sim:
  add(text("sim.scene", Type::Path, SACCADE_FIELD(sim.scene), false, "existing file; required with drivers.camera: sim",
           kRestart, "the simulated room (config/scenes/; installed: /usr/share/saccade/scenes/)"));
  add(number("sim.time_scale", SACCADE_FIELD(sim.time_scale), 0.01, 1000, kRestart,
             "simulated time per real second, where every driver is `sim` (with any real driver the world runs "
             "in real time)"));
  add(integer("sim.seed", SACCADE_FIELD(sim.seed), 0, 1 << 30, kRestart,
              "the sensor noise seed: 0 keeps the scene file's `seed`, any other value replaces it "
              "(`saccade-bench experiment --seeds` runs seed + 1000 k)"));
  add(boolean("sim.mock_hardware", SACCADE_FIELD(sim.mock_hardware), kRestart,
              "the simulated world behind the real drivers: `drivers.camera: v4l2` runs the V4L2 driver over a "
              "simulated kernel whose cameras see `sim.scene`, `drivers.ptu: canopen` the CiA 402 master over a "
              "socketpair CAN bus to simulated drives (for CI and bring-up; \"Devices and the engine\" below)"));
  add(boolean("sim.head_from_config", SACCADE_FIELD(sim.head_from_config), kRestart,
              "the engine aims with the `head:` section of this configuration instead of the scene's `head:` "
              "block, which stays the simulated world's truth: for checking a calibration (`saccade-calib head`) "
              "against the world (tests/scenes/calib)"));
  // camera:, ptu:, base: (the drivers' parsers read them; config.cpp calls them).
  add(section(
      "camera", "see \"Cameras\", \"Stereo rectification\"",
      "the V4L2 cameras' blocks `left`, `right`, `tele`, `side_by_side` and the wide pair's `rectification` "
      "(written by `saccade-calib stereo`), read by `camera::parseCameraRig()`; required with drivers.camera: "
      "v4l2 (tele included), checked when present otherwise",
      [](const Config& c) { return cameraSectionJson(c.camera); },
      [](Config& to, const Config& from) { to.camera = from.camera; }));
  add(integer("camera.frame_pool", SACCADE_FIELD(camera.frame_pool), 2, 256, kRestart,
              "preallocated frames per stream"));
  add(section(
      "ptu", "see \"Pan-tilt unit\"",
      "read by `pantilt::parsePtuConfig()`: stabilisation, limits, profile, `canopen:` and `modbus:` blocks; a "
      "SIGHUP applies `stabilisation_*`",
      [](const Config& c) { return ptuSectionJson(c.ptu.driver); },
      [](Config& to, const Config& from) { to.ptu.driver = from.ptu.driver; }));
  Key bound = stabilisation<double>("ptu.stabilisation_s", SACCADE_FIELD(ptu.driver.stabilisation.max_wait_s));
  bound.set = [](Config& c, const json& v) { c.ptu.stabilisation_s = c.ptu.driver.stabilisation.max_wait_s = v; };
  add(bound);
  add(stabilisation<bool>("ptu.stabilisation_early_exit", SACCADE_FIELD(ptu.driver.stabilisation.early_exit)));
  add(stabilisation<double>("ptu.stabilisation_min_s", SACCADE_FIELD(ptu.driver.stabilisation.min_wait_s)));
  add(stabilisation<double>("ptu.stabilisation_threshold", SACCADE_FIELD(ptu.driver.stabilisation.diff_threshold)));
  add(stabilisation<int>("ptu.stabilisation_steady_pairs", SACCADE_FIELD(ptu.driver.stabilisation.steady_pairs)));
  add(section(
      "base", "see \"Pan-tilt unit\"", "read by `pantilt::parseBaseConfig()`",
      [](const Config& c) { return baseSectionJson(c.base); },
      [](Config& to, const Config& from) { to.base = from.base; }));
  // head: the same keys (and ranges) as a scene file's head: block, less the sizes the cameras give.
  add(number("head.wide.hfov_deg", SACCADE_FIELD(head.wide_hfov_deg), 10, 150, kRestart,
             "horizontal field of view of the wide cameras"));
  add(number("head.wide.baseline_m", SACCADE_FIELD(head.baseline_m), 0.01, 1, kRestart,
             "stereo baseline; its midpoint is the head origin"));
  add(number("head.telephoto.hfov_deg", SACCADE_FIELD(head.tele_hfov_deg), 1, 60, kRestart, "telephoto field of view"));
  add(fixed<3>("head.telephoto.offset_m", SACCADE_FIELD(head.tele_offset_m), -0.5, 0.5, "[x, y, z] in metres",
               "telephoto optical centre from the PTU axes' intersection (x right, y down, z forward, tilted frame)"));
  add(fixed<3>("head.telephoto.rotation_deg", SACCADE_FIELD(head.tele_rotation_deg), -30, 30,
               "a rotation vector [x, y, z] in degrees",
               "the telephoto's mounting rotation in the tilted frame, a rotation vector (axis times angle, "
               "degrees; cv::Rodrigues' convention)"));
  add(fixed<3>("head.ptu.origin_m", SACCADE_FIELD(head.ptu_origin_m), -1, 1, "[x, y, z] in metres",
               "PTU axes' intersection in the head frame"));
  add(fixed<3>("head.ptu.rotation_deg", SACCADE_FIELD(head.ptu_rotation_deg), -30, 30,
               "a rotation vector [x, y, z] in degrees",
               "the PTU base frame's rotation in the head frame (the pan axis's tilt against the wide cameras), a "
               "rotation vector in degrees"));
  add(fixed<2>("head.ptu.zero_deg", SACCADE_FIELD(head.ptu_zero_deg), -180, 180, "[pan, tilt] in degrees",
               "what the PTU reads (pan, tilt) when its axes are at the kinematic zero (the telephoto axis along "
               "the base frame's +z)"));
}

}  // namespace saccade::daemon::schema_detail
