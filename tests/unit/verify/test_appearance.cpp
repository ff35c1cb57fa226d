// verify/appearance.h: the sample's normalised cross-correlation at the sizes a target can have in
// the wide image, on real photos: a small, dim, grey copy of the sample is the peak, though SIFT
// gives it too few features to vote for it.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "verify/appearance.h"
#include "verify/locator.h"

using namespace saccade::verify;

namespace {

const std::string kData = SACCADE_DATA_DIR;

cv::Mat grey(const std::string& name) {
  cv::Mat m = cv::imread(kData + "/" + name, cv::IMREAD_GRAYSCALE);
  EXPECT_FALSE(m.empty()) << name;
  return m;
}

// A 640x480 frame of a real photo with the sample pasted at centre c, w pixels wide, seen with
// gain and offset (a dim view) and sensor noise.
cv::Mat frameWith(const cv::Mat& sample, cv::Point c, int w, double gain, double offset, const std::string& bg_name) {
  cv::Mat bg;
  cv::resize(grey(bg_name), bg, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
  const int h = static_cast<int>(std::lround(w * static_cast<double>(sample.rows) / sample.cols));
  cv::Mat small;
  cv::resize(sample, small, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  small.convertTo(small, CV_8U, gain, offset);
  small.copyTo(bg(cv::Rect(c.x - w / 2, c.y - h / 2, w, h)));
  cv::Mat noise(bg.size(), CV_16S);
  cv::theRNG().state = 7;
  cv::randn(noise, 0, 3);
  cv::Mat out;
  bg.convertTo(out, CV_16S);
  out += noise;
  out.convertTo(out, CV_8U);
  return out;
}

}  // namespace

TEST(Appearance, WidthsBetweenCoverTheRange) {
  const auto w = widthsBetween(20, 160, 1.2);
  ASSERT_GE(w.size(), 12u);
  EXPECT_DOUBLE_EQ(w.front(), 20);
  EXPECT_DOUBLE_EQ(w.back(), 160);
  for (std::size_t i = 1; i + 1 < w.size(); ++i) EXPECT_NEAR(w[i] / w[i - 1], 1.2, 1e-9);
  EXPECT_TRUE(widthsBetween(0, 10, 1.2).empty());
  EXPECT_TRUE(widthsBetween(10, 5, 1.2).empty());
  EXPECT_TRUE(widthsBetween(10, 20, 1.0).empty());
}

TEST(Appearance, ASmallDimCopyOfTheSampleIsThePeak) {
  // Measured (raw NCC, widths 20..160 px in steps of 10 %): the copy scores 0.83..0.99 and the
  // best place elsewhere in these photos 0.77..0.78: a ranking cue, not a detector. Smaller
  // templates correlate with much of any photo; that, not the target, bounds what else scores.
  const cv::Mat sample = grey("box.png");
  for (const int w : {36, 44, 52, 64})
    for (const char* bg : {"stuff.jpg", "home.jpg", "building.jpg"}) {
      SCOPED_TRACE(std::string(bg) + " at " + std::to_string(w) + " px");
      const cv::Point c(420, 300);
      const cv::Mat frame = frameWith(sample, c, w, 0.55, 12, bg);  // dim
      const cv::Size out(40, 30);
      const cv::Mat score = templateScoreMap(frame, sample, widthsBetween(20, 160, 1.1), out);
      ASSERT_EQ(score.size(), out);
      double best = 0;
      cv::Point at;
      cv::minMaxLoc(score, nullptr, &best, nullptr, &at);
      EXPECT_NEAR(at.x, c.x / 16, 1);
      EXPECT_NEAR(at.y, c.y / 16, 1);
      EXPECT_GT(best, 0.8);
      // Everything else in the real photo scores clearly lower.
      cv::Mat rest = score.clone();
      rest(cv::Rect(at.x - 2, at.y - 2, 5, 5) & cv::Rect({0, 0}, out)).setTo(0);
      double other = 0;
      cv::Point oat;
      cv::minMaxLoc(rest, nullptr, &other, nullptr, &oat);
      EXPECT_LT(other, best - 0.05) << "background peak " << other << " at " << oat << " vs target " << best << " at "
                                    << at;
    }
}

TEST(Appearance, TheLocatorGivesTheAppearanceMapWithTheVotes) {
  const cv::Mat sample = cv::imread(kData + "/box.png", cv::IMREAD_COLOR);
  auto loc = Locator::create(sample);
  ASSERT_TRUE(loc);
  cv::Mat frame;
  cv::cvtColor(frameWith(grey("box.png"), {200, 150}, 40, 0.6, 10, "stuff.jpg"), frame, cv::COLOR_GRAY2BGR);
  const Evidence e = loc->locate(frame, cv::Size(40, 30));
  ASSERT_EQ(e.appearance.size(), cv::Size(40, 30));
  ASSERT_EQ(e.appearance.type(), CV_32F);
  double best = 0;
  cv::Point at;
  cv::minMaxLoc(e.appearance, nullptr, &best, nullptr, &at);
  EXPECT_NEAR(at.x, 200 / 16, 1);
  EXPECT_NEAR(at.y, 150 / 16, 1);
  // Switched off: no map.
  LocatorParams p;
  p.appearance = false;
  auto off = Locator::create(sample, p);
  ASSERT_TRUE(off);
  EXPECT_TRUE(off->locate(frame, cv::Size(40, 30)).appearance.empty());
}

TEST(Appearance, BadInputGivesAnEmptyMap) {
  const cv::Mat img(480, 640, CV_8U, cv::Scalar(100));
  EXPECT_TRUE(templateScoreMap(cv::Mat(), img, {40}, {40, 30}).empty());
  EXPECT_TRUE(templateScoreMap(img, cv::Mat(), {40}, {40, 30}).empty());
  EXPECT_TRUE(templateScoreMap(img, img, {40}, {0, 30}).empty());
  cv::Mat colour(480, 640, CV_8UC3);
  EXPECT_TRUE(templateScoreMap(colour, img, {40}, {40, 30}).empty());
  // A flat template or a width that does not fit correlates with nothing (zeros, no NaN).
  const cv::Mat score = templateScoreMap(img, img, {40, 4000}, {40, 30});
  ASSERT_FALSE(score.empty());
  EXPECT_EQ(cv::countNonZero(score), 0);
}
