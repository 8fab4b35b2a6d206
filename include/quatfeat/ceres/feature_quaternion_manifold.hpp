// quatfeat: the feature quaternion as a ceres::Manifold (docs/math.md sections 2 and 8).
#pragma once

#include <ceres/manifold.h>
#include <ceres/version.h>

#include <Eigen/Core>

#include "quatfeat/feature_quaternion.hpp"
#include "quatfeat/jpl.hpp"

#if !(CERES_VERSION_MAJOR > 2 || (CERES_VERSION_MAJOR == 2 && CERES_VERSION_MINOR >= 1))
#error "quatfeat/ceres needs Ceres 2.1 or newer (ceres::Manifold)"
#endif

namespace quatfeat {

/// A point feature f = [v; b] (ambient [x y z w], unit norm) with the 3-dof error state of
/// the paper (eq. 8, 13), as a Ceres manifold.
///
///   Plus(x, d)  = Exp(d) (x)JPL x            == FeatureQuaternion::boxplus   (bit for bit)
///   Minus(y, x) = Log(y (x)JPL x^-1)         == FeatureQuaternion::boxminus  (bit for bit)
///   PlusJacobian(x)  = F  = [b I + [v x]; -v^T]  (4x3, row-major, eq. 16)
///   MinusJacobian(x) = F^T                        (3x4, row-major, docs/math.md section 2)
///
/// Invariants (checked with Ceres' own matchers): Plus(x, 0) = x, Minus(x, x) = 0,
/// Minus(Plus(x, d), x) = d for |d| < pi, Plus(x, Minus(y, x)) = y for every unit y,
/// F^T F = I. x must be unit, as on any manifold of S^3. Points at infinity (b = 0) are
/// ordinary points of the manifold, which is the reason to use it: a homogeneous point can
/// move through infinity in one step.
/// Everything is fixed-size and analytic: no autodiff, no heap allocation. Uses only API
/// common to Ceres 2.1 and 2.2.
class FeatureQuaternionManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 4; }
  int TangentSize() const override { return 3; }

  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    // Exactly FeatureQuaternion::boxplus: Exp(d) (x)JPL x (eq. 8) through the shared
    // boxplusCoeffs() (its renormalization is a Newton step: no sqrt, no division).
    // Computed into a temporary first: x_plus_delta may alias x.
    const Eigen::Vector4d r = boxplusCoeffs(Eigen::Map<const Eigen::Vector4d>(x),
                                            Eigen::Map<const Eigen::Vector3d>(delta));
    Eigen::Map<Eigen::Vector4d> out(x_plus_delta);
    out = r;
    return true;
  }

  bool PlusJacobian(const double* x, double* jacobian) const override {
    // F = [b I + [v x]; -v^T], eq. 16, written out row by row.
    const double vx = x[0], vy = x[1], vz = x[2], b = x[3];
    double* J = jacobian;
    J[0] = b;
    J[1] = -vz;
    J[2] = vy;
    J[3] = vz;
    J[4] = b;
    J[5] = -vx;
    J[6] = -vy;
    J[7] = vx;
    J[8] = b;
    J[9] = -vx;
    J[10] = -vy;
    J[11] = -vz;
    return true;
  }

  bool RightMultiplyByPlusJacobian(const double* x, const int num_rows,
                                   const double* ambient_matrix,
                                   double* tangent_matrix) const override {
    // Row i of A F (A row-major num_rows x 4) is b a_xyz + (a_xyz x v) - a_w v, from
    // a_xyz (b I + [v x]) - a_w v^T, without forming F. num_rows may be 0.
    const double vx = x[0], vy = x[1], vz = x[2], b = x[3];
    for (int i = 0; i < num_rows; ++i) {
      const double* a = ambient_matrix + 4 * i;
      double* t = tangent_matrix + 3 * i;
      t[0] = b * a[0] + vz * a[1] - vy * a[2] - vx * a[3];
      t[1] = -vz * a[0] + b * a[1] + vx * a[2] - vy * a[3];
      t[2] = vy * a[0] - vx * a[1] + b * a[2] - vz * a[3];
    }
    return true;
  }

  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    // FeatureQuaternion::boxminus: Log(y (x)JPL x^-1) (docs/math.md section 2: atan2 over
    // [0, pi], no sign flip, so Plus(x, Minus(y, x)) == y) through the same inline
    // jplProduct() kernel as Plus.
    const Eigen::Vector4d r = jplProduct(Eigen::Map<const Eigen::Vector4d>(y),
                                         quaternionInverse(Eigen::Map<const Eigen::Vector4d>(x)));
    Eigen::Map<Eigen::Vector3d> out(y_minus_x);
    out = logMap(r);
    return true;
  }

  bool MinusJacobian(const double* x, double* jacobian) const override {
    // F^T: the transpose of PlusJacobian, row-major 3x4.
    const double vx = x[0], vy = x[1], vz = x[2], b = x[3];
    double* J = jacobian;
    J[0] = b;
    J[1] = vz;
    J[2] = -vy;
    J[3] = -vx;
    J[4] = -vz;
    J[5] = b;
    J[6] = vx;
    J[7] = -vy;
    J[8] = vy;
    J[9] = -vx;
    J[10] = b;
    J[11] = -vz;
    return true;
  }
};

}  // namespace quatfeat
