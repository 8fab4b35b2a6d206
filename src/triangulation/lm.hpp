// The Levenberg-Marquardt triangulation of Test 1 (paper eq. 38-39), written once against
// the point-parameterization interface of include/quatfeat/parameterizations.hpp:
// homogeneous(), homogeneousJacobian() and boxplus(). It serves CartesianPoint,
// InverseDepthPoint, FeatureQuaternion and (with Ceres) SpherePoint alike.
//
// Fixed-size Eigen throughout and no allocation: a trial runs in a few microseconds.
#pragma once

#include <array>
#include <cstddef>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "quatfeat/parameterizations.hpp"
#include "quatfeat/projection.hpp"

namespace quatfeat::triangulation {

/// One camera of the batch problem: its pose (R_CW, p_W_C) and its measurement y in
/// normalized coordinates (eq. 37).
struct View {
  Eigen::Matrix3d R_CW = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_W_C = Eigen::Vector3d::Zero();
  Eigen::Vector2d y = Eigen::Vector2d::Zero();
};

/// The normal equations of the stacked reprojection residuals at one estimate.
struct NormalEquations {
  Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();  ///< J^T J (unweighted, as in eq. 38)
  Eigen::Vector3d Jtr = Eigen::Vector3d::Zero();  ///< J^T (y - y^)
  double cost = 0.0;                              ///< |y - y^|^2
  bool valid = false;  ///< false when a view cannot project the estimate (on its principal plane)
};

/// The stacked residuals r = y - y^(x) (2N) and their Jacobian J = d y^ / d delta (2N x 3)
/// at x: per view, y^ and J_y_X from projectHomogeneous (projection.hpp), chained with
/// J_X_delta = x.homogeneousJacobian(), so J is the derivative with respect to the
/// parameterization's native error state (boxplus). A point behind a camera still has a
/// well defined projection and residual; only a point on a camera's principal plane (no
/// projection) makes it fail (returns false).
template <typename P, std::size_t N>
bool stackedResiduals(const P& x, const std::array<View, N>& views,
                      Eigen::Matrix<double, 2 * static_cast<int>(N), 1>* r,
                      Eigen::Matrix<double, 2 * static_cast<int>(N), 3>* J) {
  static_assert(isPointParameterization<P>, "stackedResiduals: P is not a point parameterization");
  const Eigen::Vector4d X = x.homogeneous().template cast<double>();
  const Eigen::Matrix<double, 4, 3> J_X_d = x.homogeneousJacobian().template cast<double>();
  for (std::size_t i = 0; i < N; ++i) {
    const View& view = views[i];
    Eigen::Matrix<double, 2, 4> J_y_X;
    const Projection<double> proj = projectHomogeneous(X, view.R_CW, view.p_W_C, &J_y_X);
    if (proj.status == ProjectionStatus::kOnPrincipalPlane) return false;
    const Eigen::Index row = 2 * static_cast<Eigen::Index>(i);
    r->template segment<2>(row) = view.y - proj.y;
    J->template middleRows<2>(row).noalias() = J_y_X * J_X_d;
  }
  return true;
}

/// The normal equations of eq. 38 at x (see stackedResiduals).
template <typename P, std::size_t N>
NormalEquations linearize(const P& x, const std::array<View, N>& views) {
  NormalEquations ne;
  Eigen::Matrix<double, 2 * static_cast<int>(N), 1> r;
  Eigen::Matrix<double, 2 * static_cast<int>(N), 3> J;
  if (!stackedResiduals(x, views, &r, &J)) return ne;
  ne.JtJ.noalias() = J.transpose() * J;
  ne.Jtr.noalias() = J.transpose() * r;
  ne.cost = r.squaredNorm();
  ne.valid = true;
  return ne;
}

struct LmOptions {
  double lambda = 1e-5;  ///< eq. 38's fixed relaxation factor
  int iterations = 100;  ///< fixed count, as in the paper (no early exit)
};

template <typename P>
struct LmResult {
  P estimate;             ///< after the last completed iteration
  NormalEquations final;  ///< linearization at the estimate (for eq. 39)
  int iterations_done = 0;
  bool ok = false;  ///< false when a step or the final linearization failed
};

/// Runs `options.iterations` steps of eq. 38,
///   delta = (J^T J + lambda I)^-1 J^T (y - y^(x)),  x <- x boxplus delta,
/// with a fixed lambda and every step accepted (the paper's algorithm: no gain ratio, no
/// damping schedule), then linearizes once more at the result for the covariance (eq. 39).
/// after_step(k, x) is called after step k = 1..iterations with the new estimate, so callers
/// can track convergence against a truth the solver does not know. Stops early (ok =
/// false) only when a linearization is invalid or the damped system is not positive definite.
template <typename P, std::size_t N, typename AfterStep>
LmResult<P> solveLevenbergMarquardt(const P& x0, const std::array<View, N>& views,
                                    const LmOptions& options, AfterStep&& after_step) {
  LmResult<P> result{x0, NormalEquations{}, 0, false};
  for (int k = 1; k <= options.iterations; ++k) {
    const NormalEquations ne = linearize(result.estimate, views);
    if (!ne.valid) return result;
    const Eigen::LLT<Eigen::Matrix3d> llt(ne.JtJ + options.lambda * Eigen::Matrix3d::Identity());
    if (llt.info() != Eigen::Success) return result;
    const Eigen::Vector3d delta = llt.solve(ne.Jtr);
    if (!delta.allFinite()) return result;
    result.estimate = result.estimate.boxplus(delta.cast<typename P::Scalar>());
    result.iterations_done = k;
    after_step(k, result.estimate);
  }
  result.final = linearize(result.estimate, views);
  result.ok = result.final.valid;
  return result;
}

/// eq. 39: P = (J^T J)^-1 sigma^2 at the estimate. Returns false (and leaves *P alone) when
/// J^T J is not numerically positive definite.
inline bool covarianceFromInformation(const Eigen::Matrix3d& JtJ, double sigma,
                                      Eigen::Matrix3d* P) {
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(JtJ);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return false;
  const Eigen::Vector3d d = ldlt.vectorD();
  if (!(d.minCoeff() > 0.0)) return false;
  const Eigen::Matrix3d inv = ldlt.solve(Eigen::Matrix3d::Identity());
  if (!inv.allFinite()) return false;
  *P = sigma * sigma * 0.5 * (inv + inv.transpose());
  return true;
}

}  // namespace quatfeat::triangulation
