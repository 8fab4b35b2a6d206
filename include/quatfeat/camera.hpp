// quatfeat: projecting a homogeneous point through a posed pinhole camera, the measurement
// every parameterization shares (paper eq. 4-5, 37).
#pragma once

#include <Eigen/Core>

#include "quatfeat/measurement.hpp"

namespace quatfeat {

/// Projects the homogeneous point X = [x; w] given in frame W (p = x / w) into a camera
/// with rotation R_CW (W-coordinates to camera coordinates) and centre p_W_C (in W), in
/// normalized coordinates: P = R_CW (x - w p_W_C) (eq. 4), y = [P_x/P_z, P_y/P_z] (eq. 5).
/// Valid when the point is in front (P_z / w > 0, or P_z > 0 at w = 0, as in
/// internal::cheirality) and |P_z| > tolerance * |X|.
/// J_y_X (2x4, optional) = dproj(P) [R_CW, -R_CW p_W_C]; chain it with a
/// parameterization's homogeneousJacobian() for the Jacobian with respect to its error.
template <typename Scalar, typename Derived>
Projection<Scalar> projectHomogeneous(
    const Eigen::MatrixBase<Derived>& X, const Eigen::Matrix<Scalar, 3, 3>& R_CW,
    const Eigen::Matrix<Scalar, 3, 1>& p_W_C,
    internal::NonDeducedT<Eigen::Matrix<Scalar, 2, 4>>* J_y_X = nullptr,
    const internal::NonDeducedT<Scalar>& tolerance = Scalar(1e-12)) {
  Projection<Scalar> out;
  const Eigen::Matrix<Scalar, 3, 1> P = R_CW * (X.template head<3>() - X(3) * p_W_C);
  out.status = internal::cheirality(P(2), Scalar(X(3)), Scalar(tolerance * X.norm()));
  if (out.status == ProjectionStatus::kOnPrincipalPlane) return out;
  out.y << P(0) / P(2), P(1) / P(2);
  if (J_y_X != nullptr) {
    const Eigen::Matrix<Scalar, 2, 3> D = perspectiveJacobian(P);
    J_y_X->template leftCols<3>() = D * R_CW;
    J_y_X->template rightCols<1>() = -D * (R_CW * p_W_C);
  }
  return out;
}

}  // namespace quatfeat
