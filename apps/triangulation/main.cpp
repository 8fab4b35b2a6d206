// quatfeat-triangulation: the paper's Test 1 (section IV-A) and the depth/noise sweep.
// A thin main: flags -> Test1Config / SweepConfig -> src/triangulation -> table, JSON, CSV.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/cli.hpp"
#include "common/plot.hpp"
#include "triangulation/experiment.hpp"
#include "triangulation/report.hpp"
#include "triangulation/sweep.hpp"

namespace {

using quatfeat::triangulation::Parameterization;

// Probabilities must lie strictly inside (0, 1).
const CLI::Validator kOpenUnitInterval(
    [](const std::string& s) -> std::string {
      double p = 0;
      if (!CLI::detail::lexical_cast(s, p)) return "not a number: " + s;
      if (!(p > 0.0 && p < 1.0)) return "must be strictly between 0 and 1, got " + s;
      return {};
    },
    "in (0, 1)");

const CLI::Validator kFinite(
    [](const std::string& s) -> std::string {
      double x = 0;
      if (!CLI::detail::lexical_cast(s, x)) return "not a number: " + s;
      if (!std::isfinite(x)) return "must be finite, got " + s;
      return {};
    },
    "finite");

}  // namespace

int main(int argc, char** argv) {
  namespace tri = quatfeat::triangulation;
  CLI::App app{
      "Test 1 of Maley and Huang (section IV-A): two-view triangulation with the Cartesian, "
      "inverse-depth, feature-quaternion and (with Ceres) SphereManifold<4> parameterizations, "
      "solved by the Levenberg-Marquardt iteration of eq. 38 with covariance from eq. 39.",
      "quatfeat-triangulation"};
  tri::Test1Config config;
  std::string json_path = "triangulation.json";
  std::string csv_dir = "triangulation_csv";
  std::vector<std::string> param_names;
  for (Parameterization p : config.parameterizations)
    param_names.push_back(tri::parameterizationName(p));
  const std::vector<std::string> known_names = param_names;
  bool plot = false;
  bool quiet = false;
  bool sweep = false;
  tri::SweepConfig sweep_config;
  long sweep_trials = 200;
  std::string sweep_json = "triangulation_sweep.json";

  app.add_option("--trials", config.trials, "trials per depth")
      ->check(CLI::Range(1L, 100000000L))
      ->capture_default_str();
  app.add_option("--seed", config.seed,
                 "random seed (trial t at depth index i uses the stream (seed, i, t))")
      ->capture_default_str();
  app.add_option("--json", json_path, "where to write the results JSON")->capture_default_str();
  app.add_option("--csv", csv_dir,
                 "directory for trials.csv and summary.csv (and the sweep CSVs, plots)")
      ->capture_default_str();
  app.add_option("--baseline", config.baseline, "baseline b: camera 2 at [b 0 0]")
      ->check(CLI::PositiveNumber & kFinite)
      ->capture_default_str();
  app.add_option("--depths", config.depths, "true feature depths d (z in camera 1)")
      ->check(CLI::PositiveNumber & kFinite)
      ->capture_default_str();
  app.add_option("--noise", config.noise, "measurement sigma in normalized coordinates (eq. 37)")
      ->check(CLI::PositiveNumber & kFinite)
      ->capture_default_str();
  app.add_option("--lambda", config.lambda, "LM relaxation factor of eq. 38 (fixed)")
      ->check(CLI::NonNegativeNumber & kFinite)
      ->capture_default_str();
  app.add_option("--iterations", config.iterations, "LM iterations (all are run)")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  app.add_option("--init-factor", config.init_factor,
                 "initial depth = factor x d along camera 1's measured ray")
      ->check(CLI::PositiveNumber & kFinite)
      ->capture_default_str();
  app.add_option("--threads", config.threads, "worker threads (results do not depend on it)")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  app.add_option("--parameterizations", param_names, "which parameterizations to run")
      ->check(CLI::IsMember(known_names))
      ->capture_default_str();
  app.add_option("--feature-x", config.feature_x,
                 "feature x in units of the baseline (0.5: midway)")
      ->check(kFinite)
      ->capture_default_str();
  app.add_option("--feature-y", config.feature_y, "feature y in units of the baseline")
      ->check(kFinite)
      ->capture_default_str();
  app.add_option("--converge-probability", config.converge_probability,
                 "converged when the squared Mahalanobis distance to the truth (inverse-depth "
                 "coordinates, Fisher information at the truth) is <= chi2inv(p, 3)")
      ->check(kOpenUnitInterval)
      ->capture_default_str();
  app.add_option("--confidence", config.confidence, "confidence of the two-sided ANEES band")
      ->check(kOpenUnitInterval)
      ->capture_default_str();
  app.add_flag("--plot", plot, "draw Fig. 4 (and the sweep heat map) into the CSV directory");
  app.add_flag("--quiet", quiet, "no progress bar");
  app.add_flag("--sweep", sweep, "also run the depth/baseline x noise sweep");
  app.add_option("--sweep-ratios", sweep_config.ratios, "sweep: depth/baseline ratios")
      ->check(CLI::PositiveNumber & kFinite)
      ->capture_default_str();
  app.add_option("--sweep-noise", sweep_config.noises, "sweep: noise levels")
      ->check(CLI::PositiveNumber & kFinite)
      ->capture_default_str();
  app.add_option("--sweep-trials", sweep_trials, "sweep: trials per cell")
      ->check(CLI::Range(1L, 100000000L))
      ->capture_default_str();
  app.add_option("--sweep-min-converged", sweep_config.min_converged_fraction,
                 "sweep: a cell converges when at least this fraction of its trials does")
      ->check(CLI::PositiveNumber & CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--sweep-json", sweep_json, "sweep: where to write its JSON")
      ->capture_default_str();

  int exit_code = 0;
  if (!quatfeat::apps::parseCommandLine(app, argc, argv, &exit_code)) return exit_code;

  try {
    config.parameterizations.clear();
    for (const std::string& name : param_names) {
      Parameterization p;
      if (!tri::parseParameterization(name, &p)) {
        std::cerr << "quatfeat-triangulation: unknown parameterization " << name << "\n";
        return quatfeat::apps::kExitBadInput;
      }
      config.parameterizations.push_back(p);
    }
    config.progress = !quiet;
    const auto t0 = std::chrono::steady_clock::now();
    const tri::Test1Result result = tri::runTest1(config);
    tri::printTable(std::cout, result);
    quatfeat::apps::writeJson(tri::toJson(result), json_path);
    tri::writeCsv(csv_dir, result);
    std::cout << "wrote " << json_path << ", " << csv_dir << "/trials.csv, " << csv_dir
              << "/summary.csv\n";

    bool plots_ok = true;
    std::cout.flush();  // the plot script shares stdout
    if (plot) {
      plots_ok = quatfeat::apps::runPlotScript("triangulation_plots.py",
                                               {"fig4", csv_dir + "/trials.csv", csv_dir});
    }
    if (sweep) {
      sweep_config.base = config;
      sweep_config.base.trials = sweep_trials;
      const tri::SweepResult sr = tri::runSweep(sweep_config);
      tri::printTable(std::cout, sr);
      quatfeat::apps::writeJson(tri::toJson(sr), sweep_json);
      tri::writeCsv(csv_dir, sr);
      std::cout << "wrote " << sweep_json << ", " << csv_dir << "/sweep_cells.csv, " << csv_dir
                << "/sweep_boundaries.csv" << std::endl;
      if (plot) {
        plots_ok =
            quatfeat::apps::runPlotScript("triangulation_plots.py",
                                          {"sweep", csv_dir + "/sweep_cells.csv", csv_dir}) &&
            plots_ok;
      }
    }
    const double total =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cout << "total time (runs, output" << (plot ? ", plots" : "") << "): " << total << " s\n";
    return plots_ok ? 0 : 1;
  } catch (const std::invalid_argument& e) {
    std::cerr << "quatfeat-triangulation: " << e.what() << "\n";
    return quatfeat::apps::kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "quatfeat-triangulation: " << e.what() << "\n";
    return 1;
  }
}
