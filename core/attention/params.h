// Configuration of the attention module (object map, inhibition of return, Kalman filter,
// strategy), with validation that names the offending field. A plain value; thread-compatible.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "attention/strategy.h"
#include "common/error.h"
#include "saliency/weights.h"

namespace saccade::attention {

// A saliency band of the object map on the 0..255 scale: Tmin <= v < Tmax, and v <= Tmax when
// Tmax is 255, so that adjacent bands [150, 200) and [200, 255] share no pixel.
struct Band {
  double tmin = 0;
  double tmax = 255;
  bool contains(double v) const { return v >= tmin && (v < tmax || (tmax >= 255.0 && v <= 255.0)); }
};

// Diagonals of the Kalman matrices per group of eq. 4 (CM, FM-I, FM-C, FM-O).
struct KalmanParams {
  // Process noise Q, in weight units squared: how far the best weights may drift per detection.
  std::array<double, saliency::kNumGroups> q{0.02, 0.02, 0.02, 0.02};
  // Measurement noise R, in units of c squared (eq. 8's R as written). c averages 1/n in a group
  // of n, so r = rho / n^2 gives every group the same gain; the defaults are rho = 1. (The YAML
  // key kalman.r is rho, in weight units; see config.h.)
  std::array<double, saliency::kNumGroups> r{1.0 / 9, 1.0 / 36, 1.0 / 144, 1.0 / 576};
  // Initial covariance P0, in weight units squared.
  std::array<double, saliency::kNumGroups> p0{1.0, 1.0, 1.0, 1.0};
};

// nullopt when valid, else a message naming the field under prefix (e.g. "kalman.q.cm: ...").
std::optional<std::string> validateKalman(const KalmanParams& kalman, const std::string& prefix = "kalman");

struct AttentionParams {
  // Descending, non-overlapping bands; the search offers the first band's candidates first.
  std::vector<Band> bands{{200, 255}, {150, 200}, {100, 150}, {50, 100}};
  // Regions smaller than this many input-image pixels are not candidates.
  double min_region_px = 256;
  // At most this many candidates per band (after inhibition of return).
  int max_candidates = 5;
  // Sec. 3.1: a band that yielded no target hands over to the next, lower one. false: the paper's
  // Fig. 9 protocol, Tmin and Tmax fixed: the first band only.
  bool lower_bands = true;
  // The 0..255 scale of the bands: false, the map's own maximum; true, the maximum over the pixels
  // not yet fixated in this view, when the map is made or re-made (docs/model.md, "Object map").
  bool scale_to_unfixated = false;
  // A fixated region grows by this many saliency-map pixels in the inhibition mask.
  int inhibition_radius = 1;
  KalmanParams kalman;
  // B1T1K1D: a distractor's negative-evidence step uses R times this factor (>= 1: weaker
  // evidence than a verified target).
  double distractor_noise_scale = 4.0;
  Strategy strategy = kDefaultStrategy;

  // Ok, else invalid_argument with one message that names the field, e.g.
  // "attention.bands[1]: tmin 210 > tmax 200".
  Status validate() const;
};

}  // namespace saccade::attention
