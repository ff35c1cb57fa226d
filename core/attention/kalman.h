// The Kalman filter on the 45 weights (eqs. 6-10, strategy B1T1K1): state x = w, A = I,
// measurement y = c with H of eq. 10, Q, R, P0 from configuration, projected onto the group sums
// of eq. 4 after every step. Thread-bound (holds the state and preallocated work matrices).
#pragma once

#include <Eigen/Core>

#include "attention/params.h"
#include "saliency/weights.h"

namespace saccade::attention {

class WeightKalman {
 public:
  using Vector = Eigen::VectorXd;
  using Matrix = Eigen::MatrixXd;

  // Diagonal Q, R, P0 per group from params (params must be valid); x0 the starting weights.
  explicit WeightKalman(const KalmanParams& params, const saliency::Weights& x0 = saliency::Weights{});
  // Any symmetric positive semi-definite Q, P0 and positive definite R (45 x 45).
  WeightKalman(Matrix q, Matrix r, Matrix p0, const saliency::Weights& x0 = saliency::Weights{});

  // H of eq. 10: diag(1/3 I3, 1/6 I6, 1/12 I12, 1/24 I24), so that H w = c for w of eq. 5.
  static Vector measurementDiagonal();
  static Matrix measurementMatrix();
  // The constraint D x = d of eq. 4: one row per group, d = (3, 6, 12, 24).
  static Matrix constraintMatrix();
  static Vector constraintValues();

  // One step (predict with A = I and Q, correct with y and R scaled by r_scale), then the
  // projection onto eq. 4. y must be 45 long with every group summing to 1 (a contribution vector).
  const saliency::Weights& update(const Vector& y, double r_scale = 1.0);

  void reset(const saliency::Weights& x0);
  const saliency::Weights& weights() const { return weights_; }
  const Vector& state() const { return x_; }
  const Matrix& covariance() const { return p_; }
  const Matrix& lastGain() const { return k_; }
  // The state right after the correction, before the projection onto eq. 4 (for tests and docs).
  const Vector& unprojectedState() const { return x_raw_; }

 private:
  void project();

  Matrix q_, r_, p0_, p_;
  Vector h_;  // diagonal of H
  Vector x_, x_raw_;
  // Work space, sized once.
  Matrix s_, k_, pht_, tmp_;
  Matrix d_;  // 4 x 45
  Vector dv_;
  saliency::Weights weights_;
};

}  // namespace saccade::attention
