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

#include "quatfeat/internal/numeric.hpp"
#include "quatfeat/internal/so3_coefficients.hpp"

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
