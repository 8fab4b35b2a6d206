// Bundle adjustment of the BAL samples and the synthetic problem with all three point
// models; few iterations, so the tests stay fast.
#include "bundle_adjustment/bundle_adjuster.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include <ceres/solver.h>
#include <gtest/gtest.h>

#include "bal_test_data.hpp"

namespace quatfeat::bundle_adjustment {
namespace {

constexpr PointModel kModels[] = {PointModel::kCartesian, PointModel::kInverseDepth,
                                  PointModel::kQuaternion, PointModel::kSphere};

// Every enum's names come from one table: each name parses to a value whose name it is, the
// lists have one name per enumerator, and an unknown name is refused naming the allowed ones.
TEST(BundleAdjustmentNames, EveryNameRoundTrips) {
  const auto check = [](const std::vector<std::string>& names, std::size_t enumerators,
                        auto parse) {
    EXPECT_EQ(names.size(), enumerators);
    for (const std::string& n : names) EXPECT_EQ(toString(parse(n)), n);
  };
  check(pointModelNames(), 4, parsePointModel);
  check(cheiralityNames(), 2, parseCheirality);
  check(jacobianModeNames(), 2, parseJacobianMode);
  check(structureSolverNames(), 2, parseStructureSolver);
  EXPECT_EQ(std::string(toString(StructureSolver::kJoint)), "joint");
  EXPECT_EQ(std::string(toString(Cheirality::kIgnore)), "ignore");
  try {
    parseStructureSolver("per_point");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("(per-point or joint)"), std::string::npos) << e.what();
  }
}

TEST(BundleAdjustmentSolve, DubrovnikDecreasesCostWithEveryModelAndJacobian) {
  QUATFEAT_REQUIRE_BAL_SAMPLE(path, "dubrovnik-3-7-pre.txt");
  const BalProblem original = readBalFile(path);
  double final_cost[std::size(kModels)][2];
  for (std::size_t m = 0; m < std::size(kModels); ++m) {
    const PointModel model = kModels[m];
    for (const JacobianMode mode : {JacobianMode::kAnalytic, JacobianMode::kAutodiff}) {
      BalProblem p = original;
      SolveOptions o;
      o.points = model;
      o.jacobians = mode;
      o.max_iterations = 10;
      const SolveReport r = solveBundleAdjustment(&p, o);
      SCOPED_TRACE(std::string(toString(model)) + " " + toString(mode));
      EXPECT_LT(r.final_cost, r.initial_cost);
      EXPECT_GT(r.iterations, 0);
      EXPECT_LE(r.iterations, 10);
      EXPECT_TRUE(std::isfinite(r.rms_reprojection_error));
      EXPECT_NEAR(r.rms_reprojection_error, std::sqrt(2.0 * r.final_cost / p.numObservations()),
                  1e-9);
      final_cost[m][static_cast<int>(mode)] = r.final_cost;
    }
  }
  // Analytic and autodiff Jacobians take the same path.
  for (auto& m : final_cost) EXPECT_NEAR(m[0], m[1], 1e-6 * m[1]);
}

TEST(BundleAdjustmentSolve, SyntheticProblemWithPointsAtInfinitySolves) {
  const BalProblem original = makeSyntheticProblem(6, 80, 0.5, 5);
  for (const PointModel model : {PointModel::kQuaternion, PointModel::kSphere}) {
    BalProblem p = original;
    SolveOptions o;
    o.points = model;
    o.max_iterations = 30;
    const SolveReport r = solveBundleAdjustment(&p, o);
    SCOPED_TRACE(toString(model));
    EXPECT_EQ(r.termination, "CONVERGENCE");
    // The residual of a well-posed problem at its optimum: about the pixel noise
    // (sqrt(2) * 0.5 per observation, less the fitted degrees of freedom).
    EXPECT_LT(r.rms_reprojection_error, 0.75);
    EXPECT_GT(r.rms_reprojection_error, 0.4);
    EXPECT_EQ(r.behind_camera_final, 0);
    // The points at infinity stay (near) infinity: |w| small against |x|.
    for (int j = 72; j < 80; ++j) {
      EXPECT_LT(std::abs(p.points[j](3)), 1e-2 * p.points[j].head<3>().norm()) << j;
    }
  }
}

TEST(BundleAdjustmentSolve, StructureOnlyQuaternionReturnsFromDepthTimesTen) {
  QUATFEAT_REQUIRE_BAL_SAMPLE(path, "bal-ladybug-problem-49-7776-pre-shrink-1800.txt");
  const BalProblem original = readBalFile(path);
  SolveOptions o;
  o.points = PointModel::kQuaternion;
  o.fix_cameras = true;
  o.max_iterations = 30;
  o.threads = 2;
  o.structure_first = false;  // the per-point solver alone
  BalProblem reference = original;
  const SolveReport ref = solveBundleAdjustment(&reference, o);
  BalProblem perturbed = original;
  perturbDepth(&perturbed, 10.0, 1);
  const SolveReport r = solveBundleAdjustment(&perturbed, o);
  EXPECT_GT(r.initial_cost, 100.0 * ref.final_cost);
  EXPECT_NEAR(r.final_cost, ref.final_cost, 1e-6 * ref.final_cost);
  EXPECT_GT(fractionOfPointsAt(perturbed, reference, 1e-3), 0.99);
  // The cameras were held.
  EXPECT_EQ(perturbed.cameras, original.cameras);
}

TEST(BundleAdjustmentSolve, JointStructureOnlyAgreesWithPerPoint) {
  QUATFEAT_REQUIRE_BAL_SAMPLE(path, "dubrovnik-3-7-pre.txt");
  const BalProblem original = readBalFile(path);
  SolveOptions o;
  o.fix_cameras = true;
  o.max_iterations = 50;
  BalProblem a = original;
  BalProblem b = original;
  const SolveReport per_point = solveBundleAdjustment(&a, o);
  o.structure_solver = StructureSolver::kJoint;
  const SolveReport joint = solveBundleAdjustment(&b, o);
  EXPECT_NEAR(per_point.final_cost, joint.final_cost, 1e-6 * joint.final_cost);
  EXPECT_GT(fractionOfPointsAt(a, b, 1e-4), 0.99);
}

TEST(BundleAdjustmentSolve, RejectsBadOptions) {
  BalProblem p = makeSyntheticProblem(3, 20, 0.5, 1);
  SolveOptions o;
  o.threads = 0;
  EXPECT_THROW(solveBundleAdjustment(&p, o), std::invalid_argument);
  o = SolveOptions();
  o.linear_solver = "cholesky_of_my_own";
  EXPECT_THROW(solveBundleAdjustment(&p, o), std::invalid_argument);
  o = SolveOptions();
  o.loss = "huber";
  o.loss_scale = 0.0;
  EXPECT_THROW(solveBundleAdjustment(&p, o), std::invalid_argument);
  for (const double bad : {-1e-9, std::nan(""), HUGE_VAL}) {
    for (double StopTolerances::*t :
         {&StopTolerances::function, &StopTolerances::gradient, &StopTolerances::parameter}) {
      o = SolveOptions();
      o.tolerances.*t = bad;
      EXPECT_THROW(solveBundleAdjustment(&p, o), std::invalid_argument);
    }
  }
  EXPECT_THROW(parsePointModel("polar"), std::invalid_argument);
  EXPECT_THROW(parseCheirality("maybe"), std::invalid_argument);
  EXPECT_EQ(parsePointModel("inverse_depth"), PointModel::kInverseDepth);
  EXPECT_EQ(parseCheirality("ignore"), Cheirality::kIgnore);
}

// The stopping tolerances are Ceres' by default and reach both kinds of solve: a function
// tolerance of 1/2 stops a joint solve sooner and shortens the per-point solves; a parameter
// tolerance of 1 (the step as long as the parameters) stops it with its own message; 0
// (never) lets the solve run on.
TEST(BundleAdjustmentSolve, StopTolerancesAreCeresDefaultsAndReachEverySolve) {
  const ceres::Solver::Options ceres_defaults;
  const StopTolerances defaults;
  EXPECT_EQ(defaults.function, ceres_defaults.function_tolerance);
  EXPECT_EQ(defaults.gradient, ceres_defaults.gradient_tolerance);
  EXPECT_EQ(defaults.parameter, ceres_defaults.parameter_tolerance);

  const BalProblem start = makeSyntheticProblem(6, 200, 0.5, 3);
  SolveOptions o;
  o.points = PointModel::kQuaternion;
  o.max_iterations = 30;
  const auto solve = [&start](const SolveOptions& options) {
    BalProblem p = start;
    return solveBundleAdjustment(&p, options);
  };
  const SolveReport ordinary = solve(o);
  ASSERT_GT(ordinary.iterations, 2);
  o.tolerances.function = 0.5;
  const SolveReport coarse = solve(o);
  EXPECT_LT(coarse.iterations, ordinary.iterations);
  EXPECT_NE(coarse.message.find("Function tolerance"), std::string::npos) << coarse.message;
  o.tolerances = StopTolerances();
  o.tolerances.parameter = 1.0;
  const SolveReport long_steps = solve(o);
  EXPECT_LE(long_steps.iterations, ordinary.iterations);
  EXPECT_NE(long_steps.message.find("Parameter tolerance"), std::string::npos)
      << long_steps.message;
  o.tolerances = StopTolerances{0.0, 0.0, 0.0};
  const SolveReport never = solve(o);
  EXPECT_EQ(never.iterations, o.max_iterations);

  o = SolveOptions();
  o.fix_cameras = true;  // per-point solves, from points moved off their optimum
  o.structure_first = false;
  const auto solve_moved = [&start](const SolveOptions& options) {
    BalProblem p = start;
    perturbDepth(&p, 3.0, 5);
    return solveBundleAdjustment(&p, options);
  };
  const SolveReport per_point = solve_moved(o);
  ASSERT_GT(per_point.mean_point_iterations, 2.0);
  o.tolerances.function = 0.5;
  const SolveReport per_point_coarse = solve_moved(o);
  EXPECT_LT(per_point_coarse.mean_point_iterations, per_point.mean_point_iterations);
}

// problem-49-7776-pre: far points that an unconstrained homogeneous solve sends through
// infinity (docs/cheirality.md). Full BA, the app's budget; each solve takes about a second.
SolveOptions problem49Options(PointModel model) {
  SolveOptions o;
  o.points = model;
  o.max_iterations = 100;
  o.threads = 2;
  return o;
}

// The side guarantee on its own: with bring_in_front off the structure-first pass leaves the
// 10 points that start behind a camera that sees them where they are.
TEST(BundleAdjustmentCheirality, Problem49KeepsEveryPointOnItsSide) {
  QUATFEAT_REQUIRE_BAL_SAMPLE(path, "problem-49-7776-pre.txt");
  const BalProblem original = readBalFile(path);
  BalProblem cartesian = original;
  SolveOptions co = problem49Options(PointModel::kCartesian);
  co.bring_in_front = false;
  const SolveReport c = solveBundleAdjustment(&cartesian, co);
  for (const PointModel model : {PointModel::kQuaternion, PointModel::kInverseDepth}) {
    SCOPED_TRACE(toString(model));
    BalProblem p = original;
    SolveOptions o = problem49Options(model);
    o.bring_in_front = false;
    const SolveReport r = solveBundleAdjustment(&p, o);
    EXPECT_EQ(r.points_changed_side, 0);
    EXPECT_EQ(r.observations_turned_behind, 0);
    // Every observation in front at the start is guarded: 31843 minus the 31 behind.
    EXPECT_EQ(r.observations_kept_in_front, r.num_observations - r.behind_camera_initial);
    EXPECT_LE(r.behind_camera_final, r.behind_camera_initial);
    EXPECT_LE(r.final_cost, c.final_cost);
    EXPECT_EQ(r.termination, "CONVERGENCE");
    EXPECT_GT(r.points_at_infinity_final, 0);  // held there by the active set
    if (model == PointModel::kQuaternion) {    // on the hemisphere b >= 0
      for (const Eigen::Vector4d& X : p.points) ASSERT_GE(X(3), 0.0);
    }
  }
  // Without cheirality the quaternion solve passes points through infinity.
  BalProblem free = original;
  SolveOptions o = problem49Options(PointModel::kQuaternion);
  o.bring_in_front = false;
  o.cheirality = Cheirality::kIgnore;
  const SolveReport r = solveBundleAdjustment(&free, o);
  EXPECT_GT(r.points_changed_side, 10);
  EXPECT_GT(r.observations_turned_behind, 10);
  EXPECT_EQ(r.observations_kept_in_front, 0);
  EXPECT_GT(r.behind_camera_final, 3 * r.behind_camera_initial);
}

// The defaults: the structure-first pass brings the 10 points (31 observations) that start
// behind a camera that sees them in front of every one, and the solve keeps every
// observation in front; the cost is higher than with those points behind (1.4284e4 against
// 1.3344e4), and every model ends at the same cost.
TEST(BundleAdjustmentCheirality, Problem49DefaultsBringEveryObservationInFront) {
  QUATFEAT_REQUIRE_BAL_SAMPLE(path, "problem-49-7776-pre.txt");
  const BalProblem original = readBalFile(path);
  BalProblem cartesian = original;
  const SolveReport c = solveBundleAdjustment(&cartesian, problem49Options(PointModel::kCartesian));
  EXPECT_EQ(c.behind_camera_final, 0);
  for (const PointModel model : {PointModel::kQuaternion, PointModel::kInverseDepth}) {
    SCOPED_TRACE(toString(model));
    BalProblem p = original;
    const SolveReport r = solveBundleAdjustment(&p, problem49Options(model));
    EXPECT_GT(r.behind_camera_initial, 0);
    EXPECT_EQ(r.behind_camera_final, 0);
    EXPECT_EQ(r.observations_turned_behind, 0);
    EXPECT_EQ(r.observations_kept_in_front, r.num_observations);
    EXPECT_EQ(r.termination, "CONVERGENCE");
    EXPECT_LE(r.final_cost, c.final_cost * (1.0 + 1e-5));
    EXPECT_GE(r.final_cost, c.final_cost * (1.0 - 1e-3));
  }
}

TEST(BundleAdjustmentCheirality, Problem49WithoutTheActiveSetStallsAbove) {
  QUATFEAT_REQUIRE_BAL_SAMPLE(path, "problem-49-7776-pre.txt");
  const BalProblem original = readBalFile(path);
  for (const PointModel model : {PointModel::kQuaternion, PointModel::kInverseDepth}) {
    SCOPED_TRACE(toString(model));
    SolveOptions o = problem49Options(model);
    o.bring_in_front = false;
    BalProblem held = original;
    const SolveReport with = solveBundleAdjustment(&held, o);
    o.hold_at_infinity = false;
    BalProblem clamped = original;
    const SolveReport without = solveBundleAdjustment(&clamped, o);
    EXPECT_EQ(without.points_changed_side, 0);
    EXPECT_GT(without.final_cost, 1.02 * with.final_cost);
  }
}

TEST(BundleAdjustmentCheirality, Problem49StructureFirstRecoversBadDepths) {
  QUATFEAT_REQUIRE_BAL_SAMPLE(path, "problem-49-7776-pre.txt");
  const BalProblem original = readBalFile(path);
  for (const PointModel model : {PointModel::kQuaternion, PointModel::kInverseDepth}) {
    SCOPED_TRACE(toString(model));
    // Full BA from depths x10 reaches the unperturbed optimum.
    BalProblem unperturbed = original;
    const SolveReport reference = solveBundleAdjustment(&unperturbed, problem49Options(model));
    BalProblem far = original;
    perturbDepth(&far, 10.0, 4);
    const SolveReport full = solveBundleAdjustment(&far, problem49Options(model));
    EXPECT_NEAR(full.final_cost, reference.final_cost, 1e-3 * reference.final_cost);
    EXPECT_EQ(full.observations_turned_behind, 0);
    EXPECT_TRUE(full.points_turned_behind.empty());
    // One joint structure-only solve from depths x100 reaches the structure optimum.
    SolveOptions o = problem49Options(model);
    o.fix_cameras = true;
    BalProblem structure = original;
    const SolveReport optimum = solveBundleAdjustment(&structure, o);
    o.structure_solver = StructureSolver::kJoint;
    BalProblem farther = original;
    perturbDepth(&farther, 100.0, 4);
    const SolveReport joint = solveBundleAdjustment(&farther, o);
    EXPECT_NEAR(joint.final_cost, optimum.final_cost, 1e-3 * optimum.final_cost);
    EXPECT_EQ(joint.observations_turned_behind, 0);
    EXPECT_GT(joint.points_retriangulated, 7000);
  }
}

// docs/cheirality.md section 7: without the structure-first pass a joint structure-only
// solve from depths x100 used to carry points across principal planes in single steps (8
// points on problem-49). The costs of the observations that start in front now fail behind
// their camera, so Ceres rejects such steps: no observation ends behind.
TEST(BundleAdjustmentCheirality, Problem49NoObservationTurnsBehindWithoutStructureFirst) {
  QUATFEAT_REQUIRE_BAL_SAMPLE(path, "problem-49-7776-pre.txt");
  const BalProblem original = readBalFile(path);
  for (const PointModel model : {PointModel::kQuaternion, PointModel::kInverseDepth}) {
    SCOPED_TRACE(toString(model));
    SolveOptions o = problem49Options(model);
    o.fix_cameras = true;
    o.structure_solver = StructureSolver::kJoint;
    o.structure_first = false;
    BalProblem farther = original;
    perturbDepth(&farther, 100.0, 4);
    const int behind_at_start = countBehindCamera(farther);
    const SolveReport r = solveBundleAdjustment(&farther, o);
    EXPECT_EQ(r.observations_turned_behind, 0);
    EXPECT_TRUE(r.points_turned_behind.empty());
    EXPECT_EQ(r.observations_kept_in_front, r.num_observations - behind_at_start);
    EXPECT_LE(r.behind_camera_final, behind_at_start);
    EXPECT_LT(r.final_cost, r.initial_cost);
    // Without the guarded costs some quaternion points jump a principal plane (inverse depth
    // happens not to on this start). (The repair round would bring them in front again.)
    if (model != PointModel::kQuaternion) continue;
    o.keep_in_front = false;
    o.repair = false;
    BalProblem unguarded = original;
    perturbDepth(&unguarded, 100.0, 4);
    const SolveReport u = solveBundleAdjustment(&unguarded, o);
    EXPECT_GT(u.observations_turned_behind, 0);
    EXPECT_EQ(u.observations_kept_in_front, 0);
  }
}

// The repair round on a generated scene (20 cameras, 800 points, 2% outliers, Huber 2 px;
// `quatfeat-ba-generate --seed 618 --cameras 20 --points 800 --rotation-noise 0.1
// --centre-noise 0.005`, found by trying seeds 600-640: 8 of them take a round), structure
// only in one joint solve of inverse-depth points. The solve stops with points on a slope of
// their own cost; refining them alone finds that, the solve resumes (twice here) and ends
// lower than without the round (0.063%; 0.5% before the structure-first pass also tried the
// rays at infinity, the folded rays and depths down to 0.01 baselines, which leave the
// round less to find). Nothing else differs: every observation keeps its side.
// The start is read from the file written then: generated in the test, its last bits differ
// between compilers, and so does whether this solve needs the round.
TEST(BundleAdjustmentRepair, ResumesAJointSolveThatLeftPointsOnASlope) {
  const BalProblem start = readBalFile(std::string(QUATFEAT_SOURCE_DIR) +
                                       "/tests/bundle_adjustment/data/generated_618.txt.bz2");
  SolveOptions o;
  o.fix_cameras = true;
  o.structure_solver = StructureSolver::kJoint;
  o.loss = "huber";
  o.loss_scale = 2.0;
  o.max_iterations = 100;
  o.points = PointModel::kInverseDepth;
  BalProblem repaired = start;
  const SolveReport r = solveBundleAdjustment(&repaired, o);
  o.repair = false;
  BalProblem unrepaired = start;
  const SolveReport u = solveBundleAdjustment(&unrepaired, o);
  EXPECT_EQ(u.repair_rounds, 0);
  EXPECT_EQ(u.points_repaired, 0);
  EXPECT_GE(r.repair_rounds, 1);
  EXPECT_GT(r.points_repaired, 0);
  EXPECT_GT(r.repair_seconds, 0.0);
  EXPECT_LT(r.final_cost, u.final_cost * (1.0 - 3e-4));

  EXPECT_LE(r.iterations, o.max_iterations);
  EXPECT_EQ(r.observations_turned_behind, 0);
  EXPECT_EQ(u.observations_turned_behind, 0);
  // The trace runs on through the resumed solve, which starts (its iteration 0 repeats the
  // last iteration's number) from the trust-region radius the solve before it ended with, or
  // from Ceres' initial one if that is smaller.
  const double initial_radius = ceres::Solver::Options().initial_trust_region_radius;
  int resumed = 0;
  for (std::size_t i = 1; i < r.trace.size(); ++i) {
    EXPECT_GE(r.trace[i].iteration, r.trace[i - 1].iteration);
    EXPECT_GE(r.trace[i].cumulative_seconds, r.trace[i - 1].cumulative_seconds);
    EXPECT_GT(r.trace[i].trust_region_radius, 0.0);
    if (r.trace[i].iteration != r.trace[i - 1].iteration) continue;
    ++resumed;
    EXPECT_EQ(r.trace[i].trust_region_radius,
              std::min(r.trace[i - 1].trust_region_radius, initial_radius));
  }
  EXPECT_EQ(resumed, r.repair_rounds);
  EXPECT_EQ(r.trace.back().iteration, r.iterations);
}

// When Ceres ends in FAILURE (here: more than 5 consecutive invalid steps, a SphereManifold<4>
// solve whose Schur complement is not positive definite) it gives back the parameters it
// started from. The report's final cost is the cost of what it gave back: evaluated again
// (a solve of no iterations from the returned problem), it is the same. It used to be the
// summary's final cost, that of an iterate Ceres did not return: 8.72e4 against the
// 1.0006e5 of the returned cameras and points, which made this run the benchmark's
// reference for the scene. The quaternion solve of the same start converges, and the same
// holds for it. The scene is quatfeat-ba-generate --seed 673 --cameras 20 --points 800
// --rotation-noise 0.1 --centre-noise 0.005, read from its file; the points are where the
// structure-first pass of an earlier version put them from perturbDepth(1000, seed 8)
// (exact, as hexadecimal floats: the pass as it is now starts this solve elsewhere, where it
// does not fail), and the solves start from there without the pass.
TEST(BundleAdjustmentSolve, FinalCostIsThatOfTheReturnedParameters) {
  const std::string data = std::string(QUATFEAT_SOURCE_DIR) + "/tests/bundle_adjustment/data/";
  BalProblem start = readBalFile(data + "generated_673.txt.bz2");
  std::ifstream points(data + "generated_673_sphere_start_points.txt");
  ASSERT_TRUE(points.good());
  for (Eigen::Vector4d& X : start.points) {
    for (int i = 0; i < 4; ++i) {
      std::string word;
      ASSERT_TRUE(static_cast<bool>(points >> word));
      X(i) = std::strtod(word.c_str(), nullptr);
    }
  }
  for (const PointModel model : {PointModel::kSphere, PointModel::kQuaternion}) {
    SCOPED_TRACE(toString(model));
    SolveOptions o;
    o.points = model;
    o.loss = "huber";
    o.loss_scale = 2.0;
    o.max_iterations = 100;
    o.threads = 1;
    o.structure_first = false;
    BalProblem solved = start;
    const SolveReport r = solveBundleAdjustment(&solved, o);
    EXPECT_EQ(r.termination, model == PointModel::kSphere ? "FAILURE" : "CONVERGENCE");
    SolveOptions again = o;
    again.repair = false;
    again.max_iterations = 0;
    BalProblem copy = solved;
    const SolveReport e = solveBundleAdjustment(&copy, again);
    EXPECT_NEAR(r.final_cost, e.initial_cost, 1e-9 * e.initial_cost);
    if (model == PointModel::kSphere) {
      // Nothing was kept of the failed solve: the cameras are the start's.
      EXPECT_EQ(solved.cameras, start.cameras);
    }
  }
}

}  // namespace
}  // namespace quatfeat::bundle_adjustment
