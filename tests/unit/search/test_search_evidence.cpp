// The search state machine's sample-evidence passes (SearchParams::sample_evidence, docs/model.md).
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "search/search.h"
#include "search_test_support.h"

using namespace saccade;
using namespace saccade::search;
using namespace saccade::search::test_support;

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
  // The found target's votes are gone: after the miss nothing with votes is left, and the lap
  // goes on in this view with its other passes (two targets are still missing); no fixation of
  // an evidence pass follows.
  EXPECT_EQ(h.m.stats().fixations, 2);
  int guard = 0;
  while (h.m.state() == State::Saccading && guard++ < 100) h.fixate(miss());
  for (std::size_t i = 2; i < h.m.fixations().size(); ++i) {
    EXPECT_NE(h.m.fixations()[i].pass, Pass::Evidence);
    EXPECT_NE(h.m.fixations()[i].pass, Pass::WeakEvidence);
  }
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

TEST(SearchMachineEvidence, WeakVotesAreTriedInTheSameVisit) {
  // View 2 (heading 90) holds a square with 1.5 votes: under the first pass's gate (3), over the
  // weak gate (1). With the weak votes in the lap (search.lap: cues), it is tried right after the
  // first pass found nothing there, before the base turns on (docs/model.md, "One lap").
  SearchParams p = params();
  p.lap = LapPasses::Cues;
  Harness h{SearchMachine(p, geometry::StereoRig{}, geometry::PanTiltKinematics{})};
  h.send(Start{request(1, attention::Strategy::B1T1K1, {0, 90, 180})});
  h.send(BaseRotated{0, 0});
  h.send(withEvidence(makeMaps(0), {}));
  ASSERT_EQ(h.m.state(), State::Rotating);
  h.send(BaseRotated{90, 5});
  MapsReady weak = withEvidence(makeMaps(90, 1), {3}, 1);
  weak.evidence *= 1.5 / 12.0;
  h.send(weak);
  ASSERT_EQ(h.m.state(), State::Saccading);  // the weak-evidence pass, in the same visit
  h.fixate(hit());
  EXPECT_EQ(h.m.state(), State::Done);
  EXPECT_EQ(h.m.endReason(), EndReason::AllFound);
  EXPECT_EQ(h.m.stats().fixations, 1);
  EXPECT_EQ(h.m.fixations()[0].pass, Pass::WeakEvidence);
  EXPECT_TRUE(near(h.m.fixations()[0].wide_px, squareCentre(3, 1), 40)) << h.m.fixations()[0].wide_px;
  EXPECT_EQ(h.m.stats().passes, 1);
  EXPECT_EQ(h.m.stats().rotations, 1);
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
  auto message = [](const SearchParams& q) { return q.validate().ok() ? std::string() : q.validate().error().message; };
  ASSERT_FALSE(p.validate().ok());
  EXPECT_NE(message(p).find("search.evidence_weight"), std::string::npos);
  p = SearchParams{};
  p.evidence_full = 0;
  EXPECT_NE(message(p).find("evidence_full"), std::string::npos);
  p = SearchParams{};
  p.evidence_min = -1;
  EXPECT_NE(message(p).find("evidence_min"), std::string::npos);
  p = SearchParams{};
  p.evidence_weak = p.evidence_min + 1;
  EXPECT_NE(message(p).find("evidence_weak"), std::string::npos);
}
