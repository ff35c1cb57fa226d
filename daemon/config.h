// saccaded's configuration: the Config value loaded from YAML and validated field by field.
// loadConfig() is the one place that throws (ConfigError, with file:line:column); Config is a value.
#pragma once

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "camera/camera_yaml.h"
#include "faults.h"  // FaultsConfig: the faults: section (fault injection, recovery policy)
#include "pantilt/ptu_config.h"

namespace saccade::daemon {

// A configuration error with the position it came from ("sim.yaml:12:5: control.max_clients: ...").
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr int kExitConfig = 78;  // EX_CONFIG (sysexits.h)

struct ControlConfig {
  std::string socket = "/run/saccade/control.sock";
  std::string group = "saccade";  // peers in this group (and root) may change things
  int socket_mode = 0660;
  int max_clients = 32;
  int max_line_bytes = 4096;            // a longer request line is refused and the client dropped
  double idle_timeout_s = 300;          // a client without traffic for this long is dropped
  int max_output_bytes = 1 << 20;       // unsent bytes for one client before it is dropped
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
  // The simulated world as mock hardware behind the real drivers (daemon/mock_hardware.h): with
  // drivers.camera: v4l2 the V4L2 driver runs over a simulated kernel whose cameras see the
  // scene; with drivers.ptu: canopen the CiA 402 master talks over a socketpair CAN bus to
  // simulated drives whose position moves the scene's telephoto camera. For CI and bring-up.
  bool mock_hardware = false;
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
};

struct SaliencyConfig {
  int output_level = 4;
  double gabor_wavelength = 4;
  double gabor_sigma = 1.5;
  int gabor_size = 5;
  std::string orientation_cm = "itti";  // itti | joint (saliency::SaliencyParams::joint_orientation)
};

struct Band {
  int min = 0;
  int max = 255;
};

struct AttentionConfig {
  std::vector<Band> bands{{200, 255}, {150, 200}, {100, 150}, {50, 100}};  // descending, disjoint
  int min_region_px = 256;                                                 // input-image pixels
  int max_candidates = 5;                                                  // per band
  bool lower_bands = true;  // a band without a target hands over to the next (false: the first band only)
};

struct KalmanConfig {
  double q = 0.02;  // process noise variance, Q = q I (eqs. 6-10)
  double r = 1.0;   // rho: R = rho / n^2 per group of n weights (the same gain in every group)
  double p0 = 1.0;  // initial covariance P0 = p0 I
};

struct VerifyConfig {
  int min_inliers = 15;
  int max_attempts = 10;  // extractions and matchings per candidate (sec. 4.1)
  double ratio = 0.75;    // Lowe's ratio test
  int max_features = 1500;
  double ransac_px = 3.0;
  int max_sample_side = 1024;      // a larger sample is downscaled to this long side first (0: never)
  int early_negative_matches = 0;  // stop a candidate's attempts after a frame with fewer matches (0: never)
};

struct SearchConfig {
  std::string strategy = "B1T1K1";  // B0T0K0 | B1T0K0 | B1T1K0 | B1T1K1 | B1T1K1D
  // The sample-evidence map and its first pass (search::SearchParams, docs/model.md).
  bool sample_evidence = true;
  double evidence_weight = 0.5;
  double evidence_full = 6.0;
  double evidence_min = 3.0;
  double evidence_weak = 1.0;
  // Appearance cues and the complete search (search::SearchParams, docs/model.md).
  bool cues = true;
  double cue_min = 0.6;
  double exemplar_min = 0.6;
  bool complete = true;
  double coverage_target_fraction = 0.5;
  double coverage_min_new = 0.1;
  double max_modelled_s = 0;                    // 0: no budget in modelled seconds
  std::string contribution_region = "outline";  // outline | candidate_box
  std::string contribution_cms = "retuned";     // retuned | measured
  bool verify_hint = false;                     // verify on a crop around where the candidate should appear
  bool contrast_contributions = false;          // eqs. 2, 3 on target-to-view contrast (docs/model.md)
  int views = 4;
  double rotate_deg = 90;
  int max_fixations = 1000;  // a complete search of 4 views (the coverage pass) takes up to ~900
  double timeout_s = 3600;
  std::string output_dir;  // pictures per fixation and view (picture_log.h); "" off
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
  AttentionConfig attention;
  KalmanConfig kalman;
  VerifyConfig verify;
  SearchConfig search;
  LoggingConfig logging;
  MetricsConfig metrics;
  DebugConfig debug;
  FaultsConfig faults;  // faults: (daemon/faults.h; docs/config.md "faults:")
  RecordConfig record;
  ReplayConfig replay;
};

// Reads and validates a configuration file. Throws ConfigError naming file:line:column and the
// field for every problem: syntax, unknown keys, wrong types, values out of range.
Config loadConfig(const std::string& path);
// The same from text; name is used in messages and base_dir resolves relative paths.
Config parseConfig(const std::string& text, const std::string& name, const std::string& base_dir);

// Which fields may change on SIGHUP without restarting threads or devices; returns the names of
// the fields that differ but cannot be applied ("" when none).
std::string unsafeReloadDifferences(const Config& running, const Config& loaded);

}  // namespace saccade::daemon
