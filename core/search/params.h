// The search machine's parameters (core/search/search.h) and the coverage map's
// (core/search/coverage.h), alone so that a configuration can hold them without the machine's
// headers. Plain values; thread-compatible.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "attention/params.h"

namespace saccade::search {

struct CoverageParams {
  double cell_deg = 0.5;  // grid resolution
  // Largest target (share of the telephoto field) seen whole by one tile: the tile step is
  // (1 - f) times the field less the overlap below. 0: tiles abut (a target across two tiles is
  // seen in part by each, and a near miss gets its second look, SearchParams::second_look).
  double target_fraction = 0;
  // Aiming error of the pan-tilt unit (degrees, each axis): neighbouring tiles overlap by twice
  // this, so that no direction falls between two frames.
  double ptu_accuracy_deg = 0.25;
  double min_new = 0.1;     // a tile is worth a fixation when this share of its cells is uncovered
  int verify_attempts = 2;  // frames verified per tile (a tile has no candidate to look at longer)

  // Ok, else invalid_argument naming the field, "coverage.<field>: <why>".
  Status validate() const;
};

// Which passes the first visit of each view (the lap) runs; the rest wait for the return.
enum class LapPasses { Evidence, Votes, Cues, All };
const char* toString(LapPasses l);
// The configuration's names ("evidence", "votes", "cues", "all"), in that order; the name's
// value, or nullopt.
const std::vector<std::string>& lapNames();
std::optional<LapPasses> lapFromString(const std::string& name);

// Everything the machine needs besides the events. Filled from the daemon configuration or the
// bench; validate() names the first bad field.
struct SearchParams {
  attention::AttentionParams attention;  // bands, IOR, Kalman, strategy (overridden per request)
  double stabilisation_s = 1.0;          // sent with each move; the PTU side may end it earlier
  int verify_attempts = 10;              // frames per candidate (sec. 4.1)
  int max_fixations = 0;                 // fixation budget per search; 0 = unlimited
  // Inhibition of return in world directions across rotations: a candidate within this angle of
  // an earlier fixation is not offered again; a target verified within same_target_deg of an
  // earlier detection is the same target and is not counted twice.
  double ior_radius_deg = 4.0;
  double same_target_deg = 6.0;
  // When stereo matching fails, the candidate is pointed at assuming this distance.
  double default_distance_m = 3.0;
  // Verify with a hint around where the candidate should appear in the telephoto frame.
  bool verify_hint = false;
  // Contributions as target-to-map contrast: each V_i of eqs. 2, 3 divided by the mean of map i
  // over the whole view before the group normalisation, so that a map counts for how much more
  // it shows the target than the rest of the room (docs/model.md, "Search"). false: the paper's V,
  // the default: on the built-in scenes it did better (docs/results.md, "Search").
  bool contrast_contributions = false;
  // Beyond the paper (docs/model.md, "Sample evidence"): the top-down strategies (B1T1*) also use
  // where the sample's SIFT features vote for it in the wide image (verify::Locator). The object
  // map is cut from (1 - t) S / max S + t min(1, E / evidence_full) with t = evidence_weight. A
  // first pass over the views offers only candidates with at least evidence_min votes; while
  // targets are missing, a second pass those with evidence_weak votes (in the views that had some
  // left), and a last pass every candidate (the paper's search). false: the paper's strategies.
  bool sample_evidence = true;
  double evidence_weight = 0.5;
  double evidence_full = 6.0;
  double evidence_min = 3.0;
  double evidence_weak = 1.0;
  // Appearance cues (docs/model.md, "Appearance cues"; top-down strategies with sample_evidence):
  // the sample's normalised cross-correlation with the wide image at the sizes a target can have
  // there (MapsReady::appearance), and after each detection the verified target's own wide-image
  // appearance as an exemplar for its siblings. A cue pass fixates their peaks of at least cue_min.
  bool cues = true;
  double cue_min = 0.6;
  int cue_per_view = 2;          // cue peaks fixated per view and visit
  double exemplar_min = 0.6;     // exemplar peaks (the same object in this room) of at least this
  double exemplar_range = 1.25;  // exemplar widths from w / range to w * range
  // Complete search (docs/model.md, "Complete search"): after the candidate passes, the views are
  // covered with telephoto tiles ordered by the search's prior until M are found, the room is
  // covered (end room_covered) or the budget is spent. B0T0K0 is this pass alone, in raster order.
  bool complete = true;
  CoverageParams coverage;
  // Robot-time budget of a search, in modelled seconds (SearchStats::modeledTimeS: turning,
  // saccades, stabilisation, computation); 0 = none. The search ends `time_budget` once spent.
  double max_time_s = 0;
  // One lap (docs/model.md, "One lap"): every view is visited once, and there all the lap's
  // passes run before the base turns; the passes left out of the lap wait for one planned return,
  // made only while targets are missing. Evidence: the lap fixates what the sample's votes point
  // at, the returns the weak votes, the cues and the plain candidates (every band). Votes: the lap
  // also takes the weak votes. Cues: the lap also takes the weak votes and the cues. All: every
  // pass in the lap, no return.
  LapPasses lap = LapPasses::Evidence;
  // A near miss (a consistent outline short of min_inliers) gets a second look: the telephoto
  // re-centred on the outline and the frame verified with affine simulation.
  bool second_look = true;
  // Eqs. 2, 3 as the paper's Fig. 4 reads (docs/model.md, "The paper's search"): the region is the
  // candidate's rectangle instead of the verified outline projected into the wide image, and the
  // CM values are read from the current CMs instead of the CMs the eq.-5 FM weights would make.
  bool contributions_from_box = false;
  bool contributions_measured_cms = false;

  // Ok, else invalid_argument naming the field: "search.<field>: <why>" (and
  // "search.attention.<field>", "search.coverage.<field>").
  Status validate() const;
};

}  // namespace saccade::search
