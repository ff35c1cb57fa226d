// Attention parameters: validation names the field; strategy names. (The YAML sections are
// parsed by the daemon's configuration loader: tests/unit/daemon/test_config_params.cpp.)
#include <gtest/gtest.h>

#include "attention/params.h"
#include "attention/strategy.h"

using namespace saccade::attention;

namespace {

// Expects validation to fail with a message that contains every fragment.
void expectRejected(const AttentionParams& p, std::initializer_list<const char*> fragments) {
  const saccade::Status valid = p.validate();
  ASSERT_FALSE(valid.ok()) << "accepted";
  EXPECT_EQ(valid.error().code, saccade::ErrorCode::InvalidArgument);
  const std::string& err = valid.error().message;
  for (const char* f : fragments) EXPECT_NE(err.find(f), std::string::npos) << err << " lacks " << f;
}

}  // namespace

TEST(AttentionParams, DefaultsAreValid) { EXPECT_TRUE(AttentionParams{}.validate().ok()); }

TEST(AttentionParams, EmptyBandListIsRejected) {
  AttentionParams p;
  p.bands.clear();
  expectRejected(p, {"attention.bands", "empty"});
}

TEST(AttentionParams, TminAboveTmaxIsRejected) {
  AttentionParams p;
  p.bands = {{200, 255}, {210, 150}};
  expectRejected(p, {"attention.bands[1]", "tmin 210 > tmax 150"});
}

TEST(AttentionParams, OverlappingBandsAreRejected) {
  AttentionParams p;
  p.bands = {{200, 255}, {150, 220}};
  expectRejected(p, {"attention.bands[1]", "overlaps bands[0]"});
}

TEST(AttentionParams, AscendingBandsAreRejected) {
  AttentionParams p;
  p.bands = {{100, 150}, {150, 200}};
  expectRejected(p, {"attention.bands[1]", "not descending"});
}

TEST(AttentionParams, BandOutsideRangeIsRejected) {
  AttentionParams p;
  p.bands = {{200, 300}};
  expectRejected(p, {"attention.bands[0].tmax", "outside 0..255"});
  p.bands = {{-5, 100}};
  expectRejected(p, {"attention.bands[0].tmin"});
}

TEST(AttentionParams, NegativeNoiseIsRejected) {
  AttentionParams p;
  p.kalman.q[2] = -0.1;
  expectRejected(p, {"attention.kalman.q.fm_c", "negative"});
  p = {};
  p.kalman.r[0] = -1;
  expectRejected(p, {"attention.kalman.r.cm", "negative"});
  p = {};
  p.kalman.r[3] = 0;
  expectRejected(p, {"attention.kalman.r.fm_o"});
  p = {};
  p.kalman.p0[1] = -2;
  expectRejected(p, {"attention.kalman.p0.fm_i"});
}

TEST(AttentionParams, OtherFieldsAreChecked) {
  AttentionParams p;
  p.max_candidates = 0;
  expectRejected(p, {"attention.max_candidates"});
  p = {};
  p.min_region_px = -1;
  expectRejected(p, {"attention.min_region_px"});
  p = {};
  p.inhibition_radius = -1;
  expectRejected(p, {"attention.inhibition_radius"});
  p = {};
  p.distractor_noise_scale = 0.5;
  expectRejected(p, {"attention.distractor_noise_scale"});
}

TEST(Strategy, NamesRoundTripAndDefaultIsTbb) {
  for (Strategy s : {Strategy::B0T0K0, Strategy::B1T0K0, Strategy::B1T1K0, Strategy::B1T1K1, Strategy::B1T1K1D}) {
    const auto parsed = parseStrategy(toString(s));
    ASSERT_TRUE(parsed.has_value());
    EXPECT_EQ(*parsed, s);
  }
  EXPECT_EQ(parseStrategy("b1t1k1d"), Strategy::B1T1K1D);
  EXPECT_FALSE(parseStrategy("B1T1K2").has_value());
  EXPECT_FALSE(parseStrategy("").has_value());
  EXPECT_EQ(kDefaultStrategy, Strategy::B1T1K1);
  EXPECT_EQ(AttentionParams{}.strategy, Strategy::B1T1K1);
  EXPECT_FALSE(usesSaliency(Strategy::B0T0K0));
  EXPECT_FALSE(usesTopDown(Strategy::B1T0K0));
  EXPECT_TRUE(usesTopDown(Strategy::B1T1K0));
  EXPECT_FALSE(usesKalman(Strategy::B1T1K0));
  EXPECT_TRUE(usesKalman(Strategy::B1T1K1D));
  EXPECT_TRUE(learnsFromDistractors(Strategy::B1T1K1D));
  EXPECT_FALSE(learnsFromDistractors(Strategy::B1T1K1));
}
