// The verifier on the committed real images (issue 4, "Must show"): positives found with the quad
// around the target, negatives not found, the graf homography against its ground truth, the
// robustness variants, bad samples refused at build time, region hints and repeated attempts.
#include <cmath>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "verify/perturb.h"
#include "verify/reference.h"
#include "verify/verifier.h"

namespace saccade::verify {
namespace {

const std::string kData = SACCADE_DATA_DIR;

cv::Mat load(const std::string& name, int flags = cv::IMREAD_UNCHANGED) {
  cv::Mat m = cv::imread(kData + "/" + name, flags);
  EXPECT_FALSE(m.empty()) << name;
  return m;
}

Verifier make(const std::string& sample_name) {
  auto v = Verifier::create(load(sample_name));
  EXPECT_TRUE(v.ok()) << sample_name << ": " << v.error();
  return std::move(v).value();
}

double maxCornerError(const std::array<cv::Point2f, 4>& a, const std::array<cv::Point2f, 4>& b) {
  double e = 0;
  for (std::size_t i = 0; i < 4; ++i) e = std::max(e, static_cast<double>(cv::norm(a[i] - b[i])));
  return e;
}

bool insideFrame(const std::array<cv::Point2f, 4>& q, cv::Size s, float slack) {
  for (const auto& p : q) {
    if (p.x < -slack || p.y < -slack || p.x > s.width + slack || p.y > s.height + slack) return false;
  }
  return true;
}

// --- building -----------------------------------------------------------------------------------

TEST(VerifierBuild, AcceptsGreyAndColourSamples) {
  auto grey = Verifier::create(load("box.png"));
  ASSERT_TRUE(grey.ok()) << grey.error();
  EXPECT_EQ(grey->sampleSize(), cv::Size(324, 223));
  EXPECT_GE(grey->sampleFeatures(), grey->params().min_sample_features);
  auto colour = Verifier::create(load("graf1.png", cv::IMREAD_COLOR));
  ASSERT_TRUE(colour.ok()) << colour.error();
  auto file = Verifier::fromFile(kData + "/tracking_box1.png");
  ASSERT_TRUE(file.ok()) << file.error();
}

TEST(VerifierBuild, RefusesEmptySample) {
  auto v = Verifier::create(cv::Mat());
  ASSERT_FALSE(v.ok());
  EXPECT_NE(v.error().find("empty"), std::string::npos) << v.error();
}

TEST(VerifierBuild, RefusesUnreadableSampleFile) {
  auto missing = Verifier::fromFile(kData + "/no_such_image.png");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().find("cannot read"), std::string::npos) << missing.error();
  EXPECT_NE(missing.error().find("no_such_image.png"), std::string::npos) << missing.error();
  auto not_an_image = Verifier::fromFile(kData + "/PROVENANCE.md");
  ASSERT_FALSE(not_an_image.ok());
  EXPECT_NE(not_an_image.error().find("PROVENANCE.md"), std::string::npos) << not_an_image.error();
}

TEST(VerifierBuild, RefusesFlatSample) {
  auto v = Verifier::create(cv::Mat(240, 320, CV_8UC3, cv::Scalar(90, 120, 200)));
  ASSERT_FALSE(v.ok());
  EXPECT_NE(v.error().find("too few features"), std::string::npos) << v.error();
  // A gentle ramp has no corners or blobs either.
  cv::Mat ramp(240, 320, CV_8U);
  for (int y = 0; y < ramp.rows; ++y) ramp.row(y).setTo(y / 2);
  EXPECT_FALSE(Verifier::create(ramp).ok());
}

TEST(VerifierBuild, RefusesUnsupportedTypeAndBadParams) {
  auto f32 = Verifier::create(cv::Mat(100, 100, CV_32F, cv::Scalar(0.5)));
  ASSERT_FALSE(f32.ok());
  EXPECT_NE(f32.error().find("8-bit"), std::string::npos) << f32.error();
  VerifierParams bad;
  bad.ratio = 0.0;
  auto v = Verifier::create(load("box.png"), bad);
  ASSERT_FALSE(v.ok());
  EXPECT_NE(v.error().find("verify.ratio"), std::string::npos) << v.error();
}

// --- positives and negatives --------------------------------------------------------------------

TEST(Verifier, FindsBoxInSceneWithQuadAroundIt) {
  Verifier v = make("box.png");
  const cv::Mat scene = load("box_in_scene.png");
  const Verdict d = v.verify(scene);
  EXPECT_TRUE(d.is_target) << toString(d.reason) << ", inliers " << d.inliers;
  EXPECT_GE(d.inliers, v.params().min_inliers);
  EXPECT_GE(d.good_matches, d.inliers);
  EXPECT_GT(d.ms, 0.0);
  // The OpenCV-default pipeline at full resolution finds the box too; the quads agree.
  auto ref = ReferenceVerifier::create(load("box.png"));
  ASSERT_TRUE(ref.ok());
  const Verdict r = ref->verify(scene);
  ASSERT_TRUE(r.is_target);
  EXPECT_LT(maxCornerError(d.quad, r.quad), 6.0);
  EXPECT_TRUE(insideFrame(d.quad, scene.size(), 2.f));
  // The box is the Bastoncini packet in the lower left: its centre lies there.
  const cv::Point2f c = (d.quad[0] + d.quad[1] + d.quad[2] + d.quad[3]) * 0.25f;
  EXPECT_GT(c.x, 100.f);
  EXPECT_LT(c.x, 280.f);
  EXPECT_GT(c.y, 150.f);
  EXPECT_LT(c.y, 320.f);
}

TEST(Verifier, FindsTrackingBox) {
  Verifier v = make("tracking_box1.png");
  const Verdict d = v.verify(load("tracking_box2.png"));
  EXPECT_TRUE(d.is_target) << toString(d.reason) << ", inliers " << d.inliers;
}

TEST(Verifier, BoxIsNotInOtherImages) {
  Verifier v = make("box.png");
  for (const char* name : {"graf1.png", "scenetext01.jpg"}) {
    const Verdict d = v.verify(load(name));
    EXPECT_FALSE(d.is_target) << name << ": " << d.inliers << " inliers";
    EXPECT_LT(d.inliers, v.params().min_inliers) << name;
  }
  const Verdict noise = v.verify(uniformNoiseImage({640, 480}, CV_8UC1, 11));
  EXPECT_FALSE(noise.is_target) << noise.inliers << " inliers";
}

TEST(Verifier, GrafHomographyMatchesGroundTruth) {
  Verifier v = make("graf1.png");
  const cv::Mat graf3 = load("graf3.png", cv::IMREAD_COLOR);
  const Verdict d = v.verify(graf3);
  ASSERT_TRUE(d.is_target) << toString(d.reason);
  cv::FileStorage fs(kData + "/H1to3p.xml", cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat truth;
  fs["H13"] >> truth;
  ASSERT_EQ(truth.size(), cv::Size(3, 3));
  const cv::Matx33d ht(truth);
  double worst = 0;
  for (const cv::Point2d c : {cv::Point2d(0, 0), cv::Point2d(800, 0), cv::Point2d(800, 640), cv::Point2d(0, 640)}) {
    const cv::Vec3d a = ht * cv::Vec3d(c.x, c.y, 1), b = d.homography * cv::Vec3d(c.x, c.y, 1);
    worst = std::max(worst, std::hypot(a[0] / a[2] - b[0] / b[2], a[1] / a[2] - b[1] / b[2]));
  }
  RecordProperty("graf_corner_error_px", std::to_string(worst));
  EXPECT_LT(worst, 3.0);
}

// --- robustness ---------------------------------------------------------------------------------

struct Case {
  const char* sample;
  const char* frame;  // "noise" for a uniform noise image
  bool expect;
};

class Robustness : public ::testing::TestWithParam<Case> {};

TEST_P(Robustness, DecisionSurvivesPerturbations) {
  const Case c = GetParam();
  Verifier v = make(c.sample);
  const cv::Mat frame = std::string(c.frame) == "noise" ? uniformNoiseImage({640, 480}, CV_8UC1, 5) : load(c.frame);
  for (const Variant& var : robustnessVariants(frame, 9)) {
    const Verdict d = v.verify(var.image);
    EXPECT_EQ(d.is_target, c.expect) << c.sample << " in " << c.frame << " (" << var.name << "): " << toString(d.reason)
                                     << ", " << d.inliers << " inliers";
  }
}

INSTANTIATE_TEST_SUITE_P(RealPairs, Robustness,
                         ::testing::Values(Case{"box.png", "box_in_scene.png", true},
                                           Case{"graf1.png", "graf3.png", true},
                                           Case{"tracking_box1.png", "tracking_box2.png", true},
                                           Case{"box.png", "graf1.png", false},
                                           Case{"box.png", "scenetext01.jpg", false}, Case{"box.png", "noise", false}));

// --- telephoto frames, hints, attempts, bad frames ----------------------------------------------

TEST(Verifier, TelephotoSizedFrameAndRegionHint) {
  Verifier v = make("box.png");
  const cv::Mat tele = placeInto(load("box_in_scene.png"), {1280, 960});  // exactly 2.5x
  const Verdict whole = v.verify(tele);
  ASSERT_TRUE(whole.is_target) << toString(whole.reason);
  const cv::Rect hint = cv::boundingRect(std::vector<cv::Point2f>(whole.quad.begin(), whole.quad.end()));
  const Verdict hinted = v.verify(tele, hint);
  ASSERT_TRUE(hinted.is_target) << toString(hinted.reason);
  // Frame coordinates either way; the crop is analysed at a finer scale, so allow a few pixels.
  EXPECT_LT(maxCornerError(whole.quad, hinted.quad), 8.0);
  // A hint on an empty corner of the frame sees no box.
  const Verdict off = v.verify(tele, cv::Rect(1000, 20, 250, 200));
  EXPECT_FALSE(off.is_target) << off.inliers;
  // A hint outside the frame falls back to the whole frame rather than failing.
  EXPECT_TRUE(v.verify(tele, cv::Rect(5000, 5000, 100, 100)).is_target);
}

TEST(Verifier, HintFindsASmallTarget) {
  // box_in_scene at half size in the middle of a black 1280x960 frame: the box is ~85 px wide,
  // too small for the whole-frame reduction (see docs/model.md), found through the hint's crop.
  Verifier v = make("box.png");
  cv::Mat half;
  cv::resize(load("box_in_scene.png"), half, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
  cv::Mat tele(960, 1280, CV_8UC1, cv::Scalar(0));
  const cv::Point at((1280 - half.cols) / 2, (960 - half.rows) / 2);
  half.copyTo(tele(cv::Rect(at, half.size())));
  const Verdict d = v.verify(tele, cv::Rect(at.x + 47, at.y + 80, 95, 70));
  ASSERT_TRUE(d.is_target) << toString(d.reason) << ", " << d.inliers << " inliers";
  const cv::Point2f c = (d.quad[0] + d.quad[1] + d.quad[2] + d.quad[3]) * 0.25f;
  EXPECT_NEAR(c.x, at.x + 0.5f * 186, 25);  // the box's centre in box_in_scene is about (186, 229)
  EXPECT_NEAR(c.y, at.y + 0.5f * 229, 25);
}

TEST(Verifier, SecondLookFindsASmallTargetWithoutAHint) {
  // box.png at several small sizes on a real background in a telephoto-sized frame: where the
  // whole-frame reduction leaves a sane homography with too few inliers, the second, closer look
  // (second_look_min_inliers) verifies it; switched off, the same frames stay negative.
  const cv::Mat sample = load("box.png", cv::IMREAD_COLOR);
  cv::Mat bg;
  cv::resize(load("stuff.jpg", cv::IMREAD_COLOR), bg, cv::Size(1280, 960), 0, 0, cv::INTER_AREA);
  VerifierParams off_params;
  off_params.second_look_min_inliers = 0;
  auto on = Verifier::create(sample);
  auto off = Verifier::create(sample, off_params);
  ASSERT_TRUE(on && off);
  int rescued = 0;
  for (int w : {150, 180, 210, 240, 270}) {
    cv::Mat frame = bg.clone();
    cv::Mat small;
    cv::resize(sample, small, cv::Size(w, w * sample.rows / sample.cols), 0, 0, cv::INTER_AREA);
    small.copyTo(frame(cv::Rect(cv::Point(700, 400), small.size())));
    const Verdict a = on->verify(frame);
    const Verdict b = off->verify(frame);
    EXPECT_GE(a.inliers, b.inliers) << w;
    if (b.is_target) {
      EXPECT_TRUE(a.is_target) << w;  // never worse
    }
    if (a.is_target && !b.is_target) {
      ++rescued;
      const cv::Point2f c = (a.quad[0] + a.quad[1] + a.quad[2] + a.quad[3]) * 0.25f;
      EXPECT_NEAR(c.x, 700 + small.cols / 2.0, 10) << w;
      EXPECT_NEAR(c.y, 400 + small.rows / 2.0, 10) << w;
    }
  }
  EXPECT_GE(rescued, 1);
  // Never a target where there is none: the background alone stays negative either way.
  EXPECT_FALSE(on->verify(bg).is_target);
}

TEST(Verifier, NothingCarriesOverBetweenFrames) {
  // A positive frame followed by negatives: each verdict depends on its own frame only.
  Verifier v = make("box.png");
  const cv::Mat scene = load("box_in_scene.png");
  const Verdict first = v.verify(scene);
  ASSERT_TRUE(first.is_target);
  const cv::Mat flat(480, 640, CV_8UC1, cv::Scalar(128));
  const Verdict after = v.verify(flat);
  EXPECT_FALSE(after.is_target);
  EXPECT_EQ(after.good_matches, 0);
  EXPECT_FALSE(v.verify(load("graf1.png")).is_target);
  const Verdict again = v.verify(scene);
  EXPECT_EQ(again.inliers, first.inliers);
  EXPECT_EQ(again.good_matches, first.good_matches);
}

TEST(Verifier, BadFramesAreRejectedNotCrashed) {
  Verifier v = make("box.png");
  EXPECT_EQ(v.verify(cv::Mat()).reason, Reason::kBadFrame);
  EXPECT_EQ(v.verify(cv::Mat(100, 100, CV_16U, cv::Scalar(3))).reason, Reason::kBadFrame);
  const Verdict flat = v.verify(cv::Mat(480, 640, CV_8UC3, cv::Scalar::all(40)));
  EXPECT_FALSE(flat.is_target);
  EXPECT_EQ(flat.reason, Reason::kTooFewMatches);
  EXPECT_FALSE(v.verify(cv::Mat(3, 2, CV_8U, cv::Scalar(1))).is_target);
  EXPECT_FALSE(v.verify(cv::Mat(1, 1, CV_8UC3, cv::Scalar::all(200))).is_target);
  EXPECT_EQ(v.verify(cv::Mat(100, 100, CV_8UC2, cv::Scalar::all(5))).reason, Reason::kBadFrame);
}

TEST(VerifierBuild, RefusesTinySample) {
  EXPECT_FALSE(Verifier::create(cv::Mat(1, 1, CV_8U, cv::Scalar(7))).ok());
  EXPECT_FALSE(Verifier::create(load("box.png")(cv::Rect(100, 100, 6, 6)).clone()).ok());
}

TEST(VerifierAttempts, StopsAtFirstSuccess) {
  Verifier v = make("box.png");
  const cv::Mat scene = load("box_in_scene.png");
  const cv::Mat noise = uniformNoiseImage(scene.size(), CV_8UC1, 3);
  int served = 0;
  const AttemptsVerdict a = v.verifyAttempts(
      [&](cv::Mat& f) {
        f = (++served == 4) ? scene : noise;  // the target appears in the fourth frame
        return true;
      },
      10);
  EXPECT_TRUE(a.verdict.is_target);
  EXPECT_EQ(a.attempts, 4);
  EXPECT_EQ(served, 4);
}

TEST(VerifierAttempts, GivesUpAfterNAndKeepsTheBest) {
  Verifier v = make("box.png");
  const cv::Mat graf = load("graf1.png");
  int served = 0;
  const AttemptsVerdict a = v.verifyAttempts([&](cv::Mat& f) {
    ++served;
    f = graf;
    return true;
  });  // n from params: max_attempts
  EXPECT_FALSE(a.verdict.is_target);
  EXPECT_EQ(a.attempts, v.params().max_attempts);
  EXPECT_EQ(served, v.params().max_attempts);
}

TEST(VerifierAttempts, StopsWhenTheSourceRunsDry) {
  Verifier v = make("box.png");
  const AttemptsVerdict none = v.verifyAttempts([](cv::Mat&) { return false; }, 5);
  EXPECT_EQ(none.attempts, 0);
  EXPECT_EQ(none.verdict.reason, Reason::kNoFrame);
  const cv::Mat graf = load("graf1.png");
  int left = 2;
  const AttemptsVerdict two = v.verifyAttempts(
      [&](cv::Mat& f) {
        if (left-- <= 0) return false;
        f = graf;
        return true;
      },
      5);
  EXPECT_EQ(two.attempts, 2);
  EXPECT_FALSE(two.verdict.is_target);
}

}  // namespace
}  // namespace saccade::verify
