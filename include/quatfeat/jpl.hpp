// quatfeat: the JPL quaternion product, the exponential chart on S^3 and small helpers.
//
// Storage everywhere is [x y z w] = [vector; scalar], the order of
// Eigen::Quaternion::coeffs(). The product is the JPL one (docs/math.md section 1):
//
//   p (x)JPL q = [ p_w q_v + q_w p_v - p_v x q_v ;  p_w q_w - p_v . q_v ]
//
// which equals q *Hamilton p. Every function here is templated on Scalar so that
// ceres::Jet passes through.
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "quatfeat/constants.hpp"
#include "quatfeat/internal/numeric.hpp"

namespace quatfeat {

/// JPL quaternion product p (x)JPL q of two [x y z w] 4-vectors (docs/math.md section 1),
/// the one kernel behind boxplusCoeffs(), FeatureQuaternion::boxminus and
/// FeatureQuaternionManifold::Minus. Written out component by component and forced inline:
/// compilers keep the equivalent Eigen expression (pw qv + qw pv - pv x qv) out of line in
/// the boxplus hot path. The dot product is summed left to right for every Scalar (Eigen
/// orders a 3-term dot by its vectorization: the same for double with SSE2, the last two
/// terms first for float and Jets).
template <typename DerivedP, typename DerivedQ>
EIGEN_ALWAYS_INLINE Eigen::Matrix<typename DerivedP::Scalar, 4, 1> jplProduct(
    const Eigen::MatrixBase<DerivedP>& p, const Eigen::MatrixBase<DerivedQ>& q) {
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(DerivedP, 4);
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(DerivedQ, 4);
  Eigen::Matrix<typename DerivedP::Scalar, 4, 1> r;
  r(0) = p(3) * q(0) + q(3) * p(0) - (p(1) * q(2) - p(2) * q(1));
  r(1) = p(3) * q(1) + q(3) * p(1) - (p(2) * q(0) - p(0) * q(2));
  r(2) = p(3) * q(2) + q(3) * p(2) - (p(0) * q(1) - p(1) * q(0));
  r(3) = p(3) * q(3) - (p(0) * q(0) + p(1) * q(1) + p(2) * q(2));
  return r;
}

/// Inverse (conjugate) of a unit quaternion: [-v; w].
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 4, 1> quaternionInverse(
    const Eigen::MatrixBase<Derived>& q) {
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(Derived, 4);
  Eigen::Matrix<typename Derived::Scalar, 4, 1> r;
  r << -q(0), -q(1), -q(2), q(3);
  return r;
}

namespace internal {

/// Below this squared angle (|d| < 1/2) expMap takes sin|d| / |d| and cos|d| from their
/// Taylor polynomials in |d|^2: no square root, no division and no libm call. The first
/// terms dropped, x^8 / 17! and x^9 / 18! at x = |d|^2 = 1/4, are 4e-20 and 6e-22, far
/// below half an ulp of the results (>= 0.95 and >= 0.87), so the polynomials are as
/// accurate as sin and cos themselves, for float, double and Jets (whose derivatives
/// they also carry: exact at d = 0).
template <typename Scalar>
Scalar expPolynomialThreshold() {
  return Scalar(0.25);
}

/// sin(t) / t = sum_k (-1)^k x^k / (2k+1)! through k = 7, x = t^2, by Horner's rule
/// (within 1.1 ulp of sin(t) / t once multiplied by t; Estrin's shorter chain measured no
/// faster and twice as far).
template <typename Scalar>
Scalar sincSeries(const Scalar& x) {
  return Scalar(1) -
         x * (Scalar(1.0 / 6) -
              x * (Scalar(1.0 / 120) -
                   x * (Scalar(1.0 / 5040) -
                        x * (Scalar(1.0 / 362880) - x * (Scalar(1.0 / 39916800) -
                                                         x * (Scalar(1.0 / 6227020800) -
                                                              x * Scalar(1.0 / 1307674368000)))))));
}

/// cos(t) = sum_k (-1)^k x^k / (2k)! through k = 8, x = t^2, by Horner's rule (within
/// 0.7 ulp).
template <typename Scalar>
Scalar cosSeries(const Scalar& x) {
  return Scalar(1) - x * (Scalar(1.0 / 2) -
                          x * (Scalar(1.0 / 24) -
                               x * (Scalar(1.0 / 720) -
                                    x * (Scalar(1.0 / 40320) -
                                         x * (Scalar(1.0 / 3628800) -
                                              x * (Scalar(1.0 / 479001600) -
                                                   x * (Scalar(1.0 / 87178291200) -
                                                        x * Scalar(1.0 / 20922789888000))))))));
}

}  // namespace internal

/// Exponential chart (docs/math.md section 2): Exp(d) = [sin|d| d/|d| ; cos|d|].
/// Defined for every finite d whose norm |d| is finite too (each |d_i| <= max / sqrt(3)
/// suffices; beyond, |d| itself is not representable); |d| is the half-angle of the
/// equivalent rotation. Below |d| = 1/2 (every step of an optimizer near convergence) the
/// Taylor polynomials of internal::sincSeries / cosSeries, above it sin and cos.
template <typename Derived>
EIGEN_ALWAYS_INLINE Eigen::Matrix<typename Derived::Scalar, 4, 1> expMap(
    const Eigen::MatrixBase<Derived>& d) {
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(Derived, 3);
  using Scalar = typename Derived::Scalar;
  using std::cos;
  using std::isfinite;
  using std::sin;
  using std::sqrt;
  const Scalar theta2 = d.squaredNorm();
  Eigen::Matrix<Scalar, 4, 1> q;
  if (theta2 < internal::expPolynomialThreshold<Scalar>()) {
    q.template head<3>() = internal::sincSeries(theta2) * d;
    q(3) = internal::cosSeries(theta2);
  } else if (isfinite(theta2)) {
    const Scalar theta = sqrt(theta2);
    q.template head<3>() = (sin(theta) / theta) * d;
    q(3) = cos(theta);
  } else {
    // |d|^2 overflows beyond |d| = sqrt(max) (1.8e19 in float): |d| scaled, and d / |d|
    // first so that sin|d| / |d| cannot become subnormal.
    const Scalar theta = internal::scaledNorm(d);
    q.template head<3>() = (d / theta) * sin(theta);
    q(3) = cos(theta);
  }
  return q;
}

/// Logarithm of the chart (docs/math.md section 2): Log(q) = atan2(|q_v|, q_w) q_v / |q_v|.
/// The angle is taken over [0, pi] with no sign flip, so expMap(logMap(q)) == q for every
/// unit q, including q_w < 0. At q = [0 0 0 -1] (|d| = pi, any axis) it returns [pi 0 0].
/// For a unit q the result has |d| <= pi.
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 1> logMap(const Eigen::MatrixBase<Derived>& q) {
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(Derived, 4);
  using Scalar = typename Derived::Scalar;
  using std::atan2;
  using std::sqrt;
  const auto qv = q.template head<3>();
  const Scalar w = q(3);
  const Scalar n2 = qv.squaredNorm();
  if (n2 < internal::seriesThreshold<Scalar>()) {
    if (w > Scalar(0)) {
      // atan(n/w)/n = (1/w)(1 - n^2/(3 w^2)) + O(n^4)
      return (Scalar(1) / w - n2 / (Scalar(3) * w * w * w)) * qv;
    }
    if (qv(0) == Scalar(0) && qv(1) == Scalar(0) && qv(2) == Scalar(0)) {
      Eigen::Matrix<Scalar, 3, 1> r;
      r << Scalar(kPi<double>), Scalar(0), Scalar(0);
      return r;
    }
    // w <= 0 with a tiny vector part: |d| near pi. n2 may have underflowed (or be
    // subnormal), so take the direction from the scaled norm.
    const Scalar n = internal::scaledNorm(qv);
    return (atan2(n, w) / n) * qv;
  }
  const Scalar n = sqrt(n2);
  return (atan2(n, w) / n) * qv;
}

/// boxplus on coefficients: Exp(d) (x)JPL q (eq. 8, docs/math.md section 2) for a unit q, the one
/// implementation behind FeatureQuaternion::boxplus and FeatureQuaternionManifold::Plus.
/// The product of two unit quaternions is unit to rounding; one Newton step for 1/|r|,
/// r (3 - |r|^2) / 2, removes that rounding drift without a square root or a division
/// (exact to O(eps^2)), so the norm stays 1 over any number of updates. Its derivative at
/// d = 0 is zero (F^T q = 0), so F is still the Jacobian. Domain: d and |d| finite, q unit.
template <typename DerivedQ, typename DerivedD>
EIGEN_ALWAYS_INLINE Eigen::Matrix<typename DerivedQ::Scalar, 4, 1> boxplusCoeffs(
    const Eigen::MatrixBase<DerivedQ>& q, const Eigen::MatrixBase<DerivedD>& d) {
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(DerivedQ, 4);
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(DerivedD, 3);
  using Scalar = typename DerivedQ::Scalar;
  const Eigen::Matrix<Scalar, 4, 1> r = jplProduct(expMap(d), q);
  return r * ((Scalar(3) - r.squaredNorm()) / Scalar(2));
}

}  // namespace quatfeat
