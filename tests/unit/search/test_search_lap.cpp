// The search's robot time (issue 26): one lap (every view once, all of its passes before the base
// turns), the planned return, the coverage plan (made once, bounded, no tile twice), the
// robot-time budget and the second look at a near miss.
#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "search/search.h"
#include "search_test_support.h"

using namespace saccade;
using namespace saccade::search;
using namespace saccade::search::test_support;

namespace {

// Drives a search to its end: every fixation a miss (or what verdict() says), every turn answered
// with the view's maps. Returns the headings the base was asked to turn to, in order.
template <typename Verdict>
std::vector<double> runToEnd(Harness& h, const MapsReady& maps, Verdict verdict, int guard_max = 3000) {
  std::vector<double> turns;
  int guard = 0;
  while (guard++ < guard_max && h.m.state() != State::Done && h.m.state() != State::Fault) {
    if (h.m.state() == State::Saccading) {
      const auto* move = find<MovePtu>(h.last);
      if (!move) break;
      h.send(PtuArrived{move->target, 0.3});
      const auto a = h.send(PtuSettled{1.0});
      const auto* ver = find<Verify>(a);
      if (!ver) break;
      h.send(verdict(*ver));
    } else if (h.m.state() == State::Rotating) {
      const auto* rot = find<RotateBase>(h.last);
      if (!rot) break;
      turns.push_back(rot->heading_deg);
      if (!turnAndSend(h, maps)) break;
    } else {
      break;
    }
  }
  return turns;
}

// Every view: a strong vote (square 3, 12 votes), a weak one (square 1, 1.5) and an appearance
// cue; every fixation a miss. Starts a 4-target B1T1K1 search on h and runs it to its end.
std::vector<double> missEverythingWithAStrongAWeakVoteAndACue(Harness& h) {
  MapsReady m = withEvidence(makeMaps(0), {3, 1});
  m.evidence.setTo(1.5, m.evidence == 9);
  m.appearance = cv::Mat::zeros(m.maps->saliency.size(), CV_32F);
  m.appearance.at<float>(static_cast<int>(420 / m.maps->scaleY()), static_cast<int>(560 / m.maps->scaleX())) = 0.9f;
  h.send(Start{request(4, attention::Strategy::B1T1K1)});
  return runToEnd(h, m, [](const Verify&) { return miss(); });
}

double turnDeg(double from, double to) {
  double d = std::fmod(to - from, 360.0);
  if (d < -180) d += 360;
  if (d > 180) d -= 360;
  return std::abs(d);
}

}  // namespace

TEST(SearchLap, EachViewIsVisitedOnceWithAllItsPassesBeforeTheBaseTurns) {
  // Votes on two squares and an appearance cue in every view; nothing verifies. With the cues in
  // the lap, every view is turned to once, and its evidence, weak-evidence and cue fixations all
  // come before the turn to the next view.
  SearchParams p = params();
  p.lap = LapPasses::Cues;
  Harness h{SearchMachine(p, geometry::StereoRig{}, geometry::PanTiltKinematics{})};
  MapsReady m = withEvidence(makeMaps(0), {1, 3});
  m.appearance = cv::Mat::zeros(m.maps->saliency.size(), CV_32F);
  m.appearance.at<float>(static_cast<int>(420 / m.maps->scaleY()), static_cast<int>(560 / m.maps->scaleX())) = 0.9f;
  h.send(Start{request(4, attention::Strategy::B1T1K1)});
  const std::vector<double> turns = runToEnd(h, m, [](const Verify&) { return miss(); });
  ASSERT_EQ(h.m.state(), State::Done);
  // The lap: 0, 90, 180, 270 once each; then the planned return for the deferred candidates,
  // starting where the head is (no turn) and turning least: 180, 90, 0.
  ASSERT_GE(turns.size(), 4u);
  EXPECT_EQ(std::vector<double>(turns.begin(), turns.begin() + 4), (std::vector<double>{0, 90, 180, 270}));
  EXPECT_EQ(std::vector<double>(turns.begin() + 4, turns.end()), (std::vector<double>{270, 180, 90, 0}));
  EXPECT_EQ(h.m.stats().returns, 4);
  // Within the lap, per view: the passes in order, and no pass of the lap after the view was left.
  const auto& f = h.m.fixations();
  std::map<int, std::vector<Pass>> lap_passes;
  int last_view = -1;
  std::set<int> left;
  for (const auto& x : f) {
    if (x.pass == Pass::Candidates || x.pass == Pass::Coverage) continue;
    if (x.view != last_view) {
      if (last_view >= 0) left.insert(last_view);
      EXPECT_EQ(left.count(x.view), 0u) << "view " << x.view << " revisited in the lap (fixation " << x.number << ")";
      last_view = x.view;
    }
    lap_passes[x.view].push_back(x.pass);
  }
  ASSERT_EQ(lap_passes.size(), 4u);
  for (const auto& [v, ps] : lap_passes) {
    EXPECT_TRUE(std::is_sorted(ps.begin(), ps.end())) << "view " << v;
    EXPECT_EQ(ps.front(), Pass::Evidence) << "view " << v;
    EXPECT_NE(std::find(ps.begin(), ps.end(), Pass::Cues), ps.end()) << "view " << v << ": its cue came later";
  }
  // Every lap fixation precedes every candidate-pass fixation.
  bool seen_candidates = false;
  for (const auto& x : f) {
    if (x.pass == Pass::Candidates) seen_candidates = true;
    if (seen_candidates) {
      EXPECT_EQ(x.pass, Pass::Candidates) << "fixation " << x.number;
    }
  }
  EXPECT_TRUE(seen_candidates);
}

TEST(SearchLap, TheEvidenceLapsReturnsAreEachOneVisitOfAViewOnTheLeastTurningRoute) {
  // search.lap: evidence fixates what the strong votes point at. While targets are missing,
  // returns visit the views with weak votes left, then those with cues left (strongest first, the
  // head's view first), then every view for the plain candidates (the way that turns least): each
  // view once a return, and no return begins with a turn.
  SearchParams p = params();
  p.lap = LapPasses::Evidence;
  Harness h{SearchMachine(p, geometry::StereoRig{}, geometry::PanTiltKinematics{})};
  const std::vector<double> turns = missEverythingWithAStrongAWeakVoteAndACue(h);
  // Four visits of the four views: the lap, then three returns, each starting where the last
  // ended (no turn) and turning 270 degrees, the least a route through four views 90 apart can.
  ASSERT_EQ(turns.size(), 16u);
  EXPECT_EQ(std::vector<double>(turns.begin(), turns.begin() + 4), (std::vector<double>{0, 90, 180, 270}));
  for (int r = 1; r < 4; ++r) {
    EXPECT_DOUBLE_EQ(turns[static_cast<std::size_t>(4 * r)], turns[static_cast<std::size_t>(4 * r - 1)]);
    double cost = 0;
    for (int k = 1; k < 4; ++k)
      cost += turnDeg(turns[static_cast<std::size_t>(4 * r + k - 1)], turns[static_cast<std::size_t>(4 * r + k)]);
    EXPECT_DOUBLE_EQ(cost, 270) << "return " << r;
    std::set<double> views(turns.begin() + 4 * r, turns.begin() + 4 * r + 4);
    EXPECT_EQ(views.size(), 4u) << "return " << r;
  }
  std::vector<Pass> order;
  for (const auto& x : h.m.fixations()) {
    if (x.number <= 4) {
      EXPECT_EQ(x.pass, Pass::Evidence) << "fixation " << x.number;  // the lap
    }
    order.push_back(x.pass);
  }
  EXPECT_TRUE(std::is_sorted(order.begin(), order.end()));  // pass by pass
  EXPECT_NE(std::find(order.begin(), order.end(), Pass::WeakEvidence), order.end());
  EXPECT_NE(std::find(order.begin(), order.end(), Pass::Cues), order.end());
  EXPECT_NE(std::find(order.begin(), order.end(), Pass::Candidates), order.end());
  EXPECT_EQ(h.m.stats().returns, 12);
}

TEST(SearchLap, TheVotesLapTakesTheWeakVotesBeforeTheTurnAndLeavesTheCuesToTheReturn) {
  // search.lap: votes. Every view holds a strong vote, a weak one and an appearance cue; nothing
  // verifies. The lap fixates each view's strong and then its weak votes before the base turns;
  // the cues wait for their return, and the return for the weak votes never happens.
  SearchParams p = params();
  p.lap = LapPasses::Votes;
  Harness h{SearchMachine(p, geometry::StereoRig{}, geometry::PanTiltKinematics{})};
  const std::vector<double> turns = missEverythingWithAStrongAWeakVoteAndACue(h);
  ASSERT_EQ(h.m.state(), State::Done);
  // The lap, then one return for the cues and one for the plain candidates: 12 visits.
  ASSERT_EQ(turns.size(), 12u);
  EXPECT_EQ(std::vector<double>(turns.begin(), turns.begin() + 4), (std::vector<double>{0, 90, 180, 270}));
  EXPECT_EQ(h.m.stats().returns, 8);
  const auto& f = h.m.fixations();
  // The lap's fixations: the vote fixations, all of them before the first cue.
  std::vector<std::pair<int, Pass>> lap;
  for (const auto& x : f) {
    if (x.pass == Pass::Evidence || x.pass == Pass::WeakEvidence) lap.emplace_back(x.view, x.pass);
  }
  // Views in turn order (each left once), and in each its strong vote first, then its weak ones.
  ASSERT_GE(lap.size(), 8u);
  std::map<int, std::vector<Pass>> per_view;
  for (std::size_t i = 0; i < lap.size(); ++i) {
    if (i > 0) {
      EXPECT_LE(lap[i - 1].first, lap[i].first) << "a view revisited for its votes (vote fixation " << i << ")";
    }
    per_view[lap[i].first].push_back(lap[i].second);
  }
  ASSERT_EQ(per_view.size(), 4u);
  for (const auto& [v, ps] : per_view) {
    EXPECT_EQ(ps.front(), Pass::Evidence) << "view " << v;
    EXPECT_EQ(std::count(ps.begin(), ps.end(), Pass::Evidence), 1) << "view " << v;
    EXPECT_GE(std::count(ps.begin(), ps.end(), Pass::WeakEvidence), 1) << "view " << v;
  }
  // Every vote fixation comes before the first cue: the cues are the return's, then the candidates.
  bool cues_seen = false;
  int cues = 0;
  for (const auto& x : f) {
    if (x.pass == Pass::Cues) cues_seen = true, ++cues;
    if (cues_seen) {
      EXPECT_TRUE(x.pass == Pass::Cues || x.pass == Pass::Candidates) << "fixation " << x.number;
    }
  }
  EXPECT_GE(cues, 1);
}

TEST(SearchLap, WithEveryPassInTheLapThereIsNoReturn) {
  SearchParams p = params();
  p.lap = LapPasses::All;
  Harness h{SearchMachine(p, geometry::StereoRig{}, geometry::PanTiltKinematics{})};
  const MapsReady m = withEvidence(makeMaps(0), {1});
  h.send(Start{request(4, attention::Strategy::B1T1K1)});
  const std::vector<double> turns = runToEnd(h, m, [](const Verify&) { return miss(); });
  EXPECT_EQ(turns, (std::vector<double>{0, 90, 180, 270}));
  EXPECT_EQ(h.m.stats().returns, 0);
  EXPECT_EQ(h.m.endReason(), EndReason::ViewsExhausted);
}

TEST(SearchLap, AllFoundInTheLapNeedsNoReturn) {
  // One target with votes in each of four views: found in one lap, three turns of 90 degrees.
  Harness h;
  const MapsReady m = withEvidence(makeMaps(0), {2});
  h.send(Start{request(4, attention::Strategy::B1T1K1)});
  const std::vector<double> turns = runToEnd(h, m, [](const Verify&) { return hit(); });
  EXPECT_EQ(h.m.endReason(), EndReason::AllFound);
  EXPECT_EQ(turns, (std::vector<double>{0, 90, 180, 270}));
  EXPECT_EQ(h.m.stats().views_searched, 3);  // the last view ends with the search
  EXPECT_EQ(h.m.stats().fixations, 4);
  EXPECT_EQ(h.m.stats().returns, 0);
}

TEST(SearchLap, TheReturnRouteTurnsLeast) {
  // Views at 0, 30, 200 and 330: after the lap the head is at 330, and the deferred candidates
  // are visited 330, 30, 0 ... the shortest of the one-way and there-and-back routes.
  Harness h;
  const MapsReady m = withEvidence(makeMaps(0), {1});
  h.send(Start{request(9, attention::Strategy::B1T1K1, {0, 30, 200, 330})});
  const std::vector<double> turns = runToEnd(h, m, [](const Verify&) { return miss(); });
  ASSERT_EQ(turns.size(), 8u);
  const std::vector<double> back(turns.begin() + 4, turns.end());
  double cost = 0, here = 330;
  for (double t : back) cost += turnDeg(here, t), here = t;
  // Every order of the three other views from 330, the best of them.
  std::vector<double> others{0, 30, 200};
  double best = 1e9;
  do {
    double c = 0, at = 330;
    for (double t : others) c += turnDeg(at, t), at = t;
    best = std::min(best, c);
  } while (std::next_permutation(others.begin(), others.end()));
  EXPECT_DOUBLE_EQ(back.front(), 330);  // no turn to begin with
  EXPECT_DOUBLE_EQ(cost, best);
}

TEST(SearchCoveragePlan, TilesAreAtMostAQuarterMoreThanTheMinimumAndNoneIsVisitedTwice) {
  // B0T0K0 covers four views with tiles alone: the plan's tiles are counted against the fewest
  // telephoto frames that could cover the views' wide fields, and each is fixated once.
  SearchParams p = params();
  p.complete = true;
  Harness h{SearchMachine(p, geometry::StereoRig{}, geometry::PanTiltKinematics{})};
  h.send(Start{request(1, attention::Strategy::B0T0K0)});
  const std::vector<double> turns = runToEnd(h, makeMaps(0), [](const Verify&) { return miss(); });
  EXPECT_EQ(h.m.endReason(), EndReason::RoomCovered);
  EXPECT_EQ(turns, (std::vector<double>{0, 90, 180, 270}));
  const geometry::StereoRig rig;
  const geometry::PanTiltKinematics kin;
  const double minimum = 4 * (rig.intrinsics.horizontalFovDeg() * rig.intrinsics.verticalFovDeg()) /
                         (kin.telephoto.horizontalFovDeg() * kin.telephoto.verticalFovDeg());
  const int tiles = h.m.stats().tiles;
  EXPECT_EQ(h.m.stats().tiles_planned, tiles);
  EXPECT_LE(tiles, 1.25 * minimum) << tiles << " tiles against a minimum of " << minimum;
  EXPECT_GE(tiles, 0.8 * minimum);
  std::set<std::pair<int, int>> seen;
  for (const auto& f : h.m.fixations()) {
    EXPECT_EQ(f.pass, Pass::Coverage);
    EXPECT_TRUE(seen.insert({f.view, f.rank}).second) << "tile " << f.rank << " of view " << f.view << " twice";
  }
  for (double share : h.m.coveredShares()) EXPECT_GE(share, 0.97);
  EXPECT_EQ(h.m.tilesLeft(), 0);
}

TEST(SearchCoveragePlan, ATileIsVerifiedOnFewerFramesThanACandidate) {
  SearchParams p = params();
  p.complete = true;
  Harness h{SearchMachine(p, geometry::StereoRig{}, geometry::PanTiltKinematics{})};
  h.send(Start{request(1, attention::Strategy::B0T0K0, {0})});
  h.send(BaseRotated{0, 0});
  ASSERT_EQ(h.m.state(), State::Saccading);
  const auto* move = find<MovePtu>(h.last);
  ASSERT_NE(move, nullptr);
  h.send(PtuArrived{move->target, 0.3});
  const auto a = h.send(PtuSettled{1.0});
  const auto* ver = find<Verify>(a);
  ASSERT_NE(ver, nullptr);
  EXPECT_EQ(ver->attempts, p.coverage.verify_attempts);
  EXPECT_FALSE(ver->affine);
}

TEST(SearchTimeBudget, TheRobotTimeBudgetEndsTheSearchWithWhatWasCovered) {
  SearchParams p = params();
  p.complete = true;
  p.max_time_s = 60;
  Harness h{SearchMachine(p, geometry::StereoRig{}, geometry::PanTiltKinematics{})};
  h.send(Start{request(1, attention::Strategy::B1T0K0)});
  Notice done;
  int guard = 0;
  while (guard++ < 3000 && h.m.state() != State::Done) {
    if (h.m.state() == State::Saccading) {
      const auto* move = find<MovePtu>(h.last);
      ASSERT_NE(move, nullptr);
      h.send(PtuArrived{move->target, 0.3});
      h.send(PtuSettled{1.0});
      h.send(miss());
    } else {
      ASSERT_TRUE(turnAndSend(h, makeMaps(0)));
    }
    for (const auto& act : h.last) {
      if (const auto* n = std::get_if<Notice>(&act); n && n->kind == Notice::Kind::Done) done = *n;
    }
  }
  ASSERT_EQ(h.m.state(), State::Done);
  EXPECT_EQ(h.m.endReason(), EndReason::TimeBudget);
  EXPECT_STREQ(toString(EndReason::TimeBudget), "time_budget");
  EXPECT_NE(done.message.find("time_budget"), std::string::npos) << done.message;
  EXPECT_GE(h.m.stats().modeledTimeS(), 60);
  // At most one fixation (0.3 s saccade, 1 s wait, 5 ms SIFT) or one turn (5 s) past the budget.
  EXPECT_LT(h.m.stats().modeledTimeS(), 60 + 5.1);
  // What was not covered is in the result: tiles left, and views not wholly seen.
  EXPECT_GT(h.m.tilesLeft(), 0);
  const std::vector<double> shares = h.m.coveredShares();
  ASSERT_EQ(shares.size(), 4u);
  EXPECT_LT(*std::min_element(shares.begin(), shares.end()), 0.9);
}

TEST(SearchTimeBudget, AFixationBudgetStillEndsItAsBudgetSpent) {
  SearchParams p = params();
  p.complete = true;
  p.max_time_s = 1000;
  p.max_fixations = 5;
  Harness h{SearchMachine(p, geometry::StereoRig{}, geometry::PanTiltKinematics{})};
  h.send(Start{request(1, attention::Strategy::B1T0K0, {0})});
  runToEnd(h, makeMaps(0), [](const Verify&) { return miss(); });
  EXPECT_EQ(h.m.endReason(), EndReason::BudgetSpent);
  EXPECT_EQ(h.m.stats().fixations, 5);
}

namespace {
// A near miss: 9 inliers in an outline off the frame's centre (right and down).
VerdictReady nearMiss() {
  VerdictReady v;
  v.near_miss = true;
  v.inliers = 9;
  v.attempts = 10;
  v.compute_ms = 5;
  v.quad = {cv::Point2f(900, 500), cv::Point2f(1200, 500), cv::Point2f(1200, 700), cv::Point2f(900, 700)};
  return v;
}
}  // namespace

TEST(SearchSecondLook, ANearMissIsReCentredAndVerifiedWithAffineSimulation) {
  Harness h;
  h.startTo(request(2, attention::Strategy::B1T0K0, {0}));
  ASSERT_EQ(h.m.state(), State::Saccading);
  const geometry::PanTilt first = find<MovePtu>(h.last)->target;
  h.send(PtuArrived{first, 0.3});
  h.send(PtuSettled{1.0});
  auto a = h.send(nearMiss());
  // Not counted yet: the telephoto turns to the outline's centre (right and down of the axis).
  EXPECT_EQ(h.m.stats().fixations, 0);
  EXPECT_EQ(h.m.stats().second_looks, 1);
  ASSERT_EQ(h.m.state(), State::Saccading);
  const auto* move = find<MovePtu>(a);
  ASSERT_NE(move, nullptr);
  const geometry::PanTiltKinematics kin;
  const double dx = (1050 - kin.telephoto.cx) / kin.telephoto.fx * 180 / M_PI;
  EXPECT_NEAR(std::abs(move->target.pan_deg - first.pan_deg), dx, 1.0);
  EXPECT_GT(std::abs(move->target.tilt_deg - first.tilt_deg), 0.5);
  h.send(PtuArrived{move->target, 0.1});
  a = h.send(PtuSettled{1.0});
  const auto* ver = find<Verify>(a);
  ASSERT_NE(ver, nullptr);
  EXPECT_TRUE(ver->affine);
  EXPECT_EQ(ver->attempts, 1);
  ASSERT_TRUE(ver->hint.has_value());
  // The outline's box, about the frame's centre.
  EXPECT_NEAR(ver->hint->x + ver->hint->width / 2.0, kin.telephoto.cx, 2);
  EXPECT_NEAR(ver->hint->width, 300, 2);
  h.send(hit());
  ASSERT_EQ(h.m.fixations().size(), 1u);
  const Fixation& f = h.m.fixations()[0];
  EXPECT_TRUE(f.is_target);
  EXPECT_TRUE(f.second_look);
  EXPECT_EQ(f.first_inliers, 9);
  EXPECT_EQ(h.m.stats().found, 1);
  EXPECT_EQ(h.m.stats().fixations, 1);
  EXPECT_EQ(h.m.stats().sift_runs, 11);
  EXPECT_DOUBLE_EQ(h.m.stats().saccade_s, 0.4);
  EXPECT_DOUBLE_EQ(h.m.stats().stabilise_s, 2.0);
}

TEST(SearchSecondLook, ARefusedSecondLookMovesOnAndAPlainMissGetsNone) {
  Harness h;
  h.startTo(request(2, attention::Strategy::B1T0K0, {0}));
  const geometry::PanTilt first = find<MovePtu>(h.last)->target;
  h.send(PtuArrived{first, 0.3});
  h.send(PtuSettled{1.0});
  h.send(nearMiss());
  const auto* move = find<MovePtu>(h.last);
  ASSERT_NE(move, nullptr);
  h.send(PtuArrived{move->target, 0.1});
  h.send(PtuSettled{1.0});
  h.send(miss());  // the affine look refused it too
  ASSERT_EQ(h.m.fixations().size(), 1u);
  EXPECT_FALSE(h.m.fixations()[0].is_target);
  EXPECT_TRUE(h.m.fixations()[0].second_look);
  // The next candidate: a plain miss goes straight on, with no second look.
  ASSERT_EQ(h.m.state(), State::Saccading);
  h.fixate(miss());
  EXPECT_EQ(h.m.stats().second_looks, 1);
  EXPECT_FALSE(h.m.fixations()[1].second_look);
  // Switched off, a near miss is a miss.
  SearchParams p = params();
  p.second_look = false;
  Harness off{SearchMachine(p, geometry::StereoRig{}, geometry::PanTiltKinematics{})};
  off.startTo(request(2, attention::Strategy::B1T0K0, {0}));
  off.fixate(nearMiss());
  EXPECT_EQ(off.m.stats().second_looks, 0);
  EXPECT_EQ(off.m.stats().fixations, 1);
}
