// The schema's keys of the sections that fill the core's parameter structs: saliency:, attention:,
// kalman:, verify:, search: (schema.h; config.h says which struct each fills).
#include <array>
#include <cmath>
#include <string>

#include "attention/strategy.h"
#include "config/map_reader.h"
#include "config/schema_build.h"
#include "saliency/weights.h"

namespace saccade::daemon::schema_detail {
namespace {

// attention.bands on the 0..255 scale, descending and disjoint.
Key bands() {
  return custom(
      "attention.bands",
      "non-empty list of [min, max], 0..255, min <= max, descending, disjoint (a band may touch the one before it, "
      "not overlap it)",
      kLive,
      "object-map bands [Tmin, Tmax) on the 0..255 saliency map (a band with Tmax 255 includes 255), offered in "
      "order",
      [](MapReader& r, const YAML::Node& n, const std::string& f, Config& c) {
        auto& bands = c.search.params.attention.bands;
        if (!n.IsSequence() || n.size() == 0)
          fail(r.ctx(), n.Mark(), f, "expected a non-empty list of [min, max] pairs, got " + typeName(n));
        bands.clear();
        for (std::size_t i = 0; i < n.size(); ++i) {
          const std::string fi = f + "[" + std::to_string(i) + "]";
          const YAML::Node b = n[i];
          if (!b.IsSequence() || b.size() != 2) fail(r.ctx(), b.Mark(), fi, "expected [min, max], got " + typeName(b));
          const int lo = r.toInt(b[0], fi + ".min", 0, 255), hi = r.toInt(b[1], fi + ".max", 0, 255);
          if (lo > hi) fail(r.ctx(), b.Mark(), fi, "min is above max");
          // Descending and disjoint (touching ends allowed): a region in two bands would be fixated
          // twice, and the bands hand over in order.
          if (!bands.empty() && hi > bands.back().tmin)
            fail(r.ctx(), b.Mark(), fi,
                 "[" + std::to_string(lo) + ", " + std::to_string(hi) +
                     "] overlaps or comes above the band before it [" +
                     std::to_string(static_cast<int>(bands.back().tmin)) + ", " +
                     std::to_string(static_cast<int>(bands.back().tmax)) +
                     "]; bands go from the most salient down and do not overlap");
          bands.push_back({static_cast<double>(lo), static_cast<double>(hi)});
        }
      },
      [](const Config& c) {
        json out = json::array();
        for (const auto& b : c.search.params.attention.bands)
          out.push_back({static_cast<int>(b.tmin), static_cast<int>(b.tmax)});
        return out;
      },
      [](Config& c, const json& v) {
        auto& bands = c.search.params.attention.bands;
        bands.clear();
        for (const auto& b : v) bands.push_back({b[0].get<double>(), b[1].get<double>()});
      });
}

constexpr std::array<const char*, saliency::kNumGroups> kGroups{"cm", "fm_i", "fm_c", "fm_o"};

double groupSize(std::size_t g) {
  return static_cast<double>(saliency::groupRange(static_cast<saliency::Group>(g)).size);
}

// kalman.q, r, p0: a number (every group) or a mapping {cm, fm_i, fm_c, fm_o} (the groups given;
// the rest keep their values). to_file and from_file convert the struct's values to the file's
// (r is rho in weight units: R = rho / n^2 for a group of n weights).
using Groups = std::array<double, saliency::kNumGroups>;
template <typename F>
Key perGroup(const char* name, F field, double lo, double hi, std::string range, std::string doc, bool rho) {
  auto toFile = [rho](Groups v) {
    if (rho)
      for (std::size_t g = 0; g < v.size(); ++g) v[g] *= groupSize(g) * groupSize(g);
    return v;
  };
  auto fromFile = [rho](Groups v) {
    if (rho)
      for (std::size_t g = 0; g < v.size(); ++g) v[g] /= groupSize(g) * groupSize(g);
    return v;
  };
  Key k = custom(
      name, std::move(range), kLive, std::move(doc),
      [=](MapReader& r, const YAML::Node& n, const std::string& f, Config& c) {
        Groups v = toFile(field(c));
        if (n.IsScalar()) {
          v.fill(r.toDouble(n, f, lo, hi));
        } else {
          if (!n.IsMap())
            fail(r.ctx(), n.Mark(), f, "expected a number or a mapping {cm, fm_i, fm_c, fm_o}, got " + typeName(n));
          MapReader groups(r.ctx(), n, f);
          for (std::size_t g = 0; g < kGroups.size(); ++g) groups.number(kGroups[g], v[g], lo, hi);
          groups.finish();
        }
        field(c) = fromFile(v);
      },
      // A number when every group has the same, else per group, as the reader takes them.
      [=](const Config& c) -> json {
        const Groups v = toFile(field(c));
        auto same = [&](double x) { return std::abs(x - v[0]) <= 1e-12 * std::abs(v[0]); };
        if (same(v[1]) && same(v[2]) && same(v[3])) return v[0];
        return {{"cm", v[0]}, {"fm_i", v[1]}, {"fm_c", v[2]}, {"fm_o", v[3]}};
      },
      [=](Config& c, const json& j) {
        Groups v{};
        if (j.is_number()) v.fill(j.get<double>());
        for (std::size_t g = 0; g < kGroups.size() && j.is_object(); ++g) v[g] = j.at(kGroups[g]).get<double>();
        field(c) = fromFile(v);
      });
  k.lo = lo;
  k.hi = hi;
  return k;
}

Key lap() {
  Key k = base("search.lap", Type::Choice, kLive,
               "one lap: each view is visited once and the lap's passes run there before the base turns; each other "
               "pass is one planned, least-turn return to the views with something left for it, made only while "
               "targets are missing. evidence: the lap fixates what the sample's votes point at; votes: the lap also "
               "takes the weak votes; cues: the lap also takes the weak votes and the cues; all: every pass but the "
               "coverage in the lap (docs/model.md, "
               "\"One lap\"; `saccade-bench --lap`)");
  k.choices = search::lapNames();
  k.get = [](const Config& c) { return json(search::toString(c.search.params.lap)); };
  k.set = [](Config& c, const json& v) {
    if (auto lap = search::lapFromString(v.get<std::string>())) c.search.params.lap = *lap;
  };
  return k;
}

void addVerifyKeys(std::vector<Key>& out) {
  const auto add = [&](Key k) { out.push_back(std::move(k)); };
  Key inliers = integer("verify.min_inliers", SACCADE_FIELD(verify.params.min_inliers), 4, 100000, kLive,
                        "RANSAC inliers for \"target\" (on the real pairs of `perf verify` negatives give 0..5, "
                        "positives 47..132)");
  inliers.range_note = "at most the verifier's min_sample_features (30)";
  add(inliers);
  add(integer("verify.max_attempts", SACCADE_FIELD(verify.params.max_attempts), 1, 100, kLive,
              "frames verified per candidate (sec. 4.1)"));
  add(number("verify.ratio", SACCADE_FIELD(verify.params.ratio), 0.1, 1, kLive,
             "Lowe's ratio test, best / second-best distance"));
  Key features = integer("verify.max_features", SACCADE_FIELD(verify.params.max_frame_features), 0, 100000, kLive,
                         "strongest SIFT keypoints kept per frame and from the sample (0: all)");
  features.set = [](Config& c, const json& v) {
    c.verify.params.max_frame_features = c.verify.params.max_sample_features = v.get<int>();
  };
  add(features);
  add(number("verify.ransac_px", SACCADE_FIELD(verify.params.ransac_reproj_px), 0.1, 100, kLive,
             "RANSAC inlier distance in pixels of the analysed (downscaled) image"));
  add(integer("verify.early_negative_matches", SACCADE_FIELD(verify.params.early_negative_matches), 0, 100000, kLive,
              "a candidate's attempts stop after a frame with fewer ratio-test matches than this: a clear negative, "
              "since the attempts follow the stabilisation wait and the next frame differs only by sensor noise. 0 "
              "tries every attempt, as the paper does (`saccade-bench --early-negative`)"));
  add(integer("verify.near_miss_min_inliers", SACCADE_FIELD(verify.params.near_miss_min_inliers), 0, 100000, kLive,
              "a verdict short of min_inliers whose homography passes the sanity checks (reason \"too few "
              "inliers\") with at least this many inliers, its outline's centre inside the frame, is a near miss "
              "(`Verdict::near_miss`): the search takes a second look with `Verifier::verifyAffine` on the outline. "
              "0: never a near miss"));
  add(boolean("verify.affine_look", SACCADE_FIELD(verify.params.affine_look), kLive,
              "false: `verifyAffine` answers \"not the target\" at once"));
  add(integer("verify.affine_min_inliers", SACCADE_FIELD(verify.params.affine_min_inliers), 4, 100000, kLive,
              "inliers the affine look needs; calibrated above the highest negative (docs/results.md, \"Verifier "
              "sweep\")"));
  add(integer("verify.affine_long_side", SACCADE_FIELD(verify.params.affine_long_side), 64, 16384, kLive,
              "the affine look's region (the outline grown by hint_margin, else the frame) is downscaled to this "
              "long side"));
  add(integer("verify.affine_sample_side", SACCADE_FIELD(verify.params.affine_sample_side), 64, 16384, kLive,
              "the sample's long side for its simulated views (built on the first `verifyAffine`)"));
  add(integer("verify.affine_max_tilt_index", SACCADE_FIELD(verify.params.affine_max_tilt_index), 0, 6, kLive,
              "the sample's simulated tilts are sqrt(2)^k, k = 1..this, each at rolls 72/t degrees apart (3: tilts "
              "up to 2.83, a plate turned 69 degrees; 18 views)"));
  add(integer("verify.affine_view_features", SACCADE_FIELD(verify.params.affine_view_features), 0, 100000, kLive,
              "strongest SIFT features kept per simulated view of the sample (0: all)"));
  add(number("verify.affine_min_spread", SACCADE_FIELD(verify.params.affine_min_spread), 0, 1, kLive,
             "the affine look's inliers must span at least this share of the sample's area (convex hull, sample "
             "pixels)"));
  Key side = integer("verify.max_sample_side", SACCADE_FIELD(verify.max_sample_side), 0, 16384, kLive,
                     "a sample with a longer side is downscaled to it (INTER_AREA) before its SIFT features are "
                     "taken, for the verifier and the locator alike; frames are verified at 320 and 640 px, so finer "
                     "sample features never match, and SIFT time grows with the pixels. 0: never");
  side.range_note = "0 or at least 64";
  side.check = [](const Config& c) -> std::string {
    const int v = c.verify.max_sample_side;
    return v > 0 && v < 64 ? "must be 0 (no limit) or at least 64" : "";
  };
  add(side);
  add(integer("verify.max_sample_pixels", SACCADE_FIELD(verify.max_sample_pixels), 10000, 1 << 30, kLive,
              "a sample whose header declares more pixels (width x height, read from the PNG IHDR, JPEG SOF, BMP or "
              "PNM header before any decoder runs) is refused: `PNG of 32000 x 32000 = 1024000000 pixels, more than "
              "the 40000000 allowed (verify.max_sample_pixels)`. Only PNG, JPEG, BMP and PBM/PGM/PPM samples are "
              "decoded, from memory; OpenCV's own limit (OPENCV_IO_MAX_IMAGE_PIXELS) is set to this or 7680 x 4320, "
              "whichever is larger, as a second guard, unless the environment sets it (read once, at start-up)"));
}

void addSearchKeys(std::vector<Key>& out) {
  const auto add = [&](Key k) { out.push_back(std::move(k)); };
  add(choice("search.strategy", SACCADE_FIELD(search.strategy), attention::strategyNames(), kLive,
             "default strategy (Tab. 1)"));
  add(boolean("search.sample_evidence", SACCADE_FIELD(search.params.sample_evidence), kLive,
              "the top-down strategies add the sample-evidence map and search a first pass over candidates the "
              "sample votes for (docs/model.md, \"Sample evidence\"); false: the paper's strategies exactly"));
  add(number("search.evidence_weight", SACCADE_FIELD(search.params.evidence_weight), 0, 0.99, kLive,
             "t: the object map is cut from (1 - t) S / max S + t min(1, E / evidence_full)"));
  add(number("search.evidence_full", SACCADE_FIELD(search.params.evidence_full), 0.01, 1000, kLive,
             "votes at which the evidence term saturates"));
  add(number("search.evidence_min", SACCADE_FIELD(search.params.evidence_min), 0, 1000, kLive,
             "votes a candidate needs in the first pass"));
  Key weak = number("search.evidence_weak", SACCADE_FIELD(search.params.evidence_weak), 0, 1000, kLive,
                    "votes a candidate needs in the second pass (views with votes left)");
  weak.range_note = "at most search.evidence_min";
  weak.check = [](const Config& c) -> std::string {
    const auto& s = c.search.params;
    if (s.evidence_weak <= s.evidence_min) return "";
    return "must not exceed search.evidence_min (" + std::to_string(s.evidence_min) + ")";
  };
  add(weak);
  add(boolean("search.cues", SACCADE_FIELD(search.params.cues), kLive,
              "with sample_evidence: the cue pass over the sample's appearance (NCC) and verified targets' "
              "wide-image crops (docs/model.md, \"Appearance cues\")"));
  add(number("search.cue_min", SACCADE_FIELD(search.params.cue_min), 0.01, 1, kLive,
             "NCC a sample-appearance peak needs to be fixated in the cue pass"));
  add(number("search.exemplar_min", SACCADE_FIELD(search.params.exemplar_min), 0.01, 1, kLive,
             "NCC an exemplar peak (a verified target's wide-image crop) needs to be fixated in the cue pass"));
  add(boolean("search.complete", SACCADE_FIELD(search.params.complete), kLive,
              "after the candidate passes, cover every view with telephoto tiles until M are found, the room is "
              "covered (`room_covered`) or the budget is spent; false: end `views_exhausted` after the passes "
              "(docs/model.md, \"Complete search\")"));
  add(number("search.coverage_target_fraction", SACCADE_FIELD(search.params.coverage.target_fraction), 0, 0.8, kLive,
             "f: tiles step (1 - f) x the telephoto field less twice coverage_ptu_accuracy_deg; 0 (the default) lets "
             "tiles abut, and a target across two tiles gets its second look; 0.5 puts every target of half the "
             "field wholly inside one tile, at four times the tiles"));
  add(number("search.coverage_min_new", SACCADE_FIELD(search.params.coverage.min_new), 0.01, 1, kLive,
             "a tile is fixated when at least this share of it was never seen whole"));
  add(number("search.coverage_ptu_accuracy_deg", SACCADE_FIELD(search.params.coverage.ptu_accuracy_deg), 0, 5, kLive,
             "the pan-tilt unit's aiming error (degrees): neighbouring tiles overlap by twice this, so that no "
             "direction falls between two frames"));
  add(integer("search.coverage_verify_attempts", SACCADE_FIELD(search.params.coverage.verify_attempts), 1, 100, kLive,
              "frames verified per coverage tile (a candidate gets verify.max_attempts)"));
  Key earlier = number("search.max_modelled_s", SACCADE_FIELD(search.params.max_time_s), 0, 1e6, kLive, "");
  earlier.alias_of = "search.max_time_s";
  add(earlier);
  add(number("search.max_time_s", SACCADE_FIELD(search.params.max_time_s), 0, 1e6, kLive,
             "robot-time budget of a search, in modelled seconds (turns + saccades + stabilisation waits + "
             "computation, `modeled_time_s`); once spent the search ends `time_budget`, with what was covered and "
             "what was not in the result. The default ends a search of four views within 180 s; 0: none. "
             "(`max_modelled_s`, the key's earlier name, is still read.)"));
  add(lap());
  add(boolean("search.second_look", SACCADE_FIELD(search.params.second_look), kLive,
              "a near miss (a consistent outline short of verify.min_inliers) is looked at again: the telephoto "
              "re-centred on the outline, one frame verified with affine simulation (docs/model.md, \"Second "
              "look\")"));
  add(flag("search.contribution_region", SACCADE_FIELD(search.params.contributions_from_box), "outline",
           "candidate_box", kLive,
           "eqs. 2, 3 over the verified outline in the wide image, or the candidate's rectangle (the paper's Fig. 4)"));
  add(flag("search.contribution_cms", SACCADE_FIELD(search.params.contributions_measured_cms), "retuned", "measured",
           kLive, "CM values of eq. 2 from the CMs the eq.-5 FM weights make, or from the current CMs (the paper)"));
  add(boolean("search.verify_hint", SACCADE_FIELD(search.params.verify_hint), kLive,
              "verify on a crop around where the candidate should appear in the telephoto frame (`saccade-bench "
              "--verify-hint`)"));
  add(boolean("search.contrast_contributions", SACCADE_FIELD(search.params.contrast_contributions), kLive,
              "eqs. 2, 3 on target-to-view contrast instead of the plain map means (docs/model.md; `saccade-bench "
              "--contrast-contributions`)"));
  add(integer("search.views", SACCADE_FIELD(search.views), 1, 64, kLive, "base views"));
  add(number("search.rotate_deg", SACCADE_FIELD(search.rotate_deg), -360, 360, kLive, "base turn between views"));
  add(integer("search.max_fixations", SACCADE_FIELD(search.params.max_fixations), 0, 100000, kLive,
              "the second bound, in fixations (`budget_spent`; a complete search of four views is about 290 "
              "tiles); 0: none"));
  add(number("search.timeout_s", SACCADE_FIELD(search.timeout_s), 0.1, 86400, kLive,
             "a wall-clock bound (`search_timeout` fault)"));
  add(text("search.output_dir", Type::Path, SACCADE_FIELD(search.output_dir), true, "path or \"\"", kLive,
           "pictures of every search as it runs: a folder `search-YYYYmmdd-HHMMSS` per search with "
           "`fixation_NNNN.png` (the telephoto frame the verdict came from, the verified outline drawn) per fixation "
           "and `view_NNN_vK.png` (the wide overlay: object-map bands, candidates, fixations and verdicts) when each "
           "visit of view K ends and when the search ends; written with the daemon's rights (the packaged "
           "/var/lib/saccade is made by tmpfiles.d), a failed write a `fault` event (disk, snapshot_write, "
           "continue), never fatal. Snapshots go where the client says (docs/protocol.md). \"\": off"));
}

}  // namespace

void addAlgorithmKeys(std::vector<Key>& out) {
  const auto add = [&](Key k) { out.push_back(std::move(k)); };
  // saliency: (a restart: the saliency workers copy it at start)
  add(integer("saliency.output_level", SACCADE_FIELD(saliency.output_level), 1, 8, kRestart,
              "pyramid level of the FMs, CMs and the saliency map (4: 1/16 size)"));
  add(number("saliency.gabor_wavelength", SACCADE_FIELD(saliency.gabor_wavelength), 1, 64, kRestart,
             "Gabor wavelength, pixels at each pyramid level"));
  add(number("saliency.gabor_sigma", SACCADE_FIELD(saliency.gabor_sigma), 0.1, 32, kRestart,
             "Gabor Gaussian envelope, pixels"));
  Key size = integer("saliency.gabor_size", SACCADE_FIELD(saliency.gabor_size), 3, 63, kRestart, "Gabor kernel side");
  size.range_note = "odd";
  size.check = [](const Config& c) -> std::string { return c.saliency.gabor_size % 2 == 0 ? "must be odd" : ""; };
  add(size);
  add(flag("saliency.orientation_cm", SACCADE_FIELD(saliency.joint_orientation), "itti", "joint", kRestart,
           "itti: CM-O with N(.) per orientation; joint: one N(.) over the 24 weighted orientation FMs, the paper's "
           "eq. 1 (docs/model.md, \"The paper's search\"). `normalisation_iterations` is gone"));
  // attention:
  add(bands());
  add(number("attention.min_region_px", SACCADE_FIELD(search.params.attention.min_region_px), 0, 1 << 20, kLive,
             "smallest candidate region, input-image pixels (256 = one map pixel at output level 4)"));
  add(integer("attention.max_candidates", SACCADE_FIELD(search.params.attention.max_candidates), 1, 1000, kLive,
              "candidates offered per band (counted after inhibition of return; the paper: every region, 1000)"));
  add(boolean("attention.lower_bands", SACCADE_FIELD(search.params.attention.lower_bands), kLive,
              "a band without a target hands over to the next, lower one; false: the first band only (the paper's "
              "Fig. 9)"));
  add(boolean("attention.scale_to_unfixated", SACCADE_FIELD(search.params.attention.scale_to_unfixated), kLive,
              "the bands' 0..255 scale: false, the map's own maximum; true, the maximum over the pixels not fixated "
              "in this view, when the map is made or re-made (docs/model.md, \"Object map\")"));
  add(integer("attention.inhibition_radius", SACCADE_FIELD(search.params.attention.inhibition_radius), 0, 64, kLive,
              "map pixels by which a fixated region grows in the inhibition mask"));
  add(number("attention.distractor_noise_scale", SACCADE_FIELD(search.params.attention.distractor_noise_scale), 1, 1e6,
             kLive, "B1T1K1D: R is multiplied by this for a distractor's negative-evidence step"));
  // kalman:
  add(perGroup("kalman.q", SACCADE_FIELD(search.params.attention.kalman.q), 0, 1e6, "0..1e6, one number or per group",
               "process noise Q (diagonal), weight units squared", false));
  add(perGroup("kalman.r", SACCADE_FIELD(search.params.attention.kalman.r), 1e-12, 1e6,
               "1e-12..1e6, one number or per group",
               "measurement noise in weight units: R = r / n^2 for a group of n weights (so one r gives every group "
               "the same gain; eq. 8's R is in units of c)",
               true));
  add(perGroup("kalman.p0", SACCADE_FIELD(search.params.attention.kalman.p0), 0, 1e6, "0..1e6, one number or per group",
               "initial covariance P0 (diagonal), weight units squared", false));
  addVerifyKeys(out);
  addSearchKeys(out);
}

}  // namespace saccade::daemon::schema_detail
