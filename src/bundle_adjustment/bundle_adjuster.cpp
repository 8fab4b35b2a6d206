#include "bundle_adjustment/bundle_adjuster.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <memory>
#include <stdexcept>

#include <ceres/ceres.h>

#include "quatfeat/ceres.hpp"

namespace quatfeat::bundle_adjustment {
namespace {

// The Cartesian model cannot hold a point at infinity: it gets this far surrogate, along
// the direction, from the first observing camera.
constexpr double kInfinitySurrogateDistance = 1e8;

class TraceCallback final : public ceres::IterationCallback {
 public:
  TraceCallback(std::vector<IterationRecord>* trace, const std::function<void(int, double)>* hook)
      : trace_(trace), hook_(hook) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    trace_->push_back({s.iteration, s.cost, s.gradient_max_norm, s.step_norm,
                       s.cumulative_time_in_seconds, s.step_is_successful});
    if (*hook_) (*hook_)(s.iteration, s.cost);
    return ceres::SOLVER_CONTINUE;
  }

 private:
  std::vector<IterationRecord>* trace_;
  const std::function<void(int, double)>* hook_;
};

std::unique_ptr<ceres::LossFunction> makeLoss(const std::string& name, double scale) {
  if (name == "none") return nullptr;
  if (name == "huber") return std::make_unique<ceres::HuberLoss>(scale);
  if (name == "cauchy") return std::make_unique<ceres::CauchyLoss>(scale);
  if (name == "soft_l1") return std::make_unique<ceres::SoftLOneLoss>(scale);
  throw std::invalid_argument("unknown robust loss '" + name + "'");
}

ceres::CostFunction* makeCost(PointModel model, JacobianMode mode, const BalObservation& o) {
  const bool cartesian = model == PointModel::kCartesian;
  if (mode == JacobianMode::kAutodiff) {
    return cartesian ? BalCartesianReprojection::Create(o.x, o.y)
                     : BalHomogeneousReprojection::Create(o.x, o.y);
  }
  if (cartesian) return new BalCartesianAnalyticCost(o.x, o.y);
  return new BalHomogeneousAnalyticCost(o.x, o.y);
}

std::vector<int> firstObservingCamera(const BalProblem& problem) {
  std::vector<int> first(problem.points.size(), -1);
  for (const auto& o : problem.observations) {
    int& c = first[static_cast<std::size_t>(o.point)];
    if (c < 0) c = o.camera;
  }
  return first;
}

}  // namespace

const char* toString(PointModel model) {
  switch (model) {
    case PointModel::kCartesian: return "cartesian";
    case PointModel::kQuaternion: return "quaternion";
    case PointModel::kSphere: return "sphere";
  }
  return "?";
}

PointModel parsePointModel(const std::string& name) {
  if (name == "cartesian") return PointModel::kCartesian;
  if (name == "quaternion") return PointModel::kQuaternion;
  if (name == "sphere") return PointModel::kSphere;
  throw std::invalid_argument("unknown point model '" + name + "'");
}

const char* toString(JacobianMode mode) {
  return mode == JacobianMode::kAnalytic ? "analytic" : "autodiff";
}

JacobianMode parseJacobianMode(const std::string& name) {
  if (name == "analytic") return JacobianMode::kAnalytic;
  if (name == "autodiff") return JacobianMode::kAutodiff;
  throw std::invalid_argument("unknown Jacobian mode '" + name + "'");
}

const std::vector<std::string>& linearSolverNames() {
  static const std::vector<std::string> names = {"sparse_schur", "dense_schur", "iterative_schur",
                                                 "sparse_normal_cholesky", "dense_qr"};
  return names;
}

const std::vector<std::string>& lossNames() {
  static const std::vector<std::string> names = {"none", "huber", "cauchy", "soft_l1"};
  return names;
}

SolveReport solveBundleAdjustment(BalProblem* problem, const SolveOptions& options) {
  if (options.threads < 1) throw std::invalid_argument("threads must be >= 1");
  if (options.max_iterations < 0) throw std::invalid_argument("max_iterations must be >= 0");
  if (!(options.loss_scale > 0.0 && std::isfinite(options.loss_scale))) {
    throw std::invalid_argument("loss_scale must be finite and > 0");
  }
  std::string upper = options.linear_solver;
  std::transform(upper.begin(), upper.end(), upper.begin(), [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  ceres::LinearSolverType linear_solver;
  if (std::find(linearSolverNames().begin(), linearSolverNames().end(), options.linear_solver) ==
          linearSolverNames().end() ||
      !ceres::StringToLinearSolverType(upper, &linear_solver)) {
    throw std::invalid_argument("unknown linear solver '" + options.linear_solver + "'");
  }
  std::unique_ptr<ceres::LossFunction> loss = makeLoss(options.loss, options.loss_scale);

  SolveReport report;
  report.num_cameras = problem->numCameras();
  report.num_points = problem->numPoints();
  report.num_observations = problem->numObservations();

  // Parameter storage for the chosen model.
  const bool cartesian = options.points == PointModel::kCartesian;
  const int point_size = cartesian ? 3 : 4;
  std::vector<double> points(static_cast<std::size_t>(point_size) * problem->points.size());
  const std::vector<int> first_camera = firstObservingCamera(*problem);
  for (std::size_t j = 0; j < problem->points.size(); ++j) {
    Eigen::Vector4d& X = problem->points[j];
    double* p = points.data() + point_size * j;
    if (cartesian) {
      if (X(3) == 0.0) {
        const Eigen::Vector3d c =
            first_camera[j] >= 0 ? cameraCentre(problem->camera(first_camera[j])) : Eigen::Vector3d::Zero();
        X << c + kInfinitySurrogateDistance * X.head<3>().normalized(), 1.0;
      }
      Eigen::Map<Eigen::Vector3d> P(p);
      P = X.head<3>() / X(3);
    } else {
      Eigen::Map<Eigen::Vector4d> P(p);
      P = X / X.norm();
    }
  }
  report.initial_rms = rmsReprojectionError(*problem);
  report.behind_camera_initial = countBehindCamera(*problem);

  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem ceres_problem(problem_options);
  const FeatureQuaternionManifold quaternion_manifold;
  const ceres::SphereManifold<4> sphere_manifold;
  for (const auto& o : problem->observations) {
    ceres_problem.AddResidualBlock(makeCost(options.points, options.jacobians, o), loss.get(),
                                   problem->camera(o.camera),
                                   points.data() + point_size * o.point);
  }
  auto* ordering = new ceres::ParameterBlockOrdering;
  for (std::size_t j = 0; j < problem->points.size(); ++j) {
    double* p = points.data() + point_size * j;
    if (!ceres_problem.HasParameterBlock(p)) continue;  // a point without observations
    ordering->AddElementToGroup(p, 0);
    if (options.points == PointModel::kQuaternion) {
      ceres_problem.SetManifold(p, const_cast<FeatureQuaternionManifold*>(&quaternion_manifold));
    } else if (options.points == PointModel::kSphere) {
      ceres_problem.SetManifold(p, const_cast<ceres::SphereManifold<4>*>(&sphere_manifold));
    }
  }
  for (int i = 0; i < problem->numCameras(); ++i) {
    double* c = problem->camera(i);
    if (!ceres_problem.HasParameterBlock(c)) continue;
    ordering->AddElementToGroup(c, 1);
    if (options.fix_cameras) ceres_problem.SetParameterBlockConstant(c);
  }

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = linear_solver;
  // With the cameras held constant nothing is left to eliminate into: the point blocks
  // decouple and the sparse normal equations are block diagonal.
  if (options.fix_cameras && ceres::IsSchurType(linear_solver)) {
    solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  }
  if (ceres::IsSchurType(solver_options.linear_solver_type)) {
    solver_options.linear_solver_ordering.reset(ordering);
  } else {
    delete ordering;
  }
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.num_threads = options.threads;
  solver_options.minimizer_progress_to_stdout = options.verbose;
  solver_options.logging_type = options.verbose ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;
  TraceCallback callback(&report.trace, &options.on_iteration);
  solver_options.callbacks.push_back(&callback);

  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &ceres_problem, &summary);

  for (std::size_t j = 0; j < problem->points.size(); ++j) {
    const double* p = points.data() + point_size * j;
    if (cartesian) {
      problem->points[j] << p[0], p[1], p[2], 1.0;
    } else {
      problem->points[j] << p[0], p[1], p[2], p[3];
    }
  }
  report.initial_cost = summary.initial_cost;
  report.final_cost = summary.final_cost;
  report.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  report.solve_seconds = summary.total_time_in_seconds;
  report.seconds_per_iteration =
      report.iterations > 0 ? summary.minimizer_time_in_seconds / report.iterations : 0.0;
  report.termination = ceres::TerminationTypeToString(summary.termination_type);
  report.message = summary.message;
  report.final_rms = rmsReprojectionError(*problem, &report.failed_projections_final);
  report.behind_camera_final = countBehindCamera(*problem);
  return report;
}

double fractionOfPointsAt(const BalProblem& solution, const BalProblem& reference,
                          double tolerance) {
  const std::vector<int> first_camera = firstObservingCamera(reference);
  int reached = 0;
  int counted = 0;
  for (std::size_t j = 0; j < reference.points.size(); ++j) {
    if (first_camera[j] < 0) continue;
    ++counted;
    const Eigen::Vector4d& R = reference.points[j];
    const Eigen::Vector4d& S = solution.points[j];
    if (R(3) == 0.0 || S(3) == 0.0) {
      // Directions (sign fixed by the homogeneous weight, MATH.md section 1).
      const Eigen::Vector3d dr = (R(3) < 0.0 ? -1.0 : 1.0) * R.head<3>().normalized();
      const Eigen::Vector3d ds = (S(3) < 0.0 ? -1.0 : 1.0) * S.head<3>().normalized();
      if (R(3) == 0.0 && std::acos(std::clamp(dr.dot(ds), -1.0, 1.0)) <= tolerance) ++reached;
      continue;
    }
    const Eigen::Vector3d c = cameraCentre(reference.camera(first_camera[j]));
    const Eigen::Vector3d pr = R.head<3>() / R(3);
    const Eigen::Vector3d ps = S.head<3>() / S(3);
    if ((ps - pr).norm() <= tolerance * (pr - c).norm()) ++reached;
  }
  return counted > 0 ? static_cast<double>(reached) / counted : 1.0;
}

}  // namespace quatfeat::bundle_adjustment
