#include "linearity/linearity_app.hpp"

#include <cmath>
#include <cstdlib>
#include <exception>
#include <limits>
#include <ostream>

#include <CLI/CLI.hpp>

#include "common/cli.hpp"
#include "common/output.hpp"
#include "common/plot.hpp"

namespace quatfeat::apps::linearity {

namespace {

// "inf" or a finite positive number, as a depth in metres.
bool parseDepth(const std::string& text, double* depth) {
  if (text == "inf" || text == "+inf" || text == "infinity") {
    *depth = std::numeric_limits<double>::infinity();
    return true;
  }
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || !std::isfinite(v) || !(v > 0.0)) return false;
  *depth = v;
  return true;
}

const CLI::Validator kDepth{
    [](std::string& value) -> std::string {
      double d = 0.0;
      return parseDepth(value, &d) ? "" : "Value " + value + " is not a positive depth or inf";
    },
    "positive or inf"};

}  // namespace

std::optional<int> parse(const std::vector<std::string>& args, Options* o, std::ostream& out,
                         std::ostream& err) {
  CLI::App app{
      "The linearity index of Civera, Davison and Montiel (T-RO 2008), L = 2 sigma |f''|/|f'| "
      "of the angle camera 2 measures, for Cartesian XYZ, anchored inverse depth and the "
      "feature quaternion's boxplus chart, over depth (to infinity), parallax, depth "
      "uncertainty and bearing noise; L < 0.1 is linear (docs/linearity.md).",
      kName};
  std::vector<std::string> depths;
  app.add_option("--depths", depths,
                 "depths of the point from camera 1 (m), 'inf' for infinity "
                 "[default: 10^(k/4), k = 0..16, and inf]")
      ->check(kDepth);
  app.add_option("--parallax-deg", o->config.parallax_deg,
                 "parallax angles (deg): camera 2 moved sideways by d0 tan(alpha)")
      ->check(finiteRange(1e-9, 89.999))
      ->capture_default_str();
  app.add_option("--baselines", o->config.baselines,
                 "fixed baselines (m) of camera 2 (the parallax falls to 0 at infinity)")
      ->check(finiteRange(1e-9, 1e9))
      ->capture_default_str();
  app.add_option("--baseline-direction-deg", o->config.baseline_directions_deg,
                 "directions of the fixed baselines from sideways (0) towards the ray (90)")
      ->check(finiteRange(-180.0, 180.0))
      ->capture_default_str();
  app.add_option("--sigma-rho", o->config.sigma_rho,
                 "depth uncertainty as inverse-depth sigmas (1/m); XYZ and the quaternion use "
                 "the first-order equivalent")
      ->check(finiteRange(1e-12, 1e6))
      ->capture_default_str();
  app.add_option("--sigma-bearing-deg", o->config.sigma_bearing_deg,
                 "bearing noise sigmas (deg) for the direction across the ray")
      ->check(finiteRange(1e-9, 45.0))
      ->capture_default_str();
  app.add_option("--interval-samples", o->config.interval_samples,
                 "points per +-2 sigma interval for the interval index")
      ->check(CLI::Range(2, 100000))
      ->capture_default_str();
  app.add_option("--threshold", o->config.threshold, "L below it counts as linear")
      ->check(finiteRange(1e-12, 1e6))
      ->capture_default_str();
  app.add_option("--json", o->json_path, "where to write the results JSON")
      ->check(outputFile())
      ->capture_default_str();
  app.add_option("--csv", o->csv_path, "also write one CSV row per cell here")->check(outputFile());
  app.add_option("--plot", o->plot_path,
                 "draw the index against depth to this PNG (writes the CSV beside it if --csv "
                 "is not given)")
      ->check(outputFile());
  app.add_flag("--quiet", o->quiet, "no progress line on stderr");
  if (const std::optional<int> code = parseArguments(app, args, out, err)) return code;
  if (!depths.empty()) {
    o->config.depths.clear();
    for (const std::string& text : depths) {
      double d = 0.0;
      parseDepth(text, &d);  // checked by kDepth
      o->config.depths.push_back(d);
    }
  } else if (o->config.depths.empty()) {
    o->config.depths = quatfeat::linearity::defaultDepths();
  }
  o->config.progress = !o->quiet;
  return std::nullopt;
}

int run(const Options& o, std::ostream& out, nlohmann::json* report, std::ostream& err) {
  namespace lin = quatfeat::linearity;
  try {
    lin::SweepConfig config = o.config;
    if (config.depths.empty()) config.depths = lin::defaultDepths();
    const lin::SweepResult result = lin::runSweep(config);
    lin::printTable(out, result);
    const nlohmann::json j = lin::toJson(result);
    if (report != nullptr) *report = j;
    output::writeJson(j, o.json_path);
    out << "wrote " << o.json_path;
    std::string csv = o.csv_path;
    if (csv.empty() && !o.plot_path.empty()) csv = o.plot_path + ".csv";
    if (!csv.empty()) {
      lin::writeCsv(csv, result);
      out << ", " << csv;
    }
    out << std::endl;
    if (!o.plot_path.empty() && !runPlotScript("linearity_plots.py", {csv, o.plot_path})) {
      return kExitFailure;
    }
    return kExitSuccess;
  } catch (const std::exception& e) {
    return reportError(kName, e, err);
  }
}

}  // namespace quatfeat::apps::linearity
