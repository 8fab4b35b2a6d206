// quatfeat: the BAL reprojection error of an anchored inverse-depth point, autodiff functors
// and analytic cost functions, and the conversions to and from homogeneous points. The
// camera model is the one of bal_reprojection.hpp (docs/math.md section 9).
#pragma once

#include <cmath>

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

#include "quatfeat/ceres/bal_reprojection.hpp"
#include "quatfeat/ceres/internal/bal_evaluate.hpp"
#include "quatfeat/so3.hpp"

namespace quatfeat {

/// The inverse-depth point block: [alpha, beta, rho].
inline constexpr int kBalInverseDepthSize = 3;

/// Anchored inverse depth.
///
/// A point q = [alpha, beta, rho] is stored relative to an anchor camera a (by convention
/// the first camera that observes it) with camera block [omega_a, t_a, f_a, k1_a, k2_a].
/// With m = [alpha, beta, -1] the point in anchor-camera coordinates is m / rho: BAL
/// cameras look down -z, so [alpha, beta] is the anchor's normalized image point
/// p = -P/P_z itself and rho the inverse of the depth along -z. In world coordinates the
/// homogeneous point is
///   X = [x; w] = [R_a^T (m - rho t_a); rho],
/// (the camera frame is P = R_a x_world + t_a, so x_world = R_a^T (P - t_a); multiplying by
/// rho gives the finite form, valid at rho = 0 as well). Camera i then sees
///   P_i = R_i x + t_i w = R_i R_a^T (m - rho t_a) + rho t_i,
/// and the anchor itself P_a = R_a R_a^T (m - rho t_a) + rho t_a = m, whatever the anchor's
/// extrinsics: the anchor observation constrains only [alpha, beta] and f_a, k1_a, k2_a.
///
/// Cheirality. For the X above -P_a,z w = rho, so with respect to its anchor the point is
/// in front when rho > 0, behind when rho < 0, and at infinity (on neither side) when
/// rho = 0. The admissible set of a point in front is therefore the half-space rho >= 0.
/// CheiralInverseDepthManifold (cheiral_manifold.hpp) keeps it, together with
/// CheiralityActiveSet, which holds rho = 0 while the cost pushes outward; a plain bound,
/// problem.SetParameterLowerBound(q, 2, 0.0), keeps the domain too but lets the trust
/// region shrink while points rest on it (docs/cheirality.md). Neither says anything about
/// the other cameras: a point in front of the anchor can still be behind camera i
/// (-P_i,z w < 0).
///
/// Ceres rejects a residual block that lists one parameter block twice, so the anchor's own
/// observation must use BalInverseDepthAnchorReprojection / BalInverseDepthAnchorAnalyticCost
/// (blocks anchor, q) and every other camera BalInverseDepthReprojection /
/// BalInverseDepthAnalyticCost (blocks camera i, anchor, q). Mathematically the 3-block
/// cost with camera i == anchor is the anchor cost.

/// x = R_a^T (m - rho t_a), the first three coordinates of the world homogeneous point of
/// the inverse-depth point q anchored at anchor_camera (its fourth is rho). Templated for
/// ceres::Jet; R_a^T = R(-omega_a) through ceres::AngleAxisRotatePoint.
template <typename T>
void balInverseDepthWorldPoint(const T* anchor_camera, const T* q, T* x) {
  const T minus_omega[3] = {-anchor_camera[0], -anchor_camera[1], -anchor_camera[2]};
  const T z[3] = {q[0] - q[2] * anchor_camera[3], q[1] - q[2] * anchor_camera[4],
                  T(-1) - q[2] * anchor_camera[5]};
  ceres::AngleAxisRotatePoint(minus_omega, z, x);
}

/// The inverse-depth point of the homogeneous world point X = [x; w] anchored at
/// anchor_camera: with P = R_a x + t_a w (X in the anchor's frame),
///   alpha = -P_x / P_z,  beta = -P_y / P_z,  rho = -w / P_z,
/// i.e. the scale of X chosen so that m_z = -1. This is exact for every X off the anchor's
/// camera plane: points at infinity (w = 0 gives rho = 0) and points behind the anchor
/// (rho < 0) included, and invariant to the scale of X, sign included (X and -X give the
/// same q). Domain: finite anchor extrinsics and finite X with P_z != 0. Returns false, and
/// leaves *q untouched, when P_z == 0 (X on the anchor's camera plane, or X = 0), when the
/// input is not finite, or when the result overflows.
inline bool inverseDepthFromHomogeneous(const double* anchor_camera, const Eigen::Vector4d& X,
                                        Eigen::Vector3d* q) {
  for (int k = 0; k < 6; ++k) {
    if (!std::isfinite(anchor_camera[k])) return false;
  }
  if (!X.allFinite()) return false;
  const Eigen::Vector3d omega_a(anchor_camera[0], anchor_camera[1], anchor_camera[2]);
  const Eigen::Map<const Eigen::Vector3d> t_a(anchor_camera + 3);
  const internal::BalRotation rotation_a{omega_a};
  const Eigen::Vector3d P = rotation_a.rotate(omega_a, X.head<3>()) + X(3) * t_a;
  if (P(2) == 0.0) return false;
  const Eigen::Vector3d result(-P(0) / P(2), -P(1) / P(2), -X(3) / P(2));
  if (!result.allFinite()) return false;
  *q = result;
  return true;
}

/// The unit homogeneous world point X = [R_a^T (m - rho t_a); rho] / |.| of the
/// inverse-depth point q anchored at anchor_camera. Its w has the sign of rho, so that
/// -P_a,z w > 0 (the BAL "in front" test) exactly when rho > 0. The norm never vanishes
/// (|m| >= 1 at rho = 0, and |X| >= |rho| otherwise); for finite inputs X is finite.
inline Eigen::Vector4d homogeneousFromInverseDepth(const double* anchor_camera,
                                                   const Eigen::Vector3d& q) {
  const internal::BalRotation rotation_a{
      Eigen::Vector3d(anchor_camera[0], anchor_camera[1], anchor_camera[2])};
  Eigen::Vector3d z;
  Eigen::Vector4d X;
  X << internal::balInverseDepthWorldPoint(anchor_camera, q.data(), rotation_a, &z), q(2);
  return X / X.norm();
}

/// Autodiff functor of the anchor's own observation, blocks anchor camera (9) and q (3):
/// P = m = [alpha, beta, -1], so only f, k1, k2 of the anchor enter (its extrinsic
/// Jacobian columns are zero). P_z = -1, so evaluation never fails.
struct BalInverseDepthAnchorReprojection {
  BalInverseDepthAnchorReprojection(double observed_x, double observed_y,
                                    BalSide required = BalSide::kAny)
      : observed{observed_x, observed_y}, side(required) {}

  template <typename T>
  bool operator()(const T* anchor_camera, const T* q, T* residual) const {
    // In the anchor P = m (P_z = -1) with weight rho: in front iff rho >= 0.
    if (!balMeets(side, T(-1), q[2])) return false;
    // The anchor with zero extrinsics: R(0) m + 0 w = m exactly.
    const T intrinsics_only[kBalCameraSize] = {
        T(0), T(0), T(0), T(0), T(0), T(0), anchor_camera[6], anchor_camera[7], anchor_camera[8]};
    const T m[3] = {q[0], q[1], T(-1)};
    T u[2];
    if (!balProjectHomogeneous(intrinsics_only, m, T(0), u)) return false;
    residual[0] = u[0] - T(observed[0]);
    residual[1] = u[1] - T(observed[1]);
    return true;
  }

  static ceres::CostFunction* Create(double observed_x, double observed_y,
                                     BalSide required = BalSide::kAny) {
    return new ceres::AutoDiffCostFunction<BalInverseDepthAnchorReprojection, 2, kBalCameraSize,
                                           kBalInverseDepthSize>(
        new BalInverseDepthAnchorReprojection(observed_x, observed_y, required));
  }

  double observed[2];
  BalSide side;
};

/// Autodiff functor of the observation by camera i of a point anchored at another camera,
/// blocks observing camera (9), anchor camera (9) and q (3): the BAL model at the
/// homogeneous point X = [R_a^T (m - rho t_a); rho]. Returns false only when P_i,z == 0.
struct BalInverseDepthReprojection {
  BalInverseDepthReprojection(double observed_x, double observed_y,
                              BalSide required = BalSide::kAny)
      : observed{observed_x, observed_y}, side(required) {}

  template <typename T>
  bool operator()(const T* camera, const T* anchor_camera, const T* q, T* residual) const {
    T x[3];
    balInverseDepthWorldPoint(anchor_camera, q, x);
    T u[2];
    if (!balProjectHomogeneous(camera, x, q[2], u, side)) return false;
    residual[0] = u[0] - T(observed[0]);
    residual[1] = u[1] - T(observed[1]);
    return true;
  }

  static ceres::CostFunction* Create(double observed_x, double observed_y,
                                     BalSide required = BalSide::kAny) {
    return new ceres::AutoDiffCostFunction<BalInverseDepthReprojection, 2, kBalCameraSize,
                                           kBalCameraSize, kBalInverseDepthSize>(
        new BalInverseDepthReprojection(observed_x, observed_y, required));
  }

  double observed[2];
  BalSide side;
};

/// The anchor's own observation with analytic Jacobians; the residual of
/// BalInverseDepthAnchorReprojection, bit-identical with and without Jacobians.
///
/// P = m does not depend on omega_a, t_a, so those six columns are zero; the f, k1, k2
/// columns are those of internal::balEvaluate, and with A = du/dP (2x3)
///   dr/dq = A dm/dq = A [e_x, e_y, 0] = [A_col0, A_col1, 0].
/// balEvaluate is called on a copy of the anchor with zero extrinsics, where it computes
/// P = m + a (0 x m) + b (0 x 0) + 0 t = m exactly.
class BalInverseDepthAnchorAnalyticCost final
    : public ceres::SizedCostFunction<2, kBalCameraSize, kBalInverseDepthSize> {
 public:
  BalInverseDepthAnchorAnalyticCost(double observed_x, double observed_y,
                                    BalSide side = BalSide::kAny)
      : observed_{observed_x, observed_y}, side_(side) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double* anchor = parameters[0];
    const double* q = parameters[1];
    // In the anchor P = m (P_z = -1) with weight rho: in front iff rho >= 0.
    if (!balMeets(side_, -1.0, q[2])) return false;
    const double intrinsics_only[kBalCameraSize] = {0.0, 0.0,       0.0,       0.0,      0.0,
                                                    0.0, anchor[6], anchor[7], anchor[8]};
    const double m[3] = {q[0], q[1], -1.0};
    const bool want = jacobians != nullptr && (jacobians[0] != nullptr || jacobians[1] != nullptr);
    if (!want) {
      return internal::balEvaluate(intrinsics_only, m, 0.0, observed_, residuals, nullptr, nullptr,
                                   nullptr);
    }
    double J_anchor_scratch[2 * kBalCameraSize];
    double* J_anchor = jacobians[0] != nullptr ? jacobians[0] : J_anchor_scratch;
    Eigen::Matrix<double, 2, 3> J_r_P;
    Eigen::Matrix3d R;
    if (!internal::balEvaluate(intrinsics_only, m, 0.0, observed_, residuals, J_anchor, &J_r_P,
                               &R)) {
      return false;
    }
    if (jacobians[0] != nullptr) {
      // balEvaluate filled the rotation columns of the zero-rotation copy; P = m does not
      // depend on the anchor's extrinsics at all.
      Eigen::Map<Eigen::Matrix<double, 2, kBalCameraSize, Eigen::RowMajor>> J(jacobians[0]);
      J.leftCols<6>().setZero();
    }
    if (jacobians[1] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, kBalInverseDepthSize, Eigen::RowMajor>> J_q(jacobians[1]);
      J_q.leftCols<2>() = J_r_P.leftCols<2>();
      J_q.col(2).setZero();
    }
    return true;
  }

 private:
  double observed_[2];
  BalSide side_;
};

/// The observation by camera i of a point anchored at camera a, with analytic Jacobians;
/// the residual of BalInverseDepthReprojection, bit-identical with and without Jacobians.
///
/// Derivation. With z = m - rho t_a, x = R_a^T z, w = rho and P = R_i x + rho t_i,
/// internal::balEvaluate(camera_i, x, w) gives the residual, the full 2x9 Jacobian of
/// camera i and A = du/dP (2x3). Everything else is the chain rule through P:
///  - q:   dz/dalpha = e_x, dz/dbeta = e_y, dz/drho = -t_a, and P has the direct term
///         rho t_i, so with B = R_i R_a^T
///           dP/dalpha = B e_x,  dP/dbeta = B e_y,  dP/drho = t_i - B t_a.
///  - t_a: dz/dt_a = -rho I, so dP/dt_a = -rho B.
///  - omega_a: R_a^T = Exp(-omega_a). balEvaluate's rule d(Exp(v) z)/dv = -[Exp(v) z]x J_l(v)
///         (from Exp(v + d) = Exp(J_l(v) d) Exp(v)) at v = -omega_a, with dv/domega_a = -I,
///         gives dx/domega_a = [x]x J_l(-omega_a) = [R_a^T z]x J_r(omega_a), J_r the SO(3)
///         right Jacobian (so3.hpp). With K = [omega_a]x, J_l(-omega_a) = I - b K + c K^2
///         (the odd term changes sign). So dP/domega_a = R_i [x]x J_r(omega_a).
///         (Equivalently R_i R_a^T [z]x J_l(omega_a), since [R^T z]x = R^T [z]x R and
///         R_a J_r(omega_a) = J_l(omega_a).)
///  - f_a, k1_a, k2_a do not enter P_i: zero columns.
/// Then dr/d(.) = A dP/d(.); with AR = A R_i = dr/dx and AB = AR R_a^T = dr/dz:
///   dr/dq = [AB_col0, AB_col1, A t_i - AB t_a],
///   dr/danchor = [AR [x]x J_r(omega_a), -rho AB, 0 0 0].
/// Summing the two camera Jacobians at camera i == anchor gives the extrinsic columns
/// -A [m]x J_l + A [m]x J_l = 0 and rho A - rho A = 0: P_a = m, as it must.
/// R_a^T, J_r and balEvaluate's R, J_l share the coefficients of internal::BalRotation
/// (so3.hpp), so they are consistent at every angle.
class BalInverseDepthAnalyticCost final
    : public ceres::SizedCostFunction<2, kBalCameraSize, kBalCameraSize, kBalInverseDepthSize> {
 public:
  BalInverseDepthAnalyticCost(double observed_x, double observed_y, BalSide side = BalSide::kAny)
      : observed_{observed_x, observed_y}, side_(side) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double* camera = parameters[0];
    const double* anchor = parameters[1];
    const double* q = parameters[2];
    const double rho = q[2];
    const Eigen::Vector3d omega_a(anchor[0], anchor[1], anchor[2]);
    const internal::BalRotation rotation_a{omega_a};
    Eigen::Vector3d z;
    const Eigen::Vector3d x = internal::balInverseDepthWorldPoint(anchor, q, rotation_a, &z);
    const bool want = jacobians != nullptr && (jacobians[0] != nullptr || jacobians[1] != nullptr ||
                                               jacobians[2] != nullptr);
    if (!want) {
      return internal::balEvaluate(camera, x.data(), rho, observed_, residuals, nullptr, nullptr,
                                   nullptr, side_);
    }
    double J_camera_scratch[2 * kBalCameraSize];
    double* J_camera = jacobians[0] != nullptr ? jacobians[0] : J_camera_scratch;
    Eigen::Matrix<double, 2, 3> A;  // du/dP
    Eigen::Matrix3d R_i;
    if (!internal::balEvaluate(camera, x.data(), rho, observed_, residuals, J_camera, &A, &R_i,
                               side_)) {
      return false;
    }
    if (jacobians[1] == nullptr && jacobians[2] == nullptr) return true;

    const Eigen::Matrix3d K = skew(omega_a);
    // so3Exp(-omega_a) and so3RightJacobian(omega_a) = J_l(-omega_a): the odd terms change sign.
    const Eigen::Matrix3d R_a_transpose = internal::so3Polynomial(K, -rotation_a.a, rotation_a.b);
    const Eigen::Matrix<double, 2, 3> AR = A * R_i;             // dr/dx
    const Eigen::Matrix<double, 2, 3> AB = AR * R_a_transpose;  // dr/dz
    if (jacobians[1] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, kBalCameraSize, Eigen::RowMajor>> J(jacobians[1]);
      const Eigen::Matrix3d J_r = internal::so3Polynomial(K, -rotation_a.b, rotation_a.c);
      J.leftCols<3>() = (AR * skew(x)) * J_r;
      J.middleCols<3>(3) = -rho * AB;
      J.rightCols<3>().setZero();
    }
    if (jacobians[2] != nullptr) {
      const Eigen::Map<const Eigen::Vector3d> t_i(camera + 3);
      const Eigen::Map<const Eigen::Vector3d> t_a(anchor + 3);
      Eigen::Map<Eigen::Matrix<double, 2, kBalInverseDepthSize, Eigen::RowMajor>> J_q(jacobians[2]);
      J_q.leftCols<2>() = AB.leftCols<2>();
      J_q.col(2) = A * t_i - AB * t_a;
    }
    return true;
  }

 private:
  double observed_[2];
  BalSide side_;
};

}  // namespace quatfeat
