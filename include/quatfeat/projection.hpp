// quatfeat: pinhole projection of a feature quaternion in the camera frame (paper eq. 5,
// 24) and of a homogeneous world point through a posed camera (eq. 4-5), with their
// validity flags and Jacobians (docs/math.md section 4). Pixels: camera.hpp.
#pragma once

#include <Eigen/Core>

#include "quatfeat/cheirality.hpp"
#include "quatfeat/feature_quaternion.hpp"
#include "quatfeat/internal/numeric.hpp"

namespace quatfeat {

/// Why a projection is or is not usable.
enum class ProjectionStatus {
  kValid,         ///< In front of the camera, |w_z| above the tolerance.
  kBehindCamera,  ///< Projects, but the point is behind the camera (sideOfDepth: kBehind).
  /// |w_z| <= tolerance: the point is on the camera's principal plane (the plane through
  /// the centre parallel to the image), where the projection is undefined (y is set to 0).
  kOnPrincipalPlane,
};

/// A projection with its validity flag. y is finite for a finite, unit input (in pixels,
/// PinholeCamera::project, it overflows to inf where f times the normalized y does).
template <typename Scalar>
struct Projection {
  Eigen::Matrix<Scalar, 2, 1> y = Eigen::Matrix<Scalar, 2, 1>::Zero();
  ProjectionStatus status = ProjectionStatus::kOnPrincipalPlane;
  bool valid() const { return status == ProjectionStatus::kValid; }
};

/// The perspective Jacobian d [x/z, y/z] / d [x y z] = (1/z) [1 0 -y_x; 0 1 -y_y], given
/// the projection y = [x/z, y/z] and the inverse depth iz = 1/z of the point: the one
/// implementation behind every pinhole model here (projectNormalized, projectHomogeneous,
/// the BAL costs, whose p = -y has dp/dP = -perspectiveJacobian(-p, 1/P_z), and the apps).
template <typename Scalar>
Eigen::Matrix<Scalar, 2, 3> perspectiveJacobian(const Eigen::Matrix<Scalar, 2, 1>& y,
                                                const Scalar& iz) {
  Eigen::Matrix<Scalar, 2, 3> D;
  D << iz, Scalar(0), -y(0) * iz,  //
      Scalar(0), iz, -y(1) * iz;
  return D;
}

/// The perspective Jacobian at the point w (w_z != 0), with y = [w_x, w_y] / w_z taken as
/// w_xy * (1 / w_z): D = [1/w_z, 0, -w_x/w_z^2; 0, 1/w_z, -w_y/w_z^2].
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 2, 3> perspectiveJacobian(
    const Eigen::MatrixBase<Derived>& w) {
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(Derived, 3);
  using Scalar = typename Derived::Scalar;
  const Scalar iz = Scalar(1) / w(2);
  return perspectiveJacobian(Eigen::Matrix<Scalar, 2, 1>(w(0) * iz, w(1) * iz), iz);
}

namespace internal {
/// The projection status of a point with depth component wz and weight c (sideOfDepth).
template <typename Scalar>
ProjectionStatus projectionStatus(const Scalar& wz, const Scalar& c, const Scalar& tolerance) {
  switch (sideOfDepth(wz, c, tolerance)) {
    case Side::kInFront:
      return ProjectionStatus::kValid;
    case Side::kBehind:
      return ProjectionStatus::kBehindCamera;
    case Side::kOnPrincipalPlane:
      break;
  }
  return ProjectionStatus::kOnPrincipalPlane;
}
}  // namespace internal

/// Pinhole projection in normalized coordinates, y = [w_x/w_z, w_y/w_z] (eq. 5), of the
/// feature g = [w; c] in the camera frame. Defined at infinity (the scale c cancels).
/// Domain: |w_z| > tolerance; otherwise status kOnPrincipalPlane, y = 0 and no Jacobian.
/// J_y_g (2x3, optional) = dproj(w) (c I + [w x]), the derivative with respect to the
/// boxplus error of g (eq. 24 without the focal length).
/// Near the principal plane: when g comes through a rotation, w_z carries an absolute error
/// of about eps, so y's relative error is about eps / a at an angle a from the image plane
/// (float: 1e-3 at a = 1e-4 rad, and near 1e-7 rad the sign of w_z is noise). The default
/// tolerance 1e-12 is for double; in float pass about 1e-3 (docs/numeric_edges.md).
template <typename Scalar>
Projection<Scalar> projectNormalized(
    const FeatureQuaternion<Scalar>& g,
    internal::NonDeducedT<Eigen::Matrix<Scalar, 2, 3>>* J_y_g = nullptr,
    const internal::NonDeducedT<Scalar>& tolerance = Scalar(1e-12)) {
  Projection<Scalar> out;
  const Eigen::Matrix<Scalar, 3, 1> w = g.vec();
  out.status = internal::projectionStatus(w(2), g.w(), Scalar(tolerance));
  if (out.status == ProjectionStatus::kOnPrincipalPlane) return out;
  out.y << w(0) / w(2), w(1) / w(2);
  if (J_y_g != nullptr) {
    *J_y_g =
        perspectiveJacobian(w) * g.plusJacobian().template topRows<3>();  // (c I + [w x]), eq. 24
  }
  return out;
}

/// Projects the homogeneous point X = [x; w] given in frame W (p = x / w) into a camera
/// with rotation R_CW (W-coordinates to camera coordinates) and centre p_W_C (in W), in
/// normalized coordinates: P = R_CW (x - w p_W_C) (eq. 4), y = [P_x/P_z, P_y/P_z] (eq. 5).
/// Valid when the point is in front (P_z / w > 0, or P_z > 0 at w = 0, as in
/// sideOfDepth) and |P_z| > tolerance * |X|.
/// J_y_X (2x4, optional) = dproj(P) [R_CW, -R_CW p_W_C]; chain it with a
/// parameterization's homogeneousJacobian() for the Jacobian with respect to its error.
/// Scalar is X's; the pose may be any Eigen expression of that Scalar (non-deduced).
template <typename Derived, typename Scalar = typename Derived::Scalar>
Projection<Scalar> projectHomogeneous(
    const Eigen::MatrixBase<Derived>& X,
    const internal::NonDeducedT<Eigen::Matrix<Scalar, 3, 3>>& R_CW,
    const internal::NonDeducedT<Eigen::Matrix<Scalar, 3, 1>>& p_W_C,
    internal::NonDeducedT<Eigen::Matrix<Scalar, 2, 4>>* J_y_X = nullptr,
    const internal::NonDeducedT<Scalar>& tolerance = Scalar(1e-12)) {
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(Derived, 4);
  Projection<Scalar> out;
  const Eigen::Matrix<Scalar, 3, 1> P = R_CW * (X.template head<3>() - X(3) * p_W_C);
  out.status = internal::projectionStatus(P(2), Scalar(X(3)), Scalar(tolerance * X.norm()));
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
