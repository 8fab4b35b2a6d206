// Uses quatfeat::ceres from the package (installed or build tree): the feature-quaternion
// manifold in a tiny Ceres problem (a point seen along one ray is pulled onto another ray's
// direction).
#include <cmath>
#include <cstdio>

#include <ceres/ceres.h>
#include <quatfeat/ceres.hpp>

namespace {
// Residual: the vector part of the point should be parallel to a target bearing.
struct BearingResidual {
  explicit BearingResidual(const Eigen::Vector3d& u) : u_(u) {}
  template <typename T>
  bool operator()(const T* f, T* r) const {
    const Eigen::Matrix<T, 3, 1> v(f[0], f[1], f[2]);
    const Eigen::Matrix<T, 3, 1> c = u_.cast<T>().cross(v);
    r[0] = c(0);
    r[1] = c(1);
    r[2] = c(2);
    return true;
  }
  Eigen::Vector3d u_;
};
}  // namespace

int main() {
  auto f = quatfeat::FeatureQuaterniond::FromBearing(Eigen::Vector3d(0.1, 0.0, 1.0));
  Eigen::Vector4d x = f.coeffs();
  const Eigen::Vector3d target = Eigen::Vector3d(-0.2, 0.3, 1.0).normalized();
  ceres::Problem problem;
  problem.AddResidualBlock(
      new ceres::AutoDiffCostFunction<BearingResidual, 3, 4>(new BearingResidual(target)), nullptr,
      x.data());
  problem.SetManifold(x.data(), new quatfeat::FeatureQuaternionManifold);
  ceres::Solver::Options options;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  const double err = target.cross(x.head<3>().normalized()).norm();
  const bool ok = err < 1e-9 && std::abs(x.norm() - 1.0) < 1e-12;
  std::printf("consumer_ceres: %s (bearing error %.3g)\n", ok ? "solved" : "FAILED", err);
  return ok ? 0 : 1;
}
