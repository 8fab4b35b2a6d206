#include "bundle_adjustment/iteration_cost.hpp"

#include <algorithm>
#include <cstddef>
#include <stdexcept>

namespace quatfeat::bundle_adjustment {

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const std::size_t half = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(half),
                   values.end());
  const double upper = values[half];
  if (values.size() % 2 == 1) return upper;
  const double lower =
      *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(half));
  return 0.5 * (lower + upper);
}

IterationCostReport measureIterationCost(const BalProblem& problem,
                                         const IterationCostOptions& options) {
  if (options.iterations < 1) throw std::invalid_argument("iterations must be >= 1");
  if (options.repetitions < 1) throw std::invalid_argument("repetitions must be >= 1");
  const std::vector<PointModel>& points = options.points;
  if (points.empty()) throw std::invalid_argument("no point model to measure");
  for (std::size_t m = 0; m < points.size(); ++m) {
    if (std::count(points.begin(), points.end(), points[m]) > 1) {
      throw std::invalid_argument(std::string("point model '") + toString(points[m]) +
                                  "' listed twice");
    }
  }
  const auto reference = std::find(points.begin(), points.end(), options.reference);
  if (reference == points.end()) {
    throw std::invalid_argument(std::string("reference model '") + toString(options.reference) +
                                "' is not among the models measured");
  }

  IterationCostReport report;
  report.iterations = options.iterations;
  report.repetitions = options.repetitions;
  report.num_observations = problem.numObservations();
  for (const PointModel model : points) {
    IterationCostModel m;
    m.model = model;
    report.models.push_back(m);
  }

  SolveOptions solve = options.solve;
  solve.max_iterations = options.iterations;
  solve.run_all_iterations = true;
  for (int r = 0; r < options.repetitions; ++r) {
    for (std::size_t k = 0; k < points.size(); ++k) {
      // Forward on even repetitions, backward on odd ones.
      IterationCostModel& m = report.models[r % 2 == 0 ? k : points.size() - 1 - k];
      BalProblem copy = problem;
      solve.points = m.model;
      const SolveReport s = solveBundleAdjustment(&copy, solve);
      m.cpu_seconds_per_iteration.push_back(s.cpu_seconds_per_iteration);
      m.seconds_per_jacobian_evaluation.push_back(s.secondsPerJacobianEvaluation());
      m.seconds_per_linear_solve.push_back(s.secondsPerLinearSolve());
      if (r == 0) {
        m.iterations = s.iterations;
        m.accepted_steps = static_cast<int>(std::count_if(
            s.trace.begin(), s.trace.end(),
            [](const IterationRecord& i) { return i.iteration > 0 && i.step_accepted; }));
        m.final_cost = s.final_cost;
      }
    }
  }
  for (IterationCostModel& m : report.models) {
    m.median = median(m.cpu_seconds_per_iteration);
    m.median_jacobian = median(m.seconds_per_jacobian_evaluation);
    m.median_linear_solve = median(m.seconds_per_linear_solve);
  }
  const IterationCostModel ref =
      report.models[static_cast<std::size_t>(reference - points.begin())];
  const auto ratio = [](double a, double b) { return b > 0.0 ? a / b : 0.0; };
  for (IterationCostModel& m : report.models) {
    m.ratio = ratio(m.median, ref.median);
    m.jacobian_ratio = ratio(m.median_jacobian, ref.median_jacobian);
    m.linear_solve_ratio = ratio(m.median_linear_solve, ref.median_linear_solve);
  }
  return report;
}

}  // namespace quatfeat::bundle_adjustment
