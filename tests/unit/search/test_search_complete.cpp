// The search state machine's complete search (coverage pass), appearance cues and in-room exemplars
// (issue 14).
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "search/search.h"
#include "search_test_support.h"

using namespace saccade;
using namespace saccade::search;
using namespace saccade::search::test_support;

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
  EXPECT_GT(tiles, 40);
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
  p.max_time_s = 12;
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
  EXPECT_EQ(h.m.endReason(), EndReason::TimeBudget);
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
