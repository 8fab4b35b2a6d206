// The cost of one solver iteration for each of several point models: the same problem
// solved for a fixed number of iterations with each model, repeated with the models
// alternating, process CPU time per iteration compared by medians (docs/bundle_adjustment.md,
// "Cost per iteration").
#pragma once

#include <vector>

#include "bundle_adjustment/bal_problem.hpp"
#include "bundle_adjustment/bundle_adjuster.hpp"

namespace quatfeat::bundle_adjustment {

struct IterationCostOptions {
  /// The models compared; ratios are against `reference`, which must be among them.
  std::vector<PointModel> points = {PointModel::kQuaternion, PointModel::kCartesian};
  PointModel reference = PointModel::kCartesian;
  /// Every solve runs exactly this many iterations (> 0): Ceres' convergence tolerances
  /// are switched off (SolveOptions::run_all_iterations).
  int iterations = 8;
  /// Solves per model (> 0), in the order A B, B A, A B, ... so that a drift in the
  /// machine's load reaches every model alike.
  int repetitions = 3;
  /// Everything else of each solve (threads, linear solver, cheirality, structure-first,
  /// loss); its points, max_iterations and run_all_iterations are overridden.
  SolveOptions solve;
};

struct IterationCostModel {
  PointModel model = PointModel::kQuaternion;
  /// SolveReport::cpu_seconds_per_iteration of each repetition: process CPU time of
  /// iterations 1..N over N, Ceres' iteration 0 (and the structure-first pass) excluded.
  std::vector<double> cpu_seconds_per_iteration;
  double median = 0.0;  // of cpu_seconds_per_iteration
  /// median / the reference model's median.
  double ratio = 0.0;
  int iterations = 0;  // iterations the solves ran (the first repetition's)
  /// Of those, the accepted steps (the first repetition's). A rejected step costs a linear
  /// solve and a cost evaluation but no Jacobian, so models whose solves accept different
  /// numbers of steps do different work per iteration: compare ratios only where these agree.
  int accepted_steps = 0;
  double final_cost = 0.0;  // the first repetition's final cost
  /// SolveReport::secondsPerJacobianEvaluation and secondsPerLinearSolve of each repetition
  /// (Ceres' wall time), their medians and their ratios to the reference model's: the same
  /// work for every model, whatever steps their solves accept.
  std::vector<double> seconds_per_jacobian_evaluation;
  std::vector<double> seconds_per_linear_solve;
  double median_jacobian = 0.0;
  double median_linear_solve = 0.0;
  double jacobian_ratio = 0.0;
  double linear_solve_ratio = 0.0;
};

struct IterationCostReport {
  std::vector<IterationCostModel> models;  // in IterationCostOptions::points order
  int iterations = 0;
  int repetitions = 0;
  int num_observations = 0;
};

/// Solves copies of `problem` as described in IterationCostOptions. Throws
/// std::invalid_argument for iterations or repetitions < 1, an empty or repeated model
/// list, or a reference not in it (and whatever solveBundleAdjustment throws).
IterationCostReport measureIterationCost(const BalProblem& problem,
                                         const IterationCostOptions& options);

/// The median of `values` (the mean of the middle two for an even count; 0 when empty).
double median(std::vector<double> values);

}  // namespace quatfeat::bundle_adjustment
