// The attention loop on the real saliency engine: a constructed scene where the target's colour is
// distinctive but bottom-up attention ranks it third or lower; one update (eq. 5, and one Kalman
// step) brings it to the top.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "attention/contributions.h"
#include "attention/object_map.h"
#include "attention/top_down.h"
#include "saliency/saliency.h"

using namespace saccade::attention;
using namespace saccade::saliency;

namespace {

struct Scene {
  cv::Mat image;
  cv::Rect target;  // input-image box of the target
};

Scene makeScene() {
  Scene s;
  s.image = cv::Mat(240, 320, CV_8UC3, cv::Scalar(110, 110, 110));
  // Achromatic distractors: a bright block (intensity) and a patch of vertical bars (orientation).
  cv::rectangle(s.image, cv::Rect(20, 20, 40, 40), cv::Scalar(255, 255, 255), cv::FILLED);
  for (int i = 0; i < 6; ++i) {
    cv::rectangle(s.image, cv::Rect(230 + 8 * i, 160, 3, 48), cv::Scalar(190, 190, 190), cv::FILLED);
  }
  // A coloured distractor: a saturated yellow disc (the BY channel).
  cv::circle(s.image, {260, 50}, 14, cv::Scalar(0, 210, 220), cv::FILLED);
  // The target: a red disc (distinct in RG only).
  s.target = cv::Rect(150, 105, 24, 24);
  cv::circle(s.image, {162, 117}, 12, cv::Scalar(40, 40, 200), cv::FILLED);
  return s;
}

// 1-based rank of the first candidate whose peak lies in the box, or 0.
int rankOf(const std::vector<Candidate>& cs, cv::Rect box) {
  const cv::Rect2d b(box.x - 8, box.y - 8, box.width + 16, box.height + 16);
  for (const auto& c : cs) {
    if (b.contains(c.peak_input)) return c.id;
  }
  return 0;
}

}  // namespace

TEST(AttentionScene, OneUpdateBringsADistinctiveTargetToTheTop) {
  const Scene scene = makeScene();
  SaliencyEngine engine;
  auto r = engine.compute(scene.image);
  ASSERT_TRUE(r.ok());
  SaliencyMaps maps = std::move(r).value();
  AttentionParams p;
  p.min_region_px = 0;
  p.bands = {{200, 255}, {150, 200}, {100, 150}, {50, 100}, {25, 50}, {10, 25}};  // down to the faint target
  ObjectMap om(p);
  om.setSaliency(maps);
  const auto bottom_up = om.allCandidates();
  const int rank_bu = rankOf(bottom_up, scene.target);
  // Bottom-up the bright block, the yellow disc and the bars come first (rank 4 when written).
  EXPECT_GE(rank_bu, 3) << "bottom-up rank " << rank_bu;

  cv::Mat mask = cv::Mat::zeros(scene.image.size(), CV_8U);
  cv::circle(mask, {162, 117}, 12, cv::Scalar(255), cv::FILLED);
  const auto k = contributionsFromMask(maps, mask);
  ASSERT_TRUE(k.ok());
  for (Strategy s : {Strategy::B1T1K0, Strategy::B1T1K1}) {
    AttentionParams ps = p;
    ps.strategy = s;
    TopDown td(ps);
    ASSERT_TRUE(td.onTarget(k.value()));
    // The colour CM gains, intensity and orientation lose (the target's colour is its cue).
    EXPECT_GT(td.weights().cm(Channel::Colour), 1.5) << toString(s);
    EXPECT_LT(td.weights().cm(Channel::Intensity), 1.0) << toString(s);
    EXPECT_TRUE(td.weights().satisfiesGroupSums(1e-9));
    recombine(maps, td.weights());
    om.setSaliency(maps);
    const auto top_down = om.allCandidates();
    EXPECT_EQ(rankOf(top_down, scene.target), 1) << toString(s);
  }
}
