// quatfeat internal: the coefficients shared by Exp, J_l and J_r of SO(3) (so3.hpp explains
// them); not part of the API.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "quatfeat/internal/numeric.hpp"

namespace quatfeat::internal {

/// The coefficients a = sin(t)/t, b = (1 - cos t)/t^2, c = (t - sin t)/t^3 of t^2 = |theta|^2
/// (file comment).
template <typename Scalar>
struct So3Coefficients {
  Scalar a, b, c;
};

/// So3Coefficients of t2 = t^2 >= 0. b and c are within a few ulps (relative) for every t,
/// a within a few ulps of sin(t)/t at t = sqrt(t2) rounded (sin is ill-conditioned near pi):
/// - a, b: below seriesThreshold() their series (exact derivatives at 0 for Jets); above,
///   b = 2 (sin(t/2) / t)^2, since 1 - cos t = 2 sin^2(t/2) does not cancel for small t.
/// - c: t - sin t cancels for small t (relative error about 3 eps / t^2), so for t^2 < 1/2
///   c is its Taylor series sum_k (-t^2)^k / (2k + 3)! to k = 6 (truncation below 1 ulp);
///   at t^2 >= 1/2 the direct formula loses at most 6 eps.
template <typename Scalar>
So3Coefficients<Scalar> so3Coefficients(const Scalar& t2) {
  using std::sin;
  using std::sqrt;
  So3Coefficients<Scalar> k;
  const bool c_series = t2 < Scalar(0.5);
  if (c_series) {
    k.c = Scalar(1.0 / 6.0) - t2 * (Scalar(1.0 / 120.0) -
                                    t2 * (Scalar(1.0 / 5040.0) -
                                          t2 * (Scalar(1.0 / 362880.0) -
                                                t2 * (Scalar(1.0 / 39916800.0) -
                                                      t2 * (Scalar(1.0 / 6227020800.0) -
                                                            t2 * Scalar(1.0 / 1307674368000.0))))));
  }
  if (t2 < seriesThreshold<Scalar>()) {
    k.a = Scalar(1) - t2 / Scalar(6);
    k.b = Scalar(0.5) - t2 / Scalar(24);
    return k;
  }
  const Scalar t = sqrt(t2);
  const Scalar s = sin(t);
  k.a = s / t;
  const Scalar h = sin(t / Scalar(2)) / t;
  k.b = Scalar(2) * h * h;
  if (!c_series) k.c = (t - s) / (t2 * t);
  return k;
}

/// So3Coefficients of the rotation vector theta (3-vector).
template <typename Derived>
So3Coefficients<typename Derived::Scalar> so3CoefficientsOf(
    const Eigen::MatrixBase<Derived>& theta) {
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(Derived, 3);
  return so3Coefficients(typename Derived::Scalar(theta.squaredNorm()));
}

/// I + alpha K + beta K^2, the form of Exp, J_l and J_r (file comment).
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 3> so3Polynomial(const Eigen::Matrix<Scalar, 3, 3>& K, const Scalar& alpha,
                                          const Scalar& beta) {
  return Eigen::Matrix<Scalar, 3, 3>::Identity() + alpha * K + beta * K * K;
}

}  // namespace quatfeat::internal
