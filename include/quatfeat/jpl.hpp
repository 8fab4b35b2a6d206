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

namespace quatfeat {

/// Skew-symmetric matrix [v x], so that skew(v) * w == v.cross(w).
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 3> skew(const Eigen::MatrixBase<Derived>& v) {
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(Derived, 3);
  using Scalar = typename Derived::Scalar;
  Eigen::Matrix<Scalar, 3, 3> m;
  m << Scalar(0), -v(2), v(1),  //
      v(2), Scalar(0), -v(0),   //
      -v(1), v(0), Scalar(0);
  return m;
}

/// JPL quaternion product p (x)JPL q of two [x y z w] 4-vectors (docs/math.md section 1).
template <typename DerivedP, typename DerivedQ>
Eigen::Matrix<typename DerivedP::Scalar, 4, 1> jplProduct(const Eigen::MatrixBase<DerivedP>& p,
                                                          const Eigen::MatrixBase<DerivedQ>& q) {
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(DerivedP, 4);
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(DerivedQ, 4);
  using Scalar = typename DerivedP::Scalar;
  const auto pv = p.template head<3>();
  const auto qv = q.template head<3>();
  const Scalar pw = p(3);
  const Scalar qw = q(3);
  Eigen::Matrix<Scalar, 4, 1> r;
  r.template head<3>() = pw * qv + qw * pv - pv.cross(qv);
  r(3) = pw * qw - pv.dot(qv);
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
/// T itself, in a context where template arguments are not deduced (std::type_identity
/// of C++20). Optional Jacobian outputs and tolerances use it, so that nullptr and
/// double literals can be passed for any Scalar: transform-like calls deduce Scalar from
/// the feature and the pose only.
template <typename T>
struct NonDeduced {
  using type = T;
};
template <typename T>
using NonDeducedT = typename NonDeduced<T>::type;

/// Below this squared angle the Taylor series replace sin(x)/x and atan(x)/x: there the
/// truncated terms are far below one ulp. Eigen::NumTraits covers float, double and
/// ceres::Jet (which specializes it).
template <typename Scalar>
Scalar seriesThreshold() {
  return Eigen::NumTraits<Scalar>::epsilon() * Scalar(0.01);
}

/// max_i |x_i| (0 for an empty or zero x); with comparisons only, so Jets pass through.
template <typename Derived>
typename Derived::Scalar maxAbsCoeff(const Eigen::MatrixBase<Derived>& x) {
  using Scalar = typename Derived::Scalar;
  using std::abs;
  Scalar m(0);
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    if (abs(x(i)) > m) m = abs(x(i));
  }
  return m;
}

/// |x| computed as m |x / m| with m = max |x_i|, so that it neither overflows nor
/// underflows for finite x (Eigen's norm() squares first). Returns 0 for x = 0.
template <typename Derived>
typename Derived::Scalar scaledNorm(const Eigen::MatrixBase<Derived>& x) {
  using Scalar = typename Derived::Scalar;
  const Scalar m = maxAbsCoeff(x);
  if (!(m > Scalar(0))) return Scalar(0);
  return m * (x / m).norm();
}

/// x / |x| with the scaling of scaledNorm(). Domain: x finite and non-zero.
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, Derived::RowsAtCompileTime, 1> scaledNormalize(
    const Eigen::MatrixBase<Derived>& x) {
  const Eigen::Matrix<typename Derived::Scalar, Derived::RowsAtCompileTime, 1> y = x / maxAbsCoeff(x);
  return y / y.norm();
}
}  // namespace internal

/// Exponential chart (docs/math.md section 2): Exp(d) = [sin|d| d/|d| ; cos|d|].
/// Defined for every finite d; |d| is the half-angle of the equivalent rotation.
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 4, 1> expMap(const Eigen::MatrixBase<Derived>& d) {
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(Derived, 3);
  using Scalar = typename Derived::Scalar;
  using std::cos;
  using std::sin;
  using std::sqrt;
  const Scalar theta2 = d.squaredNorm();
  Eigen::Matrix<Scalar, 4, 1> q;
  if (theta2 < internal::seriesThreshold<Scalar>()) {
    // sin(t)/t = 1 - t^2/6 + ..., cos(t) = 1 - t^2/2 + ...; exact derivatives at 0 for Jets.
    q.template head<3>() = (Scalar(1) - theta2 / Scalar(6)) * d;
    q(3) = Scalar(1) - theta2 / Scalar(2);
  } else {
    const Scalar theta = sqrt(theta2);
    q.template head<3>() = (sin(theta) / theta) * d;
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
      r << Scalar(EIGEN_PI), Scalar(0), Scalar(0);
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
/// d = 0 is zero (F^T q = 0), so F is still the Jacobian. Domain: d finite, q unit.
template <typename DerivedQ, typename DerivedD>
Eigen::Matrix<typename DerivedQ::Scalar, 4, 1> boxplusCoeffs(const Eigen::MatrixBase<DerivedQ>& q,
                                                             const Eigen::MatrixBase<DerivedD>& d) {
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(DerivedQ, 4);
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(DerivedD, 3);
  using Scalar = typename DerivedQ::Scalar;
  const Eigen::Matrix<Scalar, 4, 1> e = expMap(d);
  // jplProduct(e, q), written out: compilers keep the generic call out of line here.
  Eigen::Matrix<Scalar, 4, 1> r;
  r(0) = e(3) * q(0) + q(3) * e(0) - (e(1) * q(2) - e(2) * q(1));
  r(1) = e(3) * q(1) + q(3) * e(1) - (e(2) * q(0) - e(0) * q(2));
  r(2) = e(3) * q(2) + q(3) * e(2) - (e(0) * q(1) - e(1) * q(0));
  r(3) = e(3) * q(3) - (e(0) * q(0) + e(1) * q(1) + e(2) * q(2));
  return r * ((Scalar(3) - r.squaredNorm()) / Scalar(2));
}

/// Rotation matrix exp([theta x]) (Rodrigues), the rotation by |theta| about theta.
/// The pose error of transform() is R = so3Exp(-theta~) R^ = (I - [theta~ x]) R^ + O(theta~^2).
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 3> so3Exp(const Eigen::MatrixBase<Derived>& theta) {
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(Derived, 3);
  using Scalar = typename Derived::Scalar;
  using std::sin;
  using std::sqrt;
  const Scalar t2 = theta.squaredNorm();
  const Eigen::Matrix<Scalar, 3, 3> K = skew(theta);
  Scalar a, b;  // sin(t)/t and (1 - cos t)/t^2
  if (t2 < internal::seriesThreshold<Scalar>()) {
    a = Scalar(1) - t2 / Scalar(6);
    b = Scalar(0.5) - t2 / Scalar(24);
  } else {
    const Scalar t = sqrt(t2);
    a = sin(t) / t;
    // 1 - cos(t) = 2 sin^2(t/2): no cancellation for small t (the effect on R is at the
    // ulp level, but b itself stays accurate, e.g. for callers that use it in Jets).
    const Scalar h = sin(t / Scalar(2)) / t;
    b = Scalar(2) * h * h;
  }
  return Eigen::Matrix<Scalar, 3, 3>::Identity() + a * K + b * K * K;
}

}  // namespace quatfeat
