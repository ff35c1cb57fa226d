// The real saccaded binary on the hardware configuration: config/robot.yaml and config/sim.yaml
// pass --check-config and broken variants of robot.yaml exit 78 naming file:line; V4L2 without
// cameras exits 69 with the device named; a search over a real Modbus TCP link to the real
// saccade-ptu-sim (simulated cameras); the external robot base answered over the socket.
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "daemon_harness.h"
#include "hardware_fixture.h"

namespace saccade::test {
namespace {

using namespace hw;  // NOLINT(google-build-using-namespace)

const std::string kRobot = std::string(SACCADE_SOURCE_DIR) + "/config/robot.yaml";
const std::string kSim = std::string(SACCADE_SOURCE_DIR) + "/config/sim.yaml";

// 1-based line of the first occurrence of `what` in text.
int lineOf(const std::string& text, const std::string& what) {
  const auto pos = text.find(what);
  if (pos == std::string::npos) return -1;
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(pos), '\n'));
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << "robot.yaml no longer has: " << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

// ---------------------------------------------------------------- configuration

TEST(HardwareConfig, RobotAndSimConfigurationsPassCheckConfig) {
  for (const auto& path : {kRobot, kSim}) {
    auto [code, out] = shell(binDir() + "/saccaded --check-config -c " + path);
    EXPECT_EQ(code, 0) << path << ": " << out;
    EXPECT_NE(out.find("configuration is valid"), std::string::npos) << out;
  }
}

TEST(HardwareConfig, BrokenRobotYamlExits78NamingFileAndLine) {
  TempDir dir;
  const std::string robot = readFile(kRobot);
  ASSERT_FALSE(robot.empty());
  struct Case {
    std::string from, to;  // the edit
    std::string at;        // text on the line the message must name (after the edit)
    std::string expect;    // the field and why
  };
  const Case cases[] = {
      // An unknown key inside a camera block (camera/camera_yaml.cpp).
      {"    format: mjpeg                     # mjpeg | yuyv\n", "    format: mjpeg\n    colour: red\n",
       "    colour: red", "camera.left.colour: unknown key"},
      // A bad range in the ptu: section (pantilt/ptu_config.cpp).
      {"  tilt_max_deg: 60\n", "  tilt_max_deg: 600\n", "  tilt_max_deg: 600",
       "ptu.tilt_max_deg: must be in [-180, 180]"},
      // An unknown key in the Modbus block.
      {"    slave_id: 1\n", "    slave_id: 1\n    parity_bits: 2\n", "    parity_bits: 2",
       "ptu.modbus.parity_bits: unknown key"},
      // The base: section.
      {"  external_timeout_s: 60 ", "  external_timeout_s: 0 ", "  external_timeout_s: 0",
       "base.external_timeout_s: must be in"},
      // A camera value of the wrong kind.
      {"    fps: 30\n", "    fps: fast\n", "    fps: fast", "camera.left.fps: 'fast' is not a valid value"},
      // The daemon's own keys in the same file.
      {"drivers:\n", "drivers:\n  gripper: none\n", "  gripper: none", "drivers.gripper: unknown key"},
      {"  base: external ", "  base: tank ", "  base: tank", "drivers.base: 'tank' is not one of: sim, external, none"},
      // A key the daemon used to read gets the key that replaced it.
      {"  frame_pool: 8 ", "  wide_width: 640\n  frame_pool: 8 ", "  wide_width: 640",
       "camera.wide_width: replaced by camera.left.width"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.to);
    const std::string text = replaced(robot, c.from, c.to);
    const int line = lineOf(text, c.at);
    ASSERT_GT(line, 0);
    auto [code, out] = runWithConfig(dir, text, {"--check-config"});
    EXPECT_EQ(code, 78) << out;
    EXPECT_NE(out.find("check.yaml:" + std::to_string(line) + ":"), std::string::npos)
        << "expected line " << line << ": " << out;
    EXPECT_NE(out.find(c.expect), std::string::npos) << out;
  }
}

TEST(HardwareConfig, EffectiveConfigurationShowsTheDriverSections) {
  TempDir dir;
  DaemonOptions o;
  o.config_yaml =
      baseConfig(dir) + "ptu:\n  stabilisation_s: 0.4\n  modbus:\n    port: 1600\nbase:\n  external_timeout_s: 12\n";
  Daemon d(dir, o);
  ASSERT_TRUE(d.waitReady()) << d.log();
  Client c;
  ASSERT_TRUE(c.connect(d.socket()));
  auto r = c.request(req("config"));
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  const json& cfg = r["result"];
  EXPECT_DOUBLE_EQ(cfg["ptu"]["stabilisation_s"].get<double>(), 0.4);
  EXPECT_EQ(cfg["ptu"]["modbus"]["port"], 1600);
  EXPECT_EQ(cfg["ptu"]["modbus"]["pan"]["enable"]["table"], "coil");
  EXPECT_DOUBLE_EQ(cfg["base"]["external_timeout_s"].get<double>(), 12);
  EXPECT_EQ(cfg["camera"]["frame_pool"], 8);
  // base_confirm needs an external base.
  EXPECT_EQ(errorCode(c.request(req("base_confirm", {{"request", 1}, {"ok", true}}))), "invalid_state");
  EXPECT_EQ(errorCode(c.request(req("base_confirm", {{"ok", true}}))), "bad_request");
  EXPECT_EQ(errorCode(c.request(req("base_confirm", {{"request", 1}, {"ok", true}, {"heading", "north"}}))),
            "bad_request");
}

// ---------------------------------------------------------------- devices

// saccade-ptu-sim as a child process on a free TCP port of 127.0.0.1.

TEST(HardwareEngine, V4l2WithoutCamerasExits69NamingTheDevice) {
  TempDir dir;
  // robot.yaml as shipped: three V4L2 cameras by-id that this machine does not have.
  const auto t0 = Clock::now();
  auto [code, out] = runWithConfig(dir, readFile(kRobot) + "logging:\n  sink: stderr\n");
  EXPECT_EQ(code, 69) << out;  // EX_UNAVAILABLE
  EXPECT_NE(out.find("cannot open the devices"), std::string::npos) << out;
  EXPECT_NE(out.find("camera 'left'"), std::string::npos) << out;
  EXPECT_NE(out.find("/dev/v4l/by-id/usb-ELP_Stereo_Left_SN0001-video-index0"), std::string::npos) << out;
  EXPECT_LT(Clock::now() - t0, scaled(Ms(10000)));
  // The same with a plain node name and the Modbus PTU: the cameras are opened first, so the PTU
  // is never powered.
  PtuSim sim(dir);
  ASSERT_GT(sim.port(), 0);
  std::string robot = readFile(kRobot);
  robot = replaced(robot, "  ptu: canopen ", "  ptu: modbus ");
  robot = replaced(robot, "    device: /dev/v4l/by-id/usb-ELP_Stereo_Left_SN0001-video-index0",
                   "    device: /dev/video-nonexistent");
  robot = replaced(robot, "    transport: rtu ", "    transport: tcp ");
  robot = replaced(robot, "    host: 192.168.10.20 ", "    host: 127.0.0.1 ");
  robot = replaced(robot, "    port: 502\n", "    port: " + std::to_string(sim.port()) + "\n");
  auto [code2, out2] = runWithConfig(dir, robot + "logging:\n  sink: stderr\n");
  EXPECT_EQ(code2, 69) << out2;
  EXPECT_NE(out2.find("/dev/video-nonexistent"), std::string::npos) << out2;
  const std::string simlog = sim.stop();
  EXPECT_NE(simlog.find("saccade-ptu-sim: 0 requests"), std::string::npos) << simlog;
}

TEST(HardwareEngine, CanopenWithoutTheBusExits69NamingTheInterface) {
  if (::access("/sys/class/net/can0", F_OK) == 0)
    GTEST_SKIP() << "this machine has a can0 interface: a real PTU might answer";
  TempDir dir;
  auto [code, out] = runWithConfig(dir, baseConfig(dir) + "drivers:\n  camera: sim\n  ptu: canopen\n");
  EXPECT_EQ(code, 69) << out;
  EXPECT_NE(out.find("ptu (canopen on can0): configure"), std::string::npos) << out;
}

TEST(HardwareEngine, UnreachableModbusPtuExits69NamingTheLink) {
  TempDir dir;
  int port = 0;
  {
    PtuSim sim(dir);  // a port that was free a moment ago and is closed now
    port = sim.port();
  }
  ASSERT_GT(port, 0);
  const std::string yaml = baseConfig(dir) + "drivers:\n  camera: sim\n  ptu: modbus\n" + modbusPtu(port);
  auto [code, out] = runWithConfig(dir, yaml);
  EXPECT_EQ(code, 69) << out;
  EXPECT_NE(out.find("ptu (modbus tcp 127.0.0.1:" + std::to_string(port) + "): configure"), std::string::npos) << out;
}

TEST(HardwareEngine, SearchOverModbusTcpAgainstSaccadePtuSimFindsTheTarget) {
  TempDir dir;
  PtuSim sim(dir);
  ASSERT_GT(sim.port(), 0);
  DaemonOptions o;
  o.config_yaml = baseConfig(dir) + "drivers:\n  camera: sim\n  ptu: modbus\n  base: sim\n" + modbusPtu(sim.port()) +
                  "base:\n  seconds_per_90_deg: 0.3\nverify:\n  max_attempts: 3\n";
  Daemon d(dir, o);
  ASSERT_TRUE(d.waitReady(Ms(10000))) << d.log();
  Client w, c;
  ASSERT_TRUE(w.connect(d.socket()) && c.connect(d.socket()));
  ASSERT_TRUE(w.request(req("watch")).value("ok", false));
  // Powered and idle over Modbus before any search.
  auto st = c.request(req("status"));
  ASSERT_TRUE(st["result"].contains("devices")) << st.dump();
  EXPECT_EQ(st["result"]["devices"]["ptu"]["driver"], "modbus");
  EXPECT_EQ(st["result"]["devices"]["ptu"]["state"], "active");
  const std::string sample = std::string(SACCADE_DATA_DIR) + "/box.png";
  auto r = c.request(req("search", {{"sample", sample}, {"count", 1}, {"views", 1}}));
  ASSERT_TRUE(r.value("ok", false)) << r.dump() << d.log();
  // The first target of the default scene (azimuth 8, elevation 3) is found by a fixation the PTU
  // reached over Modbus: the daemon reports the pose it read back from the simulator.
  const json fix = waitEvent(w, "fixation", Ms(20000));
  ASSERT_FALSE(fix.is_null()) << d.log();
  const json det = waitEvent(w, "detection", Ms(30000));
  ASSERT_FALSE(det.is_null()) << d.log();
  EXPECT_NEAR(det["azimuth"].get<double>(), 8.0, 3.0);
  EXPECT_NEAR(det["elevation"].get<double>(), 3.0, 4.0);
  ASSERT_FALSE(waitEvent(w, "state", Ms(10000), "done").is_null()) << d.log();
  st = c.request(req("status"))["result"];
  EXPECT_EQ(st["search"]["found"], 1);
  const json& ptu = st["devices"]["ptu"];
  EXPECT_GE(ptu["counters"]["moves"].get<int>(), 1) << ptu.dump();
  EXPECT_EQ(ptu["counters"]["faults"], 0);
  EXPECT_EQ(ptu["counters"]["rejected_moves"], 0);
  EXPECT_TRUE(ptu["last_fault"].is_null());
  // saccadectl shows the PTU counters.
  auto [code, out] = shell(binDir() + "/saccadectl --socket " + d.socket() + " status");
  EXPECT_EQ(code, 0) << out;
  EXPECT_NE(out.find("ptu:     modbus active"), std::string::npos) << out;
  EXPECT_NE(out.find("moves="), std::string::npos) << out;
  EXPECT_NE(out.find("last fault: none"), std::string::npos) << out;
  // SIGTERM powers the drives off and closes the link within 2 s; the simulator saw the moves.
  const auto t0 = Clock::now();
  d.signal(SIGTERM);
  EXPECT_EQ(d.waitExit(Ms(3000)), 0) << d.log();
  EXPECT_LT(Clock::now() - t0, scaled(Ms(2000)));
  const std::string simlog = sim.stop();
  unsigned long long requests = 0;
  ASSERT_EQ(std::sscanf(simlog.c_str(), "saccade-ptu-sim: %llu requests", &requests), 1) << simlog;
  EXPECT_GT(requests, 20u) << simlog;
}

TEST(HardwareEngine, PtuFaultOverModbusIsReportedWithItsCounters) {
  // The drive answers at start-up, then its simulator goes away: the PTU faults, the search fails
  // with the link's words, the daemon lives on and status shows the fault.
  TempDir dir;
  auto sim = std::make_unique<PtuSim>(dir);
  ASSERT_GT(sim->port(), 0);
  DaemonOptions o;
  o.config_yaml = baseConfig(dir) + "drivers:\n  camera: sim\n  ptu: modbus\n  base: sim\n" + modbusPtu(sim->port()) +
                  "base:\n  seconds_per_90_deg: 0.3\n";
  Daemon d(dir, o);
  ASSERT_TRUE(d.waitReady(Ms(10000))) << d.log();
  sim.reset();  // the drive goes away
  Client w, c;
  ASSERT_TRUE(w.connect(d.socket()) && c.connect(d.socket()));
  ASSERT_TRUE(w.request(req("watch")).value("ok", false));
  auto r =
      c.request(req("search", {{"sample", std::string(SACCADE_DATA_DIR) + "/box.png"}, {"count", 1}, {"views", 1}}));
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  // The one recovery policy (recovery.h) answers a lost link as any recoverable PTU fault: the
  // move is re-sent once (faults.recovery.ptu_retries), the driver tries to reconnect, and with the
  // drive still gone the search fails with the link's words.
  const json retry = waitEvent(w, "fault", Ms(20000));
  ASSERT_FALSE(retry.is_null()) << d.log();
  expectReport(retry, "ptu", "ptu_link", "retry", "ptu (modbus tcp");
  const json report = waitEvent(w, "fault", Ms(20000));
  ASSERT_FALSE(report.is_null()) << d.log();
  expectReport(report, "ptu", "ptu_link", "fault", "ptu (modbus tcp");
  EXPECT_NE(report.value("message", "").find("fault: ptu: ptu (modbus tcp"), std::string::npos) << report.dump();
  EXPECT_NE(report.value("detail", "").find("reconnect"), std::string::npos) << report.dump();
  // ...then the machine reports the state change, then the fault with its message.
  ASSERT_FALSE(waitEvent(w, "state", Ms(20000), "failed").is_null()) << d.log();
  ASSERT_FALSE(waitMessage(w, "fault", "ptu (modbus tcp", Ms(5000)).is_null()) << d.log();
  auto st = c.request(req("status"))["result"];
  // Counted where an operator looks: counters and the search's faults by kind.
  EXPECT_EQ(st["counters"]["faults_reported"], 2) << st.dump();
  EXPECT_EQ(st["counters"]["faults_fatal"], 1) << st.dump();
  EXPECT_EQ(st["counters"]["faults_injected"], 0) << st.dump();
  EXPECT_EQ(st["search"]["faults"]["reported"]["ptu_link"], 2) << st.dump();
  EXPECT_TRUE(st["search"]["faults"]["injected"].empty()) << st.dump();
  EXPECT_EQ(st["search"]["machine_state"], "fault") << st.dump();
  const json& ptu = st["devices"]["ptu"];
  EXPECT_TRUE(ptu["last_fault"].is_string()) << ptu.dump();
  EXPECT_GE(ptu["counters"]["faults"].get<int>() + ptu["counters"]["link_errors"].get<int>() +
                ptu["counters"]["timeouts"].get<int>(),
            1)
      << ptu.dump();
  auto [code, out] = shell(binDir() + "/saccadectl --socket " + d.socket() + " status");
  EXPECT_EQ(code, 0) << out;
  EXPECT_EQ(out.find("last fault: none"), std::string::npos) << out;
}

// ---------------------------------------------------------------- the external base

std::string externalBase(double timeout_s) {
  // Simulated cameras and PTU in real time; the base turns when the test says so. Few candidates
  // per view keep each view short.
  return "drivers:\n  camera: sim\n  ptu: sim\n  base: external\nbase:\n  external_timeout_s: " +
         std::to_string(timeout_s) +
         "\nptu:\n  stabilisation_s: 0.2\n  max_speed_deg_s: 360\n  accel_deg_s2: 3600\n"
         "attention:\n  bands: [[200, 255]]\n  max_candidates: 2\nverify:\n  max_attempts: 2\n";
}

TEST(HardwareEngine, ExternalBaseRotatesWhenTheControllerConfirms) {
  TempDir dir;
  DaemonOptions o;
  o.config_yaml = baseConfig(dir) + externalBase(30);
  Daemon d(dir, o);
  ASSERT_TRUE(d.waitReady(Ms(10000))) << d.log();
  Client w, c;
  ASSERT_TRUE(w.connect(d.socket()) && c.connect(d.socket()));
  ASSERT_TRUE(w.request(req("watch")).value("ok", false));
  // Three boxes in three views: the search ends after the third view (with a fourth box asked
  // for, the second pass would turn the base back to the first view).
  auto r =
      c.request(req("search", {{"sample", std::string(SACCADE_DATA_DIR) + "/box.png"}, {"count", 3}, {"views", 3}}));
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  // The first view is where the head stands: no request. Then one request per further view.
  std::vector<double> headings;
  std::uint64_t last_request = 0;
  for (int view = 1; view < 3; ++view) {
    const json rq = waitEvent(w, "rotate_request", Ms(30000));
    ASSERT_FALSE(rq.is_null()) << d.log();
    ASSERT_TRUE(rq["request"].is_number_integer()) << rq.dump();
    const auto id = rq["request"].get<std::uint64_t>();
    EXPECT_GT(id, last_request);
    last_request = id;
    EXPECT_NEAR(rq["delta"].get<double>(), 90.0, 1e-6) << rq.dump();
    EXPECT_DOUBLE_EQ(rq["timeout_s"].get<double>(), 30);
    headings.push_back(rq["heading"].get<double>());
    // status shows the pending request while the base waits.
    auto st = c.request(req("status"))["result"];
    EXPECT_EQ(st["devices"]["base"]["pending"]["request"], id) << st.dump();
    EXPECT_EQ(st["detail"], "rotating");
    // A wrong id is refused; the right one turns the base (to the heading the robot reports).
    EXPECT_EQ(errorCode(c.request(req("base_confirm", {{"request", id + 7}, {"ok", true}}))), "invalid_state");
    if (view == 1) {
      auto ok = c.request(req("base_confirm", {{"request", id}, {"ok", true}, {"heading", rq["heading"]}}));
      EXPECT_TRUE(ok.value("ok", false)) << ok.dump();
    } else {  // the operator's way
      auto [code, out] = shell(binDir() + "/saccadectl --socket " + d.socket() + " base-confirm " + std::to_string(id) +
                               " --heading 180");
      EXPECT_EQ(code, 0) << out;
    }
    // Answered once only.
    EXPECT_EQ(errorCode(c.request(req("base_confirm", {{"request", id}, {"ok", true}}))), "invalid_state");
    const json v = waitEvent(w, "view", Ms(10000));
    ASSERT_FALSE(v.is_null()) << d.log();
    EXPECT_NE(v["message"].get<std::string>().find("heading " + std::to_string(90 * view)), std::string::npos)
        << v.dump();
  }
  EXPECT_EQ(headings, (std::vector<double>{90.0, 180.0}));
  const json done = waitEvent(w, "done", Ms(30000));
  ASSERT_FALSE(done.is_null()) << d.log();
  auto st = c.request(req("status"))["result"];
  EXPECT_DOUBLE_EQ(st["devices"]["base"]["heading"].get<double>(), 180.0);
  EXPECT_TRUE(st["devices"]["base"]["pending"].is_null());
  // The third box ends the search inside the third view: two views searched to their end.
  EXPECT_EQ(st["search"]["found"], 3) << st.dump();
  EXPECT_EQ(st["search"]["views_searched"], 2);
}

TEST(HardwareEngine, ExternalBaseWithoutConfirmationIsAFault) {
  TempDir dir;
  DaemonOptions o;
  o.config_yaml = baseConfig(dir) + externalBase(1.0);
  Daemon d(dir, o);
  ASSERT_TRUE(d.waitReady(Ms(10000))) << d.log();
  Client w, c;
  ASSERT_TRUE(w.connect(d.socket()) && c.connect(d.socket()));
  ASSERT_TRUE(w.request(req("watch")).value("ok", false));
  auto r =
      c.request(req("search", {{"sample", std::string(SACCADE_DATA_DIR) + "/box.png"}, {"count", 4}, {"views", 2}}));
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  const json rq = waitEvent(w, "rotate_request", Ms(30000));
  ASSERT_FALSE(rq.is_null()) << d.log();
  // The engine's report (device, kind, action), the state change, then the machine's fault.
  const json report = waitEvent(w, "fault", Ms(10000));
  ASSERT_FALSE(report.is_null()) << d.log();
  expectReport(report, "base", "base_error", "fault", "no confirmation of rotate request");
  ASSERT_FALSE(waitEvent(w, "state", Ms(10000), "failed").is_null()) << d.log();
  ASSERT_FALSE(waitMessage(w, "fault", "no confirmation of rotate request", Ms(5000)).is_null()) << d.log();
  auto st = c.request(req("status"))["result"];
  EXPECT_EQ(st["counters"]["faults_reported"], 1) << st.dump();
  EXPECT_EQ(st["counters"]["faults_fatal"], 1) << st.dump();
  EXPECT_EQ(st["search"]["faults"]["reported"]["base_error"], 1) << st.dump();
  // Too late now: the request is void.
  EXPECT_EQ(errorCode(c.request(req("base_confirm", {{"request", rq["request"]}, {"ok", true}}))), "invalid_state");
  // The controller may also report failure; the next search's request is answered ok: false.
  auto r2 =
      c.request(req("search", {{"sample", std::string(SACCADE_DATA_DIR) + "/box.png"}, {"count", 4}, {"views", 2}}));
  ASSERT_TRUE(r2.value("ok", false)) << r2.dump();
  const json rq2 = waitEvent(w, "rotate_request", Ms(30000));
  ASSERT_FALSE(rq2.is_null()) << d.log();
  auto no = c.request(req("base_confirm", {{"request", rq2["request"]}, {"ok", false}, {"reason", "bumper pressed"}}));
  EXPECT_TRUE(no.value("ok", false)) << no.dump();
  // The machine reports the state change first, then the fault with its message.
  ASSERT_FALSE(waitEvent(w, "state", Ms(10000), "failed").is_null()) << d.log();
  ASSERT_FALSE(waitMessage(w, "fault", "bumper pressed", Ms(5000)).is_null()) << d.log();
}

}  // namespace
}  // namespace saccade::test
