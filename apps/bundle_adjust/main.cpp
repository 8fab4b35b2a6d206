// quatfeat-bundle-adjust: bundle adjustment of a BAL problem (or a synthetic one) with the
// points as cartesian, quaternion (FeatureQuaternionManifold) or sphere (SphereManifold<4>).
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "bundle_adjustment/bal_problem.hpp"
#include "bundle_adjustment/bundle_adjuster.hpp"
#include "common/cli.hpp"
#include "common/plot.hpp"
#include "common/progress.hpp"

namespace ba = quatfeat::bundle_adjustment;
using quatfeat::apps::kExitBadInput;

namespace {

struct Flags {
  std::string bal;
  std::string points = "quaternion";
  std::string jacobians = "analytic";
  std::string cheirality = "enforce";
  std::string structure_first = "on";
  std::string hold_at_infinity = "on";
  std::optional<double> perturb_depth;
  bool fix_cameras = false;
  std::uint32_t seed = 1;
  int max_iterations = 50;
  int threads = 1;
  std::string solver = "sparse_schur";
  std::string loss = "none";
  double loss_scale = 1.0;
  std::string json;
  std::string csv;
  std::string points_csv;
  std::string plot;
  bool compare_unperturbed = false;
  std::string structure_solver = "per-point";
  int synthetic_cameras = 8;
  int synthetic_points = 300;
  double noise = 0.5;
  bool verbose = false;
  bool quiet = false;
};

ba::SolveOptions solveOptions(const Flags& f) {
  ba::SolveOptions o;
  o.points = ba::parsePointModel(f.points);
  o.jacobians = ba::parseJacobianMode(f.jacobians);
  o.cheirality = ba::parseCheirality(f.cheirality);
  o.structure_first = f.structure_first == "on";
  o.hold_at_infinity = f.hold_at_infinity == "on";
  o.fix_cameras = f.fix_cameras;
  o.max_iterations = f.max_iterations;
  o.threads = f.threads;
  o.linear_solver = f.solver;
  o.loss = f.loss;
  o.loss_scale = f.loss_scale;
  o.verbose = f.verbose;
  o.structure_solver =
      f.structure_solver == "joint" ? ba::StructureSolver::kJoint : ba::StructureSolver::kPerPoint;
  return o;
}

void printRow(const char* name, const std::string& value) {
  std::printf("  %-36s %s\n", name, value.c_str());
}

std::string num(double v, const char* fmt = "%.6e") {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}

void writeCsv(const std::string& path, const ba::SolveReport& r) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  out << "iteration,cost,gradient_max_norm,step_norm,cumulative_seconds,step_accepted\n";
  for (const auto& it : r.trace) {
    out << it.iteration << ',' << num(it.cost, "%.17g") << ',' << num(it.gradient_max_norm, "%.6g")
        << ',' << num(it.step_norm, "%.6g") << ',' << num(it.cumulative_seconds, "%.6f") << ','
        << (it.step_accepted ? 1 : 0) << '\n';
  }
  if (!out) throw std::runtime_error("error while writing " + path);
}

void writePointsCsv(const std::string& path, const ba::BalProblem& start,
                    const ba::BalProblem& end) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  const std::vector<bool> front0 = ba::inFrontOfFirstCamera(start);
  const std::vector<bool> front1 = ba::inFrontOfFirstCamera(end);
  const std::vector<double> cost0 = ba::pointCosts(start);
  const std::vector<double> cost1 = ba::pointCosts(end);
  out << "point,x0,y0,z0,w0,x1,y1,z1,w1,in_front_start,in_front_end,cost_start,cost_end\n";
  for (std::size_t j = 0; j < end.points.size(); ++j) {
    const Eigen::Vector4d a = start.points[j] / start.points[j].norm();
    const Eigen::Vector4d b = end.points[j] / end.points[j].norm();
    out << j;
    for (int i = 0; i < 4; ++i) out << ',' << num(a(i), "%.17g");
    for (int i = 0; i < 4; ++i) out << ',' << num(b(i), "%.17g");
    out << ',' << (front0[j] ? 1 : 0) << ',' << (front1[j] ? 1 : 0) << ',' << num(cost0[j], "%.17g")
        << ',' << num(cost1[j], "%.17g") << '\n';
  }
  if (!out) throw std::runtime_error("error while writing " + path);
}

}  // namespace

int main(int argc, char** argv) {
  Flags f;
  CLI::App app(
      "Bundle adjustment of a BAL problem with the points as Cartesian, feature "
      "quaternion or SphereManifold<4> parameters (Ceres). Without --bal it solves a "
      "synthetic problem with far and at-infinity points.",
      "quatfeat-bundle-adjust");
  app.add_option("--bal", f.bal, "BAL problem file (plain text or .bz2)");
  app.add_option("--points", f.points, "point parameterization")
      ->check(CLI::IsMember(ba::pointModelNames()))
      ->capture_default_str();
  app.add_option("--cheirality", f.cheirality,
                 "enforce: homogeneous and inverse-depth points stop at infinity instead of "
                 "passing through it to the far side of their cameras; ignore: unconstrained")
      ->check(CLI::IsMember({"enforce", "ignore"}))
      ->capture_default_str();
  app.add_option("--structure-first", f.structure_first,
                 "before the solve, re-triangulate every point from its observations with the "
                 "cameras held, keeping it where that lowers its cost and keeps its side")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  app.add_option("--hold-at-infinity", f.hold_at_infinity,
                 "with --cheirality enforce and quaternion or inverse-depth points: hold points at "
                 "infinity "
                 "while their cost pushes outward (the active set)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  app.add_option("--jacobians", f.jacobians, "analytic cost functions or Ceres autodiff")
      ->check(CLI::IsMember({"analytic", "autodiff"}))
      ->capture_default_str();
  app.add_option("--perturb-depth", f.perturb_depth,
                 "move every point along the ray from its first camera to about K times its "
                 "distance (K > 0, factor K exp(0.2 N(0,1)) seeded by --seed)")
      ->check(CLI::PositiveNumber);
  app.add_flag("--fix-cameras", f.fix_cameras, "hold the cameras constant (structure only)");
  app.add_option("--structure-solver", f.structure_solver,
                 "with --fix-cameras: an independent Levenberg-Marquardt run per point, or one "
                 "joint run over all points")
      ->check(CLI::IsMember({"per-point", "joint"}))
      ->capture_default_str();
  app.add_option("--seed", f.seed, "random seed (perturbation, synthetic problem)")
      ->capture_default_str();
  app.add_option("--max-iterations", f.max_iterations, "iteration budget")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  app.add_option("--threads", f.threads, "Ceres threads")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_option("--solver", f.solver, "Ceres linear solver")
      ->check(CLI::IsMember(ba::linearSolverNames()))
      ->capture_default_str();
  app.add_option("--loss", f.loss, "robust loss")
      ->check(CLI::IsMember(ba::lossNames()))
      ->capture_default_str();
  app.add_option("--loss-scale", f.loss_scale, "robust loss scale in pixels (> 0)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--json", f.json, "write the figures as JSON to this path");
  app.add_option("--csv", f.csv, "write the per-iteration trace as CSV to this path");
  app.add_option("--points-csv", f.points_csv,
                 "write every point's start and end (homogeneous, side of its first camera, "
                 "cost) as CSV to this path");
  app.add_flag("--compare-unperturbed", f.compare_unperturbed,
               "with --perturb-depth: also solve from the unperturbed start and report how "
               "many points return to that optimum");
  app.add_option("--synthetic-cameras", f.synthetic_cameras, "synthetic problem: cameras")
      ->check(CLI::Range(2, 1000))
      ->capture_default_str();
  app.add_option("--synthetic-points", f.synthetic_points, "synthetic problem: points")
      ->check(CLI::Range(10, 1000000))
      ->capture_default_str();
  app.add_option("--noise", f.noise, "synthetic problem: pixel noise sigma (>= 0)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--plot", f.plot,
                 "draw the convergence (cost and gradient against iteration and time) to this "
                 "PNG; the trace goes to --csv, or beside the PNG");
  app.add_flag("--verbose", f.verbose, "Ceres' per-iteration log");
  app.add_flag("--quiet", f.quiet, "no progress line on stderr");
  int exit_code = 0;
  if (!quatfeat::apps::parseCommandLine(app, argc, argv, &exit_code)) return exit_code;
  if (f.compare_unperturbed && !f.perturb_depth) {
    std::cerr << "quatfeat-bundle-adjust: --compare-unperturbed needs --perturb-depth\n";
    return kExitBadInput;
  }

  ba::BalProblem problem;
  std::string source;
  try {
    if (!f.bal.empty()) {
      problem = ba::readBalFile(f.bal);
      source = f.bal;
    } else {
      problem = ba::makeSyntheticProblem(f.synthetic_cameras, f.synthetic_points, f.noise, f.seed);
      source = "synthetic (" + std::to_string(f.synthetic_cameras) + " cameras, " +
               std::to_string(f.synthetic_points) + " points, a tenth far, a tenth at infinity)";
    }
  } catch (const ba::BalParseError& e) {
    std::cerr << "quatfeat-bundle-adjust: " << e.what() << "\n";
    return kExitBadInput;
  }

  try {
    const ba::SolveOptions options = solveOptions(f);
    std::optional<ba::BalProblem> reference;
    std::optional<ba::SolveReport> reference_report;
    if (f.perturb_depth) {
      if (f.compare_unperturbed) {
        reference = problem;
        reference_report = ba::solveBundleAdjustment(&*reference, options);
      }
      ba::perturbDepth(&problem, *f.perturb_depth, f.seed);
    }
    const ba::BalProblem start = problem;
    ba::SolveOptions run = options;
    auto progress = std::make_unique<quatfeat::apps::Progress>(
        "bundle adjustment", static_cast<std::size_t>(ba::progressUnits(problem, run)),
        !f.quiet && !f.verbose);
    run.on_progress = [&progress](int, double) { progress->advance(); };
    const ba::SolveReport r = ba::solveBundleAdjustment(&problem, run);
    progress->finish();

    std::printf("quatfeat-bundle-adjust: %s\n", source.c_str());
    std::printf(
        "  points=%s  cheirality=%s  jacobians=%s  solver=%s  threads=%d  loss=%s  "
        "max-iterations=%d\n",
        f.points.c_str(), f.cheirality.c_str(), f.jacobians.c_str(), f.solver.c_str(), f.threads,
        f.loss.c_str(), f.max_iterations);
    std::printf("  cameras %d  points %d  observations %d  perturb-depth %s  fix-cameras %s\n\n",
                r.num_cameras, r.num_points, r.num_observations,
                f.perturb_depth ? num(*f.perturb_depth, "%g").c_str() : "-",
                f.fix_cameras ? "yes" : "no");
    printRow("quantity", "value");
    printRow(f.structure_first == "on" ? "initial cost (after structure-first)" : "initial cost",
             num(r.initial_cost));
    printRow("final cost", num(r.final_cost));
    printRow("initial RMS reprojection error [px]", num(r.initial_rms, "%.6f"));
    printRow("final RMS reprojection error [px]", num(r.final_rms, "%.6f"));
    printRow(r.mean_point_iterations > 0.0 ? "iterations (most of any point)" : "iterations",
             std::to_string(r.iterations));
    if (r.mean_point_iterations > 0.0) {
      printRow("iterations (mean per point)", num(r.mean_point_iterations, "%.2f"));
    }
    printRow("solve time [s]", num(r.solve_seconds, "%.4f"));
    printRow("time per iteration [s]", num(r.seconds_per_iteration, "%.5f"));
    printRow("CPU time per iteration [s]", num(r.cpu_seconds_per_iteration, "%.5f"));
    printRow("termination", r.termination);
    printRow("observations behind camera initial", std::to_string(r.behind_camera_initial));
    printRow("observations behind camera final", std::to_string(r.behind_camera_final));
    printRow("points re-triangulated first", std::to_string(r.points_retriangulated));
    printRow("points at infinity final", std::to_string(r.points_at_infinity_final));
    printRow("points that changed side of camera", std::to_string(r.points_changed_side));
    printRow("  their share of the final cost", num(r.final_cost_changed_side));
    if (r.failed_projections_final > 0) {
      printRow("observations on a camera plane", std::to_string(r.failed_projections_final));
    }
    double fraction = -1.0;
    if (reference) {
      fraction = ba::fractionOfPointsAt(problem, *reference, 1e-3);
      printRow("unperturbed optimum: final cost", num(reference_report->final_cost));
      printRow("points back at it (1e-3 rel.)", num(100.0 * fraction, "%.2f%%"));
    }
    if (r.termination == "FAILURE") std::printf("  Ceres: %s\n", r.message.c_str());

    if (!f.json.empty()) {
      nlohmann::json j;
      j["bal"] = f.bal.empty() ? nlohmann::json() : nlohmann::json(f.bal);
      j["points"] = f.points;
      j["jacobians"] = f.jacobians;
      j["cheirality"] = f.cheirality;
      j["structure_first"] = f.structure_first == "on";
      j["hold_at_infinity"] = f.hold_at_infinity == "on";
      j["solver"] = f.solver;
      j["threads"] = f.threads;
      j["loss"] = f.loss;
      j["max_iterations"] = f.max_iterations;
      j["perturb_depth"] = f.perturb_depth ? nlohmann::json(*f.perturb_depth) : nlohmann::json();
      j["fix_cameras"] = f.fix_cameras;
      j["seed"] = f.seed;
      j["num_cameras"] = r.num_cameras;
      j["num_points"] = r.num_points;
      j["num_observations"] = r.num_observations;
      j["initial_cost"] = r.initial_cost;
      j["final_cost"] = r.final_cost;
      j["initial_rms_reprojection_error"] = r.initial_rms;
      j["rms_reprojection_error"] = r.final_rms;
      j["iterations"] = r.iterations;
      j["structure_solver"] = f.fix_cameras ? nlohmann::json(f.structure_solver) : nlohmann::json();
      if (r.mean_point_iterations > 0.0) j["mean_point_iterations"] = r.mean_point_iterations;
      j["solve_seconds"] = r.solve_seconds;
      j["seconds_per_iteration"] = r.seconds_per_iteration;
      j["cpu_seconds_per_iteration"] = r.cpu_seconds_per_iteration;
      j["termination"] = r.termination;
      j["message"] = r.message;
      j["behind_camera_initial"] = r.behind_camera_initial;
      j["behind_camera_final"] = r.behind_camera_final;
      j["failed_projections_final"] = r.failed_projections_final;
      j["points_changed_side"] = r.points_changed_side;
      j["points_at_infinity_final"] = r.points_at_infinity_final;
      j["points_retriangulated"] = r.points_retriangulated;
      j["final_cost_changed_side"] = r.final_cost_changed_side;
      if (reference) {
        j["reference_final_cost"] = reference_report->final_cost;
        j["points_at_reference_fraction"] = fraction;
      }
      quatfeat::apps::writeJson(j, f.json);
    }
    if (!f.plot.empty() && f.csv.empty()) f.csv = f.plot + ".csv";
    if (!f.csv.empty()) writeCsv(f.csv, r);
    if (!f.points_csv.empty()) writePointsCsv(f.points_csv, start, problem);
  } catch (const std::exception& e) {
    std::cerr << "quatfeat-bundle-adjust: " << e.what() << "\n";
    return kExitBadInput;
  }
  if (!f.plot.empty()) {
    if (!quatfeat::apps::runPlotScript("bundle_adjust_plots.py",
                                       {"--out", f.plot, "--trace", f.csv, "--label", f.points})) {
      return 1;
    }
    std::printf("wrote %s\n", f.plot.c_str());
  }
  return 0;
}
