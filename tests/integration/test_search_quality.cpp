// The search targets as a regression test (issue 6, docs/results.md "Search"): the real
// saccade-bench search, on every built-in scene, under the default strategy B1T1K1, finds every
// target, with few fixations; the paper's search (--no-evidence) stays reproducible. Each run
// uses the virtual clock and takes about a second.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <sys/wait.h>

#include <nlohmann/json.hpp>

#include "daemon_harness.h"

using json = nlohmann::json;
using saccade::test::binDir;

namespace {

json benchSearch(const std::string& scene, const std::string& extra) {
  const std::string cmd = binDir() + "/saccade-bench search --json --early-negative 8 --scene " +
                          std::string(SACCADE_SOURCE_DIR) + "/" + scene + " " + extra + " 2>/dev/null";
  FILE* p = ::popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (p && std::fgets(buf, sizeof(buf), p)) out += buf;
  const int status = p ? ::pclose(p) : -1;
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << cmd << "\n" << out;
  return json::parse(out, nullptr, false);
}

}  // namespace

TEST(SearchQuality, B1T1K1FindsEveryTargetOfEveryBuiltInSceneWithFewFixations) {
  for (const char* scene : {"config/scenes/default.yaml", "config/scenes/lobby.yaml", "config/scenes/office.yaml",
                            "config/scenes/warehouse.yaml"}) {
    SCOPED_TRACE(scene);
    const json r = benchSearch(scene, "--strategy B1T1K1");
    ASSERT_TRUE(r.is_object());
    EXPECT_EQ(r["found"], r["targets"]) << r.dump();
    // The issue: at most 8 fixations for 4 targets over 4 views; here at most two per target.
    EXPECT_LE(r["fixations"].get<int>(), 2 * r["targets"].get<int>()) << r.dump();
    EXPECT_EQ(r["strategy"], "B1T1K1");
  }
}

TEST(SearchQuality, BottomUpNeedsFarMoreFixationsPerTarget) {
  const json td = benchSearch("config/scenes/lobby.yaml", "--strategy B1T1K1");
  const json bu = benchSearch("config/scenes/lobby.yaml", "--strategy B1T0K0 --no-coverage");
  ASSERT_TRUE(td.is_object() && bu.is_object());
  ASSERT_GT(td["found"].get<int>(), 0);
  ASSERT_GT(bu["found"].get<int>(), 0);
  const double per_td = td["fixations"].get<double>() / td["found"].get<int>();
  const double per_bu = bu["fixations"].get<double>() / bu["found"].get<int>();
  EXPECT_LT(per_td * 3, per_bu) << td.dump() << "\n" << bu.dump();
}

TEST(SearchQuality, ThePapersSearchStaysReproducibleWithoutEvidence) {
  // --no-evidence: one pass, candidates by (top-down biased) saliency alone, as in the paper.
  const json a = benchSearch("config/scenes/default.yaml", "--strategy B1T1K1 --no-evidence");
  const json b = benchSearch("config/scenes/default.yaml", "--strategy B1T1K1 --no-evidence");
  ASSERT_TRUE(a.is_object() && b.is_object());
  EXPECT_EQ(a["fixations"], b["fixations"]);
  EXPECT_EQ(a["found"], b["found"]);
  EXPECT_GT(a["fixations"].get<int>(), 8) << a.dump();  // the paper's search is much longer here
}
