// Configuration: validation names the field; YAML parsing; strategy names.
#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>

#include "attention/config.h"
#include "attention/params.h"
#include "attention/strategy.h"

using namespace saccade::attention;

namespace {

// Expects validation to fail with a message that contains every fragment.
void expectRejected(const AttentionParams& p, std::initializer_list<const char*> fragments) {
  const auto err = p.validate();
  ASSERT_TRUE(err.has_value()) << "accepted";
  for (const char* f : fragments) EXPECT_NE(err->find(f), std::string::npos) << *err << " lacks " << f;
}

}  // namespace

TEST(AttentionParams, DefaultsAreValid) { EXPECT_FALSE(AttentionParams{}.validate().has_value()); }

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

TEST(AttentionConfig, ParsesEveryKey) {
  const auto r = parseAttentionParamsText(R"(
strategy: B1T1K1D
bands: [[220, 255], [120, 220]]
min_region_px: 100
max_candidates: 3
inhibition_radius: 2
distractor_noise_scale: 8
kalman:
  q: 0.05
  r: 4
  p0: {cm: 2, fm_o: 0.5}
)");
  ASSERT_TRUE(r.ok()) << r.error();
  const AttentionParams& p = r.value();
  EXPECT_EQ(p.strategy, Strategy::B1T1K1D);
  ASSERT_EQ(p.bands.size(), 2u);
  EXPECT_EQ(p.bands[1].tmin, 120);
  EXPECT_EQ(p.bands[1].tmax, 220);
  EXPECT_EQ(p.min_region_px, 100);
  EXPECT_EQ(p.max_candidates, 3);
  EXPECT_EQ(p.inhibition_radius, 2);
  EXPECT_EQ(p.distractor_noise_scale, 8);
  EXPECT_EQ(p.kalman.q[3], 0.05);
  EXPECT_DOUBLE_EQ(p.kalman.r[0], 4.0 / 9);
  EXPECT_DOUBLE_EQ(p.kalman.r[3], 4.0 / 576);
  EXPECT_EQ(p.kalman.p0[0], 2);
  EXPECT_EQ(p.kalman.p0[1], 1);  // default kept
  EXPECT_EQ(p.kalman.p0[3], 0.5);
}

TEST(AttentionConfig, KalmanSectionAlone) {
  const YAML::Node node = YAML::Load("{q: 0.1, r: {cm: 9, fm_o: 576}, p0: 2}");
  const auto r = parseKalmanParams(node);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r.value().q[2], 0.1);
  EXPECT_DOUBLE_EQ(r.value().r[0], 1.0);          // 9 / 3^2
  EXPECT_DOUBLE_EQ(r.value().r[1], 1.0 / 36);     // default kept
  EXPECT_DOUBLE_EQ(r.value().r[3], 1.0);          // 576 / 24^2
  EXPECT_EQ(r.value().p0[1], 2);
  const auto bad = parseKalmanParams(YAML::Load("{q: {fm_i: -1}}"));
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("kalman.q.fm_i"), std::string::npos) << bad.error();
}

TEST(AttentionConfig, EmptySectionGivesDefaults) {
  const auto r = parseAttentionParamsText("");
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r.value().bands.size(), AttentionParams{}.bands.size());
}

TEST(AttentionConfig, ErrorsNameTheField) {
  struct Case {
    const char* yaml;
    const char* field;
  };
  const Case cases[] = {
      {"bands: []", "attention.bands"},
      {"bands: [[200, 150]]", "attention.bands[0]"},
      {"bands: [[200, 255], [150, 210]]", "attention.bands[1]"},
      {"bands: [[200, 255], [150]]", "attention.bands[1]"},
      {"bands: [[200, high]]", "attention.bands[0].tmax"},
      {"kalman: {q: -1}", "attention.kalman.q.cm"},
      {"kalman: {r: {fm_i: -0.5}}", "attention.kalman.r.fm_i"},
      {"kalman: {r: -1}", "attention.kalman.r.cm"},
      {"kalman: {r: 0}", "attention.kalman.r.cm"},
      {"kalman: {p0: {fm_o: -3}}", "attention.kalman.p0.fm_o"},
      {"kalman: {r: {fm_x: 1}}", "attention.kalman.r.fm_x"},
      {"kalman: {qq: 1}", "attention.kalman.qq"},
      {"strategy: B9", "attention.strategy"},
      {"max_candidates: many", "attention.max_candidates"},
      {"bandz: []", "attention.bandz"},
      {"bands: [[200, 255]", "attention"},
  };
  for (const Case& c : cases) {
    const auto r = parseAttentionParamsText(c.yaml);
    ASSERT_FALSE(r.ok()) << c.yaml;
    EXPECT_NE(r.error().find(c.field), std::string::npos) << c.yaml << " -> " << r.error();
  }
}
