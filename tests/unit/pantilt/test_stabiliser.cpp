// Stabilisation: the configured wait, the optional early end on steady frames, never later.
#include <gtest/gtest.h>

#include <vector>

#include "pantilt/stabiliser.h"

namespace saccade::pantilt {
namespace {

struct Frame {
  std::vector<uint8_t> px;
  int w, h;
  GrayView view() const { return {px.data(), w, h, static_cast<size_t>(w)}; }
};

// A horizontal ramp shifted by `shift` pixels: a moving (shift changes) or still scene.
Frame ramp(int shift, int w = 64, int h = 48) {
  Frame f{std::vector<uint8_t>(static_cast<size_t>(w * h)), w, h};
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) f.px[static_cast<size_t>(y * w + x)] = static_cast<uint8_t>(((x + shift) * 4) & 0xFF);
  }
  return f;
}

TEST(MeanAbsDifference, ZeroForEqualOneForInverse) {
  const Frame a = ramp(0);
  EXPECT_DOUBLE_EQ(meanAbsDifference(a.view(), a.view()), 0.0);
  Frame black{std::vector<uint8_t>(100, 0), 10, 10}, white{std::vector<uint8_t>(100, 255), 10, 10};
  EXPECT_DOUBLE_EQ(meanAbsDifference(black.view(), white.view()), 1.0);
  EXPECT_DOUBLE_EQ(meanAbsDifference(black.view(), white.view(), 3), 1.0);
  EXPECT_EQ(meanAbsDifference(a.view(), black.view()), -1.0);  // sizes differ
  EXPECT_EQ(meanAbsDifference(GrayView{}, GrayView{}), -1.0);
}

TEST(MeanAbsDifference, HonoursStride) {
  // A 4x2 image inside rows of 8 bytes: the padding must not count.
  std::vector<uint8_t> a(16, 9), b(16, 200);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x) a[static_cast<size_t>(y * 8 + x)] = b[static_cast<size_t>(y * 8 + x)] = 7;
  EXPECT_DOUBLE_EQ(meanAbsDifference({a.data(), 4, 2, 8}, {b.data(), 4, 2, 8}), 0.0);
}

TEST(Stabiliser, WaitsTheConfiguredTimeByDefault) {
  Stabiliser s;  // 1.0 s, no early exit
  s.start(5.0);
  const Frame f = ramp(0);
  for (double t = 5.0; t < 5.99; t += 0.033) EXPECT_EQ(s.feed(f.view(), t), Stabiliser::Outcome::Waiting);
  EXPECT_EQ(s.poll(5.999), Stabiliser::Outcome::Waiting);
  EXPECT_EQ(s.poll(6.0), Stabiliser::Outcome::TimeUp);
  EXPECT_DOUBLE_EQ(*s.endedAt(), 6.0);
}

TEST(Stabiliser, EndsEarlyOnceFramesAreSteady) {
  StabilisationConfig c;
  c.early_exit = true;
  c.diff_threshold = 0.01;
  c.steady_pairs = 2;
  Stabiliser s(c);
  s.start(0.0);
  // Ringing for 0.2 s (the image shifts each frame), then still.
  double t = 0.0;
  int shift = 0;
  for (; t < 0.2; t += 0.04) {
    EXPECT_EQ(s.feed(ramp(shift++).view(), t), Stabiliser::Outcome::Waiting);
  }
  EXPECT_GT(s.lastDifference(), 0.01);
  const Frame still = ramp(shift);
  EXPECT_EQ(s.feed(still.view(), t), Stabiliser::Outcome::Waiting);           // still differs from the last moving one
  EXPECT_EQ(s.feed(still.view(), t + 0.04), Stabiliser::Outcome::Waiting);    // 1 steady pair
  EXPECT_EQ(s.feed(still.view(), t + 0.08), Stabiliser::Outcome::Steady);     // 2 steady pairs
  EXPECT_DOUBLE_EQ(*s.endedAt(), t + 0.08);
  EXPECT_LT(*s.endedAt(), 1.0);
  EXPECT_EQ(s.lastDifference(), 0.0);
}

TEST(Stabiliser, NeverLaterThanTheBoundEvenIfNeverSteady) {
  StabilisationConfig c;
  c.early_exit = true;
  c.max_wait_s = 0.5;
  Stabiliser s(c);
  s.start(1.0);
  int shift = 0;
  Stabiliser::Outcome o = Stabiliser::Outcome::Waiting;
  double t = 1.0;
  for (; o == Stabiliser::Outcome::Waiting && t < 3.0; t += 0.03) o = s.feed(ramp(shift += 3).view(), t);
  EXPECT_EQ(o, Stabiliser::Outcome::TimeUp);
  EXPECT_DOUBLE_EQ(*s.endedAt(), 1.5);  // the bound, not the time of the frame that noticed
  EXPECT_LE(t, 1.5 + 0.031 + 0.03);
}

TEST(Stabiliser, MinimumWaitAndFramesBeforeStartAreIgnored) {
  StabilisationConfig c;
  c.early_exit = true;
  c.min_wait_s = 0.3;
  c.steady_pairs = 1;
  Stabiliser s(c);
  s.start(2.0);
  const Frame f = ramp(0);
  EXPECT_EQ(s.feed(ramp(9).view(), 1.9), Stabiliser::Outcome::Waiting);  // grabbed while moving
  EXPECT_EQ(s.framesCompared(), 0);
  EXPECT_EQ(s.feed(f.view(), 2.0), Stabiliser::Outcome::Waiting);
  EXPECT_EQ(s.feed(f.view(), 2.1), Stabiliser::Outcome::Waiting);  // steady, but before min_wait
  EXPECT_EQ(s.feed(f.view(), 2.31), Stabiliser::Outcome::Steady);
}

TEST(Stabiliser, RestartDropsTheOldWait) {
  StabilisationConfig c;
  c.early_exit = true;
  c.steady_pairs = 1;
  Stabiliser s(c);
  s.start(0.0);
  const Frame f = ramp(0);
  s.feed(f.view(), 0.1);
  EXPECT_EQ(s.feed(f.view(), 0.2), Stabiliser::Outcome::Steady);
  s.start(1.0);  // the next saccade
  EXPECT_EQ(s.outcome(), Stabiliser::Outcome::Waiting);
  EXPECT_EQ(s.feed(f.view(), 1.1), Stabiliser::Outcome::Waiting);  // needs a new pair
  EXPECT_EQ(s.feed(f.view(), 1.2), Stabiliser::Outcome::Steady);
}

TEST(Stabiliser, WithoutEarlyExitSteadyFramesDoNotEndIt) {
  Stabiliser s(StabilisationConfig{0.4, false});
  s.start(0.0);
  const Frame f = ramp(0);
  for (double t = 0; t < 0.39; t += 0.05) EXPECT_EQ(s.feed(f.view(), t), Stabiliser::Outcome::Waiting);
  EXPECT_EQ(s.feed(f.view(), 0.4), Stabiliser::Outcome::TimeUp);
}

}  // namespace
}  // namespace saccade::pantilt
