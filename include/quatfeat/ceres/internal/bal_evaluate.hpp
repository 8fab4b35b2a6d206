// quatfeat internal: the analytic BAL evaluation (residual and Jacobians, in double) shared
// by the BAL cost functions of bal_reprojection.hpp and bal_inverse_depth.hpp; not part of
// the API.
#pragma once

#include <Eigen/Core>

#include "quatfeat/bal_camera.hpp"
#include "quatfeat/internal/so3_coefficients.hpp"
#include "quatfeat/projection.hpp"
#include "quatfeat/so3.hpp"

namespace quatfeat::internal {

/// The SO(3) coefficients of the camera rotation omega (so3.hpp): R = Exp(omega) =
/// I + a [omega]x + b [omega]x^2 and the left Jacobian J_l = I + b [omega]x + c [omega]x^2,
/// computed once per evaluation and shared by R x, R, R^T = Exp(-omega), J_l and
/// J_r = J_l(-omega), so that these are the bits of so3Exp(), so3LeftJacobian() and
/// so3RightJacobian(). They depend on |omega| only. At omega = 0 (a = 1) R x = x exactly.
struct BalRotation : So3Coefficients<double> {
  explicit BalRotation(const Eigen::Vector3d& omega)
      : So3Coefficients<double>(so3CoefficientsOf(omega)) {}
  /// R x without forming R: x + a (omega x x) + b omega x (omega x x).
  Eigen::Vector3d rotate(const Eigen::Vector3d& omega, const Eigen::Vector3d& x) const {
    const Eigen::Vector3d wx = omega.cross(x);
    return x + a * wx + b * omega.cross(wx);
  }
};

/// Residual of the BAL model; when J_r_camera is given also its analytic Jacobians
/// J_r_camera (row-major 2x9), J_r_P (2x3, with respect to P = R x + t w) and R. The
/// residual is bit-identical with and without Jacobians. Returns false when P_z == 0 or
/// when the point does not meet `side` (balMeets).
///
/// Rotation: d(R x)/d omega = -[R x]x J_l(omega), from Exp(omega + d) = Exp(J_l d) Exp(omega).
/// Projection: with p = -P/P_z, r2 = |p|^2, d = 1 + k1 r2 + k2 r2^2, du/dP is
///   balPixelJacobian (bal_camera.hpp), du/df = d p, du/dk1 = f r2 p, du/dk2 = f r2^2 p,
///   du/dt = (du/dP) w.
inline bool balEvaluate(const double* camera, const double* x, double w, const double* observed,
                        double* residual, double* J_r_camera, Eigen::Matrix<double, 2, 3>* J_r_P,
                        Eigen::Matrix3d* R_out, BalSide side = BalSide::kAny) {
  const Eigen::Map<const Eigen::Vector3d> omega(camera);
  const Eigen::Map<const Eigen::Vector3d> t(camera + 3);
  const BalRotation rotation{Eigen::Vector3d(omega)};
  const Eigen::Vector3d Rx = rotation.rotate(omega, Eigen::Map<const Eigen::Vector3d>(x));
  const Eigen::Vector3d P = Rx + w * t;
  if (P(2) == 0.0 || !balMeets(side, P(2), w)) return false;
  const double px = -P(0) / P(2);
  const double py = -P(1) / P(2);
  const double r2 = px * px + py * py;
  const double f = camera[6];
  const double k1 = camera[7];
  const double k2 = camera[8];
  const double d = 1.0 + r2 * (k1 + k2 * r2);
  residual[0] = f * d * px - observed[0];
  residual[1] = f * d * py - observed[1];
  if (J_r_camera == nullptr) return true;

  const Eigen::Matrix<double, 2, 3> A =
      balPixelJacobian(f, k1, k2, px, py, r2, d, 1.0 / P(2));  // du/dP
  *J_r_P = A;

  const Eigen::Matrix3d K = skew(omega);
  *R_out = so3Polynomial(K, rotation.a, rotation.b);                     // so3Exp(omega)
  const Eigen::Matrix3d J_l = so3Polynomial(K, rotation.b, rotation.c);  // so3LeftJacobian(omega)
  const Eigen::Matrix<double, 2, 3> J_r_omega = -(A * skew(Rx)) * J_l;

  Eigen::Map<Eigen::Matrix<double, 2, kBalCameraSize, Eigen::RowMajor>> J(J_r_camera);
  J.leftCols<3>() = J_r_omega;
  J.middleCols<3>(3) = w * A;
  J(0, 6) = d * px;
  J(1, 6) = d * py;
  J(0, 7) = f * r2 * px;
  J(1, 7) = f * r2 * py;
  J(0, 8) = f * r2 * r2 * px;
  J(1, 8) = f * r2 * r2 * py;
  return true;
}

/// z = m - rho t_a and x = R_a^T z = R(-omega_a) z, in double, with the anchor's
/// SO(3) coefficients (which depend on |omega_a| only, so they serve R_a and R_a^T).
inline Eigen::Vector3d balInverseDepthWorldPoint(const double* anchor_camera, const double* q,
                                                 const BalRotation& rotation_a,
                                                 Eigen::Vector3d* z) {
  const Eigen::Map<const Eigen::Vector3d> omega_a(anchor_camera);
  const Eigen::Map<const Eigen::Vector3d> t_a(anchor_camera + 3);
  *z = Eigen::Vector3d(q[0], q[1], -1.0) - q[2] * t_a;
  return rotation_a.rotate(-omega_a, *z);
}

}  // namespace quatfeat::internal
