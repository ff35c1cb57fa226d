// saccaded's configuration: the Config value loaded from YAML and validated field by field.
// loadConfig() is the one place that throws (ConfigError, with file:line:column); Config is a value.
#pragma once

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "camera/camera_yaml.h"
#include "engine/faults.h"  // FaultsConfig: the faults: section (fault injection, recovery policy)
#include "pantilt/ptu_config.h"
#include "saliency/params.h"
#include "search/params.h"
#include "verify/verifier_params.h"

namespace saccade::daemon {

// A configuration error with the position it came from ("sim.yaml:12:5: control.max_clients: ...").
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr int kExitConfig = 78;  // EX_CONFIG (sysexits.h)

struct ControlConfig {
  std::string socket = "/run/saccade/control.sock";
  std::string group;     // peers in this group (and root) may change things; "": no group
  std::string group_at;  // where the file set it ("FILE:LINE:COLUMN"), for controlGroupError()
  int socket_mode = 0660;
  int max_clients = 32;
  int max_line_bytes = 4096;            // a longer request line is refused and the client dropped
  double idle_timeout_s = 300;          // a client without traffic for this long is dropped
  int max_output_bytes = 1 << 20;       // unsent bytes for one client before it is dropped
  double unread_timeout_s = 30;         // half of that unsent and none of it taken this long: dropped
  double drop_grace_s = 5;              // a dropped client's time to take its last line
  double reply_timeout_s = 5;           // a command the controller does not answer in time fails
  double search_reply_timeout_s = 30;   // the same for search, answered once its sample is prepared
  int max_requests_per_client = 4;      // requests of one client read and not yet answered; the
                                        // rest wait in its socket (replies stay in order)
  double max_connects_per_uid_s = 100;  // new connections a second per uid (a burst of twice that)
};

struct ThreadConfig {
  int saliency_workers = 2;
  bool realtime = false;             // SCHED_FIFO with the priorities of threads.h
  std::vector<int> cpus;             // affinity for every thread; empty: no pinning
  double heartbeat_timeout_s = 2.0;  // a thread silent for longer stops WATCHDOG=1
  int malloc_arenas = 2;             // glibc malloc arenas (M_ARENA_MAX) at start; 0: glibc's default
  int compute_nice = 5;              // nice of the saliency and verifier threads (not realtime)
};

struct DriversConfig {
  std::string camera = "sim";  // sim | v4l2 | replay (the whole head from replay.file)
  std::string ptu = "sim";     // sim | canopen | modbus
  std::string base = "sim";    // sim | external | none
};

struct SimConfig {
  std::string scene;        // resolved against the config file's folder
  double time_scale = 1.0;  // > 1 runs the simulated world faster than real time
  int seed = 0;             // not 0: replaces the scene's noise seed
  // The simulated world as mock hardware behind the real drivers (daemon/devices/mock_hardware.h): with
  // drivers.camera: v4l2 the V4L2 driver runs over a simulated kernel whose cameras see the
  // scene; with drivers.ptu: canopen the CiA 402 master talks over a socketpair CAN bus to
  // simulated drives whose position moves the scene's telephoto camera. For CI and bring-up.
  bool mock_hardware = false;
  // The engine aims with the head: section's calibration instead of the scene's head (which
  // stays the world's truth): for checking a calibration against the simulated world.
  bool head_from_config = false;
};

// The camera: section. left/right/tele (and side_by_side) are the camera driver's own blocks,
// read by camera::parseCameraRig(); frame_pool belongs to the daemon. With drivers.camera: sim
// the scene file's head: block defines the simulated cameras and the blocks are optional (checked
// when present).
struct CameraConfig {
  int frame_pool = 8;    // preallocated frames per stream
  bool has_rig = false;  // left (and right or side_by_side) were given
  camera::CameraRigConfig rig;
};

// The ptu: section, read by pantilt::parsePtuConfig(): limits, profile, stabilisation, and the
// canopen: and modbus: blocks (drivers.ptu picks which one is used). stabilisation_s mirrors
// driver.stabilisation.max_wait_s, the upper bound the search machine sends with every move.
struct PtuConfig {
  pantilt::PtuDriverConfig driver;
  double stabilisation_s = 1.0;  // upper bound on the wait after a move (sec. 4: 1 s)
};

// The base: section, read by pantilt::parseBaseConfig().
using BaseConfig = pantilt::BaseDriverConfig;

// The head's calibration for real cameras (drivers.camera: v4l2): the same key names as a scene
// file's head: block; image sizes come from the cameras. The simulated world uses its scene's.
struct HeadConfig {
  double wide_hfov_deg = 90;                            // head.wide.hfov_deg
  double baseline_m = 0.12;                             // head.wide.baseline_m (its midpoint: head origin)
  double tele_hfov_deg = 12;                            // head.telephoto.hfov_deg
  std::array<double, 3> tele_offset_m{0, -0.04, 0.05};  // head.telephoto.offset_m
  std::array<double, 3> ptu_origin_m{0, -0.10, 0};      // head.ptu.origin_m
  // The calibrated chain's rotations and zero (saccade-calib head; docs/model.md, "PTU
  // kinematics"): rotation vectors in degrees, the PTU's reading at the kinematic zero.
  std::array<double, 3> tele_rotation_deg{0, 0, 0};  // head.telephoto.rotation_deg
  std::array<double, 3> ptu_rotation_deg{0, 0, 0};   // head.ptu.rotation_deg
  std::array<double, 2> ptu_zero_deg{0, 0};          // head.ptu.zero_deg
};

// The sections the core's algorithms read parse straight into the core's own parameter structs
// (issue 15: one definition of each parameter, its default and its meaning). What the daemon adds
// around them (strategy names, views, time-outs, picture folder) sits beside.

// saliency: parses into saliency::SaliencyParams (orientation_cm: itti | joint is
// joint_orientation).
using SaliencyConfig = saliency::SaliencyParams;

// verify: parses into verify::VerifierParams (max_features sets both max_frame_features and
// max_sample_features; ransac_px is ransac_reproj_px); max_sample_side and
// max_sample_pixels are the daemon's, applied when it decodes a sample.
struct VerifyConfig {
  verify::VerifierParams params;
  int max_sample_side = 1024;  // a larger sample is downscaled to this long side first (0: never)
  // A sample whose header declares more pixels is refused before it is decoded (issue 27).
  int max_sample_pixels = 40'000'000;
};

// search:, attention: and kalman: parse into search::SearchParams (params.attention is
// attention::AttentionParams, params.attention.kalman attention::KalmanParams; kalman.r is rho in
// weight units, R = rho / n^2 per group of n). Its stabilisation_s and verify_attempts are
// ptu.stabilisation_s and verify.max_attempts: machineParams() fills them in. The rest is the
// daemon's.
struct SearchConfig {
  search::SearchParams params;
  std::string strategy = "B1T1K1";  // B0T0K0 | B1T0K0 | B1T1K0 | B1T1K1 | B1T1K1D
  int views = 4;
  double rotate_deg = 90;
  double timeout_s = 3600;
  std::string output_dir;  // pictures per fixation and view (picture_log.h); "" off

  // The daemon's budgets: a search of four views ends within 180 s of robot time (the last
  // fixation or turn may pass max_time_s by a few seconds); the fixation budget is the second bound.
  SearchConfig() {
    params.max_fixations = 1000;
    params.max_time_s = 170;
  }
};

// Prometheus metrics (metrics.h): node_exporter's textfile collector reads textfile.
struct MetricsConfig {
  std::string textfile;   // rewritten atomically every interval_s; "" off
  double interval_s = 5;  // 0.5..3600
};

struct LoggingConfig {
  std::string level = "info";  // trace | debug | info | warn | error
  std::string sink = "auto";   // auto (journal under systemd) | journal | stderr
};

// Fault knobs for the tests; never set in a shipped configuration.
struct DebugConfig {
  std::string hang_thread;  // a thread name from threads.h that stops its heartbeat
  double hang_after_s = 0;
};

// record: (docs/recording.md): always-on recording into the daemon's own folder, one bag per
// search, the oldest removed past max_bytes; and where `record start` spools a client's bag.
struct RecordConfig {
  std::string dir;                          // "" off
  double max_bytes = 1024.0 * 1024 * 1024;  // every bag of dir together (and one bag's own cap)
  std::string spool_dir;                    // "": $STATE_DIRECTORY, else $TMPDIR, else /tmp
  int image_slots = 16;                     // images queued for the recorder thread before drops
};

// replay: (drivers.camera: replay): the recording whose frames, PTU and base the devices replay.
struct ReplayConfig {
  std::string file;
};

struct Config {
  std::string path;  // the file it came from
  ControlConfig control;
  ThreadConfig threads;
  DriversConfig drivers;
  SimConfig sim;
  CameraConfig camera;
  PtuConfig ptu;
  BaseConfig base;
  HeadConfig head;
  SaliencyConfig saliency;
  VerifyConfig verify;
  SearchConfig search;  // search:, attention:, kalman:
  LoggingConfig logging;
  MetricsConfig metrics;
  DebugConfig debug;
  FaultsConfig faults;  // faults: (daemon/engine/faults.h; docs/config.md "faults:")
  RecordConfig record;
  ReplayConfig replay;
};

// The search machine's parameters: search.params with the values it shares with other sections
// (ptu.stabilisation_s, verify.max_attempts).
search::SearchParams machineParams(const Config& c);

// Reads and validates a configuration file. Throws ConfigError naming file:line:column and the
// field for every problem: syntax, unknown keys, wrong types, values out of range.
Config loadConfig(const std::string& path);
// The same from text; name is used in messages and base_dir resolves relative paths.
Config parseConfig(const std::string& text, const std::string& name, const std::string& base_dir);

// "" or why control.group cannot work here: it names a group this system does not have
// ("FILE:LINE:COLUMN: control.group: ..."). Start-up, --check-config and SIGHUP refuse it; tools
// that read the file for other sections do not ask.
std::string controlGroupError(const ControlConfig& c);

// The schema's restart keys (config/schema.h) whose values differ: they cannot be applied on
// SIGHUP without restarting threads or devices ("" when none).
std::string unsafeReloadDifferences(const Config& running, const Config& loaded);
// What a SIGHUP applies: loaded, with every restart key's running value.
Config reloadedConfig(const Config& running, const Config& loaded);

}  // namespace saccade::daemon
