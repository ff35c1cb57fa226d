#include "attention/top_down.h"

#include <algorithm>

namespace saccade::attention {

using saliency::Group;
using saliency::groupRange;
using saliency::kNumGroups;
using saliency::kNumWeights;

saliency::Weights oneShotWeights(const Contributions& k) {
  saliency::Weights w;
  for (int g = 0; g < kNumGroups; ++g) {
    const auto r = groupRange(static_cast<Group>(g));
    for (int i = r.begin; i < r.begin + r.size; ++i) w[i] = r.size * k.c[static_cast<std::size_t>(i)];  // eq. 5
  }
  // c sums to 1 per group up to round-off; make eq. 4 exact.
  if (!w.satisfiesGroupSums(1e-12)) w.enforceGroupSums();
  return w;
}

WeightKalman::Vector measurement(const Contributions& k) {
  WeightKalman::Vector y(kNumWeights);
  for (int i = 0; i < kNumWeights; ++i) y(i) = k.c[static_cast<std::size_t>(i)];
  return y;
}

WeightKalman::Vector distractorMeasurement(const Contributions& d, const saliency::Weights& w) {
  WeightKalman::Vector y(kNumWeights);
  for (int g = 0; g < kNumGroups; ++g) {
    const auto r = groupRange(static_cast<Group>(g));
    double sum = 0;
    for (int i = r.begin; i < r.begin + r.size; ++i) {
      const double expected = w[i] / r.size;  // H w
      const double value = d.informative[static_cast<std::size_t>(g)]
                               ? std::max(0.0, 2.0 * expected - d.c[static_cast<std::size_t>(i)])
                               : expected;
      y(i) = value;
      sum += value;
    }
    // sum(2 H w - d) = 1 within a group, so sum > 0 unless w broke eq. 4.
    if (sum > 0) {
      y.segment(r.begin, r.size) /= sum;
    } else {
      y.segment(r.begin, r.size).setConstant(1.0 / r.size);
    }
  }
  return y;
}

TopDown::TopDown(const AttentionParams& params)
    : strategy_(params.strategy), distractor_noise_scale_(params.distractor_noise_scale), kalman_(params.kalman) {}

bool TopDown::onTarget(const Contributions& k) {
  if (!usesTopDown(strategy_)) return false;
  ++targets_;
  if (usesKalman(strategy_)) {
    weights_ = kalman_.update(measurement(k));
  } else {
    weights_ = oneShotWeights(k);
  }
  return true;
}

bool TopDown::onDistractor(const Contributions& k) {
  if (!learnsFromDistractors(strategy_)) return false;
  ++distractors_;
  weights_ = kalman_.update(distractorMeasurement(k, weights_), distractor_noise_scale_);
  return true;
}

void TopDown::reset() {
  weights_ = saliency::Weights{};
  kalman_.reset(weights_);
  targets_ = 0;
  distractors_ = 0;
}

}  // namespace saccade::attention
