// The search state machine, transition by transition, driven with hand-made events.
#include <algorithm>
#include <cmath>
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

TEST(SearchMachine, FullCycleToAllFound) {
  Harness h;
  h.startTo(request(1));
  ASSERT_EQ(h.m.state(), State::Saccading);
  const auto* move = find<MovePtu>(h.last);
  ASSERT_NE(move, nullptr);
  EXPECT_DOUBLE_EQ(move->stabilisation_s, 1.0);
  EXPECT_TRUE(geometry::PanTiltKinematics{}.withinLimits(move->target));
  const auto a = h.fixate(hit());
  EXPECT_EQ(count(a, Notice::Kind::Detection), 1);
  EXPECT_EQ(h.m.state(), State::Done);
  EXPECT_EQ(h.m.endReason(), EndReason::AllFound);
  EXPECT_EQ(h.m.stats().found, 1);
  EXPECT_EQ(h.m.stats().fixations, 1);
  EXPECT_EQ(h.m.stats().sift_runs, 1);
  ASSERT_EQ(h.m.detections().size(), 1u);
  EXPECT_EQ(h.m.detections()[0].fixation, 1);
  // Time model: 1 ms maps + 5 ms SIFT + 0.3 s saccade + 1 s stabilisation.
  EXPECT_NEAR(h.m.stats().modeledTimeS(), 0.001 + 0.005 + 0.3 + 1.0, 1e-9);
}

TEST(SearchMachine, FirstCandidateIsTheMostSalient) {
  Harness h;
  h.startTo(request(1));
  ASSERT_EQ(h.m.fixations().size(), 0u);
  h.fixate(miss());
  ASSERT_EQ(h.m.fixations().size(), 1u);
  EXPECT_EQ(h.m.fixations()[0].band, 0);
  EXPECT_EQ(h.m.fixations()[0].rank, 1);
  // The fixated wide pixel is the saliency map's global maximum (within one map cell).
  const auto maps = makeMaps(0).maps;
  cv::Point peak;
  cv::minMaxLoc(maps->saliency, nullptr, nullptr, nullptr, &peak);
  EXPECT_NEAR(h.m.fixations()[0].wide_px.x, (peak.x + 0.5) * maps->scaleX(), maps->scaleX());
  EXPECT_NEAR(h.m.fixations()[0].wide_px.y, (peak.y + 0.5) * maps->scaleY(), maps->scaleY());
}

TEST(SearchMachine, RunsOutOfBandsThenRotatesThenEnds) {
  Harness h;
  h.startTo(request(2, attention::Strategy::B1T0K0, {0, 90}));
  std::vector<int> bands;
  int guard = 0;
  while (h.m.state() == State::Saccading && guard++ < 100) {
    h.fixate(miss());
    bands.push_back(h.m.fixations().back().band);
  }
  ASSERT_EQ(h.m.state(), State::Rotating);                  // out of candidates in every band of view 1
  EXPECT_TRUE(std::is_sorted(bands.begin(), bands.end()));  // bands are lowered, never raised
  EXPECT_GE(bands.size(), 3u);
  const auto* rot = find<RotateBase>(h.last);
  ASSERT_NE(rot, nullptr);
  EXPECT_DOUBLE_EQ(rot->heading_deg, 90);
  h.send(BaseRotated{90, 5.0});
  ASSERT_EQ(h.m.state(), State::Predicting);
  h.send(makeMaps(90, 1));
  guard = 0;
  while (h.m.state() == State::Saccading && guard++ < 100) h.fixate(miss());
  EXPECT_EQ(h.m.state(), State::Done);
  EXPECT_EQ(h.m.endReason(), EndReason::ViewsExhausted);
  EXPECT_EQ(h.m.stats().views_searched, 2);
  EXPECT_EQ(h.m.stats().rotations, 1);
  EXPECT_DOUBLE_EQ(h.m.stats().rotate_s, 5.0);
}

TEST(SearchMachine, InhibitionOfReturnAcrossRotations) {
  // The same heading twice: the second view must not fixate the places of the first.
  Harness h;
  h.startTo(request(3, attention::Strategy::B1T0K0, {0, 0}));
  int guard = 0;
  while (h.m.state() == State::Saccading && guard++ < 100) h.fixate(miss());
  const std::size_t first_view = h.m.fixations().size();
  ASSERT_GT(first_view, 0u);
  ASSERT_EQ(h.m.state(), State::Rotating);
  h.send(BaseRotated{0, 0});
  h.send(makeMaps(0));
  guard = 0;
  while (h.m.state() == State::Saccading && guard++ < 100) h.fixate(miss());
  const auto& f = h.m.fixations();
  for (std::size_t j = first_view; j < f.size(); ++j) {
    for (std::size_t i = 0; i < first_view; ++i) {
      EXPECT_GE(geometry::angularDistanceDeg(f[i].direction, f[j].direction), params().ior_radius_deg - 1.0)
          << "fixation " << f[j].number << " returns to fixation " << f[i].number;
    }
  }
}

TEST(SearchMachine, SameTargetIsNeverCountedTwice) {
  Harness h;
  h.startTo(request(2, attention::Strategy::B1T0K0, {0, 0}));
  h.fixate(hit());
  EXPECT_EQ(h.m.stats().found, 1);
  // Force the same direction again: a verdict at the same pose of a later fixation.
  int guard = 0;
  while (h.m.state() == State::Saccading && guard++ < 100) {
    const auto* move = find<MovePtu>(h.last);
    ASSERT_NE(move, nullptr);
    h.send(PtuArrived{h.m.fixations().front().pan_tilt, 0.1});  // the PTU went back to the first place
    h.send(PtuSettled{1.0});
    h.send(hit());
    break;
  }
  EXPECT_EQ(h.m.stats().found, 1);
  EXPECT_EQ(h.m.stats().duplicates, 1);
  EXPECT_TRUE(h.m.fixations().back().duplicate);
  EXPECT_EQ(h.m.detections().size(), 1u);
}

TEST(SearchMachine, TopDownChangesWeightsAndRecombines) {
  Harness h;
  h.startTo(request(3));
  const auto a = h.fixate(hit());
  EXPECT_EQ(count(a, Notice::Kind::WeightsUpdated), 1);
  EXPECT_EQ(h.m.stats().recombinations, 1);
  EXPECT_NE(h.m.weights(), saliency::Weights{});
  EXPECT_TRUE(h.m.weights().satisfiesGroupSums(1e-6));
  EXPECT_EQ(h.m.maps()->weights, h.m.weights());  // the cached maps were re-combined
  // The search goes on: the next candidate, or the next view when none is left in the top band.
  EXPECT_TRUE(find<MovePtu>(a) != nullptr || find<RotateBase>(a) != nullptr);
  EXPECT_TRUE(h.m.state() == State::Saccading || h.m.state() == State::Rotating);
}

TEST(SearchMachine, BottomUpNeverChangesWeights) {
  Harness h;
  h.startTo(request(3, attention::Strategy::B1T0K0));
  const auto a = h.fixate(hit());
  EXPECT_EQ(count(a, Notice::Kind::WeightsUpdated), 0);
  EXPECT_EQ(h.m.weights(), saliency::Weights{});
  EXPECT_EQ(h.m.stats().recombinations, 0);
}

TEST(SearchMachine, PauseAndResumeInTheMiddleOfASaccade) {
  Harness h;
  h.startTo(request(1));
  ASSERT_EQ(h.m.state(), State::Saccading);
  const geometry::PanTilt target = find<MovePtu>(h.last)->target;
  h.send(Pause{});
  EXPECT_EQ(h.m.state(), State::Paused);
  // The PTU finishes its move while paused: held, not acted on.
  auto a = h.send(PtuArrived{target, 0.3});
  EXPECT_EQ(h.m.state(), State::Paused);
  EXPECT_EQ(find<Verify>(a), nullptr);
  a = h.send(PtuSettled{1.0});
  EXPECT_EQ(find<Verify>(a), nullptr);
  a = h.send(Resume{});
  // Replayed: arrived -> stabilising -> settled -> verifying.
  EXPECT_EQ(h.m.state(), State::Verifying);
  EXPECT_NE(find<Verify>(a), nullptr);
  h.send(hit());
  EXPECT_EQ(h.m.state(), State::Done);
}

TEST(SearchMachine, ResumeWithNothingHeldContinuesWaiting) {
  Harness h;
  h.startTo(request(1));
  h.send(Pause{});
  h.send(Resume{});
  EXPECT_EQ(h.m.state(), State::Saccading);
  h.send(PtuArrived{{}, 0.1});
  EXPECT_EQ(h.m.state(), State::Stabilising);
  // Commands that do not apply are ignored.
  h.send(Resume{});
  EXPECT_EQ(h.m.state(), State::Stabilising);
}

TEST(SearchMachine, StopInTheMiddleOfASaccadeStopsThePtu) {
  Harness h;
  h.startTo(request(1));
  auto a = h.send(Stop{});
  EXPECT_NE(find<StopPtu>(a), nullptr);
  EXPECT_EQ(h.m.state(), State::Done);
  EXPECT_EQ(h.m.endReason(), EndReason::Stopped);
  // Late completions are ignored.
  a = h.send(PtuArrived{{}, 0.1});
  EXPECT_TRUE(a.empty());
  EXPECT_EQ(h.m.state(), State::Done);
}

TEST(SearchMachine, StopWhilePausedDuringVerification) {
  Harness h;
  h.startTo(request(1));
  h.send(PtuArrived{{}, 0.1});
  h.send(PtuSettled{1.0});
  h.send(Pause{});
  auto a = h.send(Stop{});
  EXPECT_EQ(find<StopPtu>(a), nullptr);  // the PTU is at rest
  EXPECT_EQ(h.m.endReason(), EndReason::Stopped);
}

TEST(SearchMachine, AFailingVerifierSkipsTheCandidate) {
  Harness h;
  h.startTo(request(1));
  h.send(PtuArrived{{}, 0.1});
  h.send(PtuSettled{1.0});
  auto a = h.send(Fault{Device::Verifier, "threw: out of memory", true});
  EXPECT_EQ(count(a, Notice::Kind::Fault), 1);
  EXPECT_EQ(h.m.state(), State::Saccading);  // on to the next candidate
  EXPECT_EQ(h.m.stats().faults, 1);
  ASSERT_EQ(h.m.fixations().size(), 1u);
  EXPECT_FALSE(h.m.fixations()[0].is_target);
  EXPECT_NE(h.m.lastFault().find("verifier"), std::string::npos);
  // A verifier that times out is treated the same way.
  h.send(PtuArrived{{}, 0.1});
  h.send(PtuSettled{1.0});
  h.send(Timeout{Device::Verifier});
  EXPECT_EQ(h.m.state(), State::Saccading);
  EXPECT_EQ(h.m.stats().faults, 2);
}

TEST(SearchMachine, APtuFaultEndsTheSearchAndKeepsDetections) {
  Harness h;
  h.startTo(request(2));
  h.fixate(hit());
  if (h.m.state() == State::Rotating) {  // the view had nothing left: get to the next saccade
    h.send(BaseRotated{90, 5});
    h.send(makeMaps(90, 1));
  }
  ASSERT_EQ(h.m.state(), State::Saccading);
  auto a = h.send(Fault{Device::Ptu, "pan drive: EMCY 0x7500", false});
  EXPECT_NE(find<StopPtu>(a), nullptr);
  EXPECT_EQ(h.m.state(), State::Fault);
  EXPECT_EQ(h.m.endReason(), EndReason::Fault);
  EXPECT_EQ(count(a, Notice::Kind::Fault), 1);
  EXPECT_EQ(h.m.detections().size(), 1u);  // nothing verified is lost
  EXPECT_EQ(h.m.stats().found, 1);
  // A new search may start after a fault.
  h.startTo(request(1));
  EXPECT_EQ(h.m.state(), State::Saccading);
  EXPECT_EQ(h.m.detections().size(), 0u);
}

TEST(SearchMachine, APtuTimeoutIsAFault) {
  Harness h;
  h.startTo(request(1));
  h.send(Timeout{Device::Ptu});
  EXPECT_EQ(h.m.state(), State::Fault);
  // A timeout for a device nobody waits on changes nothing.
  Harness g;
  g.startTo(request(1));
  g.send(Timeout{Device::Base});
  EXPECT_EQ(g.m.state(), State::Saccading);
}

TEST(SearchMachine, CameraFaultWhilePredicting) {
  Harness h;
  h.send(Start{request(1)});
  h.send(BaseRotated{0, 0});
  ASSERT_EQ(h.m.state(), State::Predicting);
  h.send(Fault{Device::Cameras, "left camera disconnected", false});
  EXPECT_EQ(h.m.state(), State::Fault);
}

TEST(SearchMachine, FixationBudget) {
  SearchParams p = params();
  p.max_fixations = 2;
  SearchMachine m(p, geometry::StereoRig{}, geometry::PanTiltKinematics{});
  Harness h;
  h.m = std::move(m);
  h.startTo(request(4));
  h.fixate(miss());
  h.fixate(miss());
  EXPECT_EQ(h.m.state(), State::Done);
  EXPECT_EQ(h.m.endReason(), EndReason::BudgetSpent);
  EXPECT_EQ(h.m.stats().fixations, 2);
}

TEST(SearchMachine, StartWhileRunningIsRefused) {
  Harness h;
  h.startTo(request(2));
  auto a = h.send(Start{request(1)});
  EXPECT_EQ(count(a, Notice::Kind::Fault), 1);
  EXPECT_EQ(h.m.state(), State::Saccading);
  EXPECT_EQ(h.m.request().count, 2);
}

TEST(SearchMachine, ExhaustiveScanCoversTheViewWithTiles) {
  Harness h;
  auto a = h.send(Start{request(1, attention::Strategy::B0T0K0, {0})});
  a = h.send(BaseRotated{0, 0});
  EXPECT_EQ(find<RequestMaps>(a), nullptr);  // no saliency for B0T0K0
  std::set<std::pair<int, int>> poses;
  int n = 0;
  while (h.m.state() == State::Saccading && n < 1000) {
    const auto* move = find<MovePtu>(h.last);
    ASSERT_NE(move, nullptr);
    poses.insert({static_cast<int>(std::lround(move->target.pan_deg * 10)),
                  static_cast<int>(std::lround(move->target.tilt_deg * 10))});
    EXPECT_EQ(h.m.fixations().size(), static_cast<std::size_t>(n));
    h.fixate(miss());
    EXPECT_EQ(h.m.fixations().back().pass, Pass::Coverage);
    ++n;
  }
  // The coverage pass alone: 90 x 73.7 degrees in steps of the 12 x 9 degree telephoto field less
  // twice the PTU's aiming error, 8 x 9 tiles less the corners outside the wide image, all distinct.
  EXPECT_EQ(h.m.endReason(), EndReason::RoomCovered);
  const CoverageMap fresh(CoverageParams{}, geometry::StereoRig{}, geometry::PanTiltKinematics{});
  const std::size_t tiles = fresh.tiles(0).size();
  EXPECT_GT(tiles, 60u);
  EXPECT_LE(tiles, 72u);
  EXPECT_EQ(static_cast<std::size_t>(n), tiles);
  EXPECT_EQ(poses.size(), tiles);
  EXPECT_GE(h.m.coverage().coveredShare(0), 0.97);
  int pan_min = 9999, pan_max = -9999;
  for (const auto& [pan, tilt] : poses) {
    pan_min = std::min(pan_min, pan);
    pan_max = std::max(pan_max, pan);
  }
  EXPECT_NEAR(pan_min / 10.0, -39.4, 1);  // half a step in from the field's edge
  EXPECT_NEAR(pan_max / 10.0, 39.4, 1);
}

TEST(SearchMachine, DeterministicForTheSameEvents) {
  auto run = [] {
    Harness h;
    h.startTo(request(3));
    std::vector<double> pans;
    for (int i = 0; i < 4 && h.m.state() == State::Saccading; ++i) {
      pans.push_back(find<MovePtu>(h.last)->target.pan_deg);
      h.fixate(i == 1 ? hit() : miss());
    }
    return pans;
  };
  EXPECT_EQ(run(), run());
}

TEST(SearchParams, ValidationNamesTheField) {
  SearchParams p;
  EXPECT_TRUE(p.validate().ok());
  p.verify_attempts = 0;
  ASSERT_FALSE(p.validate().ok());
  EXPECT_EQ(p.validate().error().code, ErrorCode::InvalidArgument);
  EXPECT_NE(p.validate().error().message.find("search.verify_attempts"), std::string::npos);
  p = SearchParams{};
  p.stabilisation_s = -1;
  EXPECT_NE(p.validate().error().message.find("stabilisation_s"), std::string::npos);
  p = SearchParams{};
  p.attention.bands.clear();
  ASSERT_FALSE(p.validate().ok());
  EXPECT_NE(p.validate().error().message.find("search.attention.bands"), std::string::npos);
}

TEST(SearchMachine, NothingToSearch) {
  Harness h;
  SearchRequest r = request(1);
  r.views.clear();
  h.send(Start{r});
  EXPECT_EQ(h.m.state(), State::Done);
  EXPECT_EQ(h.m.endReason(), EndReason::ViewsExhausted);
}
