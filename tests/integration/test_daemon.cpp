// The real saccaded binary, driven over its control socket: configuration errors, the protocol and
// its limits, peer credentials, sd_notify and the watchdog, signals (the searches:
// test_daemon_search.cpp).
#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <thread>

#include <fcntl.h>
#include <grp.h>
#include <pwd.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "daemon_fixture.h"

namespace saccade::test {
namespace {

// ---------------------------------------------------------------- configuration

struct BadConfig {
  const char* yaml;
  const char* expect;  // a substring of the message: position and field
};

TEST(DaemonConfig, BadConfigurationExits78WithFileLineColumn) {
  TempDir dir;
  const std::string base = baseConfig(dir);
  const BadConfig cases[] = {
      {"control:\n  max_clients: -3\n", "check.yaml:2:16: control.max_clients: -3 is outside [1, 4096]"},
      {"control:\n  colour: blue\n", "check.yaml:2:3: control.colour: unknown key"},
      {"threads:\n  saliency_workers: many\n", "check.yaml:2:21: threads.saliency_workers: expected an integer"},
      {"threads:\n  malloc_arenas: -1\n", "check.yaml:2:18: threads.malloc_arenas: -1 is outside [0, 64]"},
      {"verify:\n  max_sample_side: 32\n",
       "check.yaml:2:20: verify.max_sample_side: must be 0 (no limit) or at least 64"},
      {"search:\n  strategy: B2T2K2\n", "search.strategy: 'B2T2K2' is not one of"},
      {"control: [1, 2\n", "check.yaml:"},
      {"control:\n  socket_mode: \"0666\"\n", "control.socket_mode: other users must get no access"},
      {"attention:\n  bands: [[200, 100]]\n", "attention.bands[0]: min is above max"},
      {"kalman:\n  r: 0\n", "kalman.r: 0 is outside"},
      {"debug:\n  hang_thread: nosuch\n", "debug.hang_thread: 'nosuch' is not a thread"},
      {"verify:\n  ratio: 2\n", "check.yaml:2:10: verify.ratio: 2 is outside [0.1, 1]"},
      {"drivers:\n  camera: usb\n", "drivers.camera: 'usb' is not one of: sim, v4l2"},
      {"search:\n  sample_evidence: maybe\n", "check.yaml:2:20: search.sample_evidence: expected true or false"},
      {"search:\n  evidence_weight: 1.5\n", "search.evidence_weight: 1.5 is outside [0, 0.99]"},
      {"search:\n  evidence_min: -2\n", "search.evidence_min: -2 is outside"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.yaml);
    // Each case is the bad section after a valid base, so line numbers count from the case's start.
    auto [code, out] = runWithConfig(dir, std::string(c.yaml) + base);
    EXPECT_EQ(code, 78) << out;
    EXPECT_NE(out.find(c.expect), std::string::npos) << out;
  }
  auto [code, out] = runWithConfig(dir, "sim:\n  scene: /nonexistent/scene.yaml\n");
  EXPECT_EQ(code, 78);
  EXPECT_NE(out.find("sim.scene: no such file"), std::string::npos) << out;
}

TEST(DaemonConfig, ShippedSimConfigurationParses) {
  // config/sim.yaml names scenes/default.yaml; parse it with that scene present or not.
  TempDir dir;
  auto [code, out] = runWithConfig(dir, baseConfig(dir), {"--check-config"});
  EXPECT_EQ(code, 0) << out;
  std::ifstream in(std::string(SACCADE_SOURCE_DIR) + "/config/sim.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const auto pos = text.find("scene: scenes/default.yaml");
  ASSERT_NE(pos, std::string::npos);
  std::string not_a_scene = text;
  text.replace(pos, std::strlen("scene: scenes/default.yaml"),
               "scene: " + std::string(SACCADE_SOURCE_DIR) + "/config/scenes/default.yaml");
  auto [code2, out2] = runWithConfig(dir, text, {"--check-config"});
  EXPECT_EQ(code2, 0) << out2;
  // --check-config loads the scene as start-up does: a file that is no scene fails it.
  not_a_scene.replace(pos, std::strlen("scene: scenes/default.yaml"), "scene: " + dir.file("scene.yaml"));
  auto [code3, out3] = runWithConfig(dir, not_a_scene, {"--check-config"});
  EXPECT_EQ(code3, 78) << out3;
  EXPECT_NE(out3.find("scene.yaml"), std::string::npos) << out3;
}

// config/scenes/default.yaml with its images found in tests/data, but its panorama a file that is
// not there (issue 16: the installed configuration named scene images that were never installed;
// start-up exited 69 with `room.panorama: image not found` after --check-config said valid).
std::string sceneWithMissingPanorama(const TempDir& dir) {
  std::ifstream in(std::string(SACCADE_SOURCE_DIR) + "/config/scenes/default.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::string panorama = "../../tests/data/blender_interior.exr";
  const auto pos = text.find(panorama);
  EXPECT_NE(pos, std::string::npos) << "default.yaml no longer has its panorama";
  if (pos != std::string::npos) text.replace(pos, panorama.size(), "images/missing_panorama.exr");
  for (auto p = text.find("../../tests/data/"); p != std::string::npos; p = text.find("../../tests/data/"))
    text.replace(p, std::strlen("../../tests/data/"), std::string(SACCADE_DATA_DIR) + "/");
  dir.write("broken_scene.yaml", text);
  return dir.file("broken_scene.yaml");
}

TEST(DaemonConfig, CheckConfigNamesAMissingSceneImage) {
  TempDir dir;
  const std::string scene = sceneWithMissingPanorama(dir);
  const std::string missing = dir.file("images/missing_panorama.exr");
  const std::string logging = "logging:\n  sink: stderr\n";
  // Every driver simulated, the simulated cameras beside a real PTU driver (Modbus TCP to a port
  // nothing listens on: --check-config opens no device), and the same with a simulated PTU but no
  // base: each loads the scene as start-up does and names the image.
  const std::string drivers[] = {
      "",
      "drivers:\n  camera: sim\n  ptu: modbus\n  base: none\n"
      "ptu:\n  modbus:\n    transport: tcp\n    host: 127.0.0.1\n    port: 1\n",
      "drivers:\n  camera: sim\n  ptu: sim\n  base: none\n",
  };
  for (const auto& d : drivers) {
    SCOPED_TRACE(d);
    auto [code, out] = runWithConfig(dir, d + "sim:\n  scene: " + scene + "\n" + logging, {"--check-config"});
    EXPECT_EQ(code, 78) << out;
    EXPECT_NE(out.find("room.panorama: image not found: " + missing), std::string::npos) << out;
    EXPECT_EQ(out.find("configuration is valid"), std::string::npos) << out;
  }
  // What start-up says of the same file: the same message (exit 69, the devices could not be made).
  auto [code, out] = runWithConfig(dir, "sim:\n  scene: " + scene + "\n" + logging);
  EXPECT_EQ(code, 69) << out;
  EXPECT_NE(out.find("room.panorama: image not found: " + missing), std::string::npos) << out;
  // With the image there, the same configurations are valid.
  std::filesystem::create_directories(dir.file("images"));
  std::filesystem::copy_file(std::string(SACCADE_DATA_DIR) + "/blender_interior.exr", missing);
  for (const auto& d : drivers) {
    SCOPED_TRACE(d);
    auto [code2, out2] = runWithConfig(dir, d + "sim:\n  scene: " + scene + "\n" + logging, {"--check-config"});
    EXPECT_EQ(code2, 0) << out2;
  }
}

// ---------------------------------------------------------------- protocol

TEST_F(DaemonTest, AnswersVersionStatusConfigAndEchoesIds) {
  start();
  Client c = connect();
  auto v = c.request(req("version", {{"id", 7}}));
  EXPECT_TRUE(v.value("ok", false));
  EXPECT_EQ(v["id"], 7);
  EXPECT_EQ(v["result"]["protocol"], 1);
  auto s = c.request(req("status", {{"id", "abc"}}));
  EXPECT_EQ(s["id"], "abc");
  EXPECT_EQ(s["result"]["state"], "idle");
  EXPECT_TRUE(s["result"]["threads"].contains("controller"));
  EXPECT_TRUE(s["result"]["threads"].contains("control"));
  auto cfg = c.request(req("config"));
  EXPECT_EQ(cfg["result"]["control"]["socket"], daemon_->socket());
  EXPECT_EQ(cfg["result"]["logging"]["sink"], "stderr");
}

TEST_F(DaemonTest, MalformedRequestsGetErrorsAndTheConnectionStaysUsable) {
  start();
  Client c = connect();
  struct Case {
    std::string line;
    std::string code;
  };
  const Case cases[] = {
      {"this is not json", "bad_json"},
      {"{\"v\":1,\"cmd\":", "bad_json"},
      {"[1,2,3]", "bad_request"},
      {"{\"cmd\":\"status\"}", "bad_request"},
      {"{\"v\":2,\"cmd\":\"status\"}", "unsupported_version"},
      {"{\"v\":1,\"cmd\":\"launch\"}", "unknown_command"},
      {"{\"v\":1,\"cmd\":42}", "bad_request"},
      {"{\"v\":1,\"cmd\":\"search\",\"count\":2}", "bad_request"},
      {"{\"v\":1,\"cmd\":\"search\",\"sample\":\"/x.png\",\"count\":0}", "bad_request"},
      {"{\"v\":1,\"cmd\":\"search\",\"sample\":\"/x.png\",\"count\":1,\"strategy\":\"fast\"}", "bad_request"},
      {"{\"v\":1,\"cmd\":\"status\",\"extra\":1}", "bad_request"},
      {"{\"v\":1,\"cmd\":\"weights\",\"set\":[1,2]}", "bad_request"},
      {"{\"v\":1,\"cmd\":\"snapshot\",\"dir\":\"relative\"}", "bad_request"},
      {std::string("{\"v\":1,\"cmd\":\"st\xff\xfe\"}"), "bad_json"},
  };
  for (const auto& k : cases) {
    SCOPED_TRACE(k.line);
    ASSERT_TRUE(c.sendLine(k.line));
    auto line = c.readLine();
    ASSERT_TRUE(line.has_value());
    auto j = json::parse(*line, nullptr, false);
    ASSERT_TRUE(j.is_object()) << *line;
    EXPECT_FALSE(j.value("ok", true));
    EXPECT_EQ(errorCode(j), k.code) << *line;
    EXPECT_FALSE(j["error"].value("message", "").empty());
  }
  auto ok = c.request(req("version"));
  EXPECT_TRUE(ok.value("ok", false));
  auto st = c.request(req("status"));
  EXPECT_GE(st["result"]["counters"]["bad_requests"].get<int>(), 14);
}

TEST_F(DaemonTest, SearchWithoutEngineIsAClearError) {
  start();
  Client c = connect();
  auto r = c.request(req("search", {{"sample", std::string(SACCADE_DATA_DIR) + "/box.png"}, {"count", 1}}));
  if (r.value("ok", false)) GTEST_SKIP() << "this build has a search engine; covered by the search tests";
  EXPECT_EQ(errorCode(r), "no_engine");
  EXPECT_NE(r["error"]["message"].get<std::string>().find("search engine"), std::string::npos);
}

TEST_F(DaemonTest, OversizedLineIsRefusedAndTheClientDropped) {
  start("control:\n  max_line_bytes: 256\n");
  Client c = connect();
  ASSERT_TRUE(c.sendRaw(std::string(300, 'x')));  // no newline: refused before it ends
  auto line = c.readLine();
  ASSERT_TRUE(line.has_value());
  EXPECT_EQ(errorCode(json::parse(*line)), "line_too_long");
  EXPECT_TRUE(c.closedByPeer(Ms(2000)));

  Client d = connect();
  std::string big = "{\"v\":1,\"cmd\":\"status\",\"id\":\"" + std::string(400, 'a') + "\"}\n";
  d.sendRaw(big);
  auto l2 = d.readLine();
  ASSERT_TRUE(l2.has_value());
  EXPECT_EQ(errorCode(json::parse(*l2)), "line_too_long");
  EXPECT_TRUE(d.closedByPeer(Ms(2000)));
  expectAlive();
}

TEST_F(DaemonTest, HundredConcurrentClientsAreAllServed) {
  start("control:\n  max_clients: 128\n");
  std::vector<Client> clients(100);
  for (auto& c : clients) ASSERT_TRUE(c.connect(daemon_->socket()));
  // All connected at once; every one sends, then every one reads.
  for (std::size_t i = 0; i < clients.size(); ++i) ASSERT_TRUE(clients[i].sendLine(req("status", {{"id", i}}).dump()));
  int ok = 0;
  for (std::size_t i = 0; i < clients.size(); ++i) {
    auto line = clients[i].readLine(Ms(5000));
    ASSERT_TRUE(line.has_value()) << "client " << i;
    auto j = json::parse(*line);
    EXPECT_EQ(j["id"], i);
    ok += j.value("ok", false) ? 1 : 0;
  }
  EXPECT_EQ(ok, 100);
}

TEST_F(DaemonTest, ClientsOverTheLimitGetTooManyClients) {
  start("control:\n  max_clients: 10\n");
  // waitReady's probe connection must be gone before the slots are counted.
  std::this_thread::sleep_for(scaled(Ms(200)));
  std::vector<Client> clients(100);
  int served = 0, refused = 0;
  for (auto& c : clients) ASSERT_TRUE(c.connect(daemon_->socket()));
  for (auto& c : clients) c.sendLine(req("version").dump());
  for (auto& c : clients) {
    auto line = c.readLine(Ms(3000));
    ASSERT_TRUE(line.has_value());
    auto j = json::parse(*line);
    if (j.value("ok", false))
      ++served;
    else if (errorCode(j) == "too_many_clients")
      ++refused;
  }
  EXPECT_EQ(served, 10);
  EXPECT_EQ(refused, 90);
  clients.clear();
  // The slots free up: the daemon is unaffected.
  std::this_thread::sleep_for(scaled(Ms(200)));
  expectAlive();
}

TEST_F(DaemonTest, ClientThatNeverReadsIsDroppedWithoutBlockingOthers) {
  // Its requests wait in its socket while its replies are unread (back-pressure, issue 27), so it
  // never grows the daemon's buffers; once its outbox has been full and untaken for
  // control.unread_timeout_s it is told why, and closed after control.drop_grace_s.
  start("control:\n  max_output_bytes: 8192\n  unread_timeout_s: 1\n  drop_grace_s: 0.5\n");
  Client lazy = connect();
  lazy.setReceiveBuffer(4096);
  // Thousands of requests, never a read: its replies fill every buffer.
  std::string burst;
  for (int i = 0; i < 2000; ++i) burst += req("config").dump() + "\n";
  std::thread writer([&] { lazy.sendRaw(burst); });  // blocks while the daemon reads none; fails once closed
  const auto t0 = Clock::now();
  while (Clock::now() - t0 < std::chrono::seconds(2)) {
    // Meanwhile another client is answered promptly.
    Client other = connect();
    const auto t1 = Clock::now();
    auto r = other.request(req("version"), Ms(1000));
    ASSERT_TRUE(r.value("ok", false));
    EXPECT_LT(Clock::now() - t1, scaled(Ms(500)));
    std::this_thread::sleep_for(Ms(50));  // within control.max_connects_per_uid_s
  }
  // Not a byte read, and it never takes its last line: closed once the grace is over.
  const bool dropped = lazy.closedByPeer(scaled(Ms(10000)));
  ::shutdown(lazy.fd(), SHUT_RDWR);  // the writer returns either way
  writer.join();
  EXPECT_TRUE(dropped);
  EXPECT_TRUE(logShows("(control.unread_timeout_s); closing it")) << daemon_->log();
  EXPECT_TRUE(logShows(": not reading its replies")) << daemon_->log();
  Client c = connect();
  auto st = c.request(req("status"));
  EXPECT_GE(st["result"]["counters"]["clients_dropped"].get<int>(), 1);
}

TEST_F(DaemonTest, IdleClientIsDropped) {
  start("control:\n  idle_timeout_s: 0.3\n");
  Client c = connect();
  const auto t0 = Clock::now();
  EXPECT_TRUE(c.closedByPeer(Ms(3000)));
  EXPECT_GE(Clock::now() - t0, Ms(250));
  expectAlive();
}

TEST_F(DaemonTest, HalfClosedClientStillGetsItsReply) {
  start();
  Client c = connect();
  c.sendLine(req("status").dump());
  ::shutdown(c.fd(), SHUT_WR);
  auto line = c.readLine();
  ASSERT_TRUE(line.has_value());
  EXPECT_TRUE(json::parse(*line).value("ok", false));
  EXPECT_TRUE(c.closedByPeer(Ms(2000)));
}

TEST_F(DaemonTest, WatchStreamsEventsInOrder) {
  start();
  Client w = connect();
  auto ack = w.request(req("watch"));
  ASSERT_TRUE(ack.value("ok", false));
  Client c = connect();
  json weights = json::array();
  for (int i = 0; i < 45; ++i) weights.push_back(i < 3 ? 2.0 : 1.0);
  auto r = c.request(req("weights", {{"set", weights}}));
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  // Eq. (4): the CM group is rescaled to sum 3.
  double sum = 0;
  for (int i = 0; i < 3; ++i) sum += r["result"]["values"][static_cast<std::size_t>(i)].get<double>();
  EXPECT_NEAR(sum, 3.0, 1e-9);
  daemon_->signal(SIGHUP);
  auto e1 = w.readLine();
  auto e2 = w.readLine();
  ASSERT_TRUE(e1 && e2);
  auto j1 = json::parse(*e1), j2 = json::parse(*e2);
  EXPECT_EQ(j1["event"], "weights");
  EXPECT_EQ(j2["event"], "reload");
  EXPECT_LT(j1["seq"].get<int>(), j2["seq"].get<int>());
  EXPECT_EQ(j1["v"], 1);
}

// ---------------------------------------------------------------- peer credentials

TEST_F(DaemonPeerTest, PeerOutsideTheGroupCannotStartOrStopASearch) {
  const std::string path = dir_.file("activated.sock");
  const int lfd = openListenSocket(path);
  ASSERT_GE(lfd, 0);
  start("control:\n  group: daemon\n", {}, lfd, path);
  ::close(lfd);
  const std::string sample = std::string(SACCADE_DATA_DIR) + "/box.png";
  // Codes: 0 all as expected, 1.. which check failed.
  auto probe = [&](bool expect_privileged) {
    return [&, expect_privileged]() -> int {
      Client c;
      if (!c.connect(path)) return 10;
      auto s = c.request(req("status"));
      if (!s.value("ok", false)) return 11;
      // Another uid passes what it opened (a path would be refused: the daemon does not open
      // files for other users).
      const int sample_fd = ::open(sample.c_str(), O_RDONLY | O_CLOEXEC);
      const int tmp_fd = ::open("/tmp", O_RDONLY | O_DIRECTORY | O_CLOEXEC);
      if (sample_fd < 0 || tmp_fd < 0) return 16;
      for (const char* cmd : {"search", "stop", "pause", "resume"}) {
        json r = std::string(cmd) == "search" ? c.requestWithFd(req(cmd, {{"sample", sample}, {"count", 1}}), sample_fd)
                                              : c.request(req(cmd));
        const bool denied = errorCode(r) == "permission_denied";
        if (denied == expect_privileged) return 12;
      }
      json w = json::array();
      for (int i = 0; i < 45; ++i) w.push_back(1.0);
      if ((errorCode(c.request(req("weights", {{"set", w}}))) == "permission_denied") == expect_privileged) return 13;
      if ((errorCode(c.requestWithFd(req("snapshot", {{"dir", "/tmp"}}), tmp_fd)) == "permission_denied") ==
          expect_privileged)
        return 14;
      // Answering the external robot base moves the robot: as privileged as search.
      if ((errorCode(c.request(req("base_confirm", {{"request", 1}, {"ok", true}}))) == "permission_denied") ==
          expect_privileged)
        return 15;
      return 0;
    };
  };
  EXPECT_EQ(asNobody({}, probe(false)), 0) << daemon_->log();
  EXPECT_EQ(asNobody({control_gid_}, probe(true)), 0) << daemon_->log();
  Client c = connect();
  auto st = c.request(req("status"));
  EXPECT_GE(st["result"]["counters"]["permission_denied"].get<int>(), 6);
  EXPECT_NE(daemon_->log().find("(from systemd)"), std::string::npos);
}

TEST_F(DaemonPeerTest, BoundSocketIsClosedToOtherUsers) {
  start("control:\n  group: daemon\n");
  struct stat st {};
  ASSERT_EQ(::stat(daemon_->socket().c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0660u);
  EXPECT_EQ(st.st_gid, control_gid_);
  const std::string path = daemon_->socket();
  EXPECT_EQ(asNobody({},
                     [&] {
                       Client c;
                       return c.connect(path) ? 1 : (errno == EACCES ? 0 : 2);
                     }),
            0);
  EXPECT_EQ(asNobody({control_gid_},
                     [&] {
                       Client c;
                       return c.connect(path) && c.request(req("status")).value("ok", false) ? 0 : 1;
                     }),
            0);
}

// ---------------------------------------------------------------- sd_notify, watchdog, signals

struct Notices {
  std::vector<std::pair<double, std::string>> items;  // (seconds since start, datagram)
  std::vector<double> times(const std::string& needle) const {
    std::vector<double> t;
    for (const auto& [s, m] : items) {
      if (m.find(needle) != std::string::npos) t.push_back(s);
    }
    return t;
  }
};

Notices collect(NotifySocket& n, Clock::time_point t0, Ms duration) {
  Notices out;
  const auto end = Clock::now() + duration;
  while (Clock::now() < end) {
    auto m = n.receive(std::chrono::duration_cast<Ms>(end - Clock::now()) + Ms(1));
    if (m) out.items.emplace_back(std::chrono::duration<double>(Clock::now() - t0).count(), *m);
  }
  return out;
}

TEST_F(DaemonTest, NotifiesReadyStatusAndWatchdog) {
  NotifySocket n(dir_.file("notify.sock"));
  const auto t0 = Clock::now();
  start("", {{"NOTIFY_SOCKET", n.path()}, {"WATCHDOG_USEC", "200000"}});
  auto early = collect(n, t0, Ms(1000));
  ASSERT_FALSE(early.times("READY=1").empty());
  EXPECT_FALSE(early.times("STATUS=idle").empty());
  EXPECT_GE(early.times("WATCHDOG=1").size(), 3u);
  daemon_->signal(SIGHUP);
  auto reload = collect(n, t0, Ms(500));
  EXPECT_FALSE(reload.times("RELOADING=1").empty());
  daemon_->signal(SIGTERM);
  EXPECT_EQ(daemon_->waitExit(Ms(2000)), 0);
  auto last = collect(n, t0, Ms(100));
  EXPECT_FALSE(last.times("STOPPING=1").empty());
  EXPECT_FALSE(last.times("STATUS=stopping").empty());
}

TEST_F(DaemonTest, WatchdogStopsWhenAThreadHangs) {
  NotifySocket n(dir_.file("notify.sock"));
  const auto t0 = Clock::now();
  start("threads:\n  heartbeat_timeout_s: 0.3\ndebug:\n  hang_thread: controller\n  hang_after_s: 1.0\n",
        {{"NOTIFY_SOCKET", n.path()}, {"WATCHDOG_USEC", "100000"}});
  auto notes = collect(n, t0, Ms(2500));
  const auto ready = notes.times("READY=1");
  // start() returns once the socket answers; READY=1 may already be in the socket's queue.
  std::vector<double> wd = notes.times("WATCHDOG=1");
  const double t_ready = ready.empty() ? 0.0 : ready.front();
  for (auto& t : wd) t -= t_ready;
  ASSERT_FALSE(wd.empty());
  EXPECT_LT(wd.front(), 1.0);
  // Heartbeat stops at 1.0 s, goes stale 0.3 s later; allow a supervisor tick and start-up.
  EXPECT_LT(wd.back(), 1.6) << "WATCHDOG=1 still sent at " << wd.back() << " s";
  EXPECT_GT(wd.back(), 0.8);
  // The hung controller does not answer; the server says so instead of hanging the client.
  Client c = connect();
  auto r = c.request(req("status"), Ms(8000));
  EXPECT_EQ(errorCode(r), "timeout") << r.dump();
  EXPECT_TRUE(logShows("heartbeat stale: controller"));
  // Even with a hung thread, SIGTERM exits 0 within 2 s.
  const auto ts = Clock::now();
  daemon_->signal(SIGTERM);
  EXPECT_EQ(daemon_->waitExit(Ms(2000)), 0);
  EXPECT_LT(Clock::now() - ts, scaled(Ms(2000)));
}

// Issue 28: the recorder thread, started for a recording, goes through the one thread table and
// is watched like the pipeline's threads: listed in status while it runs, and a hung recorder
// withholds WATCHDOG=1 (before, it ran outside the table and no one would have noticed).
TEST_F(DaemonTest, TheRecorderThreadIsWatchedAndAHungOneStopsTheWatchdog) {
  NotifySocket n(dir_.file("notify.sock"));
  const auto t0 = Clock::now();
  start("threads:\n  heartbeat_timeout_s: 0.3\ndebug:\n  hang_thread: recorder\n  hang_after_s: 0.1\n",
        {{"NOTIFY_SOCKET", n.path()}, {"WATCHDOG_USEC", "100000"}});
  Client c = connect();
  json st = c.request(req("status"))["result"];
  EXPECT_FALSE(st["threads"].contains("recorder")) << st["threads"].dump();
  // Idle, every thread beats: WATCHDOG=1 keeps coming.
  auto idle = collect(n, t0, Ms(1500));
  ASSERT_FALSE(idle.times("WATCHDOG=1").empty());
  const double last_idle = idle.times("WATCHDOG=1").back();
  EXPECT_GT(last_idle, 1.0) << "WATCHDOG=1 stopped before the recording began";
  const std::string bag = dir_.file("hung.bag");
  const int fd = ::open(bag.c_str(), O_WRONLY | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  const double t_record = std::chrono::duration<double>(Clock::now() - t0).count();
  json r = c.requestWithFd(req("record", {{"action", "start"}, {"file", bag}}), fd);
  ::close(fd);
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  // The recorder runs from the reply on (on a loaded machine the request itself can take a while).
  const double t_started = std::chrono::duration<double>(Clock::now() - t0).count();
  st = c.request(req("status"))["result"];
  EXPECT_TRUE(st["threads"].contains("recorder")) << st["threads"].dump();
  auto after = collect(n, t0, Ms(2000));
  const auto wd = after.times("WATCHDOG=1");
  // The recorder hangs 0.1 s after it starts and is stale 0.3 s later; allow a supervisor tick and
  // a loaded machine's delays. A watchdog that went on would be seen up to the window's end, 2 s.
  if (!wd.empty()) {
    EXPECT_LT(wd.back(), t_started + 1.2)
        << "WATCHDOG=1 still sent while the recorder hangs (recording asked at " << t_record << " s)";
  }
  EXPECT_TRUE(logShows("heartbeat stale: recorder")) << daemon_->log();
  // The hung recorder honours the shutdown: SIGTERM still exits 0 within 2 s.
  const auto ts = Clock::now();
  daemon_->signal(SIGTERM);
  EXPECT_EQ(daemon_->waitExit(Ms(2000)), 0) << daemon_->log();
  EXPECT_LT(Clock::now() - ts, scaled(Ms(2000)));
}

TEST_F(DaemonTest, SigtermAndSigintExitZeroWithinTwoSeconds) {
  for (int sig : {SIGTERM, SIGINT}) {
    SCOPED_TRACE(sig);
    start();
    Client w = connect();
    w.request(req("watch"));
    const auto t0 = Clock::now();
    daemon_->signal(sig);
    EXPECT_EQ(daemon_->waitExit(Ms(2000)), 0) << daemon_->log();
    EXPECT_LT(Clock::now() - t0, scaled(Ms(2000)));
    // The watcher saw the state change before the stream ended.
    auto e = w.readLine(Ms(500));
    ASSERT_TRUE(e.has_value());
    EXPECT_EQ(json::parse(*e)["state"], "stopping");
    EXPECT_NE(daemon_->log().find("saccaded stopped"), std::string::npos);  // the log was flushed
    struct stat st {};
    EXPECT_NE(::stat(daemon_->socket().c_str(), &st), 0) << "socket file left behind";
    daemon_.reset();
  }
}

TEST_F(DaemonTest, SighupWithBadConfigurationKeepsRunning) {
  start();
  dir_.write("saccaded.yaml", "control:\n  max_clients: nope\n");
  daemon_->signal(SIGHUP);
  std::this_thread::sleep_for(scaled(Ms(300)));
  expectAlive();
  EXPECT_TRUE(logShows("configuration not reloaded"));
}

TEST_F(DaemonTest, SecondDaemonOnTheSameSocketRefusesToStart) {
  start();
  TempDir other;
  DaemonOptions o;
  o.config_yaml = baseConfig(other) + "control:\n  socket: " + daemon_->socket() + "\n";
  // Same socket path as the first daemon.
  other.write("saccaded.yaml", o.config_yaml);
  const auto [code, out] = shell(binDir() + "/saccaded --config " + other.file("saccaded.yaml"));
  EXPECT_TRUE(code > 0) << out;
  EXPECT_NE(out.find("in use by another running daemon"), std::string::npos) << out;
  expectAlive();
}

}  // namespace
}  // namespace saccade::test
