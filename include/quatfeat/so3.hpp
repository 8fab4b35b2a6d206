// quatfeat: the rotation group SO(3): the skew matrix, Exp and Log of rotation vectors and
// the left and right Jacobians, each written once. Eigen only; every function is templated
// on Scalar so that ceres::Jet passes through.
//
// Exp(theta) is the rotation by |theta| about theta (Rodrigues). With K = [theta x] and
// t = |theta|, the three functions share the coefficients
//   a = sin(t)/t,  b = (1 - cos t)/t^2,  c = (t - sin t)/t^3:
//   Exp(theta)  = I + a K + b K^2,
//   J_l(theta)  = I + b K + c K^2,   Exp(theta + d) = Exp(J_l(theta) d) Exp(theta) + O(d^2),
//   J_r(theta)  = I - b K + c K^2,   Exp(theta + d) = Exp(theta) Exp(J_r(theta) d) + O(d^2),
// with J_r(theta) = J_l(-theta) = J_l(theta)^T and Exp(theta) J_r(theta) = J_l(theta).
#pragma once

#include <cmath>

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

namespace internal {
/// Below this squared angle the Taylor series replace sin(x)/x and atan(x)/x: there the
/// truncated terms are far below one ulp. Eigen::NumTraits covers float, double and
/// ceres::Jet (which specializes it).
template <typename Scalar>
Scalar seriesThreshold() {
  return Eigen::NumTraits<Scalar>::epsilon() * Scalar(0.01);
}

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
}  // namespace internal

/// Rotation matrix Exp(theta) = exp([theta x]) (Rodrigues), the rotation by |theta| about
/// theta. Defined for every finite theta.
/// The pose error of transform() is R = so3Exp(-theta~) R^ = (I - [theta~ x]) R^ + O(theta~^2).
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 3> so3Exp(const Eigen::MatrixBase<Derived>& theta) {
  const auto k = internal::so3CoefficientsOf(theta);
  return internal::so3Polynomial(skew(theta), k.a, k.b);
}

/// Rotation vector of a rotation matrix R: the theta with so3Exp(theta) == R (to rounding)
/// and |theta| <= pi; at |theta| = pi the sign of theta is arbitrary. Through the unit
/// quaternion of R (Eigen's, robust near 0 and pi, unlike acos of the trace): the angle is
/// 2 atan2(|q_v|, |q_w|), the axis q_v / |q_v| with the sign of q_w, the same bits as
/// Eigen::AngleAxis(R).angle() * axis() (except that below the squared half-angle
/// seriesThreshold() the series 2 q_v / q_w takes over, so that Jets get exact
/// derivatives at R = I). Domain: R a rotation matrix.
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 1> so3Log(const Eigen::MatrixBase<Derived>& R) {
  EIGEN_STATIC_ASSERT_MATRIX_SPECIFIC_SIZE(Derived, 3, 3);
  using Scalar = typename Derived::Scalar;
  using std::abs;
  using std::atan2;
  using std::sqrt;
  const Eigen::Quaternion<Scalar> q(R);
  const Eigen::Matrix<Scalar, 3, 1> v = q.vec();
  const Scalar w = q.w();
  const Scalar n2 = v.squaredNorm();
  if (n2 < internal::seriesThreshold<Scalar>()) {
    // 2 atan2(n, |w|) / n = (2 / |w|) (1 - n^2 / (3 w^2) + ...), the n^2 term below one ulp.
    return ((w < Scalar(0) ? Scalar(-2) : Scalar(2)) / abs(w)) * v;
  }
  const Scalar n = sqrt(n2);
  return (Scalar(2) * atan2(n, abs(w))) * (v / (w < Scalar(0) ? Scalar(-n) : n));
}

/// The left Jacobian of SO(3), J_l(theta) = I + b K + c K^2 (file comment):
/// so3Exp(theta + d) = so3Exp(J_l(theta) d) so3Exp(theta) + O(d^2). Defined for every
/// finite theta; invertible for |theta| < 2 pi.
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 3> so3LeftJacobian(
    const Eigen::MatrixBase<Derived>& theta) {
  const auto k = internal::so3CoefficientsOf(theta);
  return internal::so3Polynomial(skew(theta), k.b, k.c);
}

/// The right Jacobian of SO(3), J_r(theta) = J_l(-theta) = I - b K + c K^2 (file comment):
/// so3Exp(theta + d) = so3Exp(theta) so3Exp(J_r(theta) d) + O(d^2). Defined for every
/// finite theta; invertible for |theta| < 2 pi.
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 3> so3RightJacobian(
    const Eigen::MatrixBase<Derived>& theta) {
  using Scalar = typename Derived::Scalar;
  const internal::So3Coefficients<Scalar> k = internal::so3CoefficientsOf(theta);
  return internal::so3Polynomial(skew(theta), Scalar(-k.b), k.c);
}

}  // namespace quatfeat
