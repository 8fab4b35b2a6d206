#include "triangulation/triangulation_app.hpp"

#include <chrono>
#include <cmath>
#include <exception>
#include <ostream>

#include <CLI/CLI.hpp>

#include "common/cli.hpp"
#include "common/output.hpp"
#include "common/plot.hpp"
#include "triangulation/report.hpp"

namespace quatfeat::apps::triangulation {
namespace {

namespace tri = quatfeat::triangulation;
using tri::Parameterization;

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

void addFlags(CLI::App& app, Options* o, const std::vector<std::string>& known) {
  app.add_option("--trials", o->config.trials, "trials per depth")
      ->check(CLI::Range(1L, 100000000L))
      ->capture_default_str();
  app.add_option("--seed", o->config.seed,
                 "random seed (trial t at depth index i uses the stream (seed, i, t))")
      ->capture_default_str();
  app.add_option("--json", o->json_path, "where to write the results JSON")
      ->check(outputFile())
      ->capture_default_str();
  app.add_option("--csv", o->csv_dir,
                 "directory for trials.csv and summary.csv (and the sweep CSVs, plots)")
      ->check(outputFolder())
      ->capture_default_str();
  app.add_option("--baseline", o->config.baseline, "baseline b: camera 2 at [b 0 0]")
      ->check(CLI::PositiveNumber & kFinite)
      ->capture_default_str();
  app.add_option("--depths", o->config.depths, "true feature depths d (z in camera 1)")
      ->check(CLI::PositiveNumber & kFinite)
      ->capture_default_str();
  app.add_option("--noise", o->config.noise, "measurement sigma in normalized coordinates (eq. 37)")
      ->check(CLI::PositiveNumber & kFinite)
      ->capture_default_str();
  app.add_option("--lambda", o->config.lambda, "LM relaxation factor of eq. 38 (fixed)")
      ->check(CLI::NonNegativeNumber & kFinite)
      ->capture_default_str();
  app.add_option("--iterations", o->config.iterations, "LM iterations (all are run)")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  app.add_option("--init-factor", o->config.init_factor,
                 "initial depth = factor x d along camera 1's measured ray")
      ->check(CLI::PositiveNumber & kFinite)
      ->capture_default_str();
  app.add_option("--threads", o->config.threads, "worker threads (results do not depend on it)")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  app.add_option("--parameterizations", o->parameterizations, "which parameterizations to run")
      ->check(CLI::IsMember(known))
      ->capture_default_str();
  app.add_option("--feature-x", o->config.feature_x,
                 "feature x in units of the baseline (0.5: midway)")
      ->check(kFinite)
      ->capture_default_str();
  app.add_option("--feature-y", o->config.feature_y, "feature y in units of the baseline")
      ->check(kFinite)
      ->capture_default_str();
  app.add_option("--converge-probability", o->config.converge_probability,
                 "converged when the squared Mahalanobis distance to the truth (inverse-depth "
                 "coordinates, Fisher information at the truth) is <= chi2inv(p, 3)")
      ->check(kOpenUnitInterval)
      ->capture_default_str();
  app.add_option("--confidence", o->config.confidence, "confidence of the two-sided ANEES band")
      ->check(kOpenUnitInterval)
      ->capture_default_str();
  app.add_flag("--plot", o->plot, "draw Fig. 4 (and the sweep heat map) into the CSV directory");
  app.add_flag("--quiet", o->quiet, "no progress bar");
  app.add_flag("--sweep", o->run_sweep, "also run the depth/baseline x noise sweep");
  app.add_option("--sweep-ratios", o->sweep.ratios, "sweep: depth/baseline ratios")
      ->check(CLI::PositiveNumber & kFinite)
      ->capture_default_str();
  app.add_option("--sweep-noise", o->sweep.noises, "sweep: noise levels")
      ->check(CLI::PositiveNumber & kFinite)
      ->capture_default_str();
  app.add_option("--sweep-trials", o->sweep_trials, "sweep: trials per cell")
      ->check(CLI::Range(1L, 100000000L))
      ->capture_default_str();
  app.add_option("--sweep-min-converged", o->sweep.min_converged_fraction,
                 "sweep: a cell converges when at least this fraction of its trials does")
      ->check(CLI::PositiveNumber & CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--sweep-json", o->sweep_json, "sweep: where to write its JSON")
      ->check(outputFile())
      ->capture_default_str();
}

}  // namespace

std::optional<int> parse(const std::vector<std::string>& args, Options* options, std::ostream& out,
                         std::ostream& err) {
  CLI::App app{
      "Test 1 of Maley and Huang (section IV-A): two-view triangulation with the Cartesian, "
      "inverse-depth, feature-quaternion and (with Ceres) SphereManifold<4> parameterizations, "
      "solved by the Levenberg-Marquardt iteration of eq. 38 with covariance from eq. 39.",
      kName};
  std::vector<std::string> known;
  for (Parameterization p : tri::Test1Config().parameterizations)
    known.push_back(tri::parameterizationName(p));
  options->parameterizations.clear();
  for (Parameterization p : options->config.parameterizations)
    options->parameterizations.push_back(tri::parameterizationName(p));
  addFlags(app, options, known);
  if (const std::optional<int> code = parseArguments(app, args, out, err)) return code;
  options->config.parameterizations.clear();
  for (const std::string& name : options->parameterizations) {
    Parameterization p;
    if (!tri::parseParameterization(name, &p)) {
      err << kName << ": unknown parameterization " << name << "\n";
      return kExitBadInput;
    }
    options->config.parameterizations.push_back(p);
  }
  options->config.progress = !options->quiet;
  return std::nullopt;
}

int run(const Options& o, std::ostream& out, nlohmann::json* report, std::ostream& err) {
  try {
    const auto t0 = std::chrono::steady_clock::now();
    const tri::Test1Result result = tri::runTest1(o.config);
    tri::printTable(out, result);
    nlohmann::json j = tri::toJson(result);
    output::writeJson(j, o.json_path);
    tri::writeCsv(o.csv_dir, result);
    out << "wrote " << o.json_path << ", " << o.csv_dir << "/trials.csv, " << o.csv_dir
        << "/summary.csv\n";

    bool plots_ok = true;
    out.flush();  // the plot script shares stdout
    if (o.plot) {
      plots_ok =
          runPlotScript("triangulation_plots.py", {"fig4", o.csv_dir + "/trials.csv", o.csv_dir});
    }
    if (o.run_sweep) {
      tri::SweepConfig sweep = o.sweep;
      sweep.base = o.config;
      sweep.base.trials = o.sweep_trials;
      const tri::SweepResult sr = tri::runSweep(sweep);
      tri::printTable(out, sr);
      const nlohmann::json sj = tri::toJson(sr);
      output::writeJson(sj, o.sweep_json);
      j["sweep"] = sj;
      tri::writeCsv(o.csv_dir, sr);
      out << "wrote " << o.sweep_json << ", " << o.csv_dir << "/sweep_cells.csv, " << o.csv_dir
          << "/sweep_boundaries.csv" << std::endl;
      if (o.plot) {
        plots_ok = runPlotScript("triangulation_plots.py",
                                 {"sweep", o.csv_dir + "/sweep_cells.csv", o.csv_dir}) &&
                   plots_ok;
      }
    }
    if (report != nullptr) *report = j;
    const double total =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    out << "total time (runs, output" << (o.plot ? ", plots" : "") << "): " << total << " s\n";
    return plots_ok ? kExitSuccess : kExitFailure;
  } catch (const std::exception& e) {
    return reportError(kName, e, err);
  }
}

}  // namespace quatfeat::apps::triangulation
