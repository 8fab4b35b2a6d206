// measureIterationCost: its structure (models, repetitions, exact iteration counts, medians
// and ratios) on the dubrovnik sample; never its speed (that is the benchmark's).
#include "bundle_adjustment/iteration_cost.hpp"

#include <stdexcept>

#include <gtest/gtest.h>

#include "bal_test_data.hpp"

namespace quatfeat::bundle_adjustment {
namespace {

TEST(BundleAdjustmentIterationCost, EveryModelRunsTheIterationsAskedForEveryRepetition) {
  QUATFEAT_REQUIRE_BAL_SAMPLE(path, "dubrovnik-3-7-pre.txt");
  const BalProblem problem = readBalFile(path);
  IterationCostOptions o;
  o.points = {PointModel::kQuaternion, PointModel::kCartesian, PointModel::kSphere};
  o.iterations = 4;
  o.repetitions = 3;
  const IterationCostReport r = measureIterationCost(problem, o);
  EXPECT_EQ(r.iterations, 4);
  EXPECT_EQ(r.repetitions, 3);
  EXPECT_EQ(r.num_observations, problem.numObservations());
  ASSERT_EQ(r.models.size(), 3U);
  for (std::size_t m = 0; m < r.models.size(); ++m) {
    const IterationCostModel& c = r.models[m];
    SCOPED_TRACE(toString(c.model));
    EXPECT_EQ(c.model, o.points[m]);
    // Convergence tolerances are off: no solve stops before its budget.
    EXPECT_EQ(c.iterations, 4);
    EXPECT_GE(c.accepted_steps, 1);
    EXPECT_LE(c.accepted_steps, 4);
    ASSERT_EQ(c.cpu_seconds_per_iteration.size(), 3U);
    for (const double s : c.cpu_seconds_per_iteration) EXPECT_GE(s, 0.0);
    EXPECT_EQ(c.median, median(c.cpu_seconds_per_iteration));
    ASSERT_EQ(c.seconds_per_jacobian_evaluation.size(), 3U);
    ASSERT_EQ(c.seconds_per_linear_solve.size(), 3U);
    for (const double s : c.seconds_per_jacobian_evaluation) EXPECT_GT(s, 0.0);
    for (const double s : c.seconds_per_linear_solve) EXPECT_GT(s, 0.0);
    EXPECT_EQ(c.median_jacobian, median(c.seconds_per_jacobian_evaluation));
    EXPECT_EQ(c.median_linear_solve, median(c.seconds_per_linear_solve));
    EXPECT_GT(c.final_cost, 0.0);
  }
  // Ratios are against the reference (cartesian): exactly 1 for it.
  if (r.models[1].median > 0.0) {
    EXPECT_EQ(r.models[1].ratio, 1.0);
    EXPECT_DOUBLE_EQ(r.models[0].ratio, r.models[0].median / r.models[1].median);
  }
  EXPECT_EQ(r.models[1].jacobian_ratio, 1.0);
  EXPECT_EQ(r.models[1].linear_solve_ratio, 1.0);
  EXPECT_DOUBLE_EQ(r.models[2].jacobian_ratio,
                   r.models[2].median_jacobian / r.models[1].median_jacobian);
  EXPECT_DOUBLE_EQ(r.models[0].linear_solve_ratio,
                   r.models[0].median_linear_solve / r.models[1].median_linear_solve);
}

TEST(BundleAdjustmentIterationCost,
     JacobiansAreCountedOncePerAcceptedStepAndLinearSolvesPerIteration) {
  // Ceres evaluates the Jacobian at the start and after every accepted step, and solves
  // one linear system per Levenberg-Marquardt iteration: the counts behind the
  // per-evaluation times are Ceres' own.
  QUATFEAT_REQUIRE_BAL_SAMPLE(path, "dubrovnik-3-7-pre.txt");
  const BalProblem problem = readBalFile(path);
  for (const PointModel model : {PointModel::kQuaternion, PointModel::kCartesian}) {
    SCOPED_TRACE(toString(model));
    BalProblem copy = problem;
    SolveOptions o;
    o.points = model;
    o.max_iterations = 6;
    o.run_all_iterations = true;
    const SolveReport s = solveBundleAdjustment(&copy, o);
    ASSERT_EQ(s.iterations, 6);
    int accepted = 0;
    for (const IterationRecord& i : s.trace) accepted += i.iteration > 0 && i.step_accepted;
    EXPECT_EQ(s.jacobian_evaluations, 1 + accepted);
    EXPECT_EQ(s.linear_solves, s.iterations);
    EXPECT_GT(s.jacobian_seconds, 0.0);
    EXPECT_GT(s.linear_solver_seconds, 0.0);
    EXPECT_DOUBLE_EQ(s.secondsPerJacobianEvaluation(), s.jacobian_seconds / s.jacobian_evaluations);
    EXPECT_DOUBLE_EQ(s.secondsPerLinearSolve(), s.linear_solver_seconds / s.linear_solves);
  }
}

TEST(BundleAdjustmentIterationCost, SolvesThatWouldConvergeRunTheirWholeBudget) {
  // The small synthetic problem converges in fewer than 25 iterations by Ceres' default
  // tolerances; measured, every model runs all 25.
  const BalProblem problem = makeSyntheticProblem(6, 80, 0.5, 5);
  SolveOptions plain;
  plain.max_iterations = 25;
  IterationCostOptions o;
  o.iterations = 25;
  o.repetitions = 1;
  const IterationCostReport r = measureIterationCost(problem, o);
  for (const IterationCostModel& m : r.models) {
    SCOPED_TRACE(toString(m.model));
    BalProblem copy = problem;
    plain.points = m.model;
    EXPECT_LT(solveBundleAdjustment(&copy, plain).iterations, 25);
    EXPECT_EQ(m.iterations, 25);
  }
}

TEST(BundleAdjustmentIterationCost, FixedIterationsDoNotChangeTheSolve) {
  // run_all_iterations only keeps Ceres from stopping: the first iterations are those of
  // an ordinary solve with the same budget when that one does not stop early either.
  QUATFEAT_REQUIRE_BAL_SAMPLE(path, "dubrovnik-3-7-pre.txt");
  const BalProblem problem = readBalFile(path);
  SolveOptions plain;
  plain.points = PointModel::kQuaternion;
  plain.max_iterations = 2;
  BalProblem a = problem;
  const SolveReport ordinary = solveBundleAdjustment(&a, plain);
  ASSERT_EQ(ordinary.iterations, 2);
  IterationCostOptions o;
  o.points = {PointModel::kQuaternion};
  o.reference = PointModel::kQuaternion;
  o.iterations = 2;
  o.repetitions = 1;
  const IterationCostReport r = measureIterationCost(problem, o);
  EXPECT_EQ(r.models[0].final_cost, ordinary.final_cost);
  int accepted = 0;
  for (const IterationRecord& i : ordinary.trace)
    accepted += i.iteration > 0 && i.step_accepted ? 1 : 0;
  EXPECT_EQ(r.models[0].accepted_steps, accepted);
  EXPECT_EQ(r.models[0].ratio > 0.0 || r.models[0].median == 0.0, true);
}

TEST(BundleAdjustmentIterationCost, RejectsBadOptions) {
  QUATFEAT_REQUIRE_BAL_SAMPLE(path, "dubrovnik-3-7-pre.txt");
  const BalProblem problem = readBalFile(path);
  IterationCostOptions o;
  o.iterations = 0;
  EXPECT_THROW(measureIterationCost(problem, o), std::invalid_argument);
  o = IterationCostOptions{};
  o.repetitions = 0;
  EXPECT_THROW(measureIterationCost(problem, o), std::invalid_argument);
  o = IterationCostOptions{};
  o.points = {};
  EXPECT_THROW(measureIterationCost(problem, o), std::invalid_argument);
  o = IterationCostOptions{};
  o.points = {PointModel::kQuaternion, PointModel::kQuaternion};
  o.reference = PointModel::kQuaternion;
  EXPECT_THROW(measureIterationCost(problem, o), std::invalid_argument);
  o = IterationCostOptions{};
  o.reference = PointModel::kSphere;  // not among quaternion, cartesian
  EXPECT_THROW(measureIterationCost(problem, o), std::invalid_argument);
}

TEST(BundleAdjustmentIterationCost, MedianOfOddAndEvenCounts) {
  EXPECT_EQ(median({}), 0.0);
  EXPECT_EQ(median({3.0}), 3.0);
  EXPECT_EQ(median({5.0, 1.0, 3.0}), 3.0);
  EXPECT_EQ(median({4.0, 1.0, 3.0, 2.0}), 2.5);
}

}  // namespace
}  // namespace quatfeat::bundle_adjustment
