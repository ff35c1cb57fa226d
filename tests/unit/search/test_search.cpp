// The search state machine, transition by transition, driven with hand-made events.
#include <cmath>
#include <set>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "search/search.h"

using namespace saccade;
using namespace saccade::search;

namespace {

template <typename T>
const T* find(const std::vector<Action>& actions) {
  for (const auto& a : actions) {
    if (const T* p = std::get_if<T>(&a)) return p;
  }
  return nullptr;
}

int count(const std::vector<Action>& actions, Notice::Kind kind) {
  int n = 0;
  for (const auto& a : actions) {
    if (const auto* p = std::get_if<Notice>(&a); p && p->kind == kind) ++n;
  }
  return n;
}

// A view with five bright squares of decreasing contrast on a dark background: five candidates.
MapsReady makeMaps(double heading, int variant = 0) {
  cv::Mat img(480, 640, CV_8UC3, cv::Scalar(30, 30, 30));
  const cv::Scalar colours[] = {{0, 0, 255}, {0, 255, 0}, {255, 0, 0}, {0, 200, 200}, {180, 180, 180}};
  for (int i = 0; i < 5; ++i) {
    const cv::Point c(80 + i * 120, 120 + ((i + variant) % 3) * 110);
    cv::rectangle(img, cv::Rect(c - cv::Point(24, 24), cv::Size(48, 48)), colours[i] * (1.0 - 0.12 * i), cv::FILLED);
  }
  saliency::SaliencyEngine engine;
  MapsReady m;
  m.maps = std::make_shared<saliency::SaliencyMaps>();
  EXPECT_TRUE(engine.compute(img, saliency::Weights{}, *m.maps));
  cv::cvtColor(img, m.left_grey, cv::COLOR_BGR2GRAY);
  m.right_grey = m.left_grey.clone();
  m.heading_deg = heading;
  m.compute_ms = 1.0;
  return m;
}

VerdictReady miss() {
  VerdictReady v;
  v.attempts = 10;
  v.compute_ms = 5;
  return v;
}

VerdictReady hit() {
  VerdictReady v;
  v.is_target = true;
  v.inliers = 80;
  v.attempts = 1;
  v.compute_ms = 5;
  // A target filling the middle of the telephoto frame.
  v.quad = {cv::Point2f(340, 240), cv::Point2f(940, 240), cv::Point2f(940, 720), cv::Point2f(340, 720)};
  return v;
}

// The candidate passes alone (complete = false); the coverage pass has tests of its own below.
SearchParams params() {
  SearchParams p;
  p.stabilisation_s = 1.0;
  p.verify_attempts = 10;
  p.complete = false;
  return p;
}

struct Harness {
  SearchMachine m{params(), geometry::StereoRig{}, geometry::PanTiltKinematics{}};
  std::vector<Action> last;
  std::vector<Action> send(const Event& e) {
    last = m.handle(e);
    return last;
  }
  // Start and get through the first rotation and maps: the machine is then saccading.
  void startTo(SearchRequest r, int variant = 0) {
    auto a = send(Start{r});
    ASSERT_EQ(m.state(), State::Rotating);
    const auto* rot = find<RotateBase>(a);
    ASSERT_NE(rot, nullptr);
    EXPECT_DOUBLE_EQ(rot->heading_deg, r.views[0]);
    a = send(BaseRotated{r.views[0], 0});
    ASSERT_EQ(m.state(), State::Predicting);
    ASSERT_NE(find<RequestMaps>(a), nullptr);
    send(makeMaps(r.views[0], variant));
  }
  // From Saccading, complete one fixation with the given verdict.
  std::vector<Action> fixate(const VerdictReady& v) {
    EXPECT_EQ(m.state(), State::Saccading);
    const auto* move = find<MovePtu>(last);
    EXPECT_NE(move, nullptr);
    send(PtuArrived{move ? move->target : geometry::PanTilt{}, 0.3});
    EXPECT_EQ(m.state(), State::Stabilising);
    auto a = send(PtuSettled{1.0});
    EXPECT_EQ(m.state(), State::Verifying);
    const auto* ver = find<Verify>(a);
    EXPECT_NE(ver, nullptr);
    if (ver) {
      EXPECT_EQ(ver->attempts, 10);
    }
    return send(v);
  }
};

SearchRequest request(int count, attention::Strategy s = attention::Strategy::B1T1K1,
                      std::vector<double> views = {0, 90, 180, 270}) {
  SearchRequest r;
  r.count = count;
  r.strategy = s;
  r.views = std::move(views);
  return r;
}

}  // namespace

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
  // The coverage pass alone, in raster order: 90 x 73.7 degrees in steps of half the 12 x 9
  // degree telephoto field, 15 x 17 tiles less the corners outside the wide image, all distinct.
  EXPECT_EQ(h.m.endReason(), EndReason::RoomCovered);
  const CoverageMap fresh(CoverageParams{}, geometry::StereoRig{}, geometry::PanTiltKinematics{});
  const std::size_t tiles = fresh.tiles(0).size();
  EXPECT_GT(tiles, 200u);
  EXPECT_LE(tiles, 255u);
  EXPECT_EQ(static_cast<std::size_t>(n), tiles);
  EXPECT_EQ(poses.size(), tiles);
  EXPECT_GE(h.m.coverage().coveredShare(0), 0.97);
  int pan_min = 9999, pan_max = -9999;
  for (const auto& [pan, tilt] : poses) {
    pan_min = std::min(pan_min, pan);
    pan_max = std::max(pan_max, pan);
  }
  EXPECT_NEAR(pan_min / 10.0, -42, 1);
  EXPECT_NEAR(pan_max / 10.0, 42, 1);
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
  EXPECT_FALSE(p.validate().has_value());
  p.verify_attempts = 0;
  ASSERT_TRUE(p.validate().has_value());
  EXPECT_NE(p.validate()->find("search.verify_attempts"), std::string::npos);
  p = SearchParams{};
  p.stabilisation_s = -1;
  EXPECT_NE(p.validate()->find("stabilisation_s"), std::string::npos);
  p = SearchParams{};
  p.attention.bands.clear();
  ASSERT_TRUE(p.validate().has_value());
  EXPECT_NE(p.validate()->find("bands"), std::string::npos);
}

TEST(SearchMachine, NothingToSearch) {
  Harness h;
  SearchRequest r = request(1);
  r.views.clear();
  h.send(Start{r});
  EXPECT_EQ(h.m.state(), State::Done);
  EXPECT_EQ(h.m.endReason(), EndReason::ViewsExhausted);
}

// ---- Sample evidence (SearchParams::sample_evidence, docs/model.md) ----

namespace {

// Square i of makeMaps(variant) in wide pixels.
cv::Point squareCentre(int i, int variant = 0) { return {80 + i * 120, 120 + ((i + variant) % 3) * 110}; }

// makeMaps with votes around the given squares (strongest first: 12, 9, 6 votes...).
MapsReady withEvidence(MapsReady m, std::vector<int> squares, int variant = 0) {
  m.evidence = cv::Mat::zeros(m.maps->saliency.size(), CV_32F);
  float votes = 12;
  for (int i : squares) {
    const cv::Point c = squareCentre(i, variant);
    const cv::Point cell(static_cast<int>(c.x / m.maps->scaleX()), static_cast<int>(c.y / m.maps->scaleY()));
    m.evidence(cv::Rect(cell - cv::Point(1, 1), cv::Size(3, 3)) & cv::Rect({0, 0}, m.evidence.size())).setTo(votes);
    votes -= 3;
  }
  return m;
}

bool near(cv::Point2d px, cv::Point c, double tol) { return std::hypot(px.x - c.x, px.y - c.y) < tol; }

}  // namespace

TEST(SearchMachineEvidence, RequestedOnlyByTopDownStrategies) {
  for (auto s : {attention::Strategy::B1T1K0, attention::Strategy::B1T1K1, attention::Strategy::B1T1K1D}) {
    Harness h;
    h.send(Start{request(1, s)});
    const auto a = h.send(BaseRotated{0, 0});
    ASSERT_NE(find<RequestMaps>(a), nullptr);
    EXPECT_TRUE(find<RequestMaps>(a)->evidence) << attention::toString(s);
  }
  Harness bu;
  bu.send(Start{request(1, attention::Strategy::B1T0K0)});
  auto a = bu.send(BaseRotated{0, 0});
  ASSERT_NE(find<RequestMaps>(a), nullptr);
  EXPECT_FALSE(find<RequestMaps>(a)->evidence);
  // Switched off: the paper's strategies exactly.
  SearchParams p = params();
  p.sample_evidence = false;
  SearchMachine off(p, geometry::StereoRig{}, geometry::PanTiltKinematics{});
  off.handle(Start{request(1)});
  a = off.handle(BaseRotated{0, 0});
  ASSERT_NE(find<RequestMaps>(a), nullptr);
  EXPECT_FALSE(find<RequestMaps>(a)->evidence);
}

TEST(SearchMachineEvidence, FirstPassFixatesOnlyWhatTheSampleVotesFor) {
  Harness h;
  h.send(Start{request(1, attention::Strategy::B1T1K1, {0, 90})});
  h.send(BaseRotated{0, 0});
  // Square 4 is the least salient of the five, but the only one with evidence.
  h.send(withEvidence(makeMaps(0), {4}));
  ASSERT_EQ(h.m.state(), State::Saccading);
  h.fixate(miss());
  ASSERT_EQ(h.m.fixations().size(), 1u);
  EXPECT_TRUE(near(h.m.fixations()[0].wide_px, squareCentre(4), 40)) << h.m.fixations()[0].wide_px;
  // Nothing else has votes: the view is done after one fixation.
  EXPECT_EQ(h.m.state(), State::Rotating);
  ASSERT_NE(find<RotateBase>(h.last), nullptr);
  EXPECT_DOUBLE_EQ(find<RotateBase>(h.last)->heading_deg, 90);
}

TEST(SearchMachineEvidence, AViewWithoutVotesIsLeftAtOnce) {
  Harness h;
  h.send(Start{request(1, attention::Strategy::B1T1K1, {0, 90})});
  h.send(BaseRotated{0, 0});
  h.send(withEvidence(makeMaps(0), {}));  // evidence computed, no votes anywhere
  EXPECT_EQ(h.m.state(), State::Rotating);
  EXPECT_EQ(h.m.stats().fixations, 0);
}

TEST(SearchMachineEvidence, TheVotesAFoundTargetExplainsAreCleared) {
  Harness h;
  h.send(Start{request(3, attention::Strategy::B1T1K1, {0})});
  h.send(BaseRotated{0, 0});
  h.send(withEvidence(makeMaps(0), {1, 3}));
  ASSERT_EQ(h.m.state(), State::Saccading);
  h.fixate(hit());
  ASSERT_EQ(h.m.state(), State::Saccading);  // the second square with votes
  h.fixate(miss());
  ASSERT_EQ(h.m.fixations().size(), 2u);
  // Both carry saturated evidence, so saliency orders them; each is fixated once.
  const auto& f = h.m.fixations();
  const bool order13 = near(f[0].wide_px, squareCentre(1), 40) && near(f[1].wide_px, squareCentre(3), 40);
  const bool order31 = near(f[0].wide_px, squareCentre(3), 40) && near(f[1].wide_px, squareCentre(1), 40);
  EXPECT_TRUE(order13 || order31) << f[0].wide_px << " " << f[1].wide_px;
  EXPECT_FALSE(f[1].duplicate);
  // The found target's votes are gone: after the miss nothing with votes is left, and the
  // second pass begins (two targets are still missing).
  EXPECT_EQ(h.m.state(), State::Rotating);
  EXPECT_EQ(h.m.stats().fixations, 2);
}

TEST(SearchMachineEvidence, ALastPassSearchesEveryCandidateWhileTargetsAreMissing) {
  Harness h;
  h.send(Start{request(1, attention::Strategy::B1T1K1, {0, 90})});
  h.send(BaseRotated{0, 0});
  h.send(withEvidence(makeMaps(0), {2}));
  h.fixate(miss());
  ASSERT_EQ(h.m.state(), State::Rotating);
  h.send(BaseRotated{90, 5});
  h.send(withEvidence(makeMaps(90, 1), {}));
  // The first pass is over, a target is missing, no weak votes are left anywhere: the last pass
  // (the paper's search) begins where the head is, without a turn, then goes on in order.
  ASSERT_EQ(h.m.state(), State::Rotating);
  ASSERT_NE(find<RotateBase>(h.last), nullptr);
  EXPECT_DOUBLE_EQ(find<RotateBase>(h.last)->heading_deg, 90);
  auto a = h.send(BaseRotated{90, 0});
  ASSERT_NE(find<RequestMaps>(a), nullptr);
  EXPECT_EQ(h.m.stats().passes, 2);
  h.send(withEvidence(makeMaps(90, 1), {}));
  ASSERT_EQ(h.m.state(), State::Saccading);  // no votes, but every candidate is offered now
  int guard = 0;
  while (h.m.state() == State::Saccading && guard++ < 100) h.fixate(miss());
  ASSERT_EQ(h.m.state(), State::Rotating);
  EXPECT_DOUBLE_EQ(find<RotateBase>(h.last)->heading_deg, 0);
  h.send(BaseRotated{0, 5});
  h.send(withEvidence(makeMaps(0), {2}));
  guard = 0;
  while (h.m.state() == State::Saccading && guard++ < 100) h.fixate(miss());
  // Every other square of view 1 was offered; the one fixated in the first pass was not again.
  int at_square2 = 0, in_view0 = 0;
  for (const auto& f : h.m.fixations()) {
    if (f.view != 0) continue;
    ++in_view0;
    at_square2 += near(f.wide_px, squareCentre(2), 40) ? 1 : 0;
  }
  EXPECT_EQ(at_square2, 1);
  EXPECT_GE(in_view0, 4);
  EXPECT_EQ(h.m.state(), State::Done);
  EXPECT_EQ(h.m.endReason(), EndReason::ViewsExhausted);
  EXPECT_EQ(h.m.stats().views_searched, 4);
}

TEST(SearchMachineEvidence, WeakVotesAreTriedBeforeTheLastPass) {
  // View 2 (heading 90) holds a square with 1.5 votes: under the first pass's gate (3), over the
  // weak gate (1). After the first pass the second visits only that view, and only that square.
  Harness h;
  h.send(Start{request(1, attention::Strategy::B1T1K1, {0, 90, 180})});
  h.send(BaseRotated{0, 0});
  h.send(withEvidence(makeMaps(0), {}));
  ASSERT_EQ(h.m.state(), State::Rotating);
  h.send(BaseRotated{90, 5});
  MapsReady weak = withEvidence(makeMaps(90, 1), {3}, 1);
  weak.evidence *= 1.5 / 12.0;
  h.send(weak);
  ASSERT_EQ(h.m.state(), State::Rotating);  // below the first gate: nothing fixated
  h.send(BaseRotated{180, 5});
  h.send(withEvidence(makeMaps(180, 2), {}));
  ASSERT_EQ(h.m.state(), State::Rotating);
  ASSERT_NE(find<RotateBase>(h.last), nullptr);
  EXPECT_DOUBLE_EQ(find<RotateBase>(h.last)->heading_deg, 90);  // the second pass: the weak view only
  h.send(BaseRotated{90, 5});
  h.send(weak);
  ASSERT_EQ(h.m.state(), State::Saccading);
  h.fixate(hit());
  EXPECT_EQ(h.m.state(), State::Done);
  EXPECT_EQ(h.m.endReason(), EndReason::AllFound);
  EXPECT_EQ(h.m.stats().fixations, 1);
  EXPECT_TRUE(near(h.m.fixations()[0].wide_px, squareCentre(3, 1), 40)) << h.m.fixations()[0].wide_px;
  EXPECT_EQ(h.m.stats().passes, 2);
}

TEST(SearchMachineEvidence, WithoutEvidenceThereIsOnePass) {
  Harness h;
  h.startTo(request(1, attention::Strategy::B1T1K1, {0}));  // MapsReady without evidence
  int guard = 0;
  while (h.m.state() == State::Saccading && guard++ < 100) h.fixate(miss());
  EXPECT_EQ(h.m.state(), State::Done);
  EXPECT_EQ(h.m.stats().passes, 1);
  EXPECT_GE(h.m.stats().fixations, 3);  // the paper's search: every band
}

TEST(SearchMachineEvidence, EvidenceOfTheWrongSizeIsIgnored) {
  Harness h;
  h.send(Start{request(1, attention::Strategy::B1T1K1, {0})});
  h.send(BaseRotated{0, 0});
  MapsReady m = makeMaps(0);
  m.evidence = cv::Mat::ones(7, 5, CV_32F) * 100;
  h.send(m);
  ASSERT_EQ(h.m.state(), State::Saccading);  // searched on saliency alone
  h.fixate(miss());
  EXPECT_EQ(h.m.fixations()[0].band, 0);
  EXPECT_EQ(h.m.fixations()[0].rank, 1);
}

TEST(SearchParams, EvidenceFieldsAreValidated) {
  SearchParams p;
  p.evidence_weight = 1.0;
  ASSERT_TRUE(p.validate().has_value());
  EXPECT_NE(p.validate()->find("search.evidence_weight"), std::string::npos);
  p = SearchParams{};
  p.evidence_full = 0;
  EXPECT_NE(p.validate().value_or("").find("evidence_full"), std::string::npos);
  p = SearchParams{};
  p.evidence_min = -1;
  EXPECT_NE(p.validate().value_or("").find("evidence_min"), std::string::npos);
  p = SearchParams{};
  p.evidence_weak = p.evidence_min + 1;
  EXPECT_NE(p.validate().value_or("").find("evidence_weak"), std::string::npos);
}

// ---- Complete search, appearance cues and in-room exemplars (issue 14) ----

namespace {

// Sends BaseRotated and the maps when the machine asks for a rotation; returns false otherwise.
bool turnAndSend(Harness& h, const MapsReady& m) {
  if (h.m.state() != State::Rotating) return false;
  const auto* rot = find<RotateBase>(h.last);
  if (!rot) return false;
  const double heading = rot->heading_deg;  // h.last is replaced by the next send
  h.send(BaseRotated{heading, 5});
  if (h.m.state() != State::Predicting) return true;
  MapsReady copy = m;
  copy.heading_deg = heading;
  h.send(copy);
  return true;
}

}  // namespace

TEST(SearchMachineCoverage, TheCoveragePassFollowsTheCandidatesUntilTheRoomIsCovered) {
  SearchParams p = params();
  p.complete = true;
  Harness h{SearchMachine(p, geometry::StereoRig{}, geometry::PanTiltKinematics{})};
  h.startTo(request(1, attention::Strategy::B1T0K0, {0}));
  int guard = 0, candidates = 0, tiles = 0;
  while (guard++ < 1000) {
    if (h.m.state() == State::Saccading) {
      h.fixate(miss());
      const bool tile = h.m.fixations().back().pass == Pass::Coverage;
      EXPECT_TRUE(tile || tiles == 0);  // never back to candidates after the first tile
      (tile ? tiles : candidates)++;
    } else if (!turnAndSend(h, makeMaps(0))) {
      break;
    }
  }
  EXPECT_EQ(h.m.state(), State::Done);
  EXPECT_EQ(h.m.endReason(), EndReason::RoomCovered);
  EXPECT_STREQ(toString(h.m.endReason()), "room_covered");
  EXPECT_GE(candidates, 3);
  EXPECT_EQ(h.m.stats().tiles, tiles);
  EXPECT_GE(h.m.coverage().coveredShare(0), 0.97);
  // The candidates covered some of the view: fewer tiles than a fresh view has.
  const CoverageMap fresh(CoverageParams{}, geometry::StereoRig{}, geometry::PanTiltKinematics{});
  EXPECT_LT(static_cast<std::size_t>(tiles), fresh.tiles(0).size());
  EXPECT_GT(tiles, 150);
}

TEST(SearchMachineCoverage, TilesAreOrderedByThePrior) {
  // The first tile of the coverage pass looks where the saliency is highest among the regions the
  // candidates left: with one view and candidates spent, a tile over a square comes before the
  // dark background.
  SearchParams p = params();
  p.complete = true;
  p.attention.max_candidates = 1;
  p.attention.bands = {{200, 255}};
  Harness h{SearchMachine(p, geometry::StereoRig{}, geometry::PanTiltKinematics{})};
  h.startTo(request(1, attention::Strategy::B1T0K0, {0}));
  int guard = 0;
  while (guard++ < 50 && h.m.stats().tiles == 0) {
    if (h.m.state() == State::Saccading) {
      if (h.m.stats().tiles > 0) break;
      h.fixate(miss());
    } else if (!turnAndSend(h, makeMaps(0))) {
      break;
    }
  }
  ASSERT_EQ(h.m.state(), State::Saccading);
  ASSERT_EQ(h.m.stats().tiles, 1);
  const auto* move = find<MovePtu>(h.last);
  ASSERT_NE(move, nullptr);
  // The tile's direction is within a tile of one of the squares 1..4 (square 0 was the candidate).
  const geometry::StereoRig rig;
  bool over_square = false;
  for (int i = 1; i < 5; ++i) {
    const geometry::AzEl sq =
        geometry::worldDirectionOfWidePixel(rig, Eigen::Vector2d(squareCentre(i).x, squareCentre(i).y), 0);
    const geometry::AzEl pt{move->target.pan_deg, move->target.tilt_deg};
    over_square |= geometry::angularDistanceDeg(sq, pt) < 7;
  }
  EXPECT_TRUE(over_square) << "first tile at pan " << move->target.pan_deg << " tilt " << move->target.tilt_deg;
}

TEST(SearchMachineCoverage, AModelledTimeBudgetEndsTheSearch) {
  SearchParams p = params();
  p.complete = true;
  p.max_modelled_s = 12;
  Harness h{SearchMachine(p, geometry::StereoRig{}, geometry::PanTiltKinematics{})};
  h.startTo(request(1, attention::Strategy::B1T0K0, {0}));
  int guard = 0;
  while (guard++ < 100) {
    if (h.m.state() == State::Saccading) {
      h.fixate(miss());
    } else if (!turnAndSend(h, makeMaps(0))) {
      break;
    }
  }
  EXPECT_EQ(h.m.endReason(), EndReason::BudgetSpent);
  EXPECT_GE(h.m.stats().modeledTimeS(), 12);
  // At most one fixation (0.3 s saccade, 1 s wait, 5 ms SIFT) or one turn (5 s) past the budget.
  EXPECT_LT(h.m.stats().modeledTimeS(), 12 + 5.1);
}

TEST(SearchMachineCues, AnAppearancePeakIsFixatedInTheCuePass) {
  // No votes anywhere; the sample's appearance peaks on the dark background at (560, 420), where
  // no square (no candidate) is: the cue pass looks there, before any plain candidate.
  Harness h;
  MapsReady m = withEvidence(makeMaps(0), {});
  m.appearance = cv::Mat::zeros(m.maps->saliency.size(), CV_32F);
  const cv::Point spot(560, 420);
  m.appearance.at<float>(static_cast<int>(spot.y / m.maps->scaleY()), static_cast<int>(spot.x / m.maps->scaleX())) =
      0.9f;
  h.send(Start{request(1, attention::Strategy::B1T1K1, {0})});
  h.send(BaseRotated{0, 0});
  h.send(m);
  int guard = 0;
  while (h.m.state() != State::Saccading && guard++ < 10) ASSERT_TRUE(turnAndSend(h, m));
  ASSERT_EQ(h.m.state(), State::Saccading);
  h.fixate(miss());
  ASSERT_EQ(h.m.fixations().size(), 1u);
  EXPECT_EQ(h.m.fixations()[0].pass, Pass::Cues);
  EXPECT_TRUE(near(h.m.fixations()[0].wide_px, spot, 12)) << h.m.fixations()[0].wide_px;
  EXPECT_EQ(h.m.stats().cue_fixations, 1);
  // Explained: the cue pass has nothing more; the candidates come next.
  guard = 0;
  while (h.m.state() != State::Saccading && guard++ < 10) ASSERT_TRUE(turnAndSend(h, m));
  h.fixate(miss());
  EXPECT_EQ(h.m.fixations().back().pass, Pass::Candidates);
}

TEST(SearchMachineCues, AVerifiedTargetIsAnExemplarForItsSibling) {
  // A real photo (stuff.jpg) with two copies of box.png; the sample's features vote only for the
  // left copy. Once it is verified, its wide-image crop finds the right copy (no votes, no
  // appearance map): the cue pass fixates it next.
  cv::Mat bg = cv::imread(std::string(SACCADE_DATA_DIR) + "/stuff.jpg", cv::IMREAD_COLOR);
  cv::Mat box = cv::imread(std::string(SACCADE_DATA_DIR) + "/box.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(bg.empty());
  ASSERT_FALSE(box.empty());
  cv::resize(bg, bg, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
  cv::resize(box, box, cv::Size(72, 54), 0, 0, cv::INTER_AREA);
  const cv::Point a(120, 300), b(470, 150);  // centres
  box.copyTo(bg(cv::Rect(a - cv::Point(36, 27), box.size())));
  box.copyTo(bg(cv::Rect(b - cv::Point(36, 27), box.size())));
  saliency::SaliencyEngine engine;
  MapsReady m;
  m.maps = std::make_shared<saliency::SaliencyMaps>();
  ASSERT_TRUE(engine.compute(bg, saliency::Weights{}, *m.maps));
  cv::cvtColor(bg, m.left_grey, cv::COLOR_BGR2GRAY);
  m.right_grey = m.left_grey.clone();
  m.compute_ms = 1;
  m.evidence = cv::Mat::zeros(m.maps->saliency.size(), CV_32F);
  const cv::Point cell(static_cast<int>(a.x / m.maps->scaleX()), static_cast<int>(a.y / m.maps->scaleY()));
  m.evidence(cv::Rect(cell - cv::Point(1, 1), cv::Size(3, 3))).setTo(12);

  Harness h;
  h.send(Start{request(2, attention::Strategy::B1T1K1, {0})});
  h.send(BaseRotated{0, 0});
  h.send(m);
  ASSERT_EQ(h.m.state(), State::Saccading);
  // The verifier's outline: the left copy's corners, at the default 3 m, in the telephoto frame.
  const auto* move = find<MovePtu>(h.last);
  ASSERT_NE(move, nullptr);
  const geometry::StereoRig rig;
  const geometry::PanTiltKinematics kin;
  VerdictReady outline = hit();
  const cv::Point corners[4] = {a + cv::Point(-36, -27), a + cv::Point(36, -27), a + cv::Point(36, 27),
                                a + cv::Point(-36, 27)};
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d ray =
        rig.left_in_head.linear() * rig.intrinsics.pixelToRay({corners[k].x, corners[k].y}).normalized();
    const auto px = kin.projectToTelephoto(move->target, rig.left_in_head.translation() + ray * 3.0);
    ASSERT_TRUE(px.has_value());
    outline.quad[static_cast<std::size_t>(k)] = cv::Point2f(static_cast<float>(px->x()), static_cast<float>(px->y()));
  }
  h.fixate(outline);
  ASSERT_EQ(h.m.detections().size(), 1u);
  EXPECT_EQ(h.m.stats().exemplars, 1);
  int guard = 0;
  while (h.m.state() != State::Saccading && guard++ < 10) ASSERT_TRUE(turnAndSend(h, m));
  ASSERT_EQ(h.m.state(), State::Saccading);
  h.fixate(hit());
  ASSERT_EQ(h.m.fixations().size(), 2u);
  EXPECT_EQ(h.m.fixations()[1].pass, Pass::Cues);
  EXPECT_TRUE(near(h.m.fixations()[1].wide_px, b, 24)) << h.m.fixations()[1].wide_px;
  EXPECT_EQ(h.m.endReason(), EndReason::AllFound);
}
