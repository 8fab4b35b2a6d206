#include "bundle_adjustment/ba_benchmark_app.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <ostream>
#include <stdexcept>

#include <CLI/CLI.hpp>

#include "bundle_adjustment/bal_problem.hpp"
#include "bundle_adjustment/bundle_adjuster.hpp"
#include "bundle_adjustment/iteration_cost.hpp"
#include "bundle_adjustment/solve_flags.hpp"
#include "common/cli.hpp"
#include "common/output.hpp"
#include "common/plot.hpp"
#include "common/progress.hpp"

namespace quatfeat::apps::ba_benchmark {
namespace {

namespace ba = quatfeat::bundle_adjustment;
using output::format;

const char* onOff(bool on) { return on ? "on" : "off"; }

/// A depth factor: finite and > 0 (CLI::PositiveNumber lets inf and nan through, and its
/// message spells out the largest double).
const CLI::Validator kDepthFactor(
    [](std::string& value) -> std::string {
      char* end = nullptr;
      const double k = std::strtod(value.c_str(), &end);
      if (end == value.c_str() || *end != '\0' || !std::isfinite(k) || k <= 0.0) {
        return "Value " + value + " is not a finite factor > 0";
      }
      return "";
    },
    "K > 0");

void addFlags(CLI::App& app, Options* o) {
  app.add_option("--bal", o->flags.bal, "BAL problem files (plain text or .bz2)")->required();
  app.add_option("--truth", o->flags.truth,
                 "BAL files of the true cameras, one per --bal file in its order "
                 "(quatfeat-ba-generate --truth): every full-BA run's cameras are scored "
                 "against them after a similarity alignment");
  ba::BenchmarkOptions& b = o->benchmark;
  addChoices(app, "--points", &b.points, ba::pointModelNames(), ba::parsePointModel, ba::toString,
             "point parameterizations");
  app.add_option("--perturb-depth", b.perturb_depths,
                 "depth factors K > 0: every point moved along the ray from its first camera to "
                 "about K times its distance (K = 1: the file's start, one run)")
      ->check(kDepthFactor)
      ->capture_default_str();
  addChoices(app, "--modes", &b.modes, ba::benchmarkModeNames(), ba::parseBenchmarkMode,
             ba::toString,
             "full: cameras and points free; structure: cameras fixed, one joint solve");
  app.add_option("--seeds", o->benchmark.seeds, "seeded perturbations per cell")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_option("--seed", o->benchmark.seed, "the first seed (then seed + 1, ...)")
      ->capture_default_str();
  app.add_option("--max-iterations", o->benchmark.max_iterations, "iteration budget of every solve")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  ba::addSolveModeFlags(app, &b);
  app.add_option("--iteration-cost", o->flags.iteration_cost,
                 "also measure the CPU time of one iteration of every model at this many "
                 "iterations of full BA, convergence tests off (0: not measured)")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  app.add_option("--iteration-repetitions", o->flags.iteration_repetitions,
                 "solves per model for --iteration-cost, models alternating")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  app.add_option("--json", o->flags.json, "write the results as JSON to this path")
      ->check(outputFile());
  app.add_option("--csv", o->flags.csv, "write the table as CSV to this path")->check(outputFile());
  app.add_option("--plot", o->flags.plot,
                 "draw success fractions and final costs to this PNG (the JSON goes to --json, "
                 "or beside the PNG)")
      ->check(outputFile());
  app.add_flag("--quiet", o->flags.quiet, "no progress line on stderr");
}

}  // namespace

std::optional<int> parse(const std::vector<std::string>& args, Options* options, std::ostream& out,
                         std::ostream& err) {
  ba::BenchmarkOptions& b = options->benchmark;
  Options::Flags& f = options->flags;
  CLI::App app(
      "Convergence of bundle adjustment with every point parameterization: each BAL "
      "problem solved from its own start and from seeded depth perturbations, in full "
      "bundle adjustment and structure only, each run compared with the lowest "
      "unperturbed cost that keeps every point on its side of the camera.",
      kName);
  addFlags(app, options);
  if (const std::optional<int> code = parseArguments(app, args, out, err)) return code;
  try {
    ba::validate(b);
    if (!f.truth.empty() && f.truth.size() != f.bal.size()) {
      throw std::invalid_argument("--truth: " + std::to_string(f.truth.size()) + " files for " +
                                  std::to_string(f.bal.size()) +
                                  " --bal files (one per problem, in the same order)");
    }
    if (!f.plot.empty() && f.json.empty()) f.json = f.plot + ".json";
  } catch (const std::exception& e) {
    return reportError(kName, e, err);
  }
  return std::nullopt;
}

int run(const Options& o, std::ostream& out, nlohmann::json* report, std::ostream& err) {
  const Options::Flags& f = o.flags;
  const ba::BenchmarkOptions& options = o.benchmark;
  std::vector<ba::BenchmarkProblem> problems;
  ba::BenchmarkResults results;
  std::vector<ba::IterationCostReport> iteration_costs;
  try {
    for (std::size_t i = 0; i < f.bal.size(); ++i) {
      problems.push_back({f.bal[i], ba::readBalFile(f.bal[i]), {}});
      if (f.truth.empty()) continue;
      problems.back().truth_cameras = ba::readBalFile(f.truth[i]).cameras;
      ba::checkTruth(problems.back().problem.cameras, problems.back().truth_cameras, f.truth[i]);
    }
    const int solves = ba::benchmarkSolveCount(static_cast<int>(problems.size()), options);
    Progress progress("ba benchmark", static_cast<std::size_t>(solves), !f.quiet);
    results = ba::runBenchmark(problems, options, [&progress] { progress.advance(); });
    progress.finish();
    if (f.iteration_cost > 0) {
      ba::IterationCostOptions ic;
      ic.points = options.points;
      const bool has_cartesian = std::find(ic.points.begin(), ic.points.end(),
                                           ba::PointModel::kCartesian) != ic.points.end();
      ic.reference = has_cartesian ? ba::PointModel::kCartesian : ic.points.front();
      ic.iterations = f.iteration_cost;
      ic.repetitions = f.iteration_repetitions;
      ic.solve = ba::benchmarkSolveOptions(options, ic.points.front(), ba::BenchmarkMode::kFull);
      Progress timing("iteration cost", problems.size(), !f.quiet);
      for (const ba::BenchmarkProblem& p : problems) {
        iteration_costs.push_back(ba::measureIterationCost(p.problem, ic));
        timing.advance();
      }
      timing.finish();
    }
  } catch (const std::exception& e) {
    return reportError(kName, e, err);
  }

  out << format(
      "%s: %zu problem(s), max-iterations %d, seeds %d from %u, threads %d, "
      "cheirality %s, structure-first %s, bring-in-front %s, repair %s, hold-at-infinity %s, "
      "keep-in-front %s, loss %s\n  "
      "success: final "
      "cost within %g (relative) or %g (absolute) of the reference, no observation that "
      "started in front of its camera ended behind it\n\n",
      kName, problems.size(), options.max_iterations, options.seeds,
      static_cast<unsigned>(options.seed), options.threads, ba::toString(options.cheirality),
      onOff(options.structure_first), onOff(options.bring_in_front), onOff(options.repair),
      onOff(options.hold_at_infinity), onOff(options.keep_in_front), options.loss.c_str(),
      ba::kSuccessTolerance, ba::kSuccessFloor);
  ba::writeTable(results, out);
  out << "\n";
  for (const ba::BenchmarkReference& r : results.references) {
    const std::string label = r.bal + " (" + ba::toString(r.mode) + ")";
    if (r.points) {
      const std::string from =
          r.seed ? format("K %g, seed %u", r.perturb_depth, static_cast<unsigned>(*r.seed))
                 : std::string("the file's start");
      out << format("reference %s: %s from %s, cost %.6e\n", label.c_str(), ba::toString(*r.points),
                    from.c_str(), *r.cost);
      if (r.accuracy && r.start_accuracy) {
        out << format(
            "  cameras against the truth: rotation error %.4f deg (max %.4f), centre error "
            "%.2e of the spread; the start %.4f deg (max %.4f), %.2e\n",
            r.accuracy->rotation_error_deg, r.accuracy->rotation_error_max_deg,
            r.accuracy->centre_error_rel, r.start_accuracy->rotation_error_deg,
            r.start_accuracy->rotation_error_max_deg, r.start_accuracy->centre_error_rel);
      }
    } else {
      out << format("reference %s: none\n", label.c_str());
      err << kName << ": " << label << ": every solution moved a point to "
          << "the other side of its camera, so there is no reference and no run counts as "
          << "a success\n";
    }
  }

  if (!iteration_costs.empty()) {
    out << format(
        "\ncost of one iteration: full BA, %d iterations each (convergence tests off), "
        "%d solves per model alternating, %d thread(s), CPU seconds\n",
        f.iteration_cost, f.iteration_repetitions, options.threads);
    out << format("  %-52s %-14s %12s %8s %9s %12s %8s %12s %8s\n", "bal", "points", "median s/it.",
                  "ratio", "accepted", "s/Jacobian", "ratio", "s/lin. solve", "ratio");
    for (std::size_t i = 0; i < problems.size(); ++i) {
      for (const ba::IterationCostModel& m : iteration_costs[i].models) {
        out << format("  %-52s %-14s %12.4e %8.3f %5d/%-3d %12.4e %8.3f %12.4e %8.3f\n",
                      std::filesystem::path(problems[i].name).filename().string().c_str(),
                      ba::toString(m.model), m.median, m.ratio, m.accepted_steps, m.iterations,
                      m.median_jacobian, m.jacobian_ratio, m.median_linear_solve,
                      m.linear_solve_ratio);
      }
    }
  }
  try {
    nlohmann::json j = ba::toJson(results);
    if (!iteration_costs.empty()) {
      j["iteration_cost"] = nlohmann::json::array();
      for (std::size_t i = 0; i < problems.size(); ++i) {
        for (const ba::IterationCostModel& m : iteration_costs[i].models) {
          j["iteration_cost"].push_back(
              {{"bal", problems[i].name},
               {"points", ba::toString(m.model)},
               {"iterations", m.iterations},
               {"accepted_steps", m.accepted_steps},
               {"cpu_seconds_per_iteration", m.cpu_seconds_per_iteration},
               {"median_cpu_seconds_per_iteration", m.median},
               {"ratio", m.ratio},
               {"seconds_per_jacobian_evaluation", m.seconds_per_jacobian_evaluation},
               {"median_seconds_per_jacobian_evaluation", m.median_jacobian},
               {"jacobian_ratio", m.jacobian_ratio},
               {"seconds_per_linear_solve", m.seconds_per_linear_solve},
               {"median_seconds_per_linear_solve", m.median_linear_solve},
               {"linear_solve_ratio", m.linear_solve_ratio},
               {"final_cost", m.final_cost}});
        }
      }
    }
    if (report != nullptr) *report = j;
    if (!f.json.empty()) output::writeJson(j, f.json);
    if (!f.csv.empty()) {
      std::ofstream csv = output::openForWriting(f.csv);
      ba::writeCsv(results, csv);
      output::finishWriting(csv, f.csv);
    }
  } catch (const std::exception& e) {
    err << kName << ": " << e.what() << "\n";
    return kExitFailure;
  }
  if (!f.plot.empty()) {
    out.flush();  // the plot script shares stdout
    if (!runPlotScript("ba_benchmark_plots.py", {"--json", f.json, "--out", f.plot})) {
      return kExitFailure;
    }
    out << "wrote " << f.plot << "\n";
  }
  return kExitSuccess;
}

}  // namespace quatfeat::apps::ba_benchmark
