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

enum class RegionError {
  NoMaps,        // the SaliencyMaps are empty or the maps differ in size
  WrongMask,     // mask of the wrong size or type
  TooFewPoints,  // a polygon needs at least 3 vertices
  Empty,         // the region covers no map area (outside the image, or degenerate)
};
std::string toString(RegionError e);

// From coverage weights at map resolution (CV_32F in [0, 1], or CV_8U where non-zero counts 1).
Result<Contributions, RegionError> contributionsFromCoverage(const saliency::SaliencyMaps& maps,
                                                             const cv::Mat& coverage);
// From a mask in input-image coordinates (CV_8U, input size; non-zero = inside), area-averaged
// down to map resolution so that a region smaller than a map pixel still counts by its share.
Result<Contributions, RegionError> contributionsFromMask(const saliency::SaliencyMaps& maps,
                                                         const cv::Mat& input_mask);
// From a polygon in input-image coordinates (e.g. the verifier's quadrilateral mapped into the
// wide image), rasterised at 4x4 sub-pixels per map pixel.
Result<Contributions, RegionError> contributionsFromPolygon(const saliency::SaliencyMaps& maps,
                                                            std::span<const cv::Point2f> polygon);
// From an object-map candidate's region (already at map resolution).
Result<Contributions, RegionError> contributionsFromCandidate(const saliency::SaliencyMaps& maps,
                                                              const Candidate& candidate);

// Eqs. 2, 3 alone: c from V, per group; sets informative.
void normaliseContributions(Contributions& k);

}  // namespace saccade::attention
