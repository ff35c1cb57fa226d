// The robot path in CI (issue 15): saccaded on config/robot.yaml as shipped, but with the
// simulated world as mock hardware behind its real drivers (sim.mock_hardware,
// daemon/devices/mock_hardware.h): the V4L2 driver over a simulated kernel whose cameras see the scene,
// the CiA 402 master over a socketpair CAN bus to simulated drives, or Modbus TCP to
// saccade-ptu-sim, whose position moves the scene's telephoto camera.
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "daemon_harness.h"
#include "hardware_fixture.h"

namespace saccade::test {
namespace {

using namespace hw;  // NOLINT(google-build-using-namespace)

const std::string kRobot = std::string(SACCADE_SOURCE_DIR) + "/config/robot.yaml";

std::string replacedIn(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << "robot.yaml no longer has: " << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

// robot.yaml with the world behind its drivers: the base simulated (the world turns), the
// telephoto the scene's size, 10 fps sensors (the mock renders every frame), a quick base.
std::string robotOnMockHardware(const std::string& extra = "") {
  std::string y = readFile(kRobot);
  y = replacedIn(y, "  base: external ", "  base: sim ");
  y = replacedIn(y, "    width: 1920\n    height: 1080\n", "    width: 1280\n    height: 960\n");
  for (int i = 0; i < 3; ++i) y = replacedIn(y, "    fps: 30\n", "    fps: 10\n");
  y = replacedIn(y, "  seconds_per_90_deg: 5.0 ", "  seconds_per_90_deg: 0.5 ");
  y = replacedIn(y, "  settle_s: 0.5\n", "  settle_s: 0.1\n");
  return y + "sim:\n  scene: " + std::string(SACCADE_SOURCE_DIR) +
         "/config/scenes/default.yaml\n  mock_hardware: true\n"
         "logging:\n  sink: stderr\n  level: debug\n" +
         extra;
}

class RobotPath : public ::testing::Test {
 protected:
  void start(const std::string& yaml) {
    DaemonOptions o;
    o.config_yaml = yaml;
    daemon_ = std::make_unique<Daemon>(dir_, o);
    ASSERT_TRUE(daemon_->waitReady(Ms(15000))) << daemon_->log();
    ASSERT_TRUE(watch_.connect(daemon_->socket()) && ctl_.connect(daemon_->socket()));
    ASSERT_TRUE(watch_.request(req("watch")).value("ok", false));
  }
  json search(int count = 4, int views = 4) {
    return ctl_.request(
        req("search", {{"sample", std::string(SACCADE_DATA_DIR) + "/box.png"}, {"count", count}, {"views", views}}));
  }
  // Waits for the search to end (done or failed); the last status.
  json finish(Ms timeout = Ms(120000)) {
    const auto deadline = Clock::now() + scaled(timeout);
    while (Clock::now() < deadline) {
      const json e = waitEventUntil(watch_, "state", deadline);
      if (e.is_null()) break;
      const std::string s = e.value("state", "");
      if (s == "done" || s == "failed" || s == "stopped") break;
    }
    return ctl_.request(req("status"))["result"];
  }
  // Every target of the default scene found and judged true by the world's ground truth.
  void expectAllFound(const json& st) {
    EXPECT_EQ(st["state"], "done") << st.dump() << daemon_->log();
    EXPECT_EQ(st["search"]["found"], 4) << st.dump();
    EXPECT_EQ(st["search"]["found_true"], 4) << st.dump();
    EXPECT_EQ(st["search"]["false_positives"], 0) << st.dump();
  }

  TempDir dir_;
  std::unique_ptr<Daemon> daemon_;
  Client watch_, ctl_;
};

TEST_F(RobotPath, V4l2AndCanopenOverMockHardwareFindEveryTarget) {
  start(robotOnMockHardware());
  json st = ctl_.request(req("status"))["result"];
  EXPECT_EQ(st["devices"]["ptu"]["driver"], "canopen") << st.dump();
  EXPECT_EQ(st["devices"]["ptu"]["state"], "active") << st.dump();
  ASSERT_TRUE(search().value("ok", false)) << daemon_->log();
  st = finish();
  expectAllFound(st);
  // The frames came through the V4L2 driver (its own counters: paired left/right buffers) and
  // every move through the CiA 402 master.
  const json& cams = st["devices"]["cameras"];
  EXPECT_EQ(cams["driver"], "v4l2") << cams.dump();
  EXPECT_GT(cams["wide"]["pairs"].get<int>(), 4) << cams.dump();
  EXPECT_GT(cams["wide"]["left"]["frames"].get<int>(), 4) << cams.dump();
  EXPECT_GT(cams["tele"]["frames"].get<int>(), 4) << cams.dump();
  const json& ptu = st["devices"]["ptu"];
  EXPECT_GE(ptu["counters"]["moves"].get<int>(), 4) << ptu.dump();
  EXPECT_EQ(ptu["counters"]["faults"], 0) << ptu.dump();
  EXPECT_EQ(st["counters"]["faults_reported"], 0) << st.dump();
}

TEST_F(RobotPath, ModbusTcpToPtuSimWithV4l2CamerasFindsEveryTarget) {
  PtuSim sim(dir_);
  ASSERT_GT(sim.port(), 0);
  std::string y = robotOnMockHardware();
  y = replacedIn(y, "  ptu: canopen ", "  ptu: modbus ");
  y = replacedIn(y, "    transport: rtu ", "    transport: tcp ");
  y = replacedIn(y, "    host: 192.168.10.20 ", "    host: 127.0.0.1 ");
  y = replacedIn(y, "    port: 502\n", "    port: " + std::to_string(sim.port()) + "\n");
  start(y);
  ASSERT_TRUE(search().value("ok", false)) << daemon_->log();
  const json st = finish();
  expectAllFound(st);
  EXPECT_EQ(st["devices"]["ptu"]["driver"], "modbus");
  EXPECT_GE(st["devices"]["ptu"]["counters"]["moves"].get<int>(), 4);
}

TEST_F(RobotPath, InjectedFaultsOnTheRobotPathAreReportedAndRecovered) {
  // The fault wrappers sit around the real drivers here: a camera that vanishes for two grabs
  // (between requests or during one: the V4L2 stream is read all the time), a refused move and a
  // verifier that throws, each recovered as in the simulated world.
  start(
      robotOnMockHardware("faults:\n  camera_disconnect: {at: [2], count: 2}\n  ptu_refused: {at: [2]}\n"
                          "  verifier_throws: {at: [1]}\n  recovery: {camera_retries: 3, ptu_retries: 1}\n"));
  ASSERT_TRUE(search().value("ok", false)) << daemon_->log();
  const json st = finish();
  expectAllFound(st);
  const json& reported = st["search"]["faults"]["reported"];
  // Two disconnected grabs in a row between requests are one outage: reported once. The stream
  // is read before the search starts too, so the outage may come before it: the totals since
  // start (status.faults) have it either way; search.faults has the search's own only.
  EXPECT_GE(st["faults"]["reported"].value("camera_disconnect", 0), 1) << st.dump();
  EXPECT_EQ(st["faults"]["injected"]["camera_disconnect"], 2) << st.dump();
  EXPECT_EQ(reported["ptu_refused"], 1) << st.dump();
  EXPECT_EQ(reported["verifier_throws"], 1) << st.dump();
  EXPECT_EQ(st["counters"]["faults_injected"], 4) << st.dump();
  EXPECT_EQ(st["counters"]["faults_fatal"], 0) << st.dump();
}

TEST_F(RobotPath, ADroppedModbusLinkIsReconnectedAndTheSearchGoesOn) {
  // The drive's Modbus TCP server goes away after the first detection and comes back on the same
  // port: the driver reconnects (today's search goes on), where before every later move failed
  // with "Bad file descriptor" until the daemon restarted.
  auto sim = std::make_unique<PtuSim>(dir_);
  const int port = sim->port();
  ASSERT_GT(port, 0);
  std::string y = robotOnMockHardware();
  y = replacedIn(y, "  ptu: canopen ", "  ptu: modbus ");
  y = replacedIn(y, "    transport: rtu ", "    transport: tcp ");
  y = replacedIn(y, "    host: 192.168.10.20 ", "    host: 127.0.0.1 ");
  y = replacedIn(y, "    port: 502\n", "    port: " + std::to_string(port) + "\n");
  start(y);
  ASSERT_TRUE(search().value("ok", false)) << daemon_->log();
  ASSERT_FALSE(waitEvent(watch_, "detection", Ms(60000)).is_null()) << daemon_->log();
  sim.reset();
  sim = std::make_unique<PtuSim>(dir_, std::vector<std::string>{}, port);
  ASSERT_EQ(sim->port(), port);
  const json st = finish();
  expectAllFound(st);
  const json& ptu = st["devices"]["ptu"];
  // The driver saw the outage: as a lost link, or (when the server was back before the next
  // request) as a drive that lost its enable, recovered through the recovery policy's retry.
  EXPECT_GE(ptu["counters"]["link_errors"].get<int>() + ptu["counters"]["faults"].get<int>(), 1) << ptu.dump();
  EXPECT_EQ(ptu["state"], "active") << ptu.dump();
}

TEST_F(RobotPath, ACanNodeResetDuringASearchIsRecovered) {
  // The pan drive reboots as move 2 is sent (boot-up, NMT pre-operational, switched off): the
  // CiA 402 master sees the boot-up, the PTU faults, the recovery policy re-sends the move, the
  // driver re-configures the node, and the search finds every target.
  start(robotOnMockHardware("faults:\n  ptu_node_reset: {at: [2]}\n  recovery: {ptu_retries: 1}\n"));
  ASSERT_TRUE(search().value("ok", false)) << daemon_->log();
  const json st = finish();
  expectAllFound(st);
  EXPECT_EQ(st["search"]["faults"]["injected"]["ptu_node_reset"], 1) << st.dump();
  EXPECT_GE(st["search"]["faults"]["reported"].value("ptu_drive_fault", 0), 1) << st.dump();
  EXPECT_EQ(st["counters"]["faults_fatal"], 0) << st.dump();
  const json& ptu = st["devices"]["ptu"];
  EXPECT_GE(ptu["counters"]["recoveries"].get<int>(), 1) << ptu.dump();
  EXPECT_EQ(ptu["state"], "active") << ptu.dump();
  EXPECT_NE(daemon_->log().find("node reset (boot-up message received)"), std::string::npos) << daemon_->log();
}

TEST(RobotPathConfig, MockHardwareNeedsARealDriverAndMatchingSizes) {
  TempDir dir;
  // Nothing to mock with every driver simulated.
  auto [code, out] = runWithConfig(
      dir, "sim:\n  scene: " + std::string(SACCADE_SOURCE_DIR) + "/config/scenes/default.yaml\n  mock_hardware: true\n",
      {"--check-config"});
  EXPECT_EQ(code, 78) << out;
  EXPECT_NE(out.find("sim.mock_hardware"), std::string::npos) << out;
  // A telephoto camera the scene's head does not have is refused at start, naming both sizes.
  std::string y = robotOnMockHardware();
  y = replacedIn(y, "    width: 1280\n    height: 960\n", "    width: 1920\n    height: 1080\n");
  auto [code2, out2] = runWithConfig(dir, y);
  EXPECT_EQ(code2, 69) << out2;
  EXPECT_NE(out2.find("camera.tele is 1920x1080 but the scene's telephoto camera is 1280x960"), std::string::npos)
      << out2;
}

// --check-config loads the scene the mock hardware sees and builds the mock over it, as start-up
// does: a missing scene image and a camera the scene's head does not have are refused (78) by the
// check, not first by start-up (69).
TEST(RobotPathConfig, CheckConfigLoadsTheMockHardwaresScene) {
  TempDir dir;
  auto [code, out] = runWithConfig(dir, robotOnMockHardware(), {"--check-config"});
  EXPECT_EQ(code, 0) << out;
  std::string scene = readFile(std::string(SACCADE_SOURCE_DIR) + "/config/scenes/default.yaml");
  scene = replacedIn(scene, "sample: ../../tests/data/box.png", "sample: no_such_sample.png");
  for (auto p = scene.find("../../tests/data/"); p != std::string::npos; p = scene.find("../../tests/data/"))
    scene.replace(p, std::strlen("../../tests/data/"), std::string(SACCADE_DATA_DIR) + "/");
  dir.write("scene.yaml", scene);
  const std::string shipped = "scene: " + std::string(SACCADE_SOURCE_DIR) + "/config/scenes/default.yaml";
  auto [code2, out2] = runWithConfig(
      dir, replacedIn(robotOnMockHardware(), shipped, "scene: " + dir.file("scene.yaml")), {"--check-config"});
  EXPECT_EQ(code2, 78) << out2;
  EXPECT_NE(out2.find("sample: image not found: " + dir.file("no_such_sample.png")), std::string::npos) << out2;
  std::string y = robotOnMockHardware();
  y = replacedIn(y, "    width: 1280\n    height: 960\n", "    width: 1920\n    height: 1080\n");
  auto [code3, out3] = runWithConfig(dir, y, {"--check-config"});
  EXPECT_EQ(code3, 78) << out3;
  EXPECT_NE(out3.find("camera.tele is 1920x1080 but the scene's telephoto camera is 1280x960"), std::string::npos)
      << out3;
}

// drivers.camera: webcam (docs/webcam.md) over the mock hardware: one V4L2 camera that sees the
// scene's left wide view, the telephoto a view of it turned by the simulated PTU, no base. The
// one target of the first view is found and verified where it is.
TEST_F(RobotPath, WebcamModeFindsTheTargetOfItsOneView) {
  start(
      "drivers: {camera: webcam, ptu: sim, base: none}\n"
      "camera:\n  left: {device: /dev/video0, width: 640, height: 480, fps: 10, format: yuyv}\n"
      "head:\n  wide: {hfov_deg: 90, baseline_m: 0.12}\n  telephoto: {hfov_deg: 20}\n"
      "sim:\n  scene: " +
      std::string(SACCADE_SOURCE_DIR) +
      "/config/scenes/default.yaml\n  mock_hardware: true\n"
      "logging:\n  sink: stderr\n  level: debug\n");
  ASSERT_TRUE(search(1, 1).value("ok", false)) << daemon_->log();
  const auto deadline = Clock::now() + scaled(Ms(60000));
  const json d = waitEventUntil(watch_, "detection", deadline);
  ASSERT_FALSE(d.is_null()) << daemon_->log();
  // The box of view 1 is at azimuth 8, elevation 3 from the head's centre (about 9 from the left
  // camera, 6 cm to its left).
  EXPECT_NEAR(d["azimuth"].get<double>(), 8.5, 2.0) << d.dump();
  EXPECT_NEAR(d["elevation"].get<double>(), 3.0, 2.0) << d.dump();
  const json st = finish();
  EXPECT_EQ(st["state"], "done") << st.dump() << daemon_->log();
  EXPECT_EQ(st["search"]["found"], 1) << st.dump();
  const json& cams = st["devices"]["cameras"];
  EXPECT_EQ(cams["driver"], "webcam") << cams.dump();
  EXPECT_TRUE(cams["wide"]["mono"].get<bool>()) << cams.dump();
  EXPECT_GT(cams["wide"]["left"]["frames"].get<int>(), 0) << cams.dump();
  EXPECT_GT(cams["tele"]["frames"].get<int>(), 0) << cams.dump();
  EXPECT_EQ(st["counters"]["faults_reported"], 0) << st.dump();
}

}  // namespace
}  // namespace saccade::test
