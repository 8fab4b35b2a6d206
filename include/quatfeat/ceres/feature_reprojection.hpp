// quatfeat: reprojection of a feature-quaternion point through a posed pinhole camera, as
// an autodiff functor and as an analytic cost function built from the library's Jacobians
// (paper eq. 4-5, 22-24; docs/math.md sections 3-4).
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "quatfeat/camera.hpp"
#include "quatfeat/feature_quaternion.hpp"
#include "quatfeat/projection.hpp"
#include "quatfeat/so3.hpp"
#include "quatfeat/transform.hpp"

namespace quatfeat {

/// Parameter blocks, in this order:
///  - q_CW (4): the camera rotation as an Eigen quaternion [x y z w] taking W-coordinates to
///    camera coordinates; use ceres::EigenQuaternionManifold.
///  - p_W_C (3): the camera centre in W (Euclidean).
///  - f (4): the feature quaternion [v; b] in W; use FeatureQuaternionManifold.
/// Residual (2): (y - y_obs) / sigma, y = [P_x/P_z, P_y/P_z] in normalized coordinates with
/// P = R_CW (v - b p_W_C) (eq. 4-5). y is invariant to the scale of f (sign included), so
/// a point at infinity (b = 0) projects like any other. Evaluation fails (returns false)
/// only on the camera plane (|P_z| <= 1e-12 |f|); a point behind the camera still gives
/// its residual (the caller decides what to do with it, see ProjectionStatus).
struct FeatureReprojection {
  FeatureReprojection(const Eigen::Vector2d& observed, double sigma)
      : observed(observed), inv_sigma(1.0 / sigma) {}

  template <typename T>
  bool operator()(const T* q_CW, const T* p_W_C, const T* f, T* residual) const {
    using Vector3 = Eigen::Matrix<T, 3, 1>;
    using Vector4 = Eigen::Matrix<T, 4, 1>;
    // Normalized, so that the function (and its ambient derivative) is invariant to the
    // scale of q, like the analytic version below.
    const Eigen::Matrix<T, 3, 3> R_CW =
        Eigen::Quaternion<T>(q_CW[3], q_CW[0], q_CW[1], q_CW[2]).normalized().toRotationMatrix();
    const Projection<T> y = projectHomogeneous(Eigen::Map<const Vector4>(f), R_CW,
                                               Vector3(Eigen::Map<const Vector3>(p_W_C)));
    if (y.status == ProjectionStatus::kOnPrincipalPlane) return false;
    residual[0] = (y.y(0) - T(observed(0))) * T(inv_sigma);
    residual[1] = (y.y(1) - T(observed(1))) * T(inv_sigma);
    return true;
  }

  /// sigma > 0: the measurement standard deviation in normalized coordinates.
  static ceres::CostFunction* Create(const Eigen::Vector2d& observed, double sigma) {
    return new ceres::AutoDiffCostFunction<FeatureReprojection, 2, 4, 3, 4>(
        new FeatureReprojection(observed, sigma));
  }

  Eigen::Vector2d observed;
  double inv_sigma;
};

/// The same residual as FeatureReprojection with analytic Jacobians from transform()
/// (J_g_f, J_g_pose, eq. 22-23) and projectNormalized() (J_y_g, eq. 24).
///
/// Ceres wants ambient Jacobians and multiplies them by each manifold's PlusJacobian. For a
/// block whose manifold has orthonormal PlusJacobian columns Q orthogonal to the unit point
/// x (both F and the quaternion manifold's), and a residual invariant to the scale of x,
/// the ambient Jacobian is exactly J_tangent Q^T, since Q Q^T + x x^T = I and the scale
/// direction contributes nothing. So:
///  - f: J_tangent = J_y_g J_g_f, ambient = J_tangent F^T.
///  - q_CW: ceres::EigenQuaternionManifold moves q to Exp(d) * q (Hamilton, |d| the
///    half-angle), i.e. R_CW to Exp_SO3(2 d) R_CW, while J_g_pose uses R = Exp_SO3(-theta) R^:
///    theta = -2 d, so J_tangent = -2 J_y_g J_g_pose.leftCols(3), ambient = J_tangent Q^T with
///    Q = [q_w I - [q_v x]; -q_v^T] that manifold's PlusJacobian.
///  - p_W_C: additive on both sides, J_y_g J_g_pose.rightCols(3).
class FeatureReprojectionAnalyticCost final : public ceres::SizedCostFunction<2, 4, 3, 4> {
 public:
  /// sigma > 0: the measurement standard deviation in normalized coordinates.
  FeatureReprojectionAnalyticCost(const Eigen::Vector2d& observed, double sigma)
      : observed_(observed), inv_sigma_(1.0 / sigma) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Map<const Eigen::Vector4d> q(parameters[0]);
    const Eigen::Vector3d p_W_C = Eigen::Map<const Eigen::Vector3d>(parameters[1]);
    const Eigen::Vector4d fc = Eigen::Map<const Eigen::Vector4d>(parameters[2]);
    const Eigen::Vector4d q_unit = q / q.norm();
    const Eigen::Matrix3d R_CW =
        Eigen::Quaterniond(q_unit(3), q_unit(0), q_unit(1), q_unit(2)).toRotationMatrix();
    const FeatureQuaterniond f = FeatureQuaterniond::FromUnitCoeffsUnchecked(fc / fc.norm());

    const bool want = jacobians != nullptr && (jacobians[0] != nullptr || jacobians[1] != nullptr ||
                                               jacobians[2] != nullptr);
    Eigen::Matrix3d J_g_f;
    Eigen::Matrix<double, 3, 6> J_g_pose;
    const FeatureQuaterniond g = transform(f, R_CW, p_W_C, want ? &J_g_f : nullptr,
                                           want ? &J_g_pose : nullptr);  // eq. 15
    Eigen::Matrix<double, 2, 3> J_y_g;
    const Projection<double> y = projectNormalized(g, want ? &J_y_g : nullptr);  // eq. 5
    if (y.status == ProjectionStatus::kOnPrincipalPlane) return false;
    Eigen::Map<Eigen::Vector2d> r(residuals);
    r = (y.y - observed_) * inv_sigma_;
    if (!want) return true;

    const Eigen::Matrix<double, 2, 3> J_y_g_s = inv_sigma_ * J_y_g;
    if (jacobians[0] != nullptr) {
      Eigen::Matrix<double, 4, 3> Q;  // EigenQuaternionManifold's PlusJacobian at q
      Q.topRows<3>() = q_unit(3) * Eigen::Matrix3d::Identity() - skew(q_unit.head<3>());
      Q.bottomRows<1>() = -q_unit.head<3>().transpose();
      const Eigen::Matrix<double, 2, 3> J_y_d = -2.0 * J_y_g_s * J_g_pose.leftCols<3>();
      // The autodiff functor normalizes q, so the ambient derivative scales with 1/|q|.
      Eigen::Map<Eigen::Matrix<double, 2, 4, Eigen::RowMajor>> J_r_q(jacobians[0]);
      J_r_q = (J_y_d * Q.transpose()) / q.norm();
    }
    if (jacobians[1] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J_r_p(jacobians[1]);
      J_r_p = J_y_g_s * J_g_pose.rightCols<3>();
    }
    if (jacobians[2] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, 4, Eigen::RowMajor>> J_r_f(jacobians[2]);
      J_r_f = (J_y_g_s * J_g_f) * f.minusJacobian() / fc.norm();  // J_tangent F^T
    }
    return true;
  }

 private:
  Eigen::Vector2d observed_;
  double inv_sigma_;
};

}  // namespace quatfeat
