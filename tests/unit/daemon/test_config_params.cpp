// The configuration parses into the core's own parameter structs (issue 15): what a key sets is
// the field the algorithm reads, with the core's defaults when it is left out, and the core's
// own validation applied. The attention: and kalman: sections had a second parser in
// core/attention (config.cpp), used only by its tests; these are its cases, through the one loader.
#include <string>

#include <gtest/gtest.h>

#include "config/config.h"
#include "config/config_json.h"

namespace saccade::daemon {
namespace {

Config parse(const std::string& body) { return parseConfig("sim:\n  scene: s.yaml\n" + body, "test.yaml", "."); }

// The loader's message for body; fails the test when it is accepted.
std::string refusal(const std::string& body) {
  try {
    parse(body);
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "accepted:\n" << body;
  return "";
}

TEST(ConfigParams, LeftOutKeysAreTheCoresDefaults) {
  const Config c = parse("");
  const search::SearchParams core;
  EXPECT_EQ(c.search.params.evidence_min, core.evidence_min);
  EXPECT_EQ(c.search.params.coverage.target_fraction, core.coverage.target_fraction);
  EXPECT_EQ(c.search.params.attention.bands.size(), core.attention.bands.size());
  EXPECT_EQ(c.search.params.attention.kalman.r, core.attention.kalman.r);
  EXPECT_EQ(c.verify.params.min_inliers, verify::VerifierParams{}.min_inliers);
  EXPECT_EQ(c.verify.params.work_long_side, verify::VerifierParams{}.work_long_side);
  EXPECT_EQ(c.saliency.output_level, saliency::SaliencyParams{}.output_level);
  EXPECT_EQ(c.search.params.max_fixations, 1000);  // the daemon's budget (the core's 0 is unlimited)
}

TEST(ConfigParams, EveryKeyLandsInTheCoreField) {
  const Config c = parse(R"(
saliency: {output_level: 3, orientation_cm: joint}
attention:
  bands: [[220, 255], [120, 220]]
  min_region_px: 100
  max_candidates: 3
  lower_bands: false
  inhibition_radius: 2
  distractor_noise_scale: 8
kalman:
  q: 0.05
  r: 4
  p0: {cm: 2, fm_o: 0.5}
verify: {min_inliers: 20, max_features: 900, ransac_px: 2.5, max_attempts: 7, early_negative_matches: 8}
search: {contribution_region: candidate_box, contribution_cms: measured, coverage_min_new: 0.2, max_fixations: 50}
ptu: {stabilisation_s: 0.5}
)");
  EXPECT_EQ(c.saliency.output_level, 3);
  EXPECT_TRUE(c.saliency.joint_orientation);
  const attention::AttentionParams& a = c.search.params.attention;
  ASSERT_EQ(a.bands.size(), 2u);
  EXPECT_EQ(a.bands[1].tmin, 120);
  EXPECT_EQ(a.bands[1].tmax, 220);
  EXPECT_EQ(a.min_region_px, 100);
  EXPECT_EQ(a.max_candidates, 3);
  EXPECT_FALSE(a.lower_bands);
  EXPECT_EQ(a.inhibition_radius, 2);
  EXPECT_EQ(a.distractor_noise_scale, 8);
  EXPECT_EQ(a.kalman.q[3], 0.05);
  EXPECT_DOUBLE_EQ(a.kalman.r[0], 4.0 / 9);  // rho / n^2
  EXPECT_DOUBLE_EQ(a.kalman.r[3], 4.0 / 576);
  EXPECT_EQ(a.kalman.p0[0], 2);
  EXPECT_EQ(a.kalman.p0[1], 1);  // default kept
  EXPECT_EQ(a.kalman.p0[3], 0.5);
  EXPECT_EQ(c.verify.params.min_inliers, 20);
  EXPECT_EQ(c.verify.params.max_frame_features, 900);
  EXPECT_EQ(c.verify.params.max_sample_features, 900);
  EXPECT_EQ(c.verify.params.ransac_reproj_px, 2.5);
  EXPECT_EQ(c.verify.params.early_negative_matches, 8);
  EXPECT_TRUE(c.search.params.contributions_from_box);
  EXPECT_TRUE(c.search.params.contributions_measured_cms);
  EXPECT_EQ(c.search.params.coverage.min_new, 0.2);
  // The values the machine shares with other sections.
  const search::SearchParams m = machineParams(c);
  EXPECT_EQ(m.verify_attempts, 7);
  EXPECT_EQ(m.stabilisation_s, 0.5);
  EXPECT_EQ(m.max_fixations, 50);
}

TEST(ConfigParams, KalmanPerGroupKeepsTheOtherGroupsDefaults) {
  const Config c = parse("kalman: {q: 0.1, r: {cm: 9, fm_o: 576}, p0: 2}\n");
  const attention::KalmanParams& k = c.search.params.attention.kalman;
  EXPECT_EQ(k.q[2], 0.1);
  EXPECT_DOUBLE_EQ(k.r[0], 1.0);       // 9 / 3^2
  EXPECT_DOUBLE_EQ(k.r[1], 1.0 / 36);  // default rho 1 kept
  EXPECT_DOUBLE_EQ(k.r[3], 1.0);       // 576 / 24^2
  EXPECT_EQ(k.p0[1], 2);
}

TEST(ConfigParams, ErrorsNameTheFieldAndThePosition) {
  struct Case {
    const char* yaml;
    const char* field;
  };
  const Case cases[] = {
      {"attention: {bands: []}\n", "test.yaml:3:"},
      {"attention: {bands: [[200, 150]]}\n", "attention.bands[0]: min is above max"},
      {"attention: {bands: [[200, 255], [150, 210]]}\n", "attention.bands[1]"},
      {"attention: {bands: [[200, 255], [150]]}\n", "attention.bands[1]"},
      {"attention: {bands: [[200, high]]}\n", "attention.bands[0].max"},
      {"attention: {inhibition_radius: -1}\n", "attention.inhibition_radius"},
      {"attention: {distractor_noise_scale: 0.5}\n", "attention.distractor_noise_scale"},
      {"kalman: {q: -1}\n", "kalman.q"},
      {"kalman: {r: {fm_i: -0.5}}\n", "kalman.r.fm_i"},
      {"kalman: {r: 0}\n", "kalman.r"},
      {"kalman: {p0: {fm_o: -3}}\n", "kalman.p0.fm_o"},
      {"kalman: {r: {fm_x: 1}}\n", "kalman.r.fm_x: unknown key"},
      {"kalman: {r: [1, 2]}\n", "kalman.r: expected a number or a mapping"},
      {"kalman: {qq: 1}\n", "kalman.qq: unknown key"},
      {"attention: {max_candidates: many}\n", "attention.max_candidates"},
      {"saliency: {orientation_cm: sideways}\n", "saliency.orientation_cm: 'sideways' is not one of: itti, joint"},
      {"search: {contribution_region: everywhere}\n", "search.contribution_region"},
  };
  for (const Case& k : cases) {
    const std::string msg = refusal(k.yaml);
    EXPECT_NE(msg.find(k.field), std::string::npos) << k.yaml << " -> " << msg;
  }
}

// toJson (the `config` request) writes every key back as the file spells it: parsing its YAML
// form gives the same configuration.
TEST(ConfigParams, JsonRoundTripsThroughTheLoader) {
  const Config c = parse(R"(
saliency: {orientation_cm: joint}
attention: {bands: [[210, 255], [100, 210]], inhibition_radius: 3}
kalman: {q: 0.05, r: {cm: 2}, p0: 100}
verify: {max_features: 800}
search: {contribution_region: candidate_box}
)");
  nlohmann::json j = toJson(c);
  const std::string yaml = "sim:\n  scene: s.yaml\nsaliency: " + j["saliency"].dump() +
                           "\nattention: " + j["attention"].dump() + "\nkalman: " + j["kalman"].dump() +
                           "\nverify: " + j["verify"].dump() + "\nsearch: " + j["search"].dump() + "\n";
  const Config back = parseConfig(yaml, "back.yaml", ".");
  EXPECT_EQ(toJson(back)["attention"], j["attention"]);
  EXPECT_EQ(toJson(back)["kalman"], j["kalman"]);
  EXPECT_EQ(toJson(back)["verify"], j["verify"]);
  EXPECT_EQ(toJson(back)["saliency"], j["saliency"]);
  EXPECT_EQ(j["kalman"]["p0"], 100.0);
  EXPECT_EQ(j["kalman"]["r"]["cm"], 2.0);
  EXPECT_EQ(j["kalman"]["r"]["fm_i"], 1.0);
  EXPECT_EQ(back.search.params.attention.inhibition_radius, 3);
  EXPECT_TRUE(back.search.params.contributions_from_box);
}

// Issue 26's near miss and affine look: each key sets its VerifierParams field, the dump shows
// it, and the core's validation refuses an impossible value.
TEST(ConfigParams, AffineLookKeys) {
  const Config c = parse(R"(verify:
  near_miss_min_inliers: 7
  affine_look: false
  affine_min_inliers: 30
  affine_long_side: 480
  affine_sample_side: 400
  affine_max_tilt_index: 2
  affine_view_features: 300
  affine_min_spread: 0.2
)");
  const verify::VerifierParams& p = c.verify.params;
  EXPECT_EQ(p.near_miss_min_inliers, 7);
  EXPECT_FALSE(p.affine_look);
  EXPECT_EQ(p.affine_min_inliers, 30);
  EXPECT_EQ(p.affine_long_side, 480);
  EXPECT_EQ(p.affine_sample_side, 400);
  EXPECT_EQ(p.affine_max_tilt_index, 2);
  EXPECT_EQ(p.affine_view_features, 300);
  EXPECT_EQ(p.affine_min_spread, 0.2);
  const auto j = toJson(c)["verify"];
  EXPECT_EQ(j["affine_min_inliers"], 30);
  EXPECT_EQ(j["affine_look"], false);
  EXPECT_EQ(j["near_miss_min_inliers"], 7);
  const Config d = parse("");
  EXPECT_EQ(d.verify.params.affine_min_inliers, verify::VerifierParams{}.affine_min_inliers);
  EXPECT_NE(refusal("verify: {affine_max_tilt_index: 7}\n").find("affine_max_tilt_index"), std::string::npos);
  EXPECT_NE(refusal("verify: {affine_min_inliers: 2}\n").find("affine_min_inliers"), std::string::npos);
}

}  // namespace
}  // namespace saccade::daemon
