// The Kalman filter on the weights (eqs. 6-10), eq. 4 after every update, convergence, and the
// strategies' update rules including B1T1K1D's negative evidence.
#include <gtest/gtest.h>

#include <random>

#include <Eigen/Dense>

#include "attention/kalman.h"
#include "attention/top_down.h"

using namespace saccade::attention;
using namespace saccade::saliency;

namespace {

// A contribution vector with the CM part (0.2, 0.6, 0.2) and random shares elsewhere.
Contributions randomContributions(std::mt19937& rng, bool fixed_cm = true) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Contributions k;
  for (int i = 0; i < kNumWeights; ++i) k.v[static_cast<std::size_t>(i)] = u(rng);
  if (fixed_cm) {
    k.v[0] = 0.2, k.v[1] = 0.6, k.v[2] = 0.2;
  }
  normaliseContributions(k);
  return k;
}

}  // namespace

TEST(Kalman, MeasurementMatrixIsEquationTen) {
  const auto h = WeightKalman::measurementMatrix();
  EXPECT_DOUBLE_EQ(h(0, 0), 1.0 / 3);
  EXPECT_DOUBLE_EQ(h(2, 2), 1.0 / 3);
  EXPECT_DOUBLE_EQ(h(3, 3), 1.0 / 6);
  EXPECT_DOUBLE_EQ(h(8, 8), 1.0 / 6);
  EXPECT_DOUBLE_EQ(h(9, 9), 1.0 / 12);
  EXPECT_DOUBLE_EQ(h(20, 20), 1.0 / 12);
  EXPECT_DOUBLE_EQ(h(21, 21), 1.0 / 24);
  EXPECT_DOUBLE_EQ(h(44, 44), 1.0 / 24);
  EXPECT_EQ(h.cwiseAbs().sum(), 4.0);  // diagonal only: 3/3 + 6/6 + 12/12 + 24/24
}

TEST(Kalman, OneStepEqualsHandComputation) {
  // Defaults: P0 = 1, Q = 0.02, R_CM = 1/9. For a CM weight from x = 1 with y = 0.6:
  //   P- = 1.02, S = (1/3)^2 1.02 + 1/9 = 2.02/9, K = 1.02 (1/3) / S = 3.06/2.02 = 1.514851...
  //   x = 1 + K (0.6 - 1/3) = 1 + (1.02/2.02)(3 * 0.6 - 1) = 1.403960...
  //   P = (1 - K/3) P- = 1.02/2.02 = 0.504950...
  KalmanParams params;
  WeightKalman kf(params);
  std::mt19937 rng(7);
  const Contributions k = randomContributions(rng);
  kf.update(measurement(k));
  EXPECT_NEAR(kf.lastGain()(1, 1), 3.06 / 2.02, 1e-12);
  EXPECT_NEAR(kf.state()(1), 1.0 + 1.02 / 2.02 * 0.8, 1e-12);
  EXPECT_NEAR(kf.state()(0), 1.0 - 1.02 / 2.02 * 0.4, 1e-12);
  EXPECT_NEAR(kf.covariance()(1, 1), 1.02 / 2.02, 1e-12);
  EXPECT_NEAR(kf.weights().cm(Channel::Colour), 1.403960396039604, 1e-12);

  // Every one of the 45 entries against the scalar hand formula of its group (all matrices are
  // diagonal here, so each weight is its own one-dimensional filter).
  for (int i = 0; i < kNumWeights; ++i) {
    const auto g = static_cast<std::size_t>(groupOf(i));
    const double n = groupRange(groupOf(i)).size;
    const double h = 1.0 / n;
    const double pm = params.p0[g] + params.q[g];
    const double s = h * h * pm + params.r[g];
    const double gain = pm * h / s;
    const double x = 1.0 + gain * (k.c[static_cast<std::size_t>(i)] - h);
    EXPECT_NEAR(kf.lastGain()(i, i), gain, 1e-12) << Weights::name(i);
    EXPECT_NEAR(kf.state()(i), x, 1e-12) << Weights::name(i);
    EXPECT_NEAR(kf.weights()[i], x, 1e-12) << Weights::name(i);
    EXPECT_NEAR(kf.covariance()(i, i), (1.0 - gain * h) * pm, 1e-12) << Weights::name(i);
  }
  // Off-diagonal terms stay zero.
  EXPECT_NEAR((kf.lastGain() - Eigen::MatrixXd(kf.lastGain().diagonal().asDiagonal())).cwiseAbs().maxCoeff(), 0.0, 1e-15);
  EXPECT_TRUE(kf.weights().satisfiesGroupSums(1e-12));
}

TEST(Kalman, DenseStepEqualsTextbookFormulas) {
  // A full (non-diagonal) Q and R: the filter's structured step must equal the textbook one.
  std::mt19937 rng(11);
  std::normal_distribution<double> n01(0.0, 1.0);
  Eigen::MatrixXd a(kNumWeights, kNumWeights), b(kNumWeights, kNumWeights);
  for (int i = 0; i < kNumWeights; ++i)
    for (int j = 0; j < kNumWeights; ++j) a(i, j) = 0.05 * n01(rng), b(i, j) = 0.01 * n01(rng);
  const Eigen::MatrixXd q = a * a.transpose() + 0.01 * Eigen::MatrixXd::Identity(kNumWeights, kNumWeights);
  const Eigen::MatrixXd r = b * b.transpose() + 0.001 * Eigen::MatrixXd::Identity(kNumWeights, kNumWeights);
  const Eigen::MatrixXd p0 = Eigen::MatrixXd::Identity(kNumWeights, kNumWeights);
  WeightKalman kf(q, r, p0);
  const Contributions k = randomContributions(rng);
  const Eigen::VectorXd y = measurement(k);
  kf.update(y);

  const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(kNumWeights, kNumWeights);
  const Eigen::MatrixXd H = WeightKalman::measurementMatrix();
  const Eigen::VectorXd x0 = Eigen::VectorXd::Ones(kNumWeights);
  const Eigen::VectorXd xm = A * x0;                                          // predict
  const Eigen::MatrixXd pm = A * p0 * A.transpose() + q;
  const Eigen::MatrixXd K = pm * H.transpose() * (H * pm * H.transpose() + r).inverse();  // gain
  const Eigen::VectorXd x = xm + K * (y - H * xm);                            // correct
  const Eigen::MatrixXd p = (Eigen::MatrixXd::Identity(kNumWeights, kNumWeights) - K * H) * pm;
  for (int i = 0; i < kNumWeights; ++i) EXPECT_NEAR(kf.unprojectedState()(i), x(i), 1e-9) << Weights::name(i);
  EXPECT_LT((kf.covariance() - 0.5 * (p + p.transpose())).cwiseAbs().maxCoeff(), 1e-9);
  // The correlated noise breaks the group sums before the projection; after it eq. 4 holds.
  EXPECT_TRUE(kf.weights().satisfiesGroupSums(1e-9));
}

TEST(Kalman, GroupSumsHoldAfterEveryKindOfUpdate) {
  std::mt19937 rng(3);
  // Group-uniform noise (the configured case), non-uniform diagonal noise (needs the projection),
  // one-shot and distractor steps, with random measurements.
  KalmanParams params;
  WeightKalman uniform(params);
  Eigen::VectorXd qd(kNumWeights), rd(kNumWeights);
  std::uniform_real_distribution<double> u(0.001, 0.2);
  for (int i = 0; i < kNumWeights; ++i) qd(i) = u(rng), rd(i) = u(rng) / 100;
  WeightKalman skewed(Eigen::MatrixXd(qd.asDiagonal()), Eigen::MatrixXd(rd.asDiagonal()),
                      Eigen::MatrixXd::Identity(kNumWeights, kNumWeights));
  AttentionParams ap;
  ap.strategy = Strategy::B1T1K1D;
  TopDown td(ap);
  for (int step = 0; step < 40; ++step) {
    const Contributions k = randomContributions(rng, false);
    EXPECT_TRUE(uniform.update(measurement(k)).satisfiesGroupSums(1e-9)) << step;
    EXPECT_TRUE(skewed.update(measurement(k)).satisfiesGroupSums(1e-9)) << step;
    EXPECT_TRUE(oneShotWeights(k).satisfiesGroupSums(1e-12)) << step;
    ASSERT_TRUE(step % 2 == 0 ? td.onTarget(k) : td.onDistractor(k));
    EXPECT_TRUE(td.weights().satisfiesGroupSums(1e-9)) << step;
  }
  // The skewed filter's raw correction did break eq. 4 (so the projection was exercised).
  const Eigen::VectorXd raw = skewed.unprojectedState();
  EXPECT_GT(std::abs(raw.head(3).sum() - 3.0), 1e-6);
}

TEST(Kalman, ConvergesTowardAConstantMeasurement) {
  std::mt19937 rng(5);
  const Contributions k = randomContributions(rng, false);
  const Weights target = oneShotWeights(k);  // the fixed point: H w = c  <=>  w = eq. 5
  WeightKalman kf(KalmanParams{});
  double previous_error = 1e9;
  for (int step = 0; step < 100; ++step) {
    kf.update(measurement(k));
    double err = 0;
    for (int i = 0; i < kNumWeights; ++i) err = std::max(err, std::abs(kf.weights()[i] - target[i]));
    EXPECT_LE(err, previous_error + 1e-12) << step;  // monotone
    previous_error = err;
  }
  EXPECT_LT(previous_error, 1e-3);
  // The covariance settles at the steady state of the scalar Riccati equation:
  // P- = (q + sqrt(q^2 + 4 q rho)) / 2 with rho = r n^2 = 1, and P = P- - q.
  const double q = 0.02;
  const double pm = (q + std::sqrt(q * q + 4 * q)) / 2;
  EXPECT_NEAR(kf.covariance()(0, 0), pm - q, 1e-9);
  EXPECT_NEAR(kf.covariance()(30, 30), pm - q, 1e-9);
}

TEST(TopDown, StrategiesUpdateAsTableOneSays) {
  std::mt19937 rng(9);
  const Contributions k = randomContributions(rng);
  for (Strategy s : {Strategy::B0T0K0, Strategy::B1T0K0}) {
    AttentionParams p;
    p.strategy = s;
    TopDown td(p);
    EXPECT_FALSE(td.onTarget(k));
    EXPECT_EQ(td.weights(), Weights::bottomUp());
  }
  AttentionParams p;
  p.strategy = Strategy::B1T1K0;
  TopDown one_shot(p);
  EXPECT_TRUE(one_shot.onTarget(k));
  EXPECT_EQ(one_shot.weights(), oneShotWeights(k));
  EXPECT_FALSE(one_shot.onDistractor(k));

  p.strategy = Strategy::B1T1K1;
  TopDown tbb(p);
  WeightKalman kf(p.kalman);
  EXPECT_TRUE(tbb.onTarget(k));
  EXPECT_EQ(tbb.weights(), kf.update(measurement(k)));
  const Weights before = tbb.weights();
  EXPECT_FALSE(tbb.onDistractor(k));  // B1T1K1 ignores distractors
  EXPECT_EQ(tbb.weights(), before);
  tbb.reset();
  EXPECT_EQ(tbb.weights(), Weights::bottomUp());
}

TEST(TopDown, DistractorLowersTheMapsThatMadeItSalient) {
  AttentionParams p;
  p.strategy = Strategy::B1T1K1D;
  TopDown td(p);
  // A distractor that is all colour (CM-C) and all RG[0]: those weights must go down.
  Contributions d;
  d.v.fill(1.0);
  d.v[0] = 0.1, d.v[1] = 0.8, d.v[2] = 0.1;
  d.v[static_cast<std::size_t>(fmIndex(Feature::RG, 0))] = 12.0;
  normaliseContributions(d);
  ASSERT_TRUE(td.onDistractor(d));
  const Weights& w = td.weights();
  EXPECT_LT(w.cm(Channel::Colour), 1.0);
  EXPECT_GT(w.cm(Channel::Intensity), 1.0);
  EXPECT_GT(w.cm(Channel::Orientation), 1.0);
  EXPECT_LT(w.fm(Feature::RG, 0), 1.0);
  EXPECT_GT(w.fm(Feature::BY, 3), 1.0);
  EXPECT_TRUE(w.satisfiesGroupSums(1e-9));

  // Hand computation of the CM measurement: H w = 1/3 each; 2/3 - (0.1, 0.8, 0.1) =
  // (0.5667, -0.1333, 0.5667) -> clamp (0.5667, 0, 0.5667) -> renormalise (0.5, 0, 0.5).
  const auto y = distractorMeasurement(d, Weights{});
  EXPECT_NEAR(y(0), 0.5, 1e-12);
  EXPECT_NEAR(y(1), 0.0, 1e-12);
  EXPECT_NEAR(y(2), 0.5, 1e-12);
  // A distractor that looks exactly like the current expectation changes nothing.
  Contributions neutral;
  neutral.v.fill(1.0);
  normaliseContributions(neutral);
  const auto y0 = distractorMeasurement(neutral, Weights{});
  for (int i = 0; i < kNumWeights; ++i) EXPECT_NEAR(y0(i), WeightKalman::measurementDiagonal()(i), 1e-12);
  // And its step is weaker than a target's: R is scaled by distractor_noise_scale.
  AttentionParams pt;
  pt.strategy = Strategy::B1T1K1;
  TopDown t(pt);
  Contributions mirrored = d;  // a target with the same profile moves CM-C up by more
  t.onTarget(mirrored);
  EXPECT_GT(t.weights().cm(Channel::Colour) - 1.0, 1.0 - w.cm(Channel::Colour));
}
