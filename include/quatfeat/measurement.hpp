// quatfeat: the unit-vector (bearing) measurement model of a feature quaternion in the
// camera frame (paper eq. 25-28; docs/math.md section 4). The perspective model is in
// projection.hpp and camera.hpp, which this header includes, so that it still provides
// every camera measurement model.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "quatfeat/camera.hpp"
#include "quatfeat/feature_quaternion.hpp"
#include "quatfeat/internal/numeric.hpp"
#include "quatfeat/projection.hpp"
#include "quatfeat/so3.hpp"

namespace quatfeat {

/// Unit-vector (cross-product) residual of eq. 25-27: y = u^ x w for the measured unit
/// bearing u^ and the feature g = [w; c] in the camera frame; 0 when the bearing is exact.
/// Defined for every g (also at infinity and for omnidirectional cameras). Rank 2.
/// u^ is expected to be unit: the residual and its Jacobians scale with |u^|.
/// - J_y_g (3x3) = [u^ x] (c I + [w x])                      (eq. 26)
/// - J_y_alpha (3x3) = -[w x][u^ x], for u = (I - [alpha x]) u^ (docs/math.md section 4; the
///   paper's eq. 27 prints -[u^ x][w x], equal only where w is parallel to u^).
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 1> unitVectorResidual(
    const FeatureQuaternion<Scalar>& g,
    const internal::NonDeducedT<Eigen::Matrix<Scalar, 3, 1>>& u_meas,
    internal::NonDeducedT<Eigen::Matrix<Scalar, 3, 3>>* J_y_g = nullptr,
    internal::NonDeducedT<Eigen::Matrix<Scalar, 3, 3>>* J_y_alpha = nullptr) {
  const Eigen::Matrix<Scalar, 3, 1> w = g.vec();
  const Eigen::Matrix<Scalar, 3, 3> Su = skew(u_meas);
  if (J_y_g != nullptr) *J_y_g = Su * g.plusJacobian().template topRows<3>();
  if (J_y_alpha != nullptr) *J_y_alpha = -skew(w) * Su;
  return u_meas.cross(w);
}

/// An orthonormal basis (as the rows of a 2x3 matrix) of the plane perpendicular to u
/// (eq. 28 accepts any such basis). It is built from the coordinate axis least aligned
/// with u, so it is well conditioned for every u. Domain: u != 0 (any length; both rows
/// are normalized); u = 0 has no such plane.
template <typename Scalar>
Eigen::Matrix<Scalar, 2, 3> tangentBasis(const Eigen::Matrix<Scalar, 3, 1>& u) {
  using std::abs;
  Eigen::Matrix<Scalar, 3, 1> a = Eigen::Matrix<Scalar, 3, 1>::Zero();
  Eigen::Index k = 0;
  if (abs(u(1)) < abs(u(k))) k = 1;
  if (abs(u(2)) < abs(u(k))) k = 2;
  a(k) = Scalar(1);
  Eigen::Matrix<Scalar, 3, 1> e1 = u.cross(a);
  e1 /= e1.norm();
  Eigen::Matrix<Scalar, 3, 1> e2 = u.cross(e1);
  e2 /= e2.norm();  // |u x e1| = |u|: normalize so that a non-unit u still gives B B^T = I
  Eigen::Matrix<Scalar, 2, 3> B;
  B.row(0) = e1.transpose();
  B.row(1) = e2.transpose();
  return B;
}

/// The rank-2 reduction of the unit-vector residual (eq. 28): y' = B (u^ x w), B the 2x3
/// orthonormal basis of the plane perpendicular to u^ (tangentBasis). The residual and
/// the columns of J_y_g lie in that plane, so B loses no information about g
/// (J'^T J' == J^T J) and plays the role of the QR step's M_{1:2}^T.
/// J_y_g, J_y_alpha (2x3, optional) are B times the 3-row Jacobians, B built from u^ and
/// held fixed. J_y_alpha = -[w x][u^ x] has a component along u^, u^T J_y_alpha =
/// -(w - (w.u^) u^)^T, which B drops: it vanishes where w is parallel to u^ (zero
/// residual), so the reduction is exact there and first-order accurate near it.
/// Domain: |u^| = 1.
template <typename Scalar>
Eigen::Matrix<Scalar, 2, 1> unitVectorResidualReduced(
    const FeatureQuaternion<Scalar>& g,
    const internal::NonDeducedT<Eigen::Matrix<Scalar, 3, 1>>& u_meas,
    internal::NonDeducedT<Eigen::Matrix<Scalar, 2, 3>>* J_y_g = nullptr,
    internal::NonDeducedT<Eigen::Matrix<Scalar, 2, 3>>* J_y_alpha = nullptr) {
  const Eigen::Matrix<Scalar, 2, 3> B = tangentBasis(u_meas);
  Eigen::Matrix<Scalar, 3, 3> Jg, Ja;
  const Eigen::Matrix<Scalar, 3, 1> y = unitVectorResidual(
      g, u_meas, J_y_g != nullptr ? &Jg : nullptr, J_y_alpha != nullptr ? &Ja : nullptr);
  if (J_y_g != nullptr) *J_y_g = B * Jg;
  if (J_y_alpha != nullptr) *J_y_alpha = B * Ja;
  return B * y;
}

}  // namespace quatfeat
