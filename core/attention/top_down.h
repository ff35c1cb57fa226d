// Weight adaptation per strategy: the one-shot update of eq. 5 (B1T1K0), the Kalman filter
// (B1T1K1), and negative evidence from distractors (B1T1K1D, beyond the paper). TopDown is
// thread-bound (it owns a WeightKalman).
#pragma once

#include "attention/contributions.h"
#include "attention/kalman.h"
#include "attention/params.h"
#include "attention/strategy.h"
#include "saliency/weights.h"

namespace saccade::attention {

// Eq. 5: w = 3c for the CMs, 6c for FM-I, 12c for FM-C, 24c for FM-O (each group sums to its size).
saliency::Weights oneShotWeights(const Contributions& k);

// The measurement vector y = c of eq. 7 (45 long).
WeightKalman::Vector measurement(const Contributions& k);

// B1T1K1D: the negative-evidence measurement from a distractor's contributions d, given the
// current weights w: per group, y = (2 H w - d) clamped at 0 and renormalised to sum 1. Maps in
// which the distractor stood out more than the current weights expect get a lower y, the others a
// higher one; a distractor that looks like the current weights' expectation changes nothing.
WeightKalman::Vector distractorMeasurement(const Contributions& d, const saliency::Weights& w);

class TopDown {
 public:
  // params must be valid; the strategy is params.strategy.
  explicit TopDown(const AttentionParams& params);

  Strategy strategy() const { return strategy_; }
  const saliency::Weights& weights() const { return weights_; }
  int targets() const { return targets_; }
  int distractors() const { return distractors_; }

  // A region verified as a target. Returns true when the weights changed (B1T1K0, B1T1K1, D).
  bool onTarget(const Contributions& k);
  // A region verified as a non-target. Changes the weights only for B1T1K1D.
  bool onDistractor(const Contributions& k);
  // Back to bottom-up (all ones) and P0.
  void reset();

 private:
  Strategy strategy_;
  double distractor_noise_scale_;
  WeightKalman kalman_;
  saliency::Weights weights_;
  int targets_ = 0;
  int distractors_ = 0;
};

}  // namespace saccade::attention
