// What is measured is what runs (issue 15): saccade-bench search (the one engine in lockstep on a
// virtual clock) and saccaded (the same engine on its pipeline threads, the world at time_scale)
// give the same fixation log for the same scene, seed and configuration: the same candidates in
// the same order, the same passes, bands, ranks and verdicts, the PTU within 0.3 degrees (where a
// thread notices the drive's arrival differs by the poll).
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <sys/wait.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "daemon_harness.h"

namespace saccade::test {
namespace {

struct Fix {
  int n = 0;
  std::string pass;
  int view = 0, band = 0, rank = 0;
  double pan = 0, tilt = 0;
  bool target = false, duplicate = false;
  int truth = -1;
};

json run(const std::string& cmd, int& code) {
  FILE* p = ::popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (p && std::fgets(buf, sizeof(buf), p)) out += buf;
  const int status = p ? ::pclose(p) : -1;
  code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return json(out);
}

std::vector<Fix> benchLog(const std::string& scene, int& targets) {
  int code = 0;
  const std::string out =
      run(binDir() + "/saccade-bench search --json --early-negative 8 --max-time-s 0 --scene " + scene + " 2>/dev/null",
          code)
          .get<std::string>();
  EXPECT_EQ(code, 0) << out;
  const json r = json::parse(out, nullptr, false);
  std::vector<Fix> log;
  if (!r.is_object()) {
    ADD_FAILURE() << out;
    return log;
  }
  targets = r.value("targets", 0);
  for (const auto& f : r["fixation_log"]) {
    log.push_back({f["n"], f["pass"], f["view"], f["band"], f["rank"], f["pan_deg"], f["tilt_deg"], f["verified"],
                   f["duplicate"], f["truth_target"]});
  }
  return log;
}

std::vector<Fix> daemonLog(const TempDir& dir, const std::string& scene, const std::string& sample, int targets) {
  // The bench's configuration: the built-in defaults with its --early-negative 8.
  Daemon d(dir, {"sim:\n  scene: " + scene +
                     "\n  time_scale: 2\nverify:\n  early_negative_matches: 8\n"
                     // No robot-time budget: its modelled time counts the measured computation,
                     // which differs between the two engines and grows in a sanitizer build.
                     "search:\n  max_time_s: 0\n"
                     "logging:\n  sink: stderr\n  level: info\n",
                 {},
                 -1,
                 {},
                 {}});
  std::vector<Fix> log;
  if (!d.waitReady(scaled(Ms(10000)))) {
    ADD_FAILURE() << d.log();
    return log;
  }
  int code = 0;
  const std::string out = run(binDir() + "/saccadectl --socket " + d.socket() + " search " + sample + " --count " +
                                  std::to_string(targets) + " --views 4 --wait --json 2>&1",
                              code)
                              .get<std::string>();
  EXPECT_EQ(code, 0) << out << d.log();
  std::size_t at = 0;
  while (at < out.size()) {
    const auto nl = out.find('\n', at);
    const std::string line = out.substr(at, nl == std::string::npos ? std::string::npos : nl - at);
    at = nl == std::string::npos ? out.size() : nl + 1;
    const json e = json::parse(line, nullptr, false);
    if (!e.is_object() || e.value("event", "") != "fixation") continue;
    log.push_back({e["fixation"], e["pass"], e["view"], e["band"], e["rank"], e["pan"], e["tilt"],
                   e["target"].get<int>() != 0, e["duplicate"], e.value("truth_target", -1)});
  }
  return log;
}

void expectSameLog(const std::string& scene_rel, const std::string& sample_rel) {
  const std::string scene = std::string(SACCADE_SOURCE_DIR) + "/" + scene_rel;
  const std::string sample = std::string(SACCADE_SOURCE_DIR) + "/" + sample_rel;
  int targets = 0;
  const auto bench = benchLog(scene, targets);
  ASSERT_GT(targets, 0);
  TempDir dir;
  const auto daemon = daemonLog(dir, scene, sample, targets);
  ASSERT_EQ(bench.size(), daemon.size()) << "fixations through the bench and through saccaded";
  for (std::size_t i = 0; i < bench.size(); ++i) {
    const Fix& b = bench[i];
    const Fix& s = daemon[i];
    SCOPED_TRACE("fixation " + std::to_string(b.n));
    EXPECT_EQ(b.n, s.n);
    EXPECT_EQ(b.pass, s.pass);
    EXPECT_EQ(b.view, s.view);
    EXPECT_EQ(b.band, s.band);
    EXPECT_EQ(b.rank, s.rank);
    EXPECT_NEAR(b.pan, s.pan, 0.3);
    EXPECT_NEAR(b.tilt, s.tilt, 0.3);
    EXPECT_EQ(b.target, s.target);
    EXPECT_EQ(b.duplicate, s.duplicate);
    EXPECT_EQ(b.truth, s.truth);
  }
}

TEST(EngineParity, TheBenchAndSaccadedGiveTheSameFixationsOnTheDefaultScene) {
  expectSameLog("config/scenes/default.yaml", "tests/data/box.png");
}

// A grey sample (the scene's sample_grey) and misses before the finds: the candidates after
// each verdict depend on every verdict before.
TEST(EngineParity, TheBenchAndSaccadedGiveTheSameFixationsWithAGreySampleAndMisses) {
  expectSameLog("tests/scenes/heldout3/h3_3_walls_grey_stuff.yaml", "tests/data/stuff.jpg");
}

}  // namespace
}  // namespace saccade::test
