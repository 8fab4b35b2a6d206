// What the cheiral-manifold tests share: three BAL cameras on the x axis, the observed point
// behind them with a start far in front, and a solve with tight tolerances.
#pragma once

#include <vector>

#include <ceres/problem.h>
#include <ceres/solver.h>

#include <Eigen/Core>

#include "cost_function_checks.hpp"

namespace quatfeat::test {

/// A BAL camera looking down -z from `centre`, no rotation, f = 500, no distortion.
inline std::vector<double> cheiralTestCamera(const Eigen::Vector3d& centre) {
  return {0.0, 0.0, 0.0, -centre.x(), -centre.y(), -centre.z(), 500.0, 0.0, 0.0};
}

/// The three cameras of the tiny problems, centres at x = -1, 0, 1.
inline std::vector<std::vector<double>> cheiralTestCameras() {
  std::vector<std::vector<double>> cameras;
  for (const double x : {-1.0, 0.0, 1.0}) cameras.push_back(cheiralTestCamera({x, 0.0, 0.0}));
  return cameras;
}

/// A far point behind the cameras (BAL cameras look down -z), and a start far in front, its
/// mirror image through the middle camera: it fits that camera, but its parallax has the
/// wrong sign. An unconstrained parameterization reaches the point behind by passing through
/// infinity; the best point in front is at infinity.
inline const Eigen::Vector4d kBehind = Eigen::Vector4d(0.3, 0.2, 400.0, 1.0).normalized();
inline const Eigen::Vector4d kFarInFront = Eigen::Vector4d(-0.3, -0.2, -400.0, 1.0).normalized();

/// Solves with 200 iterations and tolerances tight enough that a converging run ends at its
/// optimum.
inline ceres::Solver::Summary solveTinyProblem(ceres::Problem* problem) {
  return solveWith(problem, 200, 1e-14, 1e-16, 1e-14);
}

}  // namespace quatfeat::test
