// Test helpers for Ceres cost functions: evaluate with Jacobians, compare two cost
// functions, and check Jacobians against central differences taken through each block's
// manifold (Plus), as the project requires.
#pragma once

#include <algorithm>
#include <vector>

#include <gtest/gtest.h>

#include <ceres/cost_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <Eigen/Core>

#include "support/numeric_jacobian.hpp"

namespace quatfeat::test {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct Evaluation {
  bool ok = false;
  Eigen::VectorXd residual;
  std::vector<RowMatrix> jacobians;  // ambient, one per block
};

inline Evaluation evaluate(const ceres::CostFunction& cost, const std::vector<double*>& blocks,
                           bool with_jacobians = true) {
  Evaluation e;
  const int m = cost.num_residuals();
  const std::vector<int>& sizes = cost.parameter_block_sizes();
  e.residual.setZero(m);
  std::vector<double*> jac_ptrs;
  for (const int size : sizes) e.jacobians.emplace_back(RowMatrix::Constant(m, size, -7.0));
  for (auto& J : e.jacobians) jac_ptrs.push_back(J.data());
  e.ok =
      cost.Evaluate(blocks.data(), e.residual.data(), with_jacobians ? jac_ptrs.data() : nullptr);
  return e;
}

/// The two cost functions give the same residual and ambient Jacobians (relative tol).
inline void expectSameEvaluation(const ceres::CostFunction& a, const ceres::CostFunction& b,
                                 const std::vector<double*>& blocks, double tolerance) {
  const Evaluation ea = evaluate(a, blocks);
  const Evaluation eb = evaluate(b, blocks);
  ASSERT_TRUE(ea.ok);
  ASSERT_TRUE(eb.ok);
  EXPECT_LE((ea.residual - eb.residual).norm(), tolerance * std::max(1.0, eb.residual.norm()))
      << "residual " << ea.residual.transpose() << " vs " << eb.residual.transpose();
  for (std::size_t k = 0; k < ea.jacobians.size(); ++k) {
    const double scale = std::max(1.0, eb.jacobians[k].norm());
    EXPECT_LE((ea.jacobians[k] - eb.jacobians[k]).norm(), tolerance * scale)
        << "block " << k << "\nfirst:\n"
        << ea.jacobians[k] << "\nsecond:\n"
        << eb.jacobians[k];
  }
  // Residual-only evaluation gives the same residual.
  const Evaluation ra = evaluate(a, blocks, false);
  ASSERT_TRUE(ra.ok);
  EXPECT_EQ(ra.residual, ea.residual);
}

/// The tangent Jacobian J_ambient * PlusJacobian of each block equals central differences
/// of the residual through manifold->Plus (nullptr: Euclidean). tolerance is relative to
/// max(1, |J|).
inline void expectTangentJacobiansMatchCentralDifferences(
    const ceres::CostFunction& cost, const std::vector<double*>& blocks,
    const std::vector<const ceres::Manifold*>& manifolds, double step, double tolerance) {
  const Evaluation e = evaluate(cost, blocks);
  ASSERT_TRUE(e.ok);
  const std::vector<int>& sizes = cost.parameter_block_sizes();
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    const int ambient = sizes[k];
    const ceres::Manifold* manifold = manifolds[k];
    const int tangent = manifold != nullptr ? manifold->TangentSize() : ambient;
    RowMatrix plus_jacobian = RowMatrix::Identity(ambient, tangent);
    if (manifold != nullptr) manifold->PlusJacobian(blocks[k], plus_jacobian.data());
    const RowMatrix analytic = e.jacobians[k] * plus_jacobian;

    const Eigen::VectorXd x0 = Eigen::Map<const Eigen::VectorXd>(blocks[k], ambient);
    bool all_evaluated = true;
    const RowMatrix numeric = test::centralDifferences<double, Eigen::Dynamic, Eigen::Dynamic>(
        [&](const Eigen::VectorXd& delta) -> Eigen::VectorXd {
          Eigen::VectorXd moved(ambient);
          if (manifold != nullptr) {
            manifold->Plus(x0.data(), delta.data(), moved.data());
          } else {
            moved = x0 + delta;
          }
          Eigen::Map<Eigen::VectorXd>(blocks[k], ambient) = moved;
          const Evaluation ej = evaluate(cost, blocks, false);
          Eigen::Map<Eigen::VectorXd>(blocks[k], ambient) = x0;
          all_evaluated = all_evaluated && ej.ok;
          return ej.ok ? ej.residual : Eigen::VectorXd::Zero(cost.num_residuals());
        },
        tangent, step);
    ASSERT_TRUE(all_evaluated) << "block " << k << ": a stepped evaluation failed";
    EXPECT_LE((analytic - numeric).norm(), tolerance * std::max(1.0, numeric.norm()))
        << "block " << k << "\nanalytic:\n"
        << analytic << "\nnumeric:\n"
        << numeric;
  }
}

/// Solves with the given iteration budget and tolerances (every other option Ceres'
/// default): the one solve the Ceres tests share.
inline ceres::Solver::Summary solveWith(ceres::Problem* problem, int max_iterations,
                                        double function_tolerance, double gradient_tolerance,
                                        double parameter_tolerance) {
  ceres::Solver::Options options;
  options.max_num_iterations = max_iterations;
  options.function_tolerance = function_tolerance;
  options.gradient_tolerance = gradient_tolerance;
  options.parameter_tolerance = parameter_tolerance;
  ceres::Solver::Summary summary;
  ceres::Solve(options, problem, &summary);
  return summary;
}

/// Solves with tolerances tight enough that only the iteration limit (50) stops a
/// converging run.
inline ceres::Solver::Summary solveToConvergence(ceres::Problem* problem) {
  return solveWith(problem, 50, 1e-16, 1e-16, 1e-16);
}

}  // namespace quatfeat::test
