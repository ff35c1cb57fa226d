// verify::Locator: the sample-evidence map (docs/model.md, "Sample evidence") on real images:
// the sample pasted small into a real scene must be the peak; a scene without it must stay
// below the search's gate (SearchParams::evidence_min = 3 votes).
#include <gtest/gtest.h>

#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "verify/locator.h"

using namespace saccade::verify;

namespace {

const std::string kData = SACCADE_DATA_DIR;

cv::Mat load(const std::string& name) {
  cv::Mat m = cv::imread(kData + "/" + name, cv::IMREAD_COLOR);
  EXPECT_FALSE(m.empty()) << name;
  return m;
}

// A 640x480 "wide" frame from a real photo with the sample pasted at centre c, width w pixels.
cv::Mat sceneWith(const cv::Mat& sample, cv::Point c, int w, const std::string& background = "stuff.jpg") {
  cv::Mat bg;
  cv::resize(load(background), bg, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
  if (w <= 0) return bg;
  const int h = static_cast<int>(std::lround(w * static_cast<double>(sample.rows) / sample.cols));
  cv::Mat small;
  cv::resize(sample, small, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  small.copyTo(bg(cv::Rect(c.x - w / 2, c.y - h / 2, w, h)));
  return bg;
}

constexpr int kCell = 16;  // the saliency map's cell at output level 4
const cv::Size kMapSize(640 / kCell, 480 / kCell);

cv::Point peakCell(const Evidence& e) {
  cv::Point at;
  cv::minMaxLoc(e.votes, nullptr, nullptr, nullptr, &at);
  return at;
}

}  // namespace

TEST(Locator, FindsTheSamplePastedSmallIntoARealScene) {
  const cv::Mat sample = load("box.png");
  auto loc = Locator::create(sample);
  ASSERT_TRUE(loc) << loc.error();
  for (const auto& [centre, width] : {std::pair{cv::Point(420, 300), 90}, std::pair{cv::Point(150, 140), 64}}) {
    const Evidence e = loc->locate(sceneWith(sample, centre, width), kMapSize);
    ASSERT_EQ(e.votes.size(), kMapSize);
    ASSERT_EQ(e.votes.type(), CV_32FC1);
    EXPECT_GE(e.peak, 6.0) << "width " << width;
    const cv::Point p = peakCell(e);
    EXPECT_LE(std::abs(p.x - centre.x / kCell), 1) << p << " width " << width;
    EXPECT_LE(std::abs(p.y - centre.y / kCell), 1) << p << " width " << width;
  }
}

TEST(Locator, ASceneWithoutTheSampleStaysBelowTheGate) {
  auto loc = Locator::create(load("box.png"));
  ASSERT_TRUE(loc);
  for (const char* bg : {"stuff.jpg", "fruits.jpg", "home.jpg"}) {
    const Evidence e = loc->locate(sceneWith(cv::Mat(), {}, 0, bg), kMapSize);
    EXPECT_LT(e.peak, 3.0) << bg;
    EXPECT_GT(e.frame_keypoints, 50) << bg;  // the scene has features; none vote coherently
  }
}

TEST(Locator, OtherSamplesInTheSameSceneDoNotVote) {
  // Two different planar objects pasted side by side: each sample's peak is on itself.
  const cv::Mat box = load("box.png"), sign = load("hotel_sign.jpg");
  cv::Mat frame = sceneWith(box, {160, 240}, 90);
  cv::Mat small;
  cv::resize(sign, small, cv::Size(100, 75), 0, 0, cv::INTER_AREA);
  small.copyTo(frame(cv::Rect(430, 200, 100, 75)));
  auto lb = Locator::create(box);
  auto ls = Locator::create(sign);
  ASSERT_TRUE(lb && ls);
  const cv::Point pb = peakCell(lb->locate(frame, kMapSize));
  const cv::Point ps = peakCell(ls->locate(frame, kMapSize));
  EXPECT_LE(std::abs(pb.x - 160 / kCell), 1) << pb;
  EXPECT_LE(std::abs(ps.x - 480 / kCell), 1) << ps;
}

TEST(Locator, DeterministicAndSafeFromSeveralThreads) {
  const cv::Mat sample = load("box.png");
  auto loc = Locator::create(sample);
  ASSERT_TRUE(loc);
  const cv::Mat frame = sceneWith(sample, {320, 240}, 80);
  Evidence a, b;
  std::thread t1([&] { a = loc->locate(frame, kMapSize); });
  std::thread t2([&] { b = loc->locate(frame, kMapSize); });
  t1.join();
  t2.join();
  ASSERT_FALSE(a.votes.empty());
  EXPECT_EQ(cv::norm(a.votes, b.votes, cv::NORM_INF), 0.0);
  EXPECT_EQ(a.matches, b.matches);
}

TEST(Locator, BadInputIsRefusedOrGivesNoEvidence) {
  EXPECT_FALSE(Locator::create(cv::Mat()));
  const auto flat = Locator::create(cv::Mat(200, 200, CV_8UC3, cv::Scalar(90, 90, 90)));
  ASSERT_FALSE(flat);
  EXPECT_NE(flat.error().find("keypoints"), std::string::npos) << flat.error();
  EXPECT_FALSE(Locator::create(cv::Mat(100, 100, CV_32F, cv::Scalar(1))));
  const auto missing = Locator::fromFile("/nonexistent/sample.png");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().find("/nonexistent/sample.png"), std::string::npos);
  LocatorParams bad;
  bad.ratio = 1.5;
  const auto refused = Locator::create(load("box.png"), bad);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().find("locate.ratio"), std::string::npos);

  auto loc = Locator::create(load("box.png"));
  ASSERT_TRUE(loc);
  // A frame of the wrong type, an empty or tiny frame: zero votes of the asked size, no throw.
  for (const cv::Mat& f : {cv::Mat(), cv::Mat(480, 640, CV_16UC1, cv::Scalar(7)), cv::Mat(8, 8, CV_8UC1, cv::Scalar(3))}) {
    const Evidence e = loc->locate(f, kMapSize);
    EXPECT_EQ(e.votes.size(), kMapSize);
    EXPECT_EQ(e.peak, 0.0);
    EXPECT_EQ(e.matches, 0);
  }
  EXPECT_TRUE(loc->locate(load("stuff.jpg"), cv::Size(0, 0)).votes.empty());
}
