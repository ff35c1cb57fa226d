// Contributions (eqs. 2, 3) and the one-shot update (eq. 5) on hand-built maps.
#include <gtest/gtest.h>

#include <vector>

#include <opencv2/core.hpp>

#include "attention/contributions.h"
#include "attention/object_map.h"
#include "attention/top_down.h"
#include "maps_fixture.h"

using namespace saccade::attention;
using namespace saccade::saliency;
using saccade::attention::test::mapAt;
using saccade::attention::test::zeroMaps;

namespace {

// The target region: map pixels x 2..3, y 2..3, i.e. input pixels [32, 64) x [32, 64).
const cv::Rect kRegion(2, 2, 2, 2);

// Sets map i to values (row-major over kRegion) inside the region, zero elsewhere.
void fill(SaliencyMaps& m, int i, std::initializer_list<float> four) {
  cv::Mat& map = mapAt(m, i);
  auto it = four.begin();
  for (int y = kRegion.y; y < kRegion.br().y; ++y)
    for (int x = kRegion.x; x < kRegion.br().x; ++x) map.at<float>(y, x) = *it++;
}

// CM-I mean 0.2, CM-C 0.6, CM-O 0.2; FM-I[k] mean 0.1 (k+1); RG[0] 0.5, BY[2] 1.5; orientation 0.
// Outside the region every map is 9 so that any leak shows.
SaliencyMaps handMaps() {
  SaliencyMaps m = zeroMaps();
  for (int i = 0; i < kNumWeights; ++i) mapAt(m, i).setTo(9.f);
  for (int i = 0; i < kNumWeights; ++i) fill(m, i, {0, 0, 0, 0});
  fill(m, cmIndex(Channel::Intensity), {0.1f, 0.3f, 0.2f, 0.2f});
  fill(m, cmIndex(Channel::Colour), {0.6f, 0.6f, 0.4f, 0.8f});
  fill(m, cmIndex(Channel::Orientation), {0.2f, 0.2f, 0.2f, 0.2f});
  for (int k = 0; k < 6; ++k) {
    const float v = 0.1f * static_cast<float>(k + 1);
    fill(m, fmIndex(Feature::I, k), {v - 0.05f, v + 0.05f, v, v});
  }
  fill(m, fmIndex(Feature::RG, 0), {0.5f, 0.5f, 0.5f, 0.5f});
  fill(m, fmIndex(Feature::BY, 2), {1.0f, 2.0f, 1.5f, 1.5f});
  return m;
}

void expectHandNumbers(const Contributions& k) {
  // Eq. 2 on the CMs: V = (0.2, 0.6, 0.2), sum 1.0.
  EXPECT_NEAR(k.v[0], 0.2, 1e-6);
  EXPECT_NEAR(k.v[1], 0.6, 1e-6);
  EXPECT_NEAR(k.c[0], 0.2, 1e-6);
  EXPECT_NEAR(k.c[1], 0.6, 1e-6);
  EXPECT_NEAR(k.c[2], 0.2, 1e-6);
  // Eq. 3 on FM-I: V_k = 0.1 (k+1), sum 2.1, c_k = (k+1) / 21.
  for (int j = 0; j < 6; ++j) EXPECT_NEAR(k.c[static_cast<std::size_t>(fmIndex(Feature::I, j))], (j + 1) / 21.0, 1e-6);
  // FM-C (RG and BY together, eq. 4's group): V = 0.5 and 1.5, c = 0.25 and 0.75.
  EXPECT_NEAR(k.c[static_cast<std::size_t>(fmIndex(Feature::RG, 0))], 0.25, 1e-6);
  EXPECT_NEAR(k.c[static_cast<std::size_t>(fmIndex(Feature::BY, 2))], 0.75, 1e-6);
  EXPECT_NEAR(k.c[static_cast<std::size_t>(fmIndex(Feature::RG, 1))], 0.0, 1e-9);
  // FM-O: all V zero, no evidence: c = 1/24.
  EXPECT_FALSE(k.informative[3]);
  EXPECT_TRUE(k.informative[0] && k.informative[1] && k.informative[2]);
  for (int i = 21; i < 45; ++i) EXPECT_DOUBLE_EQ(k.c[static_cast<std::size_t>(i)], 1.0 / 24);
}

}  // namespace

TEST(Contributions, InputMaskGivesHandComputedValues) {
  const SaliencyMaps m = handMaps();
  cv::Mat mask = cv::Mat::zeros(m.input_size, CV_8U);
  mask(cv::Rect(32, 32, 32, 32)).setTo(255);
  const auto r = contributionsFromMask(m, mask, CmMeasurement::AsGiven);
  ASSERT_TRUE(r.ok()) << toString(r.error());
  EXPECT_NEAR(r.value().coverage, 4.0, 1e-6);
  expectHandNumbers(r.value());
}

TEST(Contributions, PolygonGivesHandComputedValues) {
  const SaliencyMaps m = handMaps();
  // Pixel-centre coordinates: input pixels 32..63 span [31.5, 63.5].
  const std::vector<cv::Point2f> quad{{31.5f, 31.5f}, {63.5f, 31.5f}, {63.5f, 63.5f}, {31.5f, 63.5f}};
  const auto r = contributionsFromPolygon(m, quad, CmMeasurement::AsGiven);
  ASSERT_TRUE(r.ok()) << toString(r.error());
  EXPECT_NEAR(r.value().coverage, 4.0, 1e-6);
  expectHandNumbers(r.value());
}

TEST(Contributions, PartialMapPixelsCountByTheirShare) {
  SaliencyMaps m = zeroMaps();
  mapAt(m, 0).at<float>(2, 2) = 1.0f;
  mapAt(m, 0).at<float>(2, 3) = 4.0f;
  mapAt(m, 1).setTo(1.0f);
  // Covers map pixel (2,2) fully and the left half of (3,2): V = (1 + 0.5 * 4) / 1.5 = 2.
  const std::vector<cv::Point2f> quad{{31.5f, 31.5f}, {55.5f, 31.5f}, {55.5f, 47.5f}, {31.5f, 47.5f}};
  const auto r = contributionsFromPolygon(m, quad, CmMeasurement::AsGiven);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r.value().coverage, 1.5, 1e-6);
  EXPECT_NEAR(r.value().v[0], 2.0, 1e-6);
  EXPECT_NEAR(r.value().v[1], 1.0, 1e-6);
  // CM V = (2, 1, 0): c = (2/3, 1/3, 0).
  EXPECT_NEAR(r.value().c[0], 2.0 / 3, 1e-6);
  EXPECT_NEAR(r.value().c[1], 1.0 / 3, 1e-6);
  // The same region as an input mask (input pixels x 32..55, y 32..47).
  cv::Mat mask = cv::Mat::zeros(m.input_size, CV_8U);
  mask(cv::Rect(32, 32, 24, 16)).setTo(1);
  const auto rm = contributionsFromMask(m, mask, CmMeasurement::AsGiven);
  ASSERT_TRUE(rm.ok());
  EXPECT_NEAR(rm.value().v[0], 2.0, 1e-6);
}

TEST(Contributions, CandidateRegion) {
  const SaliencyMaps m = handMaps();
  Candidate c;
  c.mask = cv::Mat::zeros(m.saliency.size(), CV_8U);
  c.mask(kRegion).setTo(255);
  const auto r = contributionsFromCandidate(m, c, CmMeasurement::AsGiven);
  ASSERT_TRUE(r.ok());
  expectHandNumbers(r.value());
}

TEST(Contributions, TriangleCoverageIsItsArea) {
  SaliencyMaps m = zeroMaps();
  mapAt(m, 1).setTo(1.0f);
  // A right triangle with legs of 2 map pixels (32 input pixels): area 2 map pixels; the four
  // scan lines per row make the diagonal exact here because it crosses each line's pixels linearly.
  const std::vector<cv::Point2f> tri{{31.5f, 31.5f}, {63.5f, 31.5f}, {31.5f, 63.5f}};
  const auto r = contributionsFromPolygon(m, tri, CmMeasurement::AsGiven);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r.value().coverage, 2.0, 1e-6);
}

TEST(Contributions, CmsAreReadAfterTuningTheFeatureWeights) {
  // FM-I[0] is 1 at the target pixel (2, 2) and at a distractor pixel (7, 6); RG[0] is 1 at the
  // target, BY[0] at another distractor (7, 5). The CMs given are all zero (bottom-up they would
  // not matter: only the FMs are read for the tuned CMs).
  SaliencyMaps m = zeroMaps();
  mapAt(m, fmIndex(Feature::I, 0)).at<float>(2, 2) = 1.0f;
  mapAt(m, fmIndex(Feature::I, 0)).at<float>(6, 7) = 1.0f;
  mapAt(m, fmIndex(Feature::RG, 0)).at<float>(2, 2) = 1.0f;
  mapAt(m, fmIndex(Feature::BY, 0)).at<float>(5, 7) = 1.0f;
  Candidate c;
  c.mask = cv::Mat::zeros(m.saliency.size(), CV_8U);
  c.mask.at<unsigned char>(2, 2) = 255;
  // As given: the CMs are zero, so eq. 2 has no evidence and c_CM = 1/3.
  const auto given = contributionsFromCandidate(m, c, CmMeasurement::AsGiven);
  ASSERT_TRUE(given.ok());
  EXPECT_FALSE(given.value().informative[0]);
  EXPECT_DOUBLE_EQ(given.value().c[1], 1.0 / 3);
  // Tuned: eq. 5 gives w_FM-I[0] = 6 (others 0), w_RG[0] = 12 (others 0), w_FM-O = 1. Then
  // CM-I = N(6 FM-I[0]) has two equal peaks, so N(.) multiplies it by (1 - 1)^2 = 0;
  // CM-C = N(12 RG[0]) has one peak: 1 at the target; CM-O = 0. V_CM = (0, 1, 0).
  const auto tuned = contributionsFromCandidate(m, c);
  ASSERT_TRUE(tuned.ok());
  const Contributions& k = tuned.value();
  EXPECT_NEAR(k.v[0], 0.0, 1e-6);
  EXPECT_NEAR(k.v[1], 1.0, 1e-6);
  EXPECT_NEAR(k.v[2], 0.0, 1e-6);
  EXPECT_NEAR(k.c[1], 1.0, 1e-6);
  EXPECT_NEAR(k.c[static_cast<std::size_t>(fmIndex(Feature::RG, 0))], 1.0, 1e-6);
  EXPECT_NEAR(k.c[static_cast<std::size_t>(fmIndex(Feature::I, 0))], 1.0, 1e-6);
  const Weights w = oneShotWeights(k);
  EXPECT_NEAR(w.cm(Channel::Colour), 3.0, 1e-6);
  // The caller's maps are untouched.
  EXPECT_EQ(cv::countNonZero(m.conspicuity[1]), 0);
}

TEST(Contributions, BadRegionsAreErrors) {
  const SaliencyMaps m = handMaps();
  const std::vector<cv::Point2f> two{{0, 0}, {10, 10}};
  EXPECT_EQ(contributionsFromPolygon(m, two).error(), RegionError::TooFewPoints);
  const std::vector<cv::Point2f> outside{{1000, 1000}, {1100, 1000}, {1100, 1100}};
  EXPECT_EQ(contributionsFromPolygon(m, outside).error(), RegionError::Empty);
  const std::vector<cv::Point2f> nan{{NAN, 0}, {10, 0}, {10, 10}};
  EXPECT_EQ(contributionsFromPolygon(m, nan).error(), RegionError::Empty);
  EXPECT_EQ(contributionsFromMask(m, cv::Mat::zeros(10, 10, CV_8U)).error(), RegionError::WrongMask);
  EXPECT_EQ(contributionsFromMask(m, cv::Mat::zeros(m.input_size, CV_8U)).error(), RegionError::Empty);
  EXPECT_EQ(contributionsFromMask(SaliencyMaps{}, cv::Mat::zeros(m.input_size, CV_8U)).error(), RegionError::NoMaps);
}

TEST(OneShot, EquationFiveValues) {
  SaliencyMaps m = handMaps();
  cv::Mat mask = cv::Mat::zeros(m.input_size, CV_8U);
  mask(cv::Rect(32, 32, 32, 32)).setTo(255);
  const auto k = contributionsFromMask(m, mask, CmMeasurement::AsGiven);
  ASSERT_TRUE(k.ok());
  const Weights w = oneShotWeights(k.value());
  // w_CM = 3c = (0.6, 1.8, 0.6).
  EXPECT_NEAR(w.cm(Channel::Intensity), 0.6, 1e-6);
  EXPECT_NEAR(w.cm(Channel::Colour), 1.8, 1e-6);
  EXPECT_NEAR(w.cm(Channel::Orientation), 0.6, 1e-6);
  // w_FM-I = 6c = 6 (k+1) / 21.
  for (int j = 0; j < 6; ++j) EXPECT_NEAR(w.fm(Feature::I, j), 6.0 * (j + 1) / 21.0, 1e-6);
  // w_FM-C = 12c: 3 and 9.
  EXPECT_NEAR(w.fm(Feature::RG, 0), 3.0, 1e-6);
  EXPECT_NEAR(w.fm(Feature::BY, 2), 9.0, 1e-6);
  EXPECT_NEAR(w.fm(Feature::BY, 0), 0.0, 1e-9);
  // w_FM-O = 24 / 24 = 1 (no evidence).
  for (int j = 0; j < 6; ++j) EXPECT_DOUBLE_EQ(w.fm(Feature::O90, j), 1.0);
  EXPECT_TRUE(w.satisfiesGroupSums(1e-12));
}
