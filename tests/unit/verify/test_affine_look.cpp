// The near miss and the affine second look (issue 26, "Must show"): a plate of box.png rendered by
// the simulated world turned 50 degrees away from the telephoto is missed by the fast verifier
// but verified by verifyAffine() with its outline on the plate's true corners; the negatives of
// `perf verify` and held-out (sample, distractor) pairs are refused and are no near miss.
#include <cmath>
#include <optional>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sim/scene.h"
#include "sim/world.h"
#include "verify/perturb.h"
#include "verify/verifier.h"

namespace saccade::verify {
namespace {

const std::string kData = SACCADE_DATA_DIR;

cv::Mat load(const std::string& name) {
  cv::Mat m = cv::imread(kData + "/" + name, cv::IMREAD_COLOR);
  EXPECT_FALSE(m.empty()) << name;
  return m;
}

// The telephoto frame of box.png as a 0.5 m plate, turned yaw_deg about the vertical, at the
// distance where its width in the frame at yaw 0 is scale times the sample's (the default head:
// 1280 px over 12 degrees), centred by the PTU; corners: the plate's true corners in the frame.
cv::Mat renderPlate(double yaw_deg, double scale, double gain, std::array<cv::Point2f, 4>* corners) {
  const double f = 640.0 / std::tan(6.0 * CV_PI / 180.0);
  std::ostringstream y;
  y << "name: plate\nroom: {panorama: pmndrs_hall.exr}\nsample: box.png\ntargets:\n"
    << "  - {image: box.png, width_m: 0.5, azimuth_deg: 0, elevation_deg: 0, distance_m: " << f * 0.5 / (scale * 324)
    << ", yaw_deg: " << yaw_deg << "}\nviews: [0]\nlighting: [{gain: " << gain
    << ", offset: 0}]\nnoise_sigma: 2\nseed: 5\n";
  const sim::World world(sim::parseScene(y.str(), kData + "/plate.yaml"));
  const sim::Plate& p = world.scene().targets[0];
  const auto pt = world.pointAt(p.centreWorld(), 0.0);
  EXPECT_TRUE(pt.has_value());
  cv::Mat tele;
  world.renderTelephoto({pt->pan_deg, pt->tilt_deg, 0, 0, false, false}, 0.0, 1, tele);
  const auto cw = p.cornersWorld();
  for (std::size_t i = 0; i < 4; ++i) {
    const auto px = world.ptuKinematics().projectToTelephoto(*pt, geometry::worldToHead(cw[i], 0.0));
    EXPECT_TRUE(px.has_value());
    (*corners)[i] = cv::Point2f(static_cast<float>(px->x()), static_cast<float>(px->y()));
  }
  return tele;
}

cv::Rect box(const std::array<cv::Point2f, 4>& q) {
  return cv::boundingRect(std::vector<cv::Point2f>(q.begin(), q.end()));
}

double maxCornerError(const std::array<cv::Point2f, 4>& a, const std::array<cv::Point2f, 4>& b) {
  double e = 0;
  for (std::size_t i = 0; i < 4; ++i) e = std::max(e, static_cast<double>(cv::norm(a[i] - b[i])));
  return e;
}

TEST(AffineLook, VerifiesPlateTurned50DegreesThatTheFastVerifierMisses) {
  auto v = Verifier::create(load("box.png"));
  ASSERT_TRUE(v.ok()) << v.error();
  std::array<cv::Point2f, 4> truth{};
  const cv::Mat frame = renderPlate(50, 1.0, 1.0, &truth);
  const Verdict fast = v->verify(frame);
  EXPECT_FALSE(fast.is_target) << fast.inliers << " inliers";
  // The second look on the near miss's outline, or on the whole frame where there is none.
  const std::optional<cv::Rect> roi = fast.near_miss ? std::optional<cv::Rect>(box(fast.quad)) : std::nullopt;
  const Verdict second = v->verifyAffine(frame, roi);
  EXPECT_TRUE(second.is_target) << toString(second.reason) << ", " << second.inliers << " inliers";
  EXPECT_GE(second.inliers, v->params().affine_min_inliers);
  EXPECT_FALSE(second.near_miss);
  EXPECT_LT(maxCornerError(second.quad, truth), 0.05 * 324) << "outline off the plate";
  EXPECT_GT(v->affineSampleViews(), 1);
  EXPECT_GT(v->affineSampleFeatures(), v->sampleFeatures());
}

TEST(AffineLook, NoNearMissWhereNothingWasMissed) {
  auto v = Verifier::create(load("box.png"));
  ASSERT_TRUE(v.ok()) << v.error();
  std::array<cv::Point2f, 4> truth{};
  const Verdict facing = v->verify(renderPlate(0, 1.0, 1.0, &truth));
  EXPECT_TRUE(facing.is_target);
  EXPECT_FALSE(facing.near_miss);  // found: no second look where nothing was missed
}

// perf verify's negatives and held-out (sample, distractor) pairs, placed into a telephoto frame.
TEST(AffineLook, RefusesTheNegativesAndCallsNoneANearMiss) {
  const cv::Size tele(1280, 960);
  struct Pair {
    const char* sample;
    const char* frame;
  };
  // Small samples only (the affine look's sample views cost most of the time): perf verify's
  // three and three held-out pairs (samples and distractors of heldout/h1 and heldout2/h2_1).
  const Pair pairs[] = {
      {"box.png", "graf1.png"},     {"box.png", "scenetext01.jpg"},     {"box.png", "noise"},
      {"coffee.png", "fruits.jpg"}, {"coffee.png", "rubberwhale1.png"}, {"tracking_box1.png", "box.png"}};
  std::string built;
  std::optional<Verifier> v;
  for (const Pair& pr : pairs) {
    if (built != pr.sample) {
      auto r = Verifier::create(load(pr.sample));
      ASSERT_TRUE(r.ok()) << r.error();
      v.emplace(std::move(r).value());
      built = pr.sample;
    }
    const cv::Mat frame =
        std::string(pr.frame) == "noise" ? uniformNoiseImage(tele, CV_8UC3, 7) : placeInto(load(pr.frame), tele);
    const Verdict fast = v->verify(frame);
    EXPECT_FALSE(fast.is_target) << pr.sample << " in " << pr.frame;
    EXPECT_FALSE(fast.near_miss) << pr.sample << " in " << pr.frame << ": " << fast.inliers << " inliers";
    const Verdict a = v->verifyAffine(frame);
    EXPECT_FALSE(a.is_target) << pr.sample << " in " << pr.frame << ": " << a.inliers << " inliers";
    EXPECT_LT(a.inliers, v->params().affine_min_inliers) << pr.sample << " in " << pr.frame;
  }
}

TEST(AffineLook, SwitchedOffAnswersNoTargetAndBadFramesAreNoTarget) {
  VerifierParams p;
  p.affine_look = false;
  auto v = Verifier::create(load("box.png"), p);
  ASSERT_TRUE(v.ok()) << v.error();
  std::array<cv::Point2f, 4> truth{};
  EXPECT_FALSE(v->verifyAffine(renderPlate(50, 1.0, 1.0, &truth)).is_target);
  EXPECT_EQ(v->affineSampleViews(), 0);
  auto on = Verifier::create(load("box.png"));
  ASSERT_TRUE(on.ok());
  EXPECT_EQ(on->affineSampleViews(), 0);
  EXPECT_TRUE(on->prepareAffine());
  EXPECT_EQ(on->affineSampleViews(), 18);  // 1 + 4 + 5 + 8 at the default tilts
  EXPECT_EQ(on->verifyAffine(cv::Mat()).reason, Reason::kBadFrame);
  EXPECT_EQ(on->verifyAffine(cv::Mat(64, 64, CV_32FC1, cv::Scalar(0))).reason, Reason::kBadFrame);
}

TEST(AffineLook, ParamsAreValidated) {
  auto bad = [](auto set) {
    VerifierParams p;
    set(p);
    const Status valid = p.validate();
    return valid.ok() ? std::string() : valid.error().message;
  };
  EXPECT_TRUE(VerifierParams{}.validate().ok());
  EXPECT_NE(bad([](VerifierParams& p) { p.near_miss_min_inliers = -1; }).find("near_miss_min_inliers"),
            std::string::npos);
  EXPECT_NE(bad([](VerifierParams& p) { p.affine_min_inliers = 3; }).find("affine_min_inliers"), std::string::npos);
  EXPECT_NE(bad([](VerifierParams& p) { p.affine_long_side = 32; }).find("affine_long_side"), std::string::npos);
  EXPECT_NE(bad([](VerifierParams& p) { p.affine_sample_side = 32; }).find("affine_sample_side"), std::string::npos);
  EXPECT_NE(bad([](VerifierParams& p) { p.affine_max_tilt_index = 7; }).find("affine_max_tilt_index"),
            std::string::npos);
  EXPECT_NE(bad([](VerifierParams& p) { p.affine_view_features = -1; }).find("affine_view_features"),
            std::string::npos);
  EXPECT_NE(bad([](VerifierParams& p) { p.affine_min_spread = 1.5; }).find("affine_min_spread"), std::string::npos);
}

}  // namespace
}  // namespace saccade::verify
