// Pop-out tests from the attention literature (Treisman; Itti & Koch 2000) on synthetic arrays,
// and the engine's contracts: flat input, bad input, re-combination from cached maps.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "saliency/saliency.h"

using namespace saccade::saliency;

namespace {

struct ItemArray {
  cv::Mat image;
  std::vector<cv::Rect> items;  // input-image boxes of every item
  int odd = -1;                 // index of the odd one out
};

// An 8 x 6 array of items tiling the whole image (so that no item sits at the array's edge), the
// odd one at an interior position. The display is dense, as in Treisman's: centre-surround
// contrast is relative to the neighbours.
template <typename DrawItem>
ItemArray makeArray(cv::Scalar background, DrawItem draw, int odd_col = 4, int odd_row = 3) {
  ItemArray a;
  a.image = cv::Mat(480, 640, CV_8UC3, background);
  const int cols = 8, rows = 6;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const cv::Point centre(40 + c * 80, 40 + r * 80);
      const bool odd = c == odd_col && r == odd_row;
      if (odd) a.odd = static_cast<int>(a.items.size());
      a.items.push_back(draw(a.image, centre, odd));
    }
  }
  return a;
}

cv::Rect drawBar(cv::Mat& img, cv::Point c, bool vertical, cv::Scalar colour, int width = 14) {
  const cv::Size half = vertical ? cv::Size(width / 2, 22) : cv::Size(22, width / 2);
  const cv::Rect r(c - cv::Point(half.width, half.height), cv::Size(2 * half.width, 2 * half.height));
  cv::rectangle(img, r, colour, cv::FILLED);
  return r;
}

// Peak saliency inside an input-image box, read from the map.
float peakIn(const SaliencyMaps& m, const cv::Mat& map, cv::Rect box) {
  const int pad = 1;
  cv::Rect r(static_cast<int>(box.x / m.scaleX()) - pad, static_cast<int>(box.y / m.scaleY()) - pad,
             static_cast<int>(std::ceil(box.width / m.scaleX())) + 2 * pad,
             static_cast<int>(std::ceil(box.height / m.scaleY())) + 2 * pad);
  r &= cv::Rect(0, 0, map.cols, map.rows);
  double mx = 0;
  cv::minMaxLoc(map(r), nullptr, &mx);
  return static_cast<float>(mx);
}

// Ratio of the odd item's peak to the highest peak among the other items.
double popOutRatio(const SaliencyMaps& m, const ItemArray& a, const cv::Mat& map) {
  float others = 0.f;
  for (int i = 0; i < static_cast<int>(a.items.size()); ++i) {
    if (i != a.odd) others = std::max(others, peakIn(m, map, a.items[static_cast<std::size_t>(i)]));
  }
  return peakIn(m, map, a.items[static_cast<std::size_t>(a.odd)]) / std::max(others, 1e-6f);
}

bool globalMaxInside(const SaliencyMaps& m, const cv::Mat& map, cv::Rect box) {
  cv::Point loc;
  cv::minMaxLoc(map, nullptr, nullptr, nullptr, &loc);
  const cv::Point2d p((loc.x + 0.5) * m.scaleX(), (loc.y + 0.5) * m.scaleY());
  const double margin = m.scaleX();  // one map cell
  return p.x >= box.x - margin && p.x <= box.br().x + margin && p.y >= box.y - margin && p.y <= box.br().y + margin;
}

Weights only(Channel c) {
  Weights w;
  for (int i = 0; i < kNumConspicuity; ++i) w[i] = 0.0;
  w.cm(c) = 3.0;
  return w;
}

SaliencyMaps run(const cv::Mat& img, const Weights& w = Weights{}) {
  SaliencyEngine engine;
  auto r = engine.compute(img, w);
  EXPECT_TRUE(r.ok());
  return std::move(r).value();
}

// Red and green of equal mean intensity, so that only the colour channel can tell them apart.
const cv::Scalar kRed(0, 0, 180), kGreen(0, 180, 0);

ItemArray colourArray() {
  return makeArray(cv::Scalar(40, 40, 40), [](cv::Mat& img, cv::Point c, bool odd) {
    return drawBar(img, c, true, odd ? kRed : kGreen, 24);
  });
}

}  // namespace

TEST(SaliencyPopOut, RedBarAmongGreenBarsByColourAlone) {
  const ItemArray a = colourArray();
  const SaliencyMaps m = run(a.image, only(Channel::Colour));
  EXPECT_TRUE(globalMaxInside(m, m.saliency, a.items[static_cast<std::size_t>(a.odd)]));
  // Colour contrast is relative to the surround (|RG_c - RG_s|), so a colour singleton's lead
  // grows with the display's density; on this one it is about 1.4.
  EXPECT_GT(popOutRatio(m, a, m.saliency), 1.3);
  // Bottom-up with all channels the colour singleton still wins.
  const SaliencyMaps all = run(a.image);
  EXPECT_TRUE(globalMaxInside(all, all.saliency, a.items[static_cast<std::size_t>(a.odd)]));
}

TEST(SaliencyPopOut, BrightItemAmongDimOnesByIntensityAlone) {
  const ItemArray a = makeArray(cv::Scalar(20, 20, 20), [](cv::Mat& img, cv::Point c, bool odd) {
    const cv::Rect r(c - cv::Point(12, 12), cv::Size(24, 24));
    cv::rectangle(img, r, odd ? cv::Scalar(230, 230, 230) : cv::Scalar(100, 100, 100), cv::FILLED);
    return r;
  });
  const SaliencyMaps m = run(a.image, only(Channel::Intensity));
  EXPECT_TRUE(globalMaxInside(m, m.saliency, a.items[static_cast<std::size_t>(a.odd)]));
  EXPECT_GT(popOutRatio(m, a, m.saliency), 1.5);
}

TEST(SaliencyPopOut, VerticalBarAmongHorizontalOnesByOrientationAlone) {
  const ItemArray a = makeArray(cv::Scalar(0, 0, 0), [](cv::Mat& img, cv::Point c, bool odd) {
    return drawBar(img, c, odd, cv::Scalar(255, 255, 255));
  });
  const SaliencyMaps m = run(a.image, only(Channel::Orientation));
  EXPECT_TRUE(globalMaxInside(m, m.saliency, a.items[static_cast<std::size_t>(a.odd)]));
  EXPECT_GT(popOutRatio(m, a, m.saliency), 1.5);
  // The 90-degree feature maps carry it: the 0-degree ones do not single it out.
  cv::Mat o90 = m.feature[fmIndex(Feature::O90, 0) - kNumConspicuity];
  cv::Mat o0 = m.feature[fmIndex(Feature::O0, 0) - kNumConspicuity];
  EXPECT_GT(popOutRatio(m, a, o90), 1.5);
  EXPECT_LT(popOutRatio(m, a, o0), 1.2);
}

TEST(SaliencyPopOut, FortyFiveDegreeBarAmongOneThirtyFive) {
  const ItemArray a = makeArray(cv::Scalar(0, 0, 0), [](cv::Mat& img, cv::Point c, bool odd) {
    // odd: rising to the right (45 degrees); others falling (135 degrees). y grows downwards.
    const cv::Point d = odd ? cv::Point(13, -13) : cv::Point(13, 13);
    cv::line(img, c - d, c + d, cv::Scalar(255, 255, 255), 7);
    return cv::Rect(c - cv::Point(14, 14), cv::Size(28, 28));
  });
  const SaliencyMaps m = run(a.image, only(Channel::Orientation));
  EXPECT_TRUE(globalMaxInside(m, m.saliency, a.items[static_cast<std::size_t>(a.odd)]));
  EXPECT_GT(popOutRatio(m, a, m.saliency), 1.5);
  cv::Mat o45 = m.feature[fmIndex(Feature::O45, 0) - kNumConspicuity];
  cv::Mat o135 = m.feature[fmIndex(Feature::O135, 0) - kNumConspicuity];
  EXPECT_GT(popOutRatio(m, a, o45), 1.3);
  EXPECT_LT(popOutRatio(m, a, o135), 1.0);  // the 135-degree maps see the odd one as a gap
}

TEST(SaliencyPopOut, ZeroingAChannelRemovesItsPopOut) {
  const ItemArray a = colourArray();
  Weights no_colour;
  no_colour.cm(Channel::Intensity) = 1.5;
  no_colour.cm(Channel::Colour) = 0.0;
  no_colour.cm(Channel::Orientation) = 1.5;
  const SaliencyMaps with = run(a.image);
  const SaliencyMaps without = run(a.image, no_colour);
  EXPECT_GT(popOutRatio(with, a, with.saliency), 1.2);
  EXPECT_LT(popOutRatio(without, a, without.saliency), 1.05);
  // The same by zeroing the colour feature maps instead of the colour CM.
  Weights no_colour_fm;
  for (int k = 0; k < kScalesPerFeature; ++k) {
    no_colour_fm.fm(Feature::RG, k) = 0.0;
    no_colour_fm.fm(Feature::BY, k) = 0.0;
  }
  const SaliencyMaps without_fm = run(a.image, no_colour_fm);
  EXPECT_LT(popOutRatio(without_fm, a, without_fm.saliency), 1.05);
}

TEST(Saliency, UniformImageGivesFlatFiniteMap) {
  for (const cv::Scalar& colour : {cv::Scalar(0, 0, 0), cv::Scalar(128, 128, 128), cv::Scalar(10, 200, 30)}) {
    const SaliencyMaps m = run(cv::Mat(480, 640, CV_8UC3, colour));
    double mn = 0, mx = 0;
    cv::minMaxLoc(m.saliency, &mn, &mx);
    EXPECT_TRUE(cv::checkRange(m.saliency));
    EXPECT_LE(mx - mn, 1e-6);
    for (const auto& f : m.feature) EXPECT_TRUE(cv::checkRange(f));
    for (const auto& c : m.conspicuity) EXPECT_TRUE(cv::checkRange(c));
  }
}

TEST(Saliency, MapsHaveTheOutputLevelSize) {
  const SaliencyMaps m = run(cv::Mat(480, 640, CV_8UC3, cv::Scalar(1, 2, 3)));
  EXPECT_EQ(m.mapSize(), cv::Size(40, 30));
  for (const auto& f : m.feature) EXPECT_EQ(f.size(), cv::Size(40, 30));
  EXPECT_DOUBLE_EQ(m.scaleX(), 16.0);
  EXPECT_EQ(m.input_size, cv::Size(640, 480));
}

TEST(Saliency, BadInputIsAnErrorValue) {
  SaliencyEngine engine;
  auto empty = engine.compute(cv::Mat());
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.error(), SaliencyError::Empty);
  auto grey = engine.compute(cv::Mat(480, 640, CV_8UC1, cv::Scalar(3)));
  ASSERT_FALSE(grey.ok());
  EXPECT_EQ(grey.error(), SaliencyError::WrongType);
  auto floats = engine.compute(cv::Mat(480, 640, CV_32FC3, cv::Scalar(3)));
  EXPECT_EQ(floats.error(), SaliencyError::WrongType);
  auto small = engine.compute(cv::Mat(47, 64, CV_8UC3, cv::Scalar(3)));
  ASSERT_FALSE(small.ok());
  EXPECT_EQ(small.error(), SaliencyError::TooSmall);
  EXPECT_NE(toString(SaliencyError::TooSmall).find("64x48"), std::string::npos);
  // The smallest allowed input, odd sizes and a non-continuous ROI all work.
  cv::Mat noise(48, 64, CV_8UC3);
  cv::randu(noise, 0, 255);
  auto tiny = engine.compute(noise);
  ASSERT_TRUE(tiny.ok());
  EXPECT_TRUE(cv::checkRange(tiny->saliency));
  cv::Mat big(301, 417, CV_8UC3);
  cv::randu(big, 0, 255);
  auto roi = engine.compute(big(cv::Rect(3, 5, 331, 257)));
  ASSERT_TRUE(roi.ok());
  EXPECT_TRUE(cv::checkRange(roi->saliency));
}

TEST(Saliency, RecombiningCachedMapsEqualsFullRecomputation) {
  const cv::Mat img = cv::imread(std::string(SACCADE_DATA_DIR) + "/stuff.jpg", cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  Weights w;
  w.cm(Channel::Intensity) = 0.5;
  w.cm(Channel::Colour) = 2.0;
  w.cm(Channel::Orientation) = 0.5;
  for (int i = kNumConspicuity; i < kNumWeights; ++i) w[i] = 0.2 + 0.05 * (i % 7);
  w.enforceGroupSums();
  ASSERT_TRUE(w.satisfiesGroupSums());

  SaliencyEngine engine;
  SaliencyMaps cached;
  ASSERT_TRUE(engine.compute(img, Weights{}, cached));
  const cv::Mat bottom_up = cached.saliency.clone();
  recombine(cached, w);
  SaliencyMaps full;
  ASSERT_TRUE(engine.compute(img, w, full));
  EXPECT_LE(cv::norm(cached.saliency, full.saliency, cv::NORM_INF), 1e-6);
  for (int c = 0; c < kNumConspicuity; ++c) EXPECT_LE(cv::norm(cached.conspicuity[c], full.conspicuity[c], cv::NORM_INF), 1e-6);
  EXPECT_EQ(cached.weights, w);
  EXPECT_GT(cv::norm(bottom_up, full.saliency, cv::NORM_INF), 1e-3);  // the weights did change the map
}

TEST(Saliency, EngineReuseGivesIdenticalResults) {
  const cv::Mat img = cv::imread(std::string(SACCADE_DATA_DIR) + "/stuff.jpg", cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  SaliencyEngine engine;
  SaliencyMaps a, b;
  ASSERT_TRUE(engine.compute(img, Weights{}, a));
  const cv::Mat first = a.saliency.clone();
  cv::Mat other(480, 640, CV_8UC3);
  cv::randu(other, 0, 255);
  ASSERT_TRUE(engine.compute(other, Weights{}, b));
  ASSERT_TRUE(engine.compute(img, Weights{}, a));
  EXPECT_EQ(cv::norm(first, a.saliency, cv::NORM_INF), 0.0);
}
