// quatfeat: the BAL (Bundle Adjustment in the Large) reprojection error for Cartesian and
// homogeneous / feature-quaternion points, autodiff functors and analytic cost functions
// (docs/math.md section 9).
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

#include "quatfeat/ceres/internal/bal_evaluate.hpp"

namespace quatfeat {

/// The BAL model (docs/math.md section 9) for a homogeneous point X = [x; w] (w = 1 for a
/// Cartesian point, w = b for a feature quaternion):
///   P = R x + t w,  p = -P / P_z,  u = f (1 + k1 |p|^2 + k2 |p|^4) p,  r = u - u_obs.
/// p is invariant to the scale of X, sign included, so X and -X are the same point and a
/// point at infinity (w = 0) projects like any other. Returns false when P_z == 0 (the
/// point on the camera plane), where the projection is undefined, and when the point does
/// not meet `side` (BalSide::kInFront: not strictly in front of the camera).
template <typename T>
bool balProjectHomogeneous(const T* camera, const T* x, const T& w, T* u,
                           BalSide side = BalSide::kAny) {
  T P[3];
  ceres::AngleAxisRotatePoint(camera, x, P);
  P[0] += camera[3] * w;
  P[1] += camera[4] * w;
  P[2] += camera[5] * w;
  if (P[2] == T(0) || !balMeets(side, P[2], w)) return false;
  const T px = -P[0] / P[2];
  const T py = -P[1] / P[2];
  const T r2 = px * px + py * py;
  const T scale = camera[6] * (T(1) + r2 * (camera[7] + camera[8] * r2));
  u[0] = scale * px;
  u[1] = scale * py;
  return true;
}

/// Autodiff functor of the BAL error, blocks camera (9) and point (PointSize):
/// PointSize 3 is a Cartesian point (w = 1: the reference a plain Ceres user writes, as in
/// Ceres' simple_bundle_adjuster), PointSize 4 a homogeneous point [x y z w] (a feature
/// quaternion or a SphereManifold<4> point), whose Jacobian is ambient (2x4): Ceres applies
/// the manifold's PlusJacobian. With side = BalSide::kInFront evaluation fails where the
/// point is not strictly in front of the camera.
template <int PointSize>
struct BalReprojection {
  static_assert(PointSize == 3 || PointSize == 4, "Cartesian (3) or homogeneous (4) points");

  BalReprojection(double observed_x, double observed_y, BalSide required = BalSide::kAny)
      : observed{observed_x, observed_y}, side(required) {}

  template <typename T>
  bool operator()(const T* camera, const T* point, T* residual) const {
    T u[2];
    const T w = PointSize == 4 ? point[PointSize - 1] : T(1);
    if (!balProjectHomogeneous(camera, point, w, u, side)) return false;
    residual[0] = u[0] - T(observed[0]);
    residual[1] = u[1] - T(observed[1]);
    return true;
  }

  static ceres::CostFunction* Create(double observed_x, double observed_y,
                                     BalSide required = BalSide::kAny) {
    return new ceres::AutoDiffCostFunction<BalReprojection, 2, kBalCameraSize, PointSize>(
        new BalReprojection(observed_x, observed_y, required));
  }

  double observed[2];
  BalSide side;
};

using BalCartesianReprojection = BalReprojection<3>;
using BalHomogeneousReprojection = BalReprojection<4>;

/// The BAL error with analytic Jacobians, blocks camera (9) and point (PointSize); the same
/// residual as BalReprojection<PointSize>.
///
/// PointSize 3 (Cartesian): d r / d X = (du/dP) R.
/// PointSize 4 (homogeneous X = [x y z w]): the ambient d r / d X = (du/dP) [R, t] (2x4);
/// Ceres multiplies it by the manifold's PlusJacobian (F for FeatureQuaternionManifold,
/// giving the tangent Jacobian of eq. 24 for the BAL model). Because r is invariant to
/// the scale of X, (d r / d X) X = 0, so this ambient Jacobian is also exactly
/// J_tangent F^T at a unit X. With side = BalSide::kInFront evaluation fails where the
/// point is not strictly in front of the camera.
template <int PointSize>
class BalAnalyticCost final : public ceres::SizedCostFunction<2, kBalCameraSize, PointSize> {
  static_assert(PointSize == 3 || PointSize == 4, "Cartesian (3) or homogeneous (4) points");

 public:
  BalAnalyticCost(double observed_x, double observed_y, BalSide side = BalSide::kAny)
      : observed_{observed_x, observed_y}, side_(side) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double* camera = parameters[0];
    const double* X = parameters[1];
    const double w = PointSize == 4 ? X[PointSize - 1] : 1.0;
    const bool want = jacobians != nullptr && (jacobians[0] != nullptr || jacobians[1] != nullptr);
    if (!want) {
      return internal::balEvaluate(camera, X, w, observed_, residuals, nullptr, nullptr, nullptr,
                                   side_);
    }
    double J_camera_scratch[2 * kBalCameraSize];
    double* J_camera = jacobians[0] != nullptr ? jacobians[0] : J_camera_scratch;
    Eigen::Matrix<double, 2, 3> J_r_P;
    Eigen::Matrix3d R;
    if (!internal::balEvaluate(camera, X, w, observed_, residuals, J_camera, &J_r_P, &R, side_)) {
      return false;
    }
    if (jacobians[1] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, PointSize, Eigen::RowMajor>> J_r_X(jacobians[1]);
      J_r_X.template leftCols<3>() = J_r_P * R;
      if constexpr (PointSize == 4) {
        J_r_X.col(3) = J_r_P * Eigen::Map<const Eigen::Vector3d>(camera + 3);
      }
    }
    return true;
  }

 private:
  double observed_[2];
  BalSide side_;
};

using BalCartesianAnalyticCost = BalAnalyticCost<3>;
using BalHomogeneousAnalyticCost = BalAnalyticCost<4>;

}  // namespace quatfeat
