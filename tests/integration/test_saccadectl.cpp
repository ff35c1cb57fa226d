// saccadectl as an operator uses it (issue 16): search --wait follows a search to its end with its
// result and exit code; watch shows progress; views are numbered from 1 everywhere.
#include <cstdio>
#include <string>
#include <utility>

#include <sys/wait.h>

#include <gtest/gtest.h>

#include "daemon_fixture.h"

namespace saccade::test {
namespace {

std::pair<int, std::string> saccadectl(const std::string& socket, const std::string& args) {
  return shell(binDir() + "/saccadectl --socket " + socket + " " + args);
}

const std::string kBox = std::string(SACCADE_DATA_DIR) + "/box.png";

TEST_F(DaemonTest, SearchWaitReturnsWithTheResultAndExitZeroWhenAllAreFound) {
  start();
  auto [code, out] = saccadectl(daemon_->socket(), "search " + kBox + " --count 4 --wait");
  EXPECT_EQ(code, 0) << out;
  // The progress of every fixation and the result, views counted from 1.
  EXPECT_NE(out.find("fixation 1: view 1 "), std::string::npos) << out;
  EXPECT_NE(out.find("[found 4/4, 4 fixations, view 4/4,"), std::string::npos) << out;
  EXPECT_NE(out.find("search done (all_found): found 4 of 4 in 4 fixations"), std::string::npos) << out;
  EXPECT_EQ(out.find("view 0"), std::string::npos) << out;
  // The daemon is idle again, and status numbers views from 1 too.
  Client c = connect();
  const json st = c.request(req("status"))["result"];
  EXPECT_EQ(st["state"], "done") << st.dump();
  EXPECT_EQ(st["search"]["view"], 4) << st.dump();
  // Every engine event's hop to the controller is measured (values: docs/results.md).
  const json& hop = st["search"]["event_hop_ms"];
  EXPECT_GT(hop.value("events", 0), 10) << hop.dump();
  EXPECT_GE(hop.value("p99", -1.0), hop.value("p50", -1.0)) << hop.dump();
  EXPECT_GE(hop.value("p50", -1.0), 0.0) << hop.dump();
}

TEST_F(DaemonTest, ResultsShowsTheLastSearchWithTheExitCodeOfWait) {
  start();
  auto [none, out0] = saccadectl(daemon_->socket(), "results");
  EXPECT_EQ(none, 1) << out0;
  EXPECT_NE(out0.find("no search yet"), std::string::npos) << out0;
  // Without --count saccadectl says what it searches for.
  auto [code, out] = saccadectl(daemon_->socket(), "search " + kBox + " --wait");
  EXPECT_EQ(code, 0) << out;
  EXPECT_NE(out.find("no --count given: searching for 1 object"), std::string::npos) << out;
  auto [rc, res] = saccadectl(daemon_->socket(), "results");
  EXPECT_EQ(rc, 0) << res;
  EXPECT_NE(res.find("search done (all_found): found 1 of 1 in 1 fixations"), std::string::npos) << res;
  EXPECT_NE(res.find("  at azimuth "), std::string::npos) << res;
  auto [rj, js] = saccadectl(daemon_->socket(), "results --json");
  EXPECT_EQ(rj, 0) << js;
  const json j = json::parse(js, nullptr, false);
  ASSERT_TRUE(j.is_object()) << js;
  EXPECT_EQ(j["detections"].size(), 1u) << js;
}

TEST_F(DaemonTest, SearchWaitExitsOneWhenObjectsAreLeftAndJsonIsOneObjectPerLine) {
  // More objects than the room has, on a fixation budget: the search ends with objects left.
  start("search:\n  max_fixations: 3\n");
  auto [code, out] = saccadectl(daemon_->socket(), "search " + kBox + " --count 6 --views 1 --wait --json");
  EXPECT_EQ(code, 1) << out;
  int lines = 0;
  json last;
  std::size_t at = 0;
  while (at < out.size()) {
    const auto nl = out.find('\n', at);
    const std::string line = out.substr(at, nl == std::string::npos ? std::string::npos : nl - at);
    at = nl == std::string::npos ? out.size() : nl + 1;
    if (line.empty()) continue;
    last = json::parse(line, nullptr, false);
    ASSERT_FALSE(last.is_discarded()) << line;
    ++lines;
  }
  EXPECT_GT(lines, 3) << out;
  // The last line is the search's result from status.
  EXPECT_EQ(last.value("fixations", 0), 3) << last.dump();
  EXPECT_EQ(last["request"].value("count", 0), 6) << last.dump();
}

TEST_F(DaemonTest, SearchWaitOnAStoppedSearchExits75) {
  start("ptu:\n  stabilisation_s: 1.0\n");
  const pid_t pid = ::fork();
  if (pid == 0) {
    // Stop the search once it is running.
    Client c;
    for (int i = 0; i < 200 && !c.connect(daemon_->socket()); ++i) ::usleep(10000);
    for (int i = 0; i < 500; ++i) {
      const json st = c.request(req("status"))["result"];
      if (st.value("state", "") == "searching") break;
      ::usleep(10000);
    }
    c.request(req("stop"));
    ::_exit(0);
  }
  auto [code, out] = saccadectl(daemon_->socket(), "search " + kBox + " --count 4 --wait");
  int status = 0;
  ::waitpid(pid, &status, 0);
  EXPECT_EQ(code, 75) << out;
  EXPECT_NE(out.find("search stopped"), std::string::npos) << out;
}

}  // namespace
}  // namespace saccade::test
