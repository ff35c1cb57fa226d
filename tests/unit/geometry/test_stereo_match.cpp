#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "geometry/stereo_match.h"

namespace saccade::geometry {
namespace {

cv::Mat texture(int seed) {
  cv::Mat noise(480, 640, CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 1.5);
  cv::normalize(noise, noise, 0, 255, cv::NORM_MINMAX);
  return noise;
}

cv::Mat shiftLeft(const cv::Mat& img, double d) {  // right image: content moves left by d
  cv::Mat out;
  const cv::Matx23d m(1, 0, -d, 0, 1, 0);
  cv::warpAffine(img, out, m, img.size(), cv::INTER_CUBIC, cv::BORDER_REFLECT);
  return out;
}

TEST(StereoMatch, FindsSubPixelDisparity) {
  const cv::Mat left = texture(1);
  for (double d : {0.0, 3.0, 7.3, 12.8, 25.5}) {
    const cv::Mat right = shiftLeft(left, d);
    const auto m = matchDisparity(left, right, cv::Rect(300, 200, 30, 24));
    ASSERT_TRUE(m) << toString(m.error());
    EXPECT_NEAR(m->disparity, d, 0.15) << d;
    EXPECT_TRUE(m->ok);
    EXPECT_GT(m->confidence, 0.8);
  }
}

TEST(StereoMatch, TinyAndHugeRegionsAreResized) {
  const cv::Mat left = texture(2);
  const cv::Mat right = shiftLeft(left, 9.0);
  const auto small = matchDisparity(left, right, cv::Rect(320, 240, 1, 1));
  ASSERT_TRUE(small);
  EXPECT_EQ(small->patch.width, 7);
  EXPECT_NEAR(small->disparity, 9.0, 0.3);
  const auto big = matchDisparity(left, right, cv::Rect(100, 100, 300, 200));
  ASSERT_TRUE(big);
  EXPECT_EQ(big->patch.width, 41);
  EXPECT_NEAR(big->disparity, 9.0, 0.15);
}

TEST(StereoMatch, RepetitiveTextureIsNotConfident) {
  cv::Mat stripes(480, 640, CV_8UC1);
  for (int x = 0; x < 640; ++x) stripes.col(x).setTo(x % 8 < 4 ? 40 : 200);
  const auto m = matchDisparity(stripes, shiftLeft(stripes, 5), cv::Rect(300, 200, 21, 21));
  ASSERT_TRUE(m);
  EXPECT_LT(m->confidence, 0.5);
  EXPECT_FALSE(m->ok);
}

TEST(StereoMatch, BadInputIsAnErrorValue) {
  const cv::Mat left = texture(3);
  EXPECT_EQ(matchDisparity(cv::Mat(), left, {10, 10, 9, 9}).error(), MatchError::kEmptyImage);
  EXPECT_EQ(matchDisparity(left, left(cv::Rect(0, 0, 100, 100)).clone(), {10, 10, 9, 9}).error(),
            MatchError::kSizeMismatch);
  cv::Mat colour;
  cv::cvtColor(left, colour, cv::COLOR_GRAY2BGR);
  EXPECT_EQ(matchDisparity(colour, colour, {10, 10, 9, 9}).error(), MatchError::kBadType);
  EXPECT_EQ(matchDisparity(left, left, {700, 10, 9, 9}).error(), MatchError::kOutsideImage);
  const cv::Mat flat(480, 640, CV_8UC1, cv::Scalar(128));
  EXPECT_EQ(matchDisparity(flat, flat, {100, 100, 20, 20}).error(), MatchError::kTextureless);
  MatchParams p;
  p.min_disparity = 30;
  EXPECT_EQ(matchDisparity(left, left, {5, 100, 9, 9}, p).error(), MatchError::kNoRange);
}

}  // namespace
}  // namespace saccade::geometry
