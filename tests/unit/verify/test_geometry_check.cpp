// The homography sanity checks on hand-made homographies, and VerifierParams::validate().
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "verify/geometry_check.h"

namespace saccade::verify {
namespace {

const cv::Size kSample(300, 200);

TEST(CheckHomography, AcceptsSimilarityAndMapsCorners) {
  const cv::Matx33d h(2, 0, 10, 0, 2, 20, 0, 0, 1);
  std::array<cv::Point2f, 4> q{};
  EXPECT_EQ(checkHomography(h, kSample, {}, &q), Reason::kTarget);
  EXPECT_FLOAT_EQ(q[0].x, 10.f);
  EXPECT_FLOAT_EQ(q[0].y, 20.f);
  EXPECT_FLOAT_EQ(q[2].x, 610.f);
  EXPECT_FLOAT_EQ(q[2].y, 420.f);
}

TEST(CheckHomography, RefusesMirrorImage) {
  const cv::Matx33d h(-1, 0, 400, 0, 1, 0, 0, 0, 1);
  EXPECT_EQ(checkHomography(h, kSample, {}, nullptr), Reason::kDegenerate);
}

TEST(CheckHomography, RefusesSingularAndNonFinite) {
  EXPECT_EQ(checkHomography(cv::Matx33d(1, 2, 0, 2, 4, 0, 0, 0, 1), kSample, {}, nullptr), Reason::kDegenerate);
  EXPECT_EQ(checkHomography(cv::Matx33d(NAN, 0, 0, 0, 1, 0, 0, 0, 1), kSample, {}, nullptr), Reason::kDegenerate);
  EXPECT_EQ(checkHomography(cv::Matx33d::zeros(), kSample, {}, nullptr), Reason::kDegenerate);
}

TEST(CheckHomography, RefusesCornerBeyondTheHorizon) {
  // w = 1 - x/150 turns negative inside the sample: the plane folds through infinity.
  const cv::Matx33d h(1, 0, 0, 0, 1, 0, -1.0 / 150.0, 0, 1);
  EXPECT_EQ(checkHomography(h, kSample, {}, nullptr), Reason::kDegenerate);
}

TEST(CheckHomography, RefusesImplausibleScale) {
  EXPECT_EQ(checkHomography(cv::Matx33d(0.01, 0, 5, 0, 0.01, 5, 0, 0, 1), kSample, {}, nullptr),
            Reason::kImplausibleScale);
  EXPECT_EQ(checkHomography(cv::Matx33d(50, 0, 5, 0, 50, 5, 0, 0, 1), kSample, {}, nullptr), Reason::kImplausibleScale);
  // Squashed to a sliver: same area scale as the sample, aspect changed 25x.
  EXPECT_EQ(checkHomography(cv::Matx33d(5, 0, 0, 0, 0.2, 0, 0, 0, 1), kSample, {}, nullptr), Reason::kImplausibleScale);
}

TEST(CheckHomography, RefusesNonConvexQuad) {
  // A homography keeps a convex outline convex unless the horizon crosses it, so the dented
  // quad below can only come from a fold (some corner with w < 0): refused either way.
  const std::vector<cv::Point2f> src{{0, 0}, {300, 0}, {300, 200}, {0, 200}};
  const std::vector<cv::Point2f> dst{{0, 0}, {300, 0}, {100, 50}, {0, 200}};  // br pulled inside
  cv::Matx33d h = cv::getPerspectiveTransform(src, dst);
  EXPECT_NE(checkHomography(h, kSample, {}, nullptr), Reason::kTarget);
}

TEST(VerifierParams, DefaultsAreValid) { EXPECT_TRUE(VerifierParams{}.validate().ok()); }

TEST(VerifierParams, ValidateNamesTheField) {
  auto expectField = [](auto mutate, const std::string& field) {
    VerifierParams p;
    mutate(p);
    const Status valid = p.validate();
    ASSERT_FALSE(valid.ok()) << field;
    EXPECT_EQ(valid.error().code, ErrorCode::InvalidArgument);
    EXPECT_NE(valid.error().message.find("verify." + field), std::string::npos) << valid.error().message;
  };
  expectField([](VerifierParams& p) { p.min_inliers = 3; }, "min_inliers");
  expectField([](VerifierParams& p) { p.max_attempts = 0; }, "max_attempts");
  expectField([](VerifierParams& p) { p.ratio = 1.2; }, "ratio");
  expectField([](VerifierParams& p) { p.ransac_reproj_px = 0; }, "ransac_reproj_px");
  expectField([](VerifierParams& p) { p.work_long_side = 10; }, "work_long_side");
  expectField([](VerifierParams& p) { p.hint_margin = -1; }, "hint_margin");
  expectField([](VerifierParams& p) { p.max_frame_features = -1; }, "max_frame_features");
  expectField([](VerifierParams& p) { p.max_sample_features = -5; }, "max_sample_features");
  expectField([](VerifierParams& p) { p.min_sample_features = 5; }, "min_sample_features");
  expectField([](VerifierParams& p) { p.octave_layers = 0; }, "octave_layers");
  expectField([](VerifierParams& p) { p.flann_checks = 0; }, "flann_checks");
  expectField([](VerifierParams& p) { p.min_scale = 30; }, "min_scale");
  expectField([](VerifierParams& p) { p.max_aspect_change = 0.5; }, "max_aspect_change");
}

}  // namespace
}  // namespace saccade::verify
