// Bundle adjustment of a BalProblem with Ceres, the points parameterized as Cartesian
// (3 parameters), feature quaternions (FeatureQuaternionManifold) or homogeneous points on
// ceres::SphereManifold<4>.
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "bundle_adjustment/bal_problem.hpp"

namespace quatfeat::bundle_adjustment {

/// cartesian: 3 numbers; inverse_depth: [alpha beta rho] anchored in the point's first
/// observing camera; quaternion: FeatureQuaternionManifold (or its cheiral variant);
/// sphere: ceres::SphereManifold<4>, plain Ceres.
enum class PointModel { kCartesian, kInverseDepth, kQuaternion, kSphere };
/// enforce: homogeneous and inverse-depth points cannot pass through infinity to the far
/// side of their cameras; ignore: the unconstrained parameterizations.
enum class Cheirality { kEnforce, kIgnore };
enum class JacobianMode { kAnalytic, kAutodiff };
/// Structure-only (fix_cameras): one joint Levenberg-Marquardt run over all points, or an
/// independent run per point (the points decouple when the cameras are constant, and a
/// shared trust region lets the slowest points hold back the rest).
enum class StructureSolver { kPerPoint, kJoint };

/// The names of the enums (one table each in bundle_adjuster.cpp, common/names.hpp), the
/// flags' values and the reports' strings: PointModel "cartesian", "inverse_depth",
/// "quaternion", "sphere"; Cheirality "enforce", "ignore"; JacobianMode "analytic",
/// "autodiff"; StructureSolver "per-point", "joint". parse* throw std::invalid_argument
/// naming the allowed names; *Names() list them in enum order.
const char* toString(PointModel model);
PointModel parsePointModel(const std::string& name);
const std::vector<std::string>& pointModelNames();
const char* toString(Cheirality cheirality);
Cheirality parseCheirality(const std::string& name);
const std::vector<std::string>& cheiralityNames();
const char* toString(JacobianMode mode);
JacobianMode parseJacobianMode(const std::string& name);
const std::vector<std::string>& jacobianModeNames();
const char* toString(StructureSolver solver);
StructureSolver parseStructureSolver(const std::string& name);
const std::vector<std::string>& structureSolverNames();

/// The linear solvers and robust losses the app accepts (lower case Ceres names).
const std::vector<std::string>& linearSolverNames();
const std::vector<std::string>& lossNames();

/// Ceres' stopping tests of every solve (ceres::Solver::Options; the defaults are Ceres'):
/// the relative cost change of a step, the gradient's max norm after projection, and the step
/// norm relative to the parameters' norm |x|. The last one depends on the parameterization:
/// Cartesian points far away (or the Cartesian model's stand-ins for points at infinity,
/// kInfinitySurrogateDistance along their direction) make |x| large and a long step "small";
/// unit quaternions keep |x| at the cameras' scale. 0 switches a test off. Each must be
/// finite and >= 0 (solveBundleAdjustment throws std::invalid_argument otherwise).
struct StopTolerances {
  double function = 1e-6;
  double gradient = 1e-10;
  double parameter = 1e-8;
};
/// Throws std::invalid_argument naming the first tolerance that is not finite and >= 0.
void validate(const StopTolerances& tolerances);

struct SolveOptions {
  PointModel points = PointModel::kQuaternion;
  JacobianMode jacobians = JacobianMode::kAnalytic;
  Cheirality cheirality = Cheirality::kEnforce;
  /// With cheirality enforced on quaternion and inverse-depth points: the active set that
  /// holds a point at infinity while its cost pushes it outward (CheiralityActiveSet). Off:
  /// the cheiral manifolds alone, whose unrealizable outward steps shrink the trust region.
  bool hold_at_infinity = true;
  /// With cheirality enforced on quaternion and inverse-depth points: every observation in
  /// front of its camera at the start of the solve gets the cost that fails behind it
  /// (BalSide::kInFront), so that no accepted step carries it behind, onto the principal
  /// plane or past it along the plane at infinity (docs/cheirality.md section 7). Off: the
  /// point can still jump a principal plane in one step.
  bool keep_in_front = true;
  /// Structure-first pass before the solve: every point re-triangulated linearly from its
  /// observations with the cameras as given, swept in depth and refined on its own, and
  /// moved where it ranks best (bring_in_front, then the cost with the robust loss, when
  /// there is one) without turning behind a camera that has it in front
  /// (retriangulatePoints).
  bool structure_first = true;
  /// With structure_first: positions ranked first by how many of the point's observations
  /// have it behind their camera, then by cost, so that a point behind some camera that
  /// sees it is moved where it is in front of more of them when any candidate is (and the
  /// solves from any start of the point share one side of every camera); off: by cost only
  /// (a point keeps a cheaper position behind a camera).
  bool bring_in_front = true;
  /// Joint solves of quaternion and inverse-depth points: the repair round. When the solve
  /// ends, every point is refined on its own with the cameras held (polishPoints: no step
  /// turning a camera behind that has it in front); when that lowers the cost by more than
  /// kRepairGain of it, the solve resumes from there with what is left of max_iterations
  /// (at most kRepairRounds times). A joint trust region can leave a point on a slope of its
  /// own cost that the whole cost no longer sees (docs/cheirality.md section 6).
  bool repair = true;
  bool fix_cameras = false;
  /// Intrinsics (f, k1, k2 of the camera blocks). Empty, BAL's convention: every camera
  /// refines its own. Otherwise one entry per camera, the index of its intrinsics group:
  /// the cameras of a group share one set of intrinsics (they must start equal, as the
  /// images of one COLMAP camera do), and refined_intrinsics[g] says which of f, k1, k2
  /// group g refines (none: held). Joint solves only; structure-only solves hold them anyway.
  std::vector<int> intrinsics_group;
  std::vector<std::array<bool, 3>> refined_intrinsics;
  int max_iterations = 50;
  StopTolerances tolerances;
  /// Joint solves: Ceres' function, gradient and parameter tolerances set to 0 whatever
  /// `tolerances` says, so that the solve runs all max_iterations (measureIterationCost
  /// compares models so).
  bool run_all_iterations = false;
  int threads = 1;
  std::string linear_solver = "sparse_schur";
  std::string loss = "none";  // none, huber, cauchy, soft_l1
  double loss_scale = 1.0;    // pixels
  StructureSolver structure_solver = StructureSolver::kPerPoint;
  bool verbose = false;  // Ceres' per-iteration log on stdout
  /// Progress: called with (iteration, cost) after every joint iteration, or with
  /// (point, its final cost) after every per-point solve (from worker threads); may be
  /// empty. progressUnits() says how many calls to expect at most.
  std::function<void(int, double)> on_progress;
};

struct IterationRecord {
  int iteration = 0;
  double cost = 0.0;
  double gradient_max_norm = 0.0;
  double step_norm = 0.0;
  double cumulative_seconds = 0.0;
  bool step_accepted = false;
  /// Ceres' trust-region radius after the iteration (the next step's; 1 / mu of
  /// Levenberg-Marquardt).
  double trust_region_radius = 0.0;
};

/// What a solve did. The member names are the JSON names of every report that writes them
/// (report_table.hpp holds the one list of them with their text labels).
struct SolveReport {
  bool structure_first = false;  // the structure-first pass ran before initial_cost
  double initial_cost = 0.0;     // Ceres' initial cost (after the structure-first pass)
  /// The cost of the parameters the solve returns. When Ceres ends in FAILURE it gives back
  /// the parameters it started from, so that is its initial cost then, not the
  /// summary's final_cost (the cost of its last iterate, which it does not return).
  double final_cost = 0.0;
  /// RMS reprojection error in pixels, no robust loss: at the input (before the
  /// structure-first pass) and at the end.
  double initial_rms_reprojection_error = 0.0;
  double rms_reprojection_error = 0.0;
  /// Minimizer iterations (Ceres' iteration 0 excluded); per-point: the largest count.
  int iterations = 0;
  double mean_point_iterations = 0.0;    // per-point structure-only runs only
  double structure_first_seconds = 0.0;  // wall time of the structure-first pass
  double solve_seconds = 0.0;            // Ceres' total time (per-point: wall time)
  /// Minimizer time / iterations (per-point: wall time / the largest count).
  double seconds_per_iteration = 0.0;
  /// Process CPU time of the iterations / iterations (after Ceres' iteration 0; per-point:
  /// all CPU time / the largest count). Less sensitive than wall time to a loaded machine.
  double cpu_seconds_per_iteration = 0.0;
  /// Joint solves: Ceres' Jacobian evaluations and linear solves and their wall time
  /// (Solver::Summary, summed over the repair round's resumed solves; 0 for per-point
  /// solves). Per evaluation and per solve they compare equal work between point models
  /// whose solves accept different numbers of steps (docs/bundle_adjustment.md).
  int jacobian_evaluations = 0;
  double jacobian_seconds = 0.0;
  int linear_solves = 0;
  double linear_solver_seconds = 0.0;
  double secondsPerJacobianEvaluation() const {
    return jacobian_evaluations > 0 ? jacobian_seconds / jacobian_evaluations : 0.0;
  }
  double secondsPerLinearSolve() const {
    return linear_solves > 0 ? linear_solver_seconds / linear_solves : 0.0;
  }
  std::string termination;        // CONVERGENCE, NO_CONVERGENCE, ...
  std::string message;            // Ceres' termination message
  int behind_camera_initial = 0;  // observations behind their camera
  int behind_camera_final = 0;
  int failed_projections_final = 0;  // observations on a camera plane at the end
  int points_at_infinity_final = 0;  // points with w == 0 at the end (neither side)
  int points_retriangulated = 0;     // replaced by the structure-first pass
  int repair_rounds = 0;             // solves resumed by the repair round
  int points_repaired = 0;           // points the repair rounds moved (summed over rounds)
  double repair_seconds = 0.0;       // wall time of the repair rounds' point refinements
  /// Points whose side of some observing camera (in front / behind or on its principal
  /// plane) differs between the start (the input, before the structure-first pass) and the
  /// end, in either direction: a homogeneous point gets there through infinity or across
  /// that camera's principal plane, a Cartesian one only across the principal plane.
  /// final_cost_changed_side is their share of final_cost (without robust loss).
  int points_changed_side = 0;
  double final_cost_changed_side = 0.0;
  /// What the cheirality guarantee is about (docs/cheirality.md section 7): observations in
  /// front of their camera at the start and not at the end, the points they belong to
  /// (indices, ascending) and those points' share of final_cost (without robust loss).
  /// Always empty for quaternion and inverse-depth points with cheirality enforced.
  int observations_turned_behind = 0;
  std::vector<int> points_turned_behind;
  double final_cost_turned_behind = 0.0;
  /// Observations whose cost refused steps that would leave the front of the camera (with
  /// cheirality enforced, those in front after the structure-first pass).
  int observations_kept_in_front = 0;
  int num_cameras = 0;
  int num_points = 0;
  int num_observations = 0;
  std::vector<IterationRecord> trace;  // joint runs only
};

/// Per point: whether it lies in front of its first observing camera (false too for a
/// point without observations).
std::vector<bool> inFrontOfFirstCamera(const BalProblem& problem);

/// Per observation: whether its point lies strictly in front of its camera (inFront).
std::vector<bool> observationsInFront(const BalProblem& problem);

/// Per point: 0.5 sum |r|^2 over its observations (no robust loss).
std::vector<double> pointCosts(const BalProblem& problem);

/// The number of on_progress calls a solve makes at most.
int progressUnits(const BalProblem& problem, const SolveOptions& options);

/// Solves in place: problem->cameras and problem->points hold the result (points as
/// homogeneous [x y z w]; unit norm for quaternion and sphere, w = 1 for cartesian).
/// Throws std::invalid_argument on a bad option (unknown solver or loss, threads < 1,
/// max_iterations < 0, non-positive loss_scale) and std::runtime_error when the
/// cartesian model is asked for a point at infinity.
SolveReport solveBundleAdjustment(BalProblem* problem, const SolveOptions& options);

/// Per point: whether the point of `solution` is at that of `reference` (the test of
/// fractionOfPointsAt; true for a point without observations).
std::vector<bool> pointsAt(const BalProblem& solution, const BalProblem& reference,
                           double tolerance);

/// The fraction of the points of `solution` that are at those of `reference` (the same
/// problem solved from another start): |p - p_ref| <= tolerance |p_ref - c|, c the centre
/// of the point's first observing camera in the reference. A reference point at infinity
/// counts as reached when the solution's direction is within `tolerance` rad of it.
double fractionOfPointsAt(const BalProblem& solution, const BalProblem& reference,
                          double tolerance);

}  // namespace quatfeat::bundle_adjustment
