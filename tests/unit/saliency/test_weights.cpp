#include <cmath>

#include <gtest/gtest.h>

#include "saliency/weights.h"

using namespace saccade::saliency;

TEST(Weights, NamesFollowEquationOne) {
  EXPECT_EQ(Weights::name(0), "CM-I");
  EXPECT_EQ(Weights::name(1), "CM-C");
  EXPECT_EQ(Weights::name(2), "CM-O");
  EXPECT_EQ(Weights::name(3), "FM-I[2-5]");
  EXPECT_EQ(Weights::name(4), "FM-I[2-6]");
  EXPECT_EQ(Weights::name(5), "FM-I[3-6]");
  EXPECT_EQ(Weights::name(8), "FM-I[4-8]");
  EXPECT_EQ(Weights::name(9), "FM-RG[2-5]");
  EXPECT_EQ(Weights::name(15), "FM-BY[2-5]");
  EXPECT_EQ(Weights::name(21), "FM-O0[2-5]");
  EXPECT_EQ(Weights::name(44), "FM-O135[4-8]");
  for (int i = 0; i < kNumWeights; ++i) EXPECT_EQ(Weights::indexOf(Weights::name(i)), i);
  EXPECT_EQ(Weights::indexOf("FM-X[1-2]"), -1);
}

TEST(Weights, IndexHelpersAgreeWithGroups) {
  EXPECT_EQ(fmIndex(Feature::RG, 0), 9);
  EXPECT_EQ(fmIndex(Feature::O135, 5), 44);
  EXPECT_EQ(groupOf(fmIndex(Feature::BY, 5)), Group::FmC);
  EXPECT_EQ(groupOf(fmIndex(Feature::O0, 0)), Group::FmO);
  EXPECT_EQ(channelOf(Feature::BY), Channel::Colour);
  EXPECT_EQ(centreLevel(5), 4);
  EXPECT_EQ(surroundLevel(5), 8);
  EXPECT_EQ(surroundLevel(0), 5);
}

TEST(Weights, BottomUpSatisfiesEquationFour) {
  Weights w;
  EXPECT_TRUE(w.satisfiesGroupSums());
  EXPECT_DOUBLE_EQ(w.groupSum(Group::CM), 3.0);
  EXPECT_DOUBLE_EQ(w.groupSum(Group::FmI), 6.0);
  EXPECT_DOUBLE_EQ(w.groupSum(Group::FmC), 12.0);
  EXPECT_DOUBLE_EQ(w.groupSum(Group::FmO), 24.0);
}

TEST(Weights, EnforceGroupSumsRescalesAndClamps) {
  Weights w;
  w.cm(Channel::Intensity) = 2.0;
  w.cm(Channel::Colour) = 4.0;
  w.cm(Channel::Orientation) = -1.0;  // clamped to 0
  w.fm(Feature::I, 0) = 7.0;
  for (int k = 0; k < kScalesPerFeature; ++k) w.fm(Feature::BY, k) = 0.0;
  EXPECT_FALSE(w.satisfiesGroupSums());
  w.enforceGroupSums();
  EXPECT_TRUE(w.satisfiesGroupSums());
  EXPECT_DOUBLE_EQ(w.cm(Channel::Intensity), 1.0);
  EXPECT_DOUBLE_EQ(w.cm(Channel::Colour), 2.0);
  EXPECT_DOUBLE_EQ(w.cm(Channel::Orientation), 0.0);
  EXPECT_DOUBLE_EQ(w.fm(Feature::I, 0), 7.0 * 6.0 / 12.0);
  EXPECT_DOUBLE_EQ(w.fm(Feature::RG, 0), 2.0);  // RG keeps its share of the colour group
}

// Issue 18: a group of subnormal weights (1e-320) gave an infinite scale, then NaN, printed as
// null; a group summing past the largest double gave zeros. Both are reset to equal weights.
TEST(Weights, EnforceGroupSumsResetsGroupsWithNoUsableSum) {
  Weights w;
  for (int i = 0; i < kNumWeights; ++i) w[i] = 0.0;
  w.cm(Channel::Intensity) = 1e-320;
  for (int k = 0; k < kScalesPerFeature; ++k) w.fm(Feature::I, k) = 1e308;
  w.enforceGroupSums();
  EXPECT_TRUE(w.satisfiesGroupSums());
  for (int i = 0; i < kNumWeights; ++i) {
    EXPECT_TRUE(std::isfinite(w[i])) << Weights::name(i);
    EXPECT_GT(w[i], 0.0) << Weights::name(i);
  }
  EXPECT_DOUBLE_EQ(w.cm(Channel::Intensity), 1.0);
  EXPECT_DOUBLE_EQ(w.fm(Feature::I, 0), 1.0);
}
