#include "attention/kalman.h"

#include <cmath>

#include <Eigen/Cholesky>

namespace saccade::attention {

using saliency::Group;
using saliency::groupRange;
using saliency::kNumGroups;
using saliency::kNumWeights;

namespace {

constexpr int N = kNumWeights;

WeightKalman::Matrix diagonalPerGroup(const std::array<double, kNumGroups>& v) {
  WeightKalman::Matrix m = WeightKalman::Matrix::Zero(N, N);
  for (int g = 0; g < kNumGroups; ++g) {
    const auto r = groupRange(static_cast<Group>(g));
    for (int i = r.begin; i < r.begin + r.size; ++i) m(i, i) = v[static_cast<std::size_t>(g)];
  }
  return m;
}

WeightKalman::Vector toVector(const saliency::Weights& w) {
  WeightKalman::Vector x(N);
  for (int i = 0; i < N; ++i) x(i) = w[i];
  return x;
}

}  // namespace

WeightKalman::WeightKalman(const KalmanParams& params, const saliency::Weights& x0)
    : WeightKalman(diagonalPerGroup(params.q), diagonalPerGroup(params.r), diagonalPerGroup(params.p0), x0) {}

WeightKalman::WeightKalman(Matrix q, Matrix r, Matrix p0, const saliency::Weights& x0)
    : q_(std::move(q)), r_(std::move(r)), p0_(std::move(p0)), h_(measurementDiagonal()),
      s_(N, N), k_(Matrix::Zero(N, N)), pht_(N, N), tmp_(N, N), d_(constraintMatrix()), dv_(constraintValues()) {
  reset(x0);
}

WeightKalman::Vector WeightKalman::measurementDiagonal() {
  Vector h(N);
  for (int g = 0; g < kNumGroups; ++g) {
    const auto r = groupRange(static_cast<Group>(g));
    h.segment(r.begin, r.size).setConstant(1.0 / r.size);
  }
  return h;
}

WeightKalman::Matrix WeightKalman::measurementMatrix() { return measurementDiagonal().asDiagonal(); }

WeightKalman::Matrix WeightKalman::constraintMatrix() {
  Matrix d = Matrix::Zero(kNumGroups, N);
  for (int g = 0; g < kNumGroups; ++g) {
    const auto r = groupRange(static_cast<Group>(g));
    d.row(g).segment(r.begin, r.size).setOnes();
  }
  return d;
}

WeightKalman::Vector WeightKalman::constraintValues() {
  Vector d(kNumGroups);
  for (int g = 0; g < kNumGroups; ++g) d(g) = groupRange(static_cast<Group>(g)).size;
  return d;
}

void WeightKalman::reset(const saliency::Weights& x0) {
  x_ = toVector(x0);
  x_raw_ = x_;
  p_ = p0_;
  weights_ = x0;
}

const saliency::Weights& WeightKalman::update(const Vector& y, double r_scale) {
  // Predict (A = I): x- = x, P- = P + Q.
  p_ += q_;
  // Innovation covariance S = H P- H^T + R; H is diagonal, so H P H^T = (h h^T) .* P.
  pht_.noalias() = p_ * h_.asDiagonal();                 // P- H^T
  s_.noalias() = h_.asDiagonal() * pht_;                 // H P- H^T
  s_ += r_scale * r_;
  // Gain K = P- H^T S^-1, by solving S K^T = (P- H^T)^T (S symmetric positive definite).
  Eigen::LLT<Matrix> llt(s_);
  k_ = llt.solve(pht_.transpose()).transpose();
  // Correction: x = x- + K (y - H x-), P = (I - K H) P-.
  const Vector innovation = y - h_.cwiseProduct(x_);
  x_ += k_ * innovation;
  tmp_.noalias() = (k_ * h_.asDiagonal()) * p_;
  p_ -= tmp_;
  p_ = 0.5 * (p_ + p_.transpose()).eval();  // keep P symmetric against round-off
  x_raw_ = x_;
  project();
  return weights_;
}

void WeightKalman::project() {
  // Eq. 4 as an equality constraint D x = d. With group-uniform noise the correction already keeps
  // every group sum (docs/model.md); otherwise the estimate is projected in the metric of P
  // (x <- x - P D^T (D P D^T)^-1 (D x - d)), the minimum-variance constrained estimate.
  const Vector violation = d_ * x_ - dv_;
  if (violation.cwiseAbs().maxCoeff() > 1e-12) {
    const Matrix pdt = p_ * d_.transpose();
    const Matrix dpd = d_ * pdt;
    Eigen::LDLT<Matrix> ldlt(dpd);
    if (ldlt.info() == Eigen::Success && ldlt.isPositive() && dpd.diagonal().minCoeff() > 1e-300) {
      x_ -= pdt * ldlt.solve(violation);
    }
  }
  for (int i = 0; i < N; ++i) weights_[i] = std::isfinite(x_(i)) ? x_(i) : 0.0;
  // Weights are gains on maps: no negative ones. Clamping (and any residual violation) is settled
  // by Weights::enforceGroupSums(), which rescales each group to its sum.
  if (!weights_.satisfiesGroupSums(1e-9)) {
    weights_.enforceGroupSums();
    for (int i = 0; i < N; ++i) x_(i) = weights_[i];
  }
}

}  // namespace saccade::attention
