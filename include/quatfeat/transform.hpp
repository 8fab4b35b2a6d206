// quatfeat: moving a feature quaternion between frames (paper eq. 14-23, docs/math.md section 3).
#pragma once

#include <Eigen/Core>

#include "quatfeat/feature_quaternion.hpp"
#include "quatfeat/internal/numeric.hpp"
#include "quatfeat/jpl.hpp"
#include "quatfeat/so3.hpp"

namespace quatfeat {

/// The homogeneous transformation of eq. 15 applied to a homogeneous 4-vector h = [v; b]:
/// T h = [R_KJ (v - b p_J_K); b]. Not normalized.
/// Scalar is h's alone: R_KJ and p_J_K are in non-deduced contexts, so any Eigen
/// expression of that Scalar (Matrix3d::Identity(), R.transpose(), -R * t) is accepted and
/// evaluated once into a temporary.
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 4, 1> transformHomogeneous(
    const Eigen::MatrixBase<Derived>& h,
    const internal::NonDeducedT<Eigen::Matrix<typename Derived::Scalar, 3, 3>>& R_KJ,
    const internal::NonDeducedT<Eigen::Matrix<typename Derived::Scalar, 3, 1>>& p_J_K) {
  using Scalar = typename Derived::Scalar;
  Eigen::Matrix<Scalar, 4, 1> th;
  th.template head<3>() = R_KJ * (h.template head<3>() - h(3) * p_J_K);
  th(3) = h(3);
  return th;
}

/// The feature f, given in frame J, expressed in frame K: g = T f / |T f| (eq. 15) with
/// T = [R_KJ, -R_KJ p_J_K; 0, 1]. R_KJ maps J-coordinates to K-coordinates and p_J_K is
/// K's origin in J-coordinates. Defined for every unit f and rotation R_KJ (T is
/// invertible, so |T f| > 0); g is finite while R_KJ (v - b p_J_K) is representable,
/// which |p_J_K| <= max / 4 guarantees (|T f| is taken scaled, so its square may
/// overflow or underflow), b = 0 and subnormal b included. The Jacobians match central
/// differences through boxplus/boxminus at depths 1e-30 to 1e39 and at infinity
/// (docs/numeric_edges.md).
///
/// Jacobians (optional, computed only when asked for; docs/math.md section 3):
/// - J_g_f (3x3): d g~ / d f~ = (1/s) G^T T F, s = |T f| (eq. 22 with c/b written 1/s,
///   which has no 0/0 at b = 0).
/// - J_g_pose (3x6): d g~ / d [theta~; p~], with the pose error R_KJ = (I - [theta~ x]) R^,
///   p_J_K = p^ + p~: (1/s) G^T [[R^ (v - b p^)] x, -b R^; 0, 0] (eq. 23 as re-derived).
/// Here f~, g~ are the boxplus errors of f and g. J_g_f grows like |T F| / s <=
/// 2 (1 + |p_J_K|) / s, which is mathematically large (about |p_J_K|^2) where a far
/// feature sits near K's origin; it is finite while that bound is representable.
///
/// Scalar is deduced from f alone: R_KJ, p_J_K and the Jacobian outputs are in
/// non-deduced contexts (internal::NonDeducedT), so R_KJ and p_J_K can be any Eigen
/// expression of that Scalar (Matrix3d::Identity(), Vector3d::Zero(), R.transpose(),
/// -R * t; each is evaluated once into a temporary), and a literal nullptr can be passed
/// for either Jacobian.
template <typename Scalar>
FeatureQuaternion<Scalar> transform(
    const FeatureQuaternion<Scalar>& f,
    const internal::NonDeducedT<Eigen::Matrix<Scalar, 3, 3>>& R_KJ,
    const internal::NonDeducedT<Eigen::Matrix<Scalar, 3, 1>>& p_J_K,
    internal::NonDeducedT<Eigen::Matrix<Scalar, 3, 3>>* J_g_f = nullptr,
    internal::NonDeducedT<Eigen::Matrix<Scalar, 3, 6>>* J_g_pose = nullptr) {
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
  using Vector4 = Eigen::Matrix<Scalar, 4, 1>;
  const Vector4& fc = f.coeffs();
  const Scalar b = fc(3);
  const Vector3 r = R_KJ * (fc.template head<3>() - b * p_J_K);  // R (v - b p)
  Vector4 tf;  // eq. 15 (no comma initializer: g++ 12 -Warray-bounds false positive)
  tf.template head<3>() = r;
  tf(3) = b;
  const Scalar s = internal::scaledNorm(tf);  // |T f|^2 may over- or underflow
  const Vector4 gc = tf / s;
  if (J_g_f != nullptr || J_g_pose != nullptr) {
    const Scalar inv_s = Scalar(1) / s;
    const Eigen::Matrix<Scalar, 3, 4> Gt =
        FeatureQuaternion<Scalar>::plusJacobianOf(gc).transpose();  // G^T, eq. 16
    if (J_g_f != nullptr) {
      // T F without forming T: the columns of F pushed through eq. 15.
      const Eigen::Matrix<Scalar, 4, 3> F = f.plusJacobian();
      Eigen::Matrix<Scalar, 4, 3> TF;
      TF.template topRows<3>() =
          R_KJ * (F.template topRows<3>() - p_J_K * F.template bottomRows<1>());
      TF.template bottomRows<1>() = F.template bottomRows<1>();
      *J_g_f = inv_s * Gt * TF;  // eq. 22
    }
    if (J_g_pose != nullptr) {
      // Only the top three rows of dT f are non-zero, so only G^T's first three columns.
      const auto Gt3 = Gt.template leftCols<3>();
      J_g_pose->template leftCols<3>() = inv_s * Gt3 * skew(r);       // theta~ block
      J_g_pose->template rightCols<3>() = (-inv_s * b) * Gt3 * R_KJ;  // p~ block
    }
  }
  return FeatureQuaternion<Scalar>::FromUnitCoeffsUnchecked(gc);
}

}  // namespace quatfeat
