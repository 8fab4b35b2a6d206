// quatfeat-ba-benchmark: how often each point parameterization converges to the best
// physically valid optimum of real bundle adjustment problems, from their own start and
// from seeded depth perturbations, in full bundle adjustment and structure only.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "bundle_adjustment/bal_problem.hpp"
#include "bundle_adjustment/benchmark.hpp"
#include "bundle_adjustment/bundle_adjuster.hpp"
#include "common/cli.hpp"
#include "common/plot.hpp"
#include "common/progress.hpp"

namespace ba = quatfeat::bundle_adjustment;
using quatfeat::apps::kExitBadInput;

namespace {

constexpr const char* kName = "quatfeat-ba-benchmark";

const char* onOff(bool on) { return on ? "on" : "off"; }

struct Flags {
  std::vector<std::string> bal;
  std::vector<std::string> points;
  std::vector<std::string> modes;
  std::string cheirality;
  std::string structure_first;   // on, off
  std::string hold_at_infinity;  // on, off
  std::string json;
  std::string csv;
  std::string plot;
  bool quiet = false;
};

/// An output path whose folder does not exist, found before the benchmark rather than
/// after it.
void checkOutputPath(const std::string& flag, const std::string& path) {
  if (path.empty()) return;
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  if (!dir.empty() && !std::filesystem::is_directory(dir)) {
    throw std::invalid_argument(flag + ": the folder " + dir.string() + " does not exist");
  }
}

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

}  // namespace

int main(int argc, char** argv) {
  ba::BenchmarkOptions options;
  Flags f;
  for (const ba::PointModel p : options.points) f.points.push_back(ba::toString(p));
  for (const ba::BenchmarkMode m : options.modes) f.modes.push_back(ba::toString(m));
  f.cheirality = ba::toString(options.cheirality);
  f.structure_first = onOff(options.structure_first);
  f.hold_at_infinity = onOff(options.hold_at_infinity);

  CLI::App app(
      "Convergence of bundle adjustment with every point parameterization: each BAL "
      "problem solved from its own start and from seeded depth perturbations, in full "
      "bundle adjustment and structure only, each run compared with the lowest "
      "unperturbed cost that keeps every point on its side of the camera.",
      kName);
  app.add_option("--bal", f.bal, "BAL problem files (plain text or .bz2)")->required();
  app.add_option("--points", f.points, "point parameterizations")
      ->check(CLI::IsMember(ba::pointModelNames()))
      ->capture_default_str();
  app.add_option("--perturb-depth", options.perturb_depths,
                 "depth factors K > 0: every point moved along the ray from its first camera to "
                 "about K times its distance (K = 1: the file's start, one run)")
      ->check(kDepthFactor)
      ->capture_default_str();
  app.add_option("--modes", f.modes,
                 "full: cameras and points free; structure: cameras fixed, one joint solve")
      ->check(CLI::IsMember(ba::benchmarkModeNames()))
      ->capture_default_str();
  app.add_option("--seeds", options.seeds, "seeded perturbations per cell")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_option("--seed", options.seed, "the first seed (then seed + 1, ...)")
      ->capture_default_str();
  app.add_option("--max-iterations", options.max_iterations, "iteration budget of every solve")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app.add_option("--threads", options.threads, "Ceres threads")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_option("--cheirality", f.cheirality,
                 "enforce: homogeneous and inverse-depth points cannot pass through infinity "
                 "to the far side of their cameras; ignore: unconstrained")
      ->check(CLI::IsMember({"enforce", "ignore"}))
      ->capture_default_str();
  app.add_option("--structure-first", f.structure_first,
                 "before every solve, re-triangulate each point from its observations with the "
                 "cameras as given, kept where that lowers its cost and keeps its side (on: "
                 "most perturbed points are replaced so before the solve starts)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  app.add_option("--hold-at-infinity", f.hold_at_infinity,
                 "with --cheirality enforce and quaternion points: hold points at infinity "
                 "while their cost pushes outward (the active set)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  app.add_option("--json", f.json, "write the results as JSON to this path");
  app.add_option("--csv", f.csv, "write the table as CSV to this path");
  app.add_option("--plot", f.plot,
                 "draw success fractions and final costs to this PNG (the JSON goes to --json, "
                 "or beside the PNG)");
  app.add_flag("--quiet", f.quiet, "no progress line on stderr");
  int exit_code = 0;
  if (!quatfeat::apps::parseCommandLine(app, argc, argv, &exit_code)) return exit_code;

  std::vector<ba::BenchmarkProblem> problems;
  try {
    options.points.clear();
    for (const std::string& p : f.points) options.points.push_back(ba::parsePointModel(p));
    options.modes.clear();
    for (const std::string& m : f.modes) options.modes.push_back(ba::parseBenchmarkMode(m));
    options.cheirality = ba::parseCheirality(f.cheirality);
    options.structure_first = f.structure_first == "on";
    options.hold_at_infinity = f.hold_at_infinity == "on";
    ba::validate(options);
    checkOutputPath("--json", f.json);
    checkOutputPath("--csv", f.csv);
    checkOutputPath("--plot", f.plot);
    if (!f.plot.empty() && f.json.empty()) f.json = f.plot + ".json";
    for (const std::string& path : f.bal) problems.push_back({path, ba::readBalFile(path)});
  } catch (const std::exception& e) {
    std::cerr << kName << ": " << e.what() << "\n";
    return kExitBadInput;
  }

  ba::BenchmarkResults results;
  try {
    const int solves = ba::benchmarkSolveCount(static_cast<int>(problems.size()), options);
    quatfeat::apps::Progress progress("ba benchmark", static_cast<std::size_t>(solves), !f.quiet);
    results = ba::runBenchmark(problems, options, [&progress] { progress.advance(); });
    progress.finish();
  } catch (const std::exception& e) {
    std::cerr << kName << ": " << e.what() << "\n";
    return 1;
  }

  std::printf(
      "%s: %zu problem(s), max-iterations %d, seeds %d from %u, threads %d, "
      "cheirality %s, structure-first %s, hold-at-infinity %s\n  success: final cost "
      "within %g (relative) or %g (absolute) of the reference, no point changed "
      "side\n\n",
      kName, problems.size(), options.max_iterations, options.seeds,
      static_cast<unsigned>(options.seed), options.threads, ba::toString(options.cheirality),
      onOff(options.structure_first), onOff(options.hold_at_infinity), ba::kSuccessTolerance,
      ba::kSuccessFloor);
  ba::writeTable(results, std::cout);
  std::cout << "\n";
  for (const ba::BenchmarkReference& r : results.references) {
    const std::string label = r.bal + " (" + ba::toString(r.mode) + ")";
    if (r.points) {
      std::printf("reference %s: %s, cost %.6e\n", label.c_str(), ba::toString(*r.points), *r.cost);
    } else {
      std::printf("reference %s: none\n", label.c_str());
      std::cerr << kName << ": " << label << ": every unperturbed solution moved a point to "
                << "the other side of its camera, so there is no reference and no run counts as "
                << "a success\n";
    }
  }

  try {
    if (!f.json.empty()) quatfeat::apps::writeJson(ba::toJson(results), f.json);
    if (!f.csv.empty()) {
      std::ofstream out(f.csv);
      if (!out) throw std::runtime_error("cannot write " + f.csv);
      ba::writeCsv(results, out);
      if (!out) throw std::runtime_error("error while writing " + f.csv);
    }
  } catch (const std::exception& e) {
    std::cerr << kName << ": " << e.what() << "\n";
    return 1;
  }
  if (!f.plot.empty()) {
    if (!quatfeat::apps::runPlotScript("ba_benchmark_plots.py",
                                       {"--json", f.json, "--out", f.plot})) {
      return 1;
    }
    std::printf("wrote %s\n", f.plot.c_str());
  }
  return 0;
}
