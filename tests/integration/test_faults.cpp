// Fault injection through the real saccaded (the faults: section): each fault is reported (a watch
// event, a line on stderr, a counter in status), the search recovers or goes to Fault as
// docs/config.md says, and a detection made before a fault stays in status and in the summary.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include <sys/mount.h>
#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "daemon_harness.h"

namespace saccade::test {
namespace {

using Clock = std::chrono::steady_clock;

// The default scene with fast settings: its first detection is at fixation 3 (docs/results.md).
const char* kFast = "ptu:\n  stabilisation_s: 0.5\nverify:\n  max_attempts: 3\n";

class FaultTest : public ::testing::Test {
 protected:
  // faults_yaml: the body of the faults: section (indented two spaces).
  void start(const std::string& faults_yaml, const std::string& extra = kFast) {
    DaemonOptions o;
    o.config_yaml = baseConfig(dir_) + extra + "faults:\n" + faults_yaml;
    daemon_ = std::make_unique<Daemon>(dir_, o);
    ASSERT_TRUE(daemon_->waitReady()) << daemon_->log();
    ASSERT_TRUE(ctl_.connect(daemon_->socket()));
    if (ctl_.request(req("status"))["result"].value("engine", false) == false)
      GTEST_SKIP() << "no search engine in this build";
    ASSERT_TRUE(watch_.connect(daemon_->socket()));
    ASSERT_TRUE(watch_.request(req("watch")).value("ok", false));
  }
  json search(int count = 4, int views = 4) {
    return ctl_.request(
        req("search", {{"sample", std::string(SACCADE_DATA_DIR) + "/box.png"}, {"count", count}, {"views", views}}));
  }
  // The next watch event that satisfies pred, within timeout; every event seen is kept.
  json waitFor(const std::function<bool(const json&)>& pred, Ms timeout = Ms(30000)) {
    const auto end = Clock::now() + scaled(timeout);
    while (Clock::now() < end) {
      auto line = watch_.readLineUntil(end);
      if (!line) return nullptr;
      auto j = json::parse(*line, nullptr, false);
      seen_.push_back(j);
      if (pred(j)) return j;
    }
    return nullptr;
  }
  json waitFault(const std::string& fault, const std::string& action) {
    return waitFor([&](const json& j) {
      return j.value("event", "") == "fault" && j.value("fault", "") == fault && j.value("action", "") == action;
    });
  }
  json waitState(const std::string& state) {
    return waitFor([&](const json& j) { return j.value("event", "") == "state" && j.value("state", "") == state; });
  }
  json waitFixation(int at_least) {
    return waitFor(
        [&](const json& j) { return j.value("event", "") == "fixation" && j.value("fixation", 0) >= at_least; });
  }
  json status() { return ctl_.request(req("status"))["result"]; }

  TempDir dir_;
  std::unique_ptr<Daemon> daemon_;
  Client ctl_, watch_;
  std::vector<json> seen_;
};

TEST(FaultConfig, BadFaultsSectionExits78WithFileLineColumn) {
  TempDir dir;
  const std::string base = baseConfig(dir);
  struct Case {
    const char* yaml;
    const char* expect;
  };
  const Case cases[] = {
      {"faults:\n  camera_disconnect: {probability: 2}\n",
       "check.yaml:2:36: faults.camera_disconnect.probability: 2 is outside [0, 1]"},
      {"faults:\n  camera_melts: {probability: 0.1}\n", "check.yaml:2:3: faults.camera_melts: unknown key"},
      {"faults:\n  ptu_timeout: {at: 3}\n", "faults.ptu_timeout.at: expected a list of opportunity numbers"},
      {"faults:\n  recovery:\n    ptu_retries: -1\n", "faults.recovery.ptu_retries: -1 is outside [0, 100]"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.yaml);
    auto [code, out] = runWithConfig(dir, std::string(c.yaml) + base);
    EXPECT_EQ(code, 78) << out;
    EXPECT_NE(out.find(c.expect), std::string::npos) << out;
  }
  auto [code, out] = runWithConfig(dir, base + "faults:\n  seed: 3\n  verifier_slow: {at: [1, 4], delay_s: 0.5}\n",
                                   {"--check-config"});
  EXPECT_EQ(code, 0) << out;
}

TEST_F(FaultTest, CameraDisconnectIsReGrabbedAndTheSearchGoesOn) {
  start("  camera_disconnect: {at: [1], count: 2}\n  recovery: {camera_retries: 3, camera_retry_delay_s: 0.02}\n");
  ASSERT_TRUE(search().value("ok", false));
  const json f = waitFault("camera_disconnect", "retry");
  ASSERT_FALSE(f.is_null()) << daemon_->log();
  EXPECT_EQ(f["device"], "cameras");
  EXPECT_NE(f["detail"].get<std::string>().find("No such device"), std::string::npos) << f.dump();
  ASSERT_FALSE(waitFixation(1).is_null()) << daemon_->log();
  const json st = status();
  EXPECT_EQ(st["state"], "searching");
  EXPECT_EQ(st["counters"]["faults_injected"], 2);
  EXPECT_EQ(st["counters"]["faults_reported"], 2);
  EXPECT_EQ(st["counters"]["faults_fatal"], 0);
  EXPECT_EQ(st["search"]["faults"]["injected"]["camera_disconnect"], 2);
  EXPECT_NE(daemon_->log().find("fault: cameras: stereo grab failed"), std::string::npos);
  ASSERT_TRUE(ctl_.request(req("stop")).value("ok", false));
}

TEST_F(FaultTest, FrozenStreamBeyondTheRetriesFaultsTheSearchAndTheNextOneRuns) {
  start("  camera_frozen: {at: [1], count: 3}\n  recovery: {camera_retries: 2, camera_retry_delay_s: 0.02}\n");
  ASSERT_TRUE(search().value("ok", false));
  ASSERT_FALSE(waitFault("camera_frozen", "retry").is_null()) << daemon_->log();
  const json fatal = waitFault("camera_frozen", "fault");
  ASSERT_FALSE(fatal.is_null()) << daemon_->log();
  EXPECT_NE(fatal["detail"].get<std::string>().find("frozen stream"), std::string::npos);
  ASSERT_FALSE(waitState("failed").is_null()) << daemon_->log();
  json st = status();
  EXPECT_EQ(st["state"], "failed");
  EXPECT_EQ(st["search"]["machine_state"], "fault");
  EXPECT_EQ(st["counters"]["faults_fatal"], 1);
  // The stream is live again: a new search grabs fresh frames.
  ASSERT_TRUE(search(1, 1).value("ok", false));
  ASSERT_FALSE(waitFixation(1).is_null()) << daemon_->log();
}

TEST_F(FaultTest, PtuTimeoutIsRetriedOnceAndTheSearchGoesOn) {
  start("  ptu_timeout: {at: [1]}\n  recovery: {ptu_retries: 1}\n");
  ASSERT_TRUE(search().value("ok", false));
  const json f = waitFault("ptu_timeout", "retry");
  ASSERT_FALSE(f.is_null()) << daemon_->log();
  EXPECT_NE(f["detail"].get<std::string>().find("not acknowledged"), std::string::npos);
  const json fix = waitFixation(1);
  ASSERT_FALSE(fix.is_null()) << daemon_->log();
  EXPECT_EQ(status()["state"], "searching");
  ASSERT_TRUE(ctl_.request(req("stop")).value("ok", false));
}

TEST_F(FaultTest, RefusedMovesBeyondTheRetriesFaultTheSearch) {
  start("  ptu_refused: {at: [1], count: 2}\n  recovery: {ptu_retries: 1}\n");
  ASSERT_TRUE(search().value("ok", false));
  ASSERT_FALSE(waitFault("ptu_refused", "retry").is_null()) << daemon_->log();
  ASSERT_FALSE(waitFault("ptu_refused", "fault").is_null()) << daemon_->log();
  ASSERT_FALSE(waitState("failed").is_null()) << daemon_->log();
  EXPECT_EQ(status()["search"]["end_reason"], "fault");
  // Device faults are never logged at info: the retried one at warning, the fatal one at error.
  const auto levelOf = [&](const std::string& text) {
    const std::string log = daemon_->log();
    const auto at = log.find(text);
    if (at == std::string::npos) return std::string("none");
    const auto bol = log.rfind('\n', at);
    const std::string line =
        log.substr(bol == std::string::npos ? 0 : bol + 1, at - (bol == std::string::npos ? 0 : bol + 1));
    for (const char* l : {"warning", "error", "info"})
      if (line.find(l) != std::string::npos) return std::string(l);
    return line;
  };
  for (int i = 0; i < 250 && levelOf("[fault]") == "none"; ++i) std::this_thread::sleep_for(Ms(20));
  EXPECT_EQ(levelOf("(retry 1 of 1) [retry]"), "warning") << daemon_->log();
  EXPECT_EQ(levelOf("retries spent [fault]"), "error") << daemon_->log();
}

TEST_F(FaultTest, VerifierThatThrowsOnceIsRetriedAndTheTargetIsFound) {
  // One exception says nothing about the candidate: it is verified again (verifier_retries: 1)
  // and the default scene's first target (fixation 1) is still found there.
  start("  verifier_throws: {at: [1]}\n");
  ASSERT_TRUE(search().value("ok", false));
  const json f = waitFault("verifier_throws", "retry");
  ASSERT_FALSE(f.is_null()) << daemon_->log();
  EXPECT_NE(f["detail"].get<std::string>().find("verifying again (retry 1 of 1)"), std::string::npos) << f.dump();
  const json det = waitFor([](const json& j) { return j.value("event", "") == "detection"; });
  ASSERT_FALSE(det.is_null()) << daemon_->log();
  EXPECT_EQ(det["fixation"], 1) << det.dump();
  EXPECT_EQ(status()["counters"]["faults_fatal"], 0);
  ASSERT_TRUE(ctl_.request(req("stop")).value("ok", false));
}

TEST_F(FaultTest, VerifierThatThrowsBeyondTheRetriesSkipsTheCandidate) {
  start("  verifier_throws: {at: [1], count: 2}\n");
  ASSERT_TRUE(search().value("ok", false));
  ASSERT_FALSE(waitFault("verifier_throws", "retry").is_null()) << daemon_->log();
  const json f = waitFault("verifier_throws", "skip");
  ASSERT_FALSE(f.is_null()) << daemon_->log();
  EXPECT_NE(f["detail"].get<std::string>().find("verifier threw"), std::string::npos);
  // The candidate was skipped; the search moves on to the next one.
  ASSERT_FALSE(waitFixation(2).is_null()) << daemon_->log();
  EXPECT_EQ(status()["state"], "searching");
  ASSERT_TRUE(ctl_.request(req("stop")).value("ok", false));
}

TEST_F(FaultTest, SlowVerifierTimesOutAndTheCandidateIsSkipped) {
  start("  verifier_slow: {at: [1], delay_s: 1.5}\n  recovery: {verify_timeout_s: 0.4}\n");
  ASSERT_TRUE(search().value("ok", false));
  ASSERT_FALSE(waitFault("verify_timeout", "skip").is_null()) << daemon_->log();
  ASSERT_FALSE(waitFixation(2).is_null()) << daemon_->log();
  const json st = status();
  EXPECT_EQ(st["state"], "searching");
  EXPECT_EQ(st["search"]["faults"]["injected"]["verifier_slow"], 1);
  ASSERT_TRUE(ctl_.request(req("stop")).value("ok", false));
}

TEST_F(FaultTest, LostHeartbeatFaultsTheSearchButKeepsTheEarlierDetection) {
  // The first detection of the default scene is at fixation 1 (the box of view 1, which the
  // sample evidence points at); the drive goes silent on move 2, in view 2.
  start("  ptu_heartbeat_lost: {at: [2]}\n  recovery: {heartbeat_loss_s: 0.1}\n");
  ASSERT_TRUE(search().value("ok", false));
  const json det = waitFor([](const json& j) { return j.value("event", "") == "detection"; });
  ASSERT_FALSE(det.is_null()) << daemon_->log();
  ASSERT_FALSE(waitFault("ptu_heartbeat_lost", "fault").is_null()) << daemon_->log();
  ASSERT_FALSE(waitState("failed").is_null()) << daemon_->log();
  const json st = status();
  EXPECT_EQ(st["state"], "failed");
  ASSERT_EQ(st["search"]["detections"].size(), 1u) << st.dump();
  EXPECT_EQ(st["search"]["detections"][0]["fixation"], det["fixation"]);
  EXPECT_EQ(st["search"]["found"], 1);
}

TEST(FaultSummary, DetectionBeforeAFaultIsInTheExitSummary) {
  TempDir dir;
  auto [code, out] = runWithConfig(dir, baseConfig(dir) + kFast + "faults:\n  ptu_heartbeat_lost: {at: [2]}\n",
                                   {"--search", "scene", "--exit-when-done"});
  if (out.find("no search engine") != std::string::npos) GTEST_SKIP() << "no search engine in this build";
  EXPECT_EQ(code, 70) << out;  // EX_SOFTWARE: the search failed
  const auto a = out.find("\n{\n");
  const auto b = out.find("\n}\n", a);
  ASSERT_NE(a, std::string::npos) << out;
  ASSERT_NE(b, std::string::npos) << out;
  const json summary = json::parse(out.substr(a + 1, b - a + 1), nullptr, false);
  ASSERT_TRUE(summary.is_object()) << out.substr(a, b - a + 2);
  EXPECT_EQ(summary["state"], "failed");
  ASSERT_EQ(summary["search"]["detections"].size(), 1u) << summary.dump();
  EXPECT_EQ(summary["search"]["detections"][0]["fixation"], 1);
  EXPECT_NE(out.find("detection 1 at azimuth"), std::string::npos);
}

TEST_F(FaultTest, SnapshotOnAFullDiskFailsCleanlyAndTheSearchGoesOn) {
  start("  snapshot_enospc: {at: [1]}\n");
  ASSERT_TRUE(search().value("ok", false));
  ASSERT_FALSE(waitFixation(1).is_null()) << daemon_->log();
  // Injected: the first file write fails half way; nothing partial is left behind.
  const std::string snap = dir_.file("snap");
  json r = ctl_.request(req("snapshot", {{"dir", snap}}));
  ASSERT_FALSE(r.value("ok", true)) << r.dump();
  EXPECT_EQ(r["error"]["code"], "io_error") << r.dump();
  EXPECT_NE(r["error"]["message"].get<std::string>().find("No space left on device"), std::string::npos) << r.dump();
  EXPECT_FALSE(std::filesystem::exists(snap + "/saliency.png"));
  const json f = waitFault("snapshot_enospc", "continue");
  ASSERT_FALSE(f.is_null());
  EXPECT_EQ(f["device"], "disk");
  // A link planted under a snapshot name (here to /dev/full, which once gave a real ENOSPC) is
  // replaced, never written through (issue 18).
  const std::string full = dir_.file("full");
  std::filesystem::create_directories(full);
  ASSERT_EQ(::symlink("/dev/full", (full + "/saliency.png").c_str()), 0);
  r = ctl_.request(req("snapshot", {{"dir", full}}));
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  EXPECT_TRUE(std::filesystem::is_regular_file(std::filesystem::symlink_status(full + "/saliency.png")));
  EXPECT_TRUE(std::filesystem::is_character_file("/dev/full"));
  // A real ENOSPC from the kernel: a folder on a full file system (a 16 KiB tmpfs; needs the
  // right to mount).
  const std::string tiny = dir_.file("tiny");
  std::filesystem::create_directories(tiny);
  if (::mount("tmpfs", tiny.c_str(), "tmpfs", 0, "size=16k") == 0) {
    r = ctl_.request(req("snapshot", {{"dir", tiny}}));
    ::umount2(tiny.c_str(), MNT_DETACH);
    ASSERT_FALSE(r.value("ok", true)) << r.dump();
    EXPECT_NE(r["error"]["message"].get<std::string>().find("No space left on device"), std::string::npos) << r.dump();
  } else {
    std::printf("[   NOTE   ] no real ENOSPC checked: mount tmpfs: %s\n", std::strerror(errno));
  }
  // A client's folder that cannot be written is the client's error, answered io_error, and no
  // fault of the search: it was logged as a disk fault and counted (issue 27). Here a folder
  // stands where a picture goes.
  const std::string clash = dir_.file("clash");
  std::filesystem::create_directories(clash + "/saliency.png/x");
  const auto reported = status()["counters"]["faults_reported"].get<int>();
  r = ctl_.request(req("snapshot", {{"dir", clash}}));
  ASSERT_FALSE(r.value("ok", true)) << r.dump();
  EXPECT_EQ(r["error"]["code"], "io_error") << r.dump();
  const json after = status();
  EXPECT_EQ(after["counters"]["faults_reported"].get<int>(), reported) << after.dump();
  EXPECT_FALSE(after["search"]["faults"]["reported"].contains("snapshot_write")) << after.dump();
  EXPECT_EQ(daemon_->log().find("fault: disk: cannot write " + clash), std::string::npos) << daemon_->log();
  // The disk has room again: the next snapshot is whole, and the search never stopped.
  r = ctl_.request(req("snapshot", {{"dir", snap}}));
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  EXPECT_TRUE(std::filesystem::exists(snap + "/saliency.png"));
  const json st = status();
  EXPECT_EQ(st["state"], "searching");
  EXPECT_EQ(st["counters"]["faults_fatal"], 0);
  ASSERT_TRUE(ctl_.request(req("stop")).value("ok", false));
}

TEST_F(FaultTest, SearchFaultsListTheCurrentSearchOnly) {
  // search.faults listed a fault three searches later, and a client's failed snapshot as a disk
  // fault (issue 27, point 10). The daemon's totals stay in counters, status.faults and metrics.
  start("  ptu_timeout: {at: [1]}\n  recovery: {ptu_retries: 1}\n");
  ASSERT_TRUE(search().value("ok", false));
  ASSERT_FALSE(waitFault("ptu_timeout", "retry").is_null()) << daemon_->log();
  json st = status();
  EXPECT_EQ(st["search"]["faults"]["injected"]["ptu_timeout"], 1) << st.dump();
  EXPECT_EQ(st["search"]["faults"]["reported"]["ptu_timeout"], 1) << st.dump();
  const int reported = st["counters"]["faults_reported"].get<int>();
  EXPECT_GE(reported, 1);
  for (int i = 2; i <= 3; ++i) {
    ASSERT_TRUE(ctl_.request(req("stop")).value("ok", false));
    ASSERT_FALSE(waitState("stopped").is_null()) << daemon_->log();
    ASSERT_TRUE(search().value("ok", false)) << "search " << i;
  }
  ASSERT_FALSE(waitFixation(1).is_null()) << daemon_->log();
  // Search 3: a client's folder that cannot be written is its own error, no fault.
  const std::string clash = dir_.file("clash");
  std::filesystem::create_directories(clash + "/saliency.png/x");
  const json r = ctl_.request(req("snapshot", {{"dir", clash}}));
  ASSERT_FALSE(r.value("ok", true)) << r.dump();
  EXPECT_EQ(r["error"]["code"], "io_error") << r.dump();
  st = status();
  EXPECT_TRUE(st["search"]["faults"]["injected"].empty()) << st.dump();
  EXPECT_TRUE(st["search"]["faults"]["reported"].empty()) << "search 1's faults in search 3: " << st.dump();
  EXPECT_EQ(st["counters"]["faults_reported"].get<int>(), reported) << st.dump();
  EXPECT_EQ(st["faults"]["injected"]["ptu_timeout"], 1) << st.dump();
  EXPECT_EQ(st["faults"]["reported"]["ptu_timeout"], 1) << st.dump();
  EXPECT_FALSE(st["faults"]["reported"].contains("snapshot_write")) << st.dump();
  const json m = ctl_.request(req("metrics"));
  ASSERT_TRUE(m.value("ok", false)) << m.dump();
  EXPECT_NE(
      m["result"]["text"].get<std::string>().find("saccade_faults_reported_by_kind_total{kind=\"ptu_timeout\"} 1"),
      std::string::npos)
      << m.dump();
  ASSERT_TRUE(ctl_.request(req("stop")).value("ok", false));
}

}  // namespace
}  // namespace saccade::test
