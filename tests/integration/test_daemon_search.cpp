// The real saccaded binary searching the simulated world, driven over its control socket and by
// saccadectl: sample paths, pause/resume/stop, a large sample prepared while the controller
// serves, --search, and a whole search with its events in order.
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

// ---------------------------------------------------------------- search in the simulator

// Waits for a watch event of this kind (and state, for "state" events); returns it or null.
json waitEvent(Client& w, const std::string& kind, const std::string& state = "", Ms timeout = Ms(20000)) {
  const auto end = Clock::now() + scaled(timeout);
  while (Clock::now() < end) {
    auto line = w.readLineUntil(end);
    if (!line) return nullptr;
    auto j = json::parse(*line, nullptr, false);
    if (j.value("event", "") == kind && (state.empty() || j.value("state", "") == state)) return j;
  }
  return nullptr;
}

TEST_F(DaemonTest, SamplePathsThatThrowOrBlockAreRefusedAndTheDaemonKeepsServing) {
  // Issue 18: a symlink loop or a name too long made std::filesystem throw in the controller (the
  // daemon ended), and a FIFO blocked the sample-prep thread for ever (every later search busy).
  start();
  Client probe = connect();
  if (probe.request(req("status"))["result"].value("engine", false) == false)
    GTEST_SKIP() << "no search engine in this build";
  const std::string loop = dir_.file("loop.png"), fifo = dir_.file("fifo.png");
  ASSERT_EQ(::symlink(loop.c_str(), loop.c_str()), 0);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  Client c = connect();
  EXPECT_EQ(errorCode(c.request(req("search", {{"sample", loop}, {"count", 1}}))), "not_found");
  EXPECT_EQ(errorCode(c.request(req("search", {{"sample", "/tmp/" + std::string(300, 'a') + ".png"}, {"count", 1}}))),
            "not_found");
  const json r = c.request(req("search", {{"sample", fifo}, {"count", 1}}));
  EXPECT_FALSE(r.value("ok", true)) << r.dump();
  EXPECT_NE(r.dump().find("not a regular file"), std::string::npos) << r.dump();
  // Still serving, and free to search.
  EXPECT_TRUE(c.request(req("status")).value("ok", false));
  const auto ok =
      c.request(req("search", {{"sample", std::string(SACCADE_DATA_DIR) + "/box.png"}, {"count", 1}, {"views", 1}}));
  EXPECT_TRUE(ok.value("ok", false)) << ok.dump() << daemon_->log();
  c.request(req("stop"));
}

TEST_F(DaemonTest, SearchPauseResumeStopAndASecondSearch) {
  start("ptu:\n  stabilisation_s: 0.5\nverify:\n  max_attempts: 3\n");
  Client probe = connect();
  if (probe.request(req("status"))["result"].value("engine", false) == false)
    GTEST_SKIP() << "no search engine in this build";
  Client w = connect();
  ASSERT_TRUE(w.request(req("watch")).value("ok", false));
  Client c = connect();
  const std::string sample = std::string(SACCADE_DATA_DIR) + "/box.png";
  auto r = c.request(req("search", {{"sample", sample}, {"count", 4}, {"strategy", "B1T1K1"}}));
  ASSERT_TRUE(r.value("ok", false)) << r.dump() << daemon_->log();
  EXPECT_EQ(errorCode(c.request(req("search", {{"sample", sample}, {"count", 1}}))), "invalid_state");
  ASSERT_FALSE(waitEvent(w, "state", "searching").is_null()) << daemon_->log();
  ASSERT_FALSE(waitEvent(w, "fixation").is_null()) << daemon_->log();
  // Pause in the middle: status follows, and no fixation is reported while paused.
  ASSERT_TRUE(c.request(req("pause")).value("ok", false));
  ASSERT_FALSE(waitEvent(w, "state", "paused").is_null());
  EXPECT_EQ(c.request(req("status"))["result"]["state"], "paused");
  const int fixations = c.request(req("status"))["result"]["search"]["fixations"].get<int>();
  std::this_thread::sleep_for(scaled(Ms(500)));
  EXPECT_EQ(c.request(req("status"))["result"]["search"]["fixations"].get<int>(), fixations);
  EXPECT_EQ(errorCode(c.request(req("pause"))), "invalid_state");
  ASSERT_TRUE(c.request(req("resume")).value("ok", false));
  ASSERT_FALSE(waitEvent(w, "state", "searching").is_null());
  ASSERT_FALSE(waitEvent(w, "fixation").is_null());
  auto snap = c.request(req("snapshot", {{"dir", dir_.file("snap")}}));
  ASSERT_TRUE(snap.value("ok", false)) << snap.dump();
  EXPECT_TRUE(snap["result"]["files"].contains("saliency.png"));
  EXPECT_TRUE(std::filesystem::exists(dir_.file("snap/wide_left.png")));
  ASSERT_TRUE(c.request(req("stop")).value("ok", false));
  ASSERT_FALSE(waitEvent(w, "state", "stopped").is_null()) << daemon_->log();
  EXPECT_EQ(c.request(req("status"))["result"]["state"], "stopped");
  EXPECT_EQ(errorCode(c.request(req("resume"))), "invalid_state");
  // A second search after the first (one view with one box: looking for two keeps it running
  // past its first fixation, into the second pass).
  auto r2 = c.request(req("search", {{"sample", sample}, {"count", 2}, {"views", 1}}));
  ASSERT_TRUE(r2.value("ok", false)) << r2.dump();
  ASSERT_FALSE(waitEvent(w, "fixation").is_null()) << daemon_->log();
  ASSERT_TRUE(c.request(req("stop")).value("ok", false));
  ASSERT_FALSE(waitEvent(w, "state", "stopped").is_null()) << daemon_->log();
  EXPECT_EQ(errorCode(c.request(req("search", {{"sample", "/nonexistent.png"}, {"count", 1}}))), "not_found");
}

// SIFT on a large sample takes seconds (9 s for 3072 x 2304 on the 2-core development machine). The controller prepares
// it on a thread of its own and keeps answering and beating meanwhile; a second search waits its turn, and a stop in
// that time cancels the search before it starts.
TEST_F(DaemonTest, LargeSampleIsPreparedWhileTheControllerKeepsServing) {
  start();
  Client probe = connect();
  if (probe.request(req("status"))["result"].value("engine", false) == false)
    GTEST_SKIP() << "no search engine in this build";
  cv::Mat scene = cv::imread(std::string(SACCADE_DATA_DIR) + "/box_in_scene.png", cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(scene.empty());
  cv::Mat large;
  cv::resize(scene, large, cv::Size(), 3, 3, cv::INTER_CUBIC);  // 1536 x 1152, downscaled to 1024 x 768: about a second
  const std::string sample = dir_.file("large.png");
  ASSERT_TRUE(cv::imwrite(sample, large));
  Client w = connect();
  ASSERT_TRUE(w.request(req("watch")).value("ok", false));
  Client s = connect();
  Client c = connect();
  // Until status shows the sample being prepared (the server may forward c's status before s's
  // search): each status is answered while SIFT runs, with the controller's heartbeat fresh.
  auto waitPreparing = [&] {
    json st;
    const auto deadline = Clock::now() + scaled(Ms(10000));
    while (Clock::now() < deadline) {
      st = c.request(req("status"), Ms(1000));
      if (st.is_object() && st["result"].contains("preparing")) break;
    }
    return st;
  };
  ASSERT_TRUE(s.sendLine(req("search", {{"sample", sample}, {"count", 1}, {"views", 1}}).dump()));
  json st = waitPreparing();
  ASSERT_TRUE(st.is_object() && st["result"].contains("preparing")) << st.dump() << daemon_->log();
  EXPECT_EQ(st["result"]["preparing"]["sample"], sample);
  EXPECT_LT(st["result"]["threads"]["controller"]["heartbeat_age_ms"].get<double>(), 1000.0 * timeScale()) << st.dump();
  EXPECT_EQ(errorCode(c.request(req("search", {{"sample", sample}, {"count", 1}}))), "busy");
  // The search is answered once its features are ready, and runs.
  auto line = s.readLine(Ms(30000));
  ASSERT_TRUE(line) << daemon_->log();
  json r = json::parse(*line);
  ASSERT_TRUE(r.value("ok", false)) << *line;
  EXPECT_TRUE(r["result"].value("started", false)) << *line;
  ASSERT_FALSE(waitEvent(w, "state", "searching").is_null()) << daemon_->log();
  EXPECT_TRUE(logShows("sample " + sample + ": 1536 x 1152 downscaled to 1024 x 768 (verify.max_sample_side)"))
      << daemon_->log();
  EXPECT_TRUE(logShows("sample " + sample + ": prepared in")) << daemon_->log();
  ASSERT_TRUE(c.request(req("stop")).value("ok", false));
  ASSERT_FALSE(waitEvent(w, "state", "stopped").is_null()) << daemon_->log();
  // A stop while the next sample is prepared: answered at once, and that search never starts.
  ASSERT_TRUE(s.sendLine(req("search", {{"sample", sample}, {"count", 1}, {"views", 1}}).dump()));
  st = waitPreparing();
  ASSERT_TRUE(st.is_object() && st["result"].contains("preparing")) << st.dump();
  auto stopped = c.request(req("stop"));
  EXPECT_TRUE(stopped.value("ok", false)) << stopped.dump();
  line = s.readLine(Ms(30000));
  ASSERT_TRUE(line) << daemon_->log();
  r = json::parse(*line);
  EXPECT_EQ(errorCode(r), "invalid_state") << *line;
  EXPECT_NE(r["error"].value("message", "").find("stopped before the search started"), std::string::npos) << *line;
  st = c.request(req("status"))["result"];
  EXPECT_FALSE(st.contains("preparing")) << st.dump();
  EXPECT_EQ(st["state"], "stopped");
  // An unreadable sample fails when it is prepared, naming the file.
  const std::string junk = dir_.file("junk.png");
  dir_.write("junk.png", "not a png");
  r = c.request(req("search", {{"sample", junk}, {"count", 1}}), Ms(10000));
  EXPECT_EQ(errorCode(r), "invalid_state") << r.dump();
  EXPECT_NE(r["error"].value("message", "").find(junk), std::string::npos) << r.dump();
  expectAlive();
}

// A sample still being prepared when the server has answered `timeout` never starts a search:
// the client was told it failed.
TEST_F(DaemonTest, SearchAnsweredTimeoutNeverStartsLater) {
  start("control:\n  search_reply_timeout_s: 0.1\n");
  Client probe = connect();
  if (probe.request(req("status"))["result"].value("engine", false) == false)
    GTEST_SKIP() << "no search engine in this build";
  cv::Mat scene = cv::imread(std::string(SACCADE_DATA_DIR) + "/box_in_scene.png", cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(scene.empty());
  cv::Mat large;
  cv::resize(scene, large, cv::Size(), 3, 3, cv::INTER_CUBIC);  // about a second of SIFT: well past 0.1 s
  const std::string sample = dir_.file("large.png");
  ASSERT_TRUE(cv::imwrite(sample, large));
  Client w = connect();
  ASSERT_TRUE(w.request(req("watch")).value("ok", false));
  Client c = connect();
  auto r = c.request(req("search", {{"sample", sample}, {"count", 1}, {"views", 1}}));
  EXPECT_EQ(errorCode(r), "timeout") << r.dump();
  const json fault = waitEvent(w, "fault");
  ASSERT_FALSE(fault.is_null()) << daemon_->log();
  EXPECT_NE(fault["message"].get<std::string>().find("past control.search_reply_timeout_s"), std::string::npos)
      << fault.dump();
  const json st = c.request(req("status"))["result"];
  EXPECT_EQ(st["state"], "idle") << st.dump();
  EXPECT_FALSE(st.contains("preparing")) << st.dump();
  EXPECT_EQ(daemon_->log().find("search for 1 x " + sample), std::string::npos) << daemon_->log();
}

// saccaded --search has no client whose reply could time out: its search starts however long the
// sample takes (here longer than a search_reply_timeout_s of 0.1 s) and the run ends normally.
TEST(DaemonSearchFlag, StartsHoweverLongTheSampleTakes) {
  TempDir dir;
  cv::Mat box = cv::imread(std::string(SACCADE_DATA_DIR) + "/box.png", cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(box.empty());
  cv::Mat large;
  cv::resize(box, large, cv::Size(), 4, 4, cv::INTER_CUBIC);  // 1296 x 892, downscaled to 1024 x 705
  const std::string sample = dir.file("large_box.png");
  ASSERT_TRUE(cv::imwrite(sample, large));
  auto [code, out] = runWithConfig(dir,
                                   baseConfig(dir) +
                                       "control:\n  search_reply_timeout_s: 0.1\nptu:\n  stabilisation_s: 0.5\n"
                                       "verify:\n  max_attempts: 3\n",
                                   {"--search", sample, "--count", "1", "--exit-when-done"});
  if (out.find("no search engine") != std::string::npos) GTEST_SKIP() << "no search engine in this build";
  EXPECT_EQ(code, 0) << out;
  EXPECT_NE(out.find("downscaled to 1024 x 705"), std::string::npos) << out;
  EXPECT_NE(out.find("search for 1 x " + sample), std::string::npos) << out;
  EXPECT_EQ(out.find("past control.search_reply_timeout_s"), std::string::npos) << out;
}

// ---------------------------------------------------------------- saccadectl

std::pair<int, std::string> ctl(const std::string& socket, const std::string& args) {
  return shell(binDir() + "/saccadectl --socket " + socket + " " + args);
}

TEST_F(DaemonTest, SaccadectlPrintsReadableOrJsonWithSysexitsCodes) {
  start();
  auto [code, out] = ctl(daemon_->socket(), "status");
  EXPECT_EQ(code, 0) << out;
  EXPECT_NE(out.find("state:   idle"), std::string::npos) << out;
  auto [jcode, jout] = ctl(daemon_->socket(), "--json version");
  EXPECT_EQ(jcode, 0);
  auto j = json::parse(jout, nullptr, false);
  ASSERT_TRUE(j.is_object()) << jout;
  EXPECT_EQ(j["result"]["daemon"], "saccaded");
  auto [wcode, wout] = ctl(daemon_->socket(), "weights");
  EXPECT_EQ(wcode, 0);
  EXPECT_NE(wout.find("FM-O135[4-8]"), std::string::npos);
  auto [scode, sout] = ctl(daemon_->socket(), std::string("search ") + SACCADE_DATA_DIR + "/box.png -n 2");
  if (sout.find("no_engine") != std::string::npos) {
    EXPECT_EQ(scode, 69) << sout;  // EX_UNAVAILABLE
  } else {
    EXPECT_EQ(scode, 0) << sout;
    EXPECT_EQ(ctl(daemon_->socket(), "stop").first, 0);
    EXPECT_EQ(ctl(daemon_->socket(), "stop").first, 1);  // nothing left to stop: invalid_state
    std::this_thread::sleep_for(scaled(Ms(500)));        // let the stopped search's events pass
  }
  auto [ucode, uout] = ctl(dir_.file("nothing.sock"), "status");
  EXPECT_EQ(ucode, 69) << uout;
  auto [bcode, bout] = ctl(daemon_->socket(), "search");
  EXPECT_EQ(bcode, 64) << bout;  // EX_USAGE: the sample is required
  // watch: one line per event.
  std::atomic<int> wexit{-1};
  std::string wtext;
  std::thread watcher([&] {
    auto [c, o] = ctl(daemon_->socket(), "watch --count 1");
    wtext = o;
    wexit = c;
  });
  std::this_thread::sleep_for(scaled(Ms(300)));
  // On a slow (sanitizer) build saccadectl may not be watching yet when the first reload comes, and
  // would then wait for ever: reload again until it has seen one.
  for (int i = 0; i < 20 && wexit.load() == -1; ++i) {
    daemon_->signal(SIGHUP);
    const auto until = Clock::now() + scaled(Ms(1000));
    while (wexit.load() == -1 && Clock::now() < until) std::this_thread::sleep_for(Ms(20));
  }
  watcher.join();
  EXPECT_EQ(wexit.load(), 0);
  EXPECT_NE(wtext.find("reload"), std::string::npos) << wtext;
}

// ---------------------------------------------------------------- a whole search

TEST_F(DaemonTest, FullSearchFindsAllTargetsWithEventsInOrder) {
  DaemonOptions o;
  o.config_yaml =
      "sim:\n  scene: " + std::string(SACCADE_SOURCE_DIR) +
      "/tests/integration/scenes/two_signs.yaml\n  time_scale: 50\n"
      "logging:\n  sink: stderr\n  level: debug\nptu:\n  stabilisation_s: 0.5\nverify:\n  max_attempts: 3\n";
  daemon_ = std::make_unique<Daemon>(dir_, o);
  ASSERT_TRUE(daemon_->waitReady()) << daemon_->log();
  Client probe = connect();
  if (probe.request(req("status"))["result"].value("engine", false) == false)
    GTEST_SKIP() << "no search engine in this build";
  Client w = connect();
  ASSERT_TRUE(w.request(req("watch")).value("ok", false));
  Client c = connect();
  const std::string sample = std::string(SACCADE_DATA_DIR) + "/green_sign.jpg";
  auto r = c.request(req("search", {{"sample", sample}, {"count", 2}, {"strategy", "B1T1K1"}}));
  ASSERT_TRUE(r.value("ok", false)) << r.dump() << daemon_->log();
  // Every event up to "done", in the order they came.
  std::vector<std::string> kinds;
  int detections = 0, fixations = 0, last_fixation = 0;
  json done;
  const auto end = Clock::now() + scaled(Ms(60000));
  while (Clock::now() < end && done.is_null()) {
    auto line = w.readLine(Ms(1000));
    if (!line) continue;
    auto j = json::parse(*line, nullptr, false);
    const std::string kind = j.value("event", "");
    if (kind.empty()) continue;
    kinds.push_back(kind);
    if (kind == "fixation") {
      ++fixations;
      const int n = j.value("fixation", j.value("number", 0));
      if (n > 0) {
        EXPECT_GT(n, last_fixation);  // numbered in order
        last_fixation = n;
      }
    }
    if (kind == "detection") {
      ++detections;
      EXPECT_GT(fixations, 0);  // a detection follows the fixation that verified it
    }
    if (kind == "done") done = j;
  }
  ASSERT_FALSE(done.is_null()) << "no done event; events: " << kinds.size() << "\n" << daemon_->log();
  EXPECT_EQ(detections, 2) << daemon_->log();
  EXPECT_EQ(done.value("found", -1), 2) << done.dump();
  EXPECT_EQ(done.value("found_true", -1), 2) << done.dump();
  EXPECT_GE(fixations, 2);
  // The state stream started with the search and ended with done.
  ASSERT_FALSE(kinds.empty());
  EXPECT_EQ(kinds.back(), "done");
  auto st = c.request(req("status"));
  EXPECT_EQ(st["result"]["state"], "done") << st.dump();
  EXPECT_EQ(st["result"]["search"]["detections"].size(), 2u) << st.dump();
}

}  // namespace
}  // namespace saccade::test
