// quatfeat: camera measurement models of a feature quaternion in the camera frame
// (paper eq. 5, 24-28; docs/math.md section 4).
#pragma once

#include <cmath>
#include <stdexcept>

#include <Eigen/Core>

#include "quatfeat/feature_quaternion.hpp"

namespace quatfeat {

/// Why a projection is or is not usable.
enum class ProjectionStatus {
  kValid,         ///< In front of the camera, |w_z| above the tolerance.
  kBehindCamera,  ///< Projects, but the point is behind the camera (w_z / c < 0).
  /// |w_z| <= tolerance: the point is on the camera's principal plane (the plane through
  /// the centre parallel to the image), where the projection is undefined (y is set to 0).
  kOnPrincipalPlane,
};

/// A projection with its validity flag. y is always finite.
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
using quatfeat::perspectiveJacobian;  // its former place

/// Cheirality of a homogeneous point [w; c] in the camera frame (docs/math.md section 4).
/// For c != 0 the point is in front when w_z / c > 0. At c = 0 (infinity), f and -f are the
/// same point; quatfeat's convention is in front when w_z > 0, the sign FromBearing() gives
/// a bearing that the camera sees.
template <typename Scalar>
ProjectionStatus cheirality(const Scalar& wz, const Scalar& c, const Scalar& tolerance) {
  using std::abs;
  if (!(abs(wz) > tolerance)) return ProjectionStatus::kOnPrincipalPlane;
  const bool in_front = (c == Scalar(0)) ? (wz > Scalar(0)) : ((wz > Scalar(0)) == (c > Scalar(0)));
  return in_front ? ProjectionStatus::kValid : ProjectionStatus::kBehindCamera;
}
}  // namespace internal

/// Pinhole projection in normalized coordinates, y = [w_x/w_z, w_y/w_z] (eq. 5), of the
/// feature g = [w; c] in the camera frame. Defined at infinity (the scale c cancels).
/// Domain: |w_z| > tolerance; otherwise status kOnPrincipalPlane, y = 0 and no Jacobian.
/// J_y_g (2x3, optional) = dproj(w) (c I + [w x]), the derivative with respect to the
/// boxplus error of g (eq. 24 without the focal length).
template <typename Scalar>
Projection<Scalar> projectNormalized(
    const FeatureQuaternion<Scalar>& g,
    internal::NonDeducedT<Eigen::Matrix<Scalar, 2, 3>>* J_y_g = nullptr,
    const internal::NonDeducedT<Scalar>& tolerance = Scalar(1e-12)) {
  Projection<Scalar> out;
  const Eigen::Matrix<Scalar, 3, 1> w = g.vec();
  out.status = internal::cheirality(w(2), g.w(), tolerance);
  if (out.status == ProjectionStatus::kOnPrincipalPlane) return out;
  out.y << w(0) / w(2), w(1) / w(2);
  if (J_y_g != nullptr) {
    *J_y_g =
        perspectiveJacobian(w) * g.plusJacobian().template topRows<3>();  // (c I + [w x]), eq. 24
  }
  return out;
}

/// Pinhole intrinsics: y_px = [fx x + cx, fy y + cy] for normalized coordinates [x, y].
template <typename Scalar>
class PinholeCamera {
 public:
  /// Throws std::invalid_argument unless fx, fy are finite and > 0 and cx, cy finite.
  PinholeCamera(const Scalar& fx, const Scalar& fy, const Scalar& cx, const Scalar& cy)
      : fx_(fx), fy_(fy), cx_(cx), cy_(cy) {
    using std::isfinite;
    if (!(isfinite(fx) && isfinite(fy) && fx > Scalar(0) && fy > Scalar(0))) {
      throw std::invalid_argument("quatfeat::PinholeCamera: focal lengths must be finite and > 0");
    }
    if (!(isfinite(cx) && isfinite(cy))) {
      throw std::invalid_argument("quatfeat::PinholeCamera: principal point must be finite");
    }
  }

  /// Pixel projection of g (eq. 24): y = f [w_x/w_z, w_y/w_z] + c, with J_y_g (2x3)
  /// with respect to the boxplus error of g. Same domain and flag as projectNormalized.
  Projection<Scalar> project(const FeatureQuaternion<Scalar>& g,
                             Eigen::Matrix<Scalar, 2, 3>* J_y_g = nullptr,
                             const Scalar& tolerance = Scalar(1e-12)) const {
    Projection<Scalar> out = projectNormalized(g, J_y_g, tolerance);
    if (out.status == ProjectionStatus::kOnPrincipalPlane) return out;
    out.y = toPixels(out.y);
    if (J_y_g != nullptr) {
      J_y_g->row(0) *= fx_;
      J_y_g->row(1) *= fy_;
    }
    return out;
  }

  /// Normalized -> pixel coordinates.
  Eigen::Matrix<Scalar, 2, 1> toPixels(const Eigen::Matrix<Scalar, 2, 1>& xn) const {
    return Eigen::Matrix<Scalar, 2, 1>(fx_ * xn(0) + cx_, fy_ * xn(1) + cy_);
  }
  /// Pixel -> normalized coordinates.
  Eigen::Matrix<Scalar, 2, 1> toNormalized(const Eigen::Matrix<Scalar, 2, 1>& px) const {
    return Eigen::Matrix<Scalar, 2, 1>((px(0) - cx_) / fx_, (px(1) - cy_) / fy_);
  }

  const Scalar& fx() const { return fx_; }
  const Scalar& fy() const { return fy_; }
  const Scalar& cx() const { return cx_; }
  const Scalar& cy() const { return cy_; }

 private:
  Scalar fx_, fy_, cx_, cy_;
};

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
