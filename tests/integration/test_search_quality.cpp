// The search targets as a regression test (issue 6, docs/results.md "Search"): the real
// saccade-bench search, on every built-in scene, under the default strategy B1T1K1, finds every
// target, with few fixations; the paper's search (--no-evidence) stays reproducible. Each run
// uses the virtual clock and takes about a second.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <sys/wait.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "daemon_harness.h"

using json = nlohmann::json;
using saccade::test::binDir;

namespace {

// A command's standard output; it must exit 0.
std::string outputOf(const std::string& cmd) {
  FILE* p = ::popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (p && std::fgets(buf, sizeof(buf), p)) out += buf;
  const int status = p ? ::pclose(p) : -1;
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << cmd << "\n" << out;
  return out;
}

// These tests are about what a search finds and how: no robot-time budget, since its modelled
// time counts the computation measured here, which a sanitizer build or a loaded machine
// stretches many times (the budget has a test of its own, below).
json benchSearch(const std::string& scene, const std::string& extra) {
  const std::string budget = extra.find("--max-time-s") == std::string::npos ? " --max-time-s 0" : "";
  return json::parse(outputOf(binDir() + "/saccade-bench search --json --early-negative 8 --scene " +
                              std::string(SACCADE_SOURCE_DIR) + "/" + scene + " " + extra + budget + " 2>/dev/null"),
                     nullptr, false);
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
    // Issue 26: one lap. Every view is visited once (the last ends with the search), with no
    // return, and the base turns at most three times for the four views.
    EXPECT_EQ(r["returns"], 0) << r.dump();
    EXPECT_LE(r["views_searched"].get<int>(), 4) << r.dump();
    EXPECT_LE(r["time"]["rotate_s"].get<double>(), 15.5) << r.dump();  // 270 deg, and the base's settling
  }
}

TEST(SearchQuality, TheDefaultTimeBudgetEndsAnExhaustiveSearchWithin180Seconds) {
  // B0T0K0 would tile all four views (about 290 tiles, 12 minutes of robot time); the daemon's
  // default search.max_time_s ends it, saying what was covered and what was not.
  const json r = benchSearch("config/scenes/default.yaml", "--strategy B0T0K0 --max-time-s 170");  // the default
  ASSERT_TRUE(r.is_object());
  if (r["end_reason"] != "all_found") {
    EXPECT_EQ(r["end_reason"], "time_budget") << r.dump();
  }
  EXPECT_LT(r["modeled_time_s"].get<double>(), 180.0) << r.dump();
  EXPECT_GT(r["tiles_planned"].get<int>(), r["tiles"].get<int>()) << r.dump();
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

namespace {

// Every scene file of a folder of the source tree, sorted.
std::vector<std::string> scenesIn(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(std::string(SACCADE_SOURCE_DIR) + "/" + dir)) {
    if (e.path().extension() == ".yaml") out.push_back(dir + "/" + e.path().filename().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

void expectEveryTargetFound(const std::string& dir, int max_per_target, std::size_t scenes_in_set) {
  const auto scenes = scenesIn(dir);
  ASSERT_EQ(scenes.size(), scenes_in_set);
  for (const auto& scene : scenes) {
    SCOPED_TRACE(scene);
    const json r = benchSearch(scene, "--strategy B1T1K1");
    ASSERT_TRUE(r.is_object());
    EXPECT_EQ(r["found"], r["targets"]) << r.dump();
    EXPECT_EQ(r["false_positives"], 0) << r.dump();
    EXPECT_EQ(r["end_reason"], "all_found");
    EXPECT_LE(r["fixations"].get<int>(), max_per_target * r["targets"].get<int>()) << r.dump();
  }
}

}  // namespace

// docs/results.md, "Search": the held-out sets, written by other engineers before any run.
TEST(SearchQuality, B1T1K1FindsEveryTargetOfTheFirstHeldOutSet) {
  expectEveryTargetFound("tests/scenes/heldout", 4, 8);
}

TEST(SearchQuality, B1T1K1FindsEveryTargetOfTheSecondHeldOutSet) {
  expectEveryTargetFound("tests/scenes/heldout2", 2, 5);
}

TEST(SearchQuality, TheCoveragePassFindsWhatBottomUpCandidatesMiss) {
  // Bottom-up candidates find 3 of the 4 labels of this room (47 fixations); the coverage pass covers
  // the rest of the room with telephoto tiles and finds the others (issue 14: a search must not
  // end with targets left while part of the room was never seen).
  const json with = benchSearch("tests/scenes/heldout2/h2_3_lobby_grey_groceries.yaml", "--strategy B1T0K0");
  const json without =
      benchSearch("tests/scenes/heldout2/h2_3_lobby_grey_groceries.yaml", "--strategy B1T0K0 --no-coverage");
  ASSERT_TRUE(with.is_object() && without.is_object());
  EXPECT_EQ(with["found"], with["targets"]) << with.dump();
  EXPECT_EQ(with["end_reason"], "all_found");
  EXPECT_GT(with["tiles"].get<int>(), 0);
  EXPECT_LT(without["found"].get<int>(), without["targets"].get<int>()) << without.dump();
  EXPECT_EQ(without["end_reason"], "views_exhausted");
}

TEST(SearchQuality, B1T1K1FindsEveryTargetOfTheThirdHeldOutSet) {
  // Grey, low-texture targets of 34..48 px that the sample's SIFT features barely vote for (6 of
  // 11 have 3 votes, none in h3_3): the appearance cues and the coverage pass find them.
  expectEveryTargetFound("tests/scenes/heldout3", 3, 3);
}

TEST(SearchQuality, B1T1K1FindsEveryTargetOfTheFourthHeldOutSet) {
  // Written by a helper in session 10 before any search ran on it: 37..77 px targets, two grey
  // samples, views on room corners and five uneven views. Its first run: 18 of 18 in 8, 4, 4 and 5
  // fixations (docs/results.md); the bound, 4 a target, is over twice the worst room's 1.6.
  expectEveryTargetFound("tests/scenes/heldout4", 4, 4);
}

TEST(SearchQuality, B1T1K1FindsEveryTargetOfTheFifthHeldOutSet) {
  // Written by a helper in session 11 before any search ran on it, in the paper's conditions:
  // colour samples whose colour stands out in ordinary rooms, distractors salient through other
  // features. Its first run: 15 of 15, one fixation a target.
  expectEveryTargetFound("tests/scenes/heldout5", 2, 4);
}

// The paper's search with the bands lowered (sec. 3.1) on the fifth held-out set, where eq. 5's
// premise holds (saccade-bench rank: 28 of 42 sibling pairs in the first band, against 18
// bottom-up): B1T1K1 finds at least as many targets as B1T0K0, in fewer fixations a find
// (15 of 15 in 5.5 against 14 of 15 in 8.3 with the scenes' own seeds, when this was written).
TEST(SearchQuality, ThePapersTopDownSearchBeatsBottomUpWhereItsPremiseHolds) {
  int found[2] = {0, 0}, fixations[2] = {0, 0};
  const char* strategies[2] = {"B1T0K0", "B1T1K1"};
  for (const auto& scene : scenesIn("tests/scenes/heldout5")) {
    for (int k = 0; k < 2; ++k) {
      SCOPED_TRACE(scene + " " + strategies[k]);
      const json r = benchSearch(scene, std::string("--no-evidence --deviation bands --strategy ") + strategies[k]);
      ASSERT_TRUE(r.is_object());
      EXPECT_EQ(r["false_positives"], 0) << r.dump();
      found[k] += r["found"].get<int>();
      fixations[k] += r["fixations"].get<int>();
    }
  }
  ASSERT_GT(found[0], 0);
  ASSERT_GT(found[1], 0);
  EXPECT_GE(found[1], found[0]);
  EXPECT_LT(static_cast<double>(fixations[1]) / found[1], static_cast<double>(fixations[0]) / found[0]);
}

// saccade-bench rank (docs/results.md, "The paper's search"): the paper's premise on the built-in
// scenes. Eq. 5 from one verified target, over the candidate's rectangle that held it, brings
// more of its siblings into the object map's first band than the bottom-up weights do (8 against
// 4 of 23 pairs when this was written).
TEST(SearchQuality, EqFiveFromOneTargetBringsMoreSiblingsIntoTheFirstBandOnTheBuiltInScenes) {
  std::string cmd = binDir() + "/saccade-bench rank --candidate-region";
  for (const char* s : {"default", "lobby", "office", "warehouse"})
    cmd += std::string(" ") + SACCADE_SOURCE_DIR + "/config/scenes/" + s + ".yaml";
  const std::string out = outputOf(cmd + " 2>/dev/null");
  const auto at = out.find("summary over (sibling, target) pairs:");
  ASSERT_NE(at, std::string::npos) << out;
  int bu = -1, bu_n = -1, td = -1, td_n = -1;
  const auto b = out.find("bottom-up: first band ", at), t = out.find("sibling: first band ", at);
  ASSERT_TRUE(b != std::string::npos && t != std::string::npos) << out;
  ASSERT_EQ(std::sscanf(out.c_str() + b, "bottom-up: first band %d/%d", &bu, &bu_n), 2) << out;
  ASSERT_EQ(std::sscanf(out.c_str() + t, "sibling: first band %d/%d", &td, &td_n), 2) << out;
  EXPECT_EQ(bu_n, td_n);
  EXPECT_GT(bu_n, 15) << out;  // every built-in room has two targets or more
  EXPECT_GT(td, bu) << out;
}

// saccade-bench's exit codes (man saccade-bench): bad usage is EX_USAGE (64), whatever CLI11 says;
// --help is 0; a scene that cannot be read is EX_DATAERR (65).
TEST(SaccadeBench, BadUsageExits64AndAnUnreadableSceneExits65) {
  auto exitOf = [](const std::string& args) {
    const int status = std::system((binDir() + "/saccade-bench " + args + " >/dev/null 2>&1").c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  EXPECT_EQ(exitOf(""), 64);                        // no command
  EXPECT_EQ(exitOf("rank"), 64);                    // a required argument left out
  EXPECT_EQ(exitOf("search --bogus"), 64);          // an unknown option
  EXPECT_EQ(exitOf("experiment --seeds 0 x"), 64);  // out of range
  EXPECT_EQ(exitOf("--help"), 0);
  EXPECT_EQ(exitOf("rank /nonexistent/room.yaml"), 65);
}
