// Contributions of eqs. 2 and 3: the mean V of each of the 45 maps inside a target region,
// normalised within its group of eq. 4. Free functions on values; thread-safe.
#pragma once

#include <array>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "common/result.h"
#include "saliency/saliency.h"
#include "saliency/weights.h"

namespace saccade::attention {

struct Candidate;

struct Contributions {
  // V_i: mean of map i (saliency::SaliencyMaps::map(i)) inside the region, coverage-weighted.
  std::array<double, saliency::kNumWeights> v{};
  // c_i = V_i / sum of V over i's group (eqs. 2, 3); each group sums to 1.
  std::array<double, saliency::kNumWeights> c{};
  // False where a group's V were all zero: that group carries no evidence and c = 1/n there.
  std::array<bool, saliency::kNumGroups> informative{};
  // Region area at map resolution (sum of the coverage weights), map pixels.
  double coverage = 0;
};

// Where the V of the three CMs (eq. 2) are read. The CMs depend on the FM weights (eq. 1), and
// under bottom-up weights a CM in which the target is distinctive may be suppressed by N(.)
// through distractors of another feature (a yellow distractor in CM-C hides a red target).
enum class CmMeasurement {
  // The CMs re-combined with the FM weights of eq. 5 from this region's own FM contributions:
  // how much each CM would carry the target once the FMs are tuned to it (docs/model.md).
  TunedFeatureWeights,
  // The CMs as they are in the SaliencyMaps (made with whatever weights computed them).
  AsGiven,
};

enum class RegionError {
  NoMaps,        // the SaliencyMaps are empty or the maps differ in size
  WrongMask,     // mask of the wrong size or type
  TooFewPoints,  // a polygon needs at least 3 vertices
  Empty,         // the region covers no map area (outside the image, or degenerate)
};
std::string toString(RegionError e);

// From coverage weights at map resolution (CV_32F in [0, 1], or CV_8U where non-zero counts 1).
Result<Contributions, RegionError> contributionsFromCoverage(const saliency::SaliencyMaps& maps,
                                                             const cv::Mat& coverage,
    CmMeasurement cm = CmMeasurement::TunedFeatureWeights);
// From a mask in input-image coordinates (CV_8U, input size; non-zero = inside), area-averaged
// down to map resolution so that a region smaller than a map pixel still counts by its share.
Result<Contributions, RegionError> contributionsFromMask(const saliency::SaliencyMaps& maps,
                                                         const cv::Mat& input_mask,
    CmMeasurement cm = CmMeasurement::TunedFeatureWeights);
// From a polygon in input-image coordinates (e.g. the verifier's quadrilateral mapped into the
// wide image), even-odd rule, 4 scan lines per map-pixel row, exact along each line.
Result<Contributions, RegionError> contributionsFromPolygon(const saliency::SaliencyMaps& maps,
                                                            std::span<const cv::Point2f> polygon,
    CmMeasurement cm = CmMeasurement::TunedFeatureWeights);
// From an object-map candidate's region (already at map resolution).
Result<Contributions, RegionError> contributionsFromCandidate(const saliency::SaliencyMaps& maps,
                                                              const Candidate& candidate,
    CmMeasurement cm = CmMeasurement::TunedFeatureWeights);

// Eqs. 2, 3 alone: c from V, per group; sets informative.
void normaliseContributions(Contributions& k);

}  // namespace saccade::attention
