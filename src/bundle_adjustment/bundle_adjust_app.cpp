#include "bundle_adjustment/bundle_adjust_app.hpp"

#include <exception>
#include <filesystem>
#include <memory>
#include <ostream>
#include <stdexcept>

#include <CLI/CLI.hpp>
#include <unistd.h>

#include "bundle_adjustment/bal_problem.hpp"
#include "bundle_adjustment/bundle_adjuster.hpp"
#include "bundle_adjustment/camera_accuracy.hpp"
#include "bundle_adjustment/colmap_bal.hpp"
#include "bundle_adjustment/colmap_model.hpp"
#include "bundle_adjustment/report_table.hpp"
#include "bundle_adjustment/solve_flags.hpp"
#include "common/cli.hpp"
#include "common/output.hpp"
#include "common/plot.hpp"
#include "common/progress.hpp"

namespace quatfeat::apps::bundle_adjust {
namespace {

namespace ba = quatfeat::bundle_adjustment;
using output::format;

namespace fs = std::filesystem;

// The COLMAP side of a run: the model read from --colmap, its mapping to the BalProblem and,
// after the solve, the adjusted model written to --output.
struct ColmapRun {
  ba::colmap::Model model;
  ba::colmap::Format format = ba::colmap::Format::kText;
  ba::colmap::BalMapping mapping;
  std::vector<std::uint64_t> points_at_infinity;
};

// The folder `dir` names, absolute and without a trailing separator.
fs::path folderPath(const std::string& dir) {
  fs::path p = fs::absolute(dir).lexically_normal();
  return p.has_filename() ? p : p.parent_path();
}

// --output's folder must not hold anything (the input included) unless --overwrite.
void checkColmapOutput(const Options& f) {
  std::error_code ec;
  if (fs::exists(f.output, ec) && !fs::is_directory(f.output, ec)) {
    throw std::invalid_argument("--output " + f.output + " is a file, not a folder");
  }
  const bool same = fs::exists(f.output, ec) && fs::equivalent(f.output, f.colmap, ec);
  if (same && !f.overwrite) {
    throw std::invalid_argument("--output " + f.output +
                                " is the input model; give --overwrite to replace it");
  }
  if (!f.overwrite && fs::is_directory(f.output, ec) && !fs::is_empty(f.output, ec)) {
    throw std::invalid_argument("--output " + f.output +
                                " is a folder that is not empty; give --overwrite to replace it");
  }
  const fs::path parent = folderPath(f.output).parent_path();
  if (!fs::is_directory(parent, ec)) {
    throw std::invalid_argument("--output " + f.output + ": the folder " + parent.string() +
                                " does not exist");
  }
}

// Writes the model into a new folder beside `dir`, with copies of everything else dir holds,
// then puts it in dir's place: a run that fails or is interrupted leaves dir as it was (and
// at worst a hidden .quatfeat-tmp-* folder beside it).
void replaceModelFolder(const ba::colmap::Model& model, const std::string& dir,
                        ba::colmap::Format format) {
  const fs::path target = folderPath(dir);
  const std::string stem = target.filename().string();
  const fs::path parent = target.parent_path();
  const std::string tag = std::to_string(static_cast<long long>(::getpid()));
  const fs::path tmp = parent / ("." + stem + ".quatfeat-tmp-" + tag);
  const fs::path old = parent / ("." + stem + ".quatfeat-old-" + tag);
  fs::remove_all(tmp);
  fs::create_directory(tmp);
  try {
    ba::colmap::writeModel(model, tmp.string(), format);
    // Whatever else the folder holds (a project file, the other format's model) stays.
    if (fs::is_directory(target)) {
      for (const fs::directory_entry& e : fs::directory_iterator(target)) {
        if (!fs::exists(tmp / e.path().filename()))
          fs::copy(e.path(), tmp / e.path().filename(), fs::copy_options::recursive);
      }
    }
    const bool existed = fs::exists(target);
    if (existed) fs::rename(target, old);
    fs::rename(tmp, target);
    if (existed) fs::remove_all(old);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw;
  }
}

void addFlags(CLI::App& app, Options* o) {
  app.add_option("--bal", o->bal, "BAL problem file (plain text or .bz2)");
  app.add_option("--colmap", o->colmap,
                 "COLMAP sparse model folder (cameras, images, points3D; text or binary) "
                 "instead of --bal");
  app.add_option("--output", o->output,
                 "with --colmap: write the adjusted model to this folder, in the input's format "
                 "(a new folder, or with --overwrite an existing one)")
      ->check(outputFolder());
  app.add_flag("--overwrite", o->overwrite,
               "let --output replace an existing folder, the input model included");
  app.add_flag("--refine-intrinsics", o->refine_intrinsics,
               "with --colmap: refine the focal length and radial distortion of every camera "
               "(shared by its images); otherwise they are held, as is the principal point");
  ba::SolveOptions& solve = o->solve;
  addChoice(app, "--points", &solve.points, ba::pointModelNames(), ba::parsePointModel,
            ba::toString, "point parameterization");
  ba::addSolveModeFlags(app, &solve);
  addChoice(app, "--jacobians", &solve.jacobians, ba::jacobianModeNames(), ba::parseJacobianMode,
            ba::toString, "analytic cost functions or Ceres autodiff");
  app.add_option("--perturb-depth", o->perturb_depth,
                 "move every point along the ray from its first camera to about K times its "
                 "distance (K > 0, factor K exp(0.2 N(0,1)) seeded by --seed)")
      ->check(CLI::PositiveNumber);
  app.add_flag("--fix-cameras", solve.fix_cameras, "hold the cameras constant (structure only)");
  addChoice(app, "--structure-solver", &solve.structure_solver, ba::structureSolverNames(),
            ba::parseStructureSolver, ba::toString,
            "with --fix-cameras: an independent Levenberg-Marquardt run per point, or one joint "
            "run over all points");
  app.add_option("--seed", o->seed, "random seed (perturbation, synthetic problem)")
      ->capture_default_str();
  app.add_option("--max-iterations", solve.max_iterations, "iteration budget")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  app.add_option("--solver", solve.linear_solver, "Ceres linear solver")
      ->check(CLI::IsMember(ba::linearSolverNames()))
      ->capture_default_str();
  app.add_option("--json", o->json, "write the figures as JSON to this path")->check(outputFile());
  app.add_option("--csv", o->csv, "write the per-iteration trace as CSV to this path")
      ->check(outputFile());
  app.add_option("--points-csv", o->points_csv,
                 "write every point's start and end (homogeneous, side of its first camera, "
                 "cost) as CSV to this path")
      ->check(outputFile());
  app.add_option("--output-bal", o->output_bal,
                 "write the adjusted problem as a BAL file to this path (.bz2: compressed; "
                 "points at infinity far along their direction); any input")
      ->check(outputFile());
  app.add_option("--truth", o->truth,
                 "with --bal: a BAL file of the true cameras (quatfeat-ba-generate --truth); the "
                 "start's and the result's cameras are scored against them after a similarity "
                 "alignment");
  app.add_flag("--compare-unperturbed", o->compare_unperturbed,
               "with --perturb-depth: also solve from the unperturbed start and report how "
               "many points return to that optimum");
  app.add_option("--synthetic-cameras", o->synthetic_cameras, "synthetic problem: cameras")
      ->check(CLI::Range(2, 1000))
      ->capture_default_str();
  app.add_option("--synthetic-points", o->synthetic_points, "synthetic problem: points")
      ->check(CLI::Range(10, 1000000))
      ->capture_default_str();
  app.add_option("--noise", o->noise, "synthetic problem: pixel noise sigma (>= 0)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--plot", o->plot,
                 "draw the convergence (cost and gradient against iteration and time) to this "
                 "PNG; the trace goes to --csv, or beside the PNG")
      ->check(outputFile());
  app.add_flag("--verbose", solve.verbose, "Ceres' per-iteration log");
  app.add_flag("--quiet", o->quiet, "no progress line on stderr");
}

std::string num(double v, const char* fmt = "%.6e") { return format(fmt, v); }

void writeTraceCsv(const std::string& path, const ba::SolveReport& r) {
  std::ofstream out = output::openForWriting(path);
  out << "iteration,cost,gradient_max_norm,step_norm,cumulative_seconds,step_accepted,"
         "trust_region_radius\n";
  for (const auto& it : r.trace) {
    out << it.iteration << ',' << num(it.cost, "%.17g") << ',' << num(it.gradient_max_norm, "%.6g")
        << ',' << num(it.step_norm, "%.6g") << ',' << num(it.cumulative_seconds, "%.6f") << ','
        << (it.step_accepted ? 1 : 0) << ',' << num(it.trust_region_radius, "%.6g") << '\n';
  }
  output::finishWriting(out, path);
}

void writePointsCsv(const std::string& path, const ba::BalProblem& start,
                    const ba::BalProblem& end) {
  std::ofstream out = output::openForWriting(path);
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
  output::finishWriting(out, path);
}

// The problem to solve and where it came from.
struct Input {
  ba::BalProblem problem;
  std::string source;  // for the table's first line
  std::optional<ColmapRun> colmap;
  std::vector<double> truth_cameras;  // --truth's cameras (empty without it)
};

// A solve: its start (after --perturb-depth), its report and, with --compare-unperturbed,
// the unperturbed solve's and the fraction of points back at its solution.
struct Solved {
  ba::BalProblem start;
  ba::SolveReport report;
  // With --truth: the start's cameras and the result's against the true ones.
  std::optional<ba::CameraAccuracy> start_accuracy;
  std::optional<ba::CameraAccuracy> accuracy;
  std::optional<ba::BalProblem> reference;
  std::optional<ba::SolveReport> reference_report;
  double fraction_at_reference = -1.0;
};

Input readInput(const Options& f) {
  Input in;
  if (!f.colmap.empty()) {
    ColmapRun& colmap = in.colmap.emplace();
    colmap.format = ba::colmap::detectFormat(f.colmap);
    colmap.model = ba::colmap::readModel(f.colmap, colmap.format);
    in.problem = ba::colmap::toBalProblem(colmap.model, f.refine_intrinsics, &colmap.mapping);
    in.source = "COLMAP model " + f.colmap + " (" +
                (colmap.format == ba::colmap::Format::kText ? "text" : "binary") + ")";
  } else if (!f.bal.empty()) {
    in.problem = ba::readBalFile(f.bal);
    in.source = f.bal;
    if (!f.truth.empty()) {
      in.truth_cameras = ba::readBalFile(f.truth).cameras;
      ba::checkTruth(in.problem.cameras, in.truth_cameras, f.truth);
    }
  } else {
    in.problem = ba::makeSyntheticProblem(f.synthetic_cameras, f.synthetic_points, f.noise, f.seed);
    in.source = "synthetic (" + std::to_string(f.synthetic_cameras) + " cameras, " +
                std::to_string(f.synthetic_points) + " points, a tenth far, a tenth at infinity)";
  }
  return in;
}

// Solves in->problem in place (after the unperturbed reference solve and the perturbation
// the flags ask for), with a progress line.
Solved solve(const Options& f, Input* in) {
  Solved s;
  ba::SolveOptions options = f.solve;
  if (in->colmap) {
    options.intrinsics_group = in->colmap->mapping.intrinsics_group;
    options.refined_intrinsics = in->colmap->mapping.refined_intrinsics;
  }
  if (f.perturb_depth) {
    if (f.compare_unperturbed) {
      s.reference = in->problem;
      s.reference_report = ba::solveBundleAdjustment(&*s.reference, options);
    }
    ba::perturbDepth(&in->problem, *f.perturb_depth, f.seed);
  }
  s.start = in->problem;
  Progress progress("bundle adjustment",
                    static_cast<std::size_t>(ba::progressUnits(in->problem, options)),
                    !f.quiet && !f.solve.verbose);
  options.on_progress = [&progress](int, double) { progress.advance(); };
  s.report = ba::solveBundleAdjustment(&in->problem, options);
  progress.finish();
  if (s.reference)
    s.fraction_at_reference = ba::fractionOfPointsAt(in->problem, *s.reference, 1e-3);
  if (!in->truth_cameras.empty()) {
    s.start_accuracy = ba::cameraAccuracy(s.start.cameras, in->truth_cameras);
    s.accuracy = ba::solvedAccuracy(in->problem.cameras, in->truth_cameras);
  }
  return s;
}

void printSummary(std::ostream& out, const Options& f, const Input& in, const Solved& s) {
  const ba::SolveReport& r = s.report;
  out << kName << ": " << in.source << "\n";
  out << format(
      "  points=%s  cheirality=%s  jacobians=%s  solver=%s  threads=%d  loss=%s  "
      "max-iterations=%d\n",
      ba::toString(f.solve.points), ba::toString(f.solve.cheirality),
      ba::toString(f.solve.jacobians), f.solve.linear_solver.c_str(), f.solve.threads,
      f.solve.loss.c_str(), f.solve.max_iterations);
  out << format("  cameras %d  points %d  observations %d  perturb-depth %s  fix-cameras %s\n\n",
                r.num_cameras, r.num_points, r.num_observations,
                f.perturb_depth ? num(*f.perturb_depth, "%g").c_str() : "-",
                f.solve.fix_cameras ? "yes" : "no");
  ba::printReportRow(out, "quantity", "value");
  ba::printReport(out, r);
  if (s.reference_report) {
    ba::printReportRow(out, "unperturbed optimum: final cost", num(s.reference_report->final_cost));
    ba::printReportRow(out, "points back at it (1e-3 rel.)",
                       num(100.0 * s.fraction_at_reference, "%.2f%%"));
  }
  if (s.start_accuracy) {
    const auto row = [&out](const char* label, const std::optional<ba::CameraAccuracy>& a) {
      ba::printReportRow(
          out, label,
          a ? format("%.4f deg (max %.4f), centre %.2e, focal %.2e", a->rotation_error_deg,
                     a->rotation_error_max_deg, a->centre_error_rel, a->focal_error_rel)
            : std::string("-"));
    };
    row("cameras vs truth: start", s.start_accuracy);
    row("cameras vs truth: adjusted", s.accuracy);
  }
  if (in.colmap) {
    ba::printReportRow(out, "intrinsics", f.refine_intrinsics ? "refined (f, radial)" : "held");
    ba::printReportRow(out, "points written at infinity",
                       std::to_string(in.colmap->points_at_infinity.size()));
    if (!f.output.empty()) ba::printReportRow(out, "adjusted model written to", f.output);
  }
  if (!f.output_bal.empty())
    ba::printReportRow(out, "adjusted BAL problem written to", f.output_bal);
  if (r.termination == "FAILURE") out << "  Ceres: " << r.message << "\n";
}

// The --json report: the solve's quantities (report_table.hpp), the flags and the input's.
nlohmann::json summaryJson(const Options& f, const Input& in, const Solved& s) {
  const auto orNull = [](const std::string& v) {
    return v.empty() ? nlohmann::json() : nlohmann::json(v);
  };
  nlohmann::json j = ba::reportJson(s.report);
  j["bal"] = orNull(f.bal);
  j["colmap"] = orNull(f.colmap);
  j["output"] = orNull(f.output);
  j["output_bal"] = orNull(f.output_bal);
  if (in.colmap) {
    j["refine_intrinsics"] = f.refine_intrinsics;
    j["colmap_format"] = in.colmap->format == ba::colmap::Format::kText ? "text" : "binary";
    // Ids of the points written kColmapInfinityDistance along their direction.
    j["points_written_at_infinity"] = in.colmap->points_at_infinity;
    j["infinity_distance"] = ba::colmap::kColmapInfinityDistance;
  }
  j["points"] = ba::toString(f.solve.points);
  j["jacobians"] = ba::toString(f.solve.jacobians);
  j["cheirality"] = ba::toString(f.solve.cheirality);
  j["hold_at_infinity"] = f.solve.hold_at_infinity;
  j["keep_in_front"] = f.solve.keep_in_front;
  j["structure_first"] = f.solve.structure_first;
  j["bring_in_front"] = f.solve.bring_in_front;
  j["repair"] = f.solve.repair;
  j["solver"] = f.solve.linear_solver;
  j["threads"] = f.solve.threads;
  j["loss"] = f.solve.loss;
  j["max_iterations"] = f.solve.max_iterations;
  ba::writeTolerances(f.solve.tolerances, &j);
  j["perturb_depth"] = f.perturb_depth ? nlohmann::json(*f.perturb_depth) : nlohmann::json();
  j["fix_cameras"] = f.solve.fix_cameras;
  j["seed"] = f.seed;
  j["structure_solver"] = f.solve.fix_cameras
                              ? nlohmann::json(ba::toString(f.solve.structure_solver))
                              : nlohmann::json();
  if (s.reference_report) {
    j["reference_final_cost"] = s.reference_report->final_cost;
    j["points_at_reference_fraction"] = s.fraction_at_reference;
  }
  j["truth"] = orNull(f.truth);
  if (s.start_accuracy) {
    ba::writeAccuracy(s.accuracy, "", &j);
    ba::writeAccuracy(s.start_accuracy, "start_", &j);
  }
  return j;
}

}  // namespace

std::optional<int> parse(const std::vector<std::string>& args, Options* options, std::ostream& out,
                         std::ostream& err) {
  CLI::App app(
      "Bundle adjustment of a BAL problem or a COLMAP model with the points as Cartesian, "
      "inverse-depth, feature quaternion or SphereManifold<4> parameters (Ceres). Without --bal "
      "or --colmap it solves a synthetic problem with far and at-infinity points.",
      kName);
  addFlags(app, options);
  if (const std::optional<int> code = parseArguments(app, args, out, err)) return code;
  const auto refuse = [&err](const std::string& why) {
    err << kName << ": " << why << "\n";
    return std::optional<int>(kExitBadInput);
  };
  if (options->compare_unperturbed && !options->perturb_depth) {
    return refuse("--compare-unperturbed needs --perturb-depth");
  }
  if (!options->colmap.empty() && !options->bal.empty()) {
    return refuse("--colmap and --bal are two inputs: give one");
  }
  if (options->colmap.empty() && (!options->output.empty() || options->refine_intrinsics)) {
    return refuse(!options->output.empty() ? "--output needs --colmap"
                                           : "--refine-intrinsics needs --colmap");
  }
  if (options->overwrite && options->output.empty()) return refuse("--overwrite needs --output");
  if (!options->truth.empty() && options->bal.empty()) return refuse("--truth needs --bal");
  return std::nullopt;
}

int run(const Options& f, std::ostream& out, nlohmann::json* report, std::ostream& err) {
  std::string csv = f.csv;
  try {
    if (!f.output.empty()) checkColmapOutput(f);  // before any work
    Input in = readInput(f);
    const Solved s = solve(f, &in);
    if (in.colmap) {
      ba::colmap::fromBalProblem(in.problem, in.colmap->mapping, &in.colmap->model,
                                 &in.colmap->points_at_infinity);
      if (!f.output.empty()) replaceModelFolder(in.colmap->model, f.output, in.colmap->format);
    }
    if (!f.output_bal.empty()) ba::writeBalFile(in.problem, f.output_bal);
    printSummary(out, f, in, s);
    const nlohmann::json j = summaryJson(f, in, s);
    if (report != nullptr) *report = j;
    if (!f.json.empty()) output::writeJson(j, f.json);
    if (!f.plot.empty() && csv.empty()) csv = f.plot + ".csv";
    if (!csv.empty()) writeTraceCsv(csv, s.report);
    if (!f.points_csv.empty()) writePointsCsv(f.points_csv, s.start, in.problem);
  } catch (const std::exception& e) {
    return reportError(kName, e, err);
  }
  if (!f.plot.empty()) {
    out.flush();  // the plot script shares stdout
    if (!runPlotScript("bundle_adjust_plots.py", {"--out", f.plot, "--trace", csv, "--label",
                                                  ba::toString(f.solve.points)})) {
      return kExitFailure;
    }
    out << "wrote " << f.plot << "\n";
  }
  return kExitSuccess;
}

}  // namespace quatfeat::apps::bundle_adjust
