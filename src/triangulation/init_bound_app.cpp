#include "triangulation/init_bound_app.hpp"

#include <exception>
#include <ostream>

#include <CLI/CLI.hpp>

#include "common/cli.hpp"
#include "common/output.hpp"
#include "common/plot.hpp"

namespace quatfeat::apps::init_bound {

std::optional<int> parse(const std::vector<std::string>& args, Options* o, std::ostream& out,
                         std::ostream& err) {
  CLI::App app{
      "Test 2 of Maley and Huang (section IV-B): random features f = [u sin(phi); cos(phi)], "
      "estimates f0 = [u0; 0]; the error quaternion's vector part (eq. 30-31) lies in the unit "
      "sphere (eq. 36) and has covariance 5/18 I.",
      kName};
  app.add_option("--samples", o->config.samples, "number of random features N")
      ->check(CLI::Range(1L, 1000000000L))
      ->capture_default_str();
  app.add_option("--seed", o->config.seed, "random seed")->capture_default_str();
  app.add_option("--json", o->json_path, "where to write the results JSON")
      ->check(outputFile())
      ->capture_default_str();
  app.add_option("--csv", o->csv_path, "CSV of the first --csv-samples samples (Fig. 5)")
      ->check(outputFile())
      ->capture_default_str();
  app.add_option("--csv-samples", o->config.keep_samples, "how many samples go to the CSV")
      ->check(CLI::Range(0L, 1000000L))
      ->capture_default_str();
  app.add_flag("--plot", o->plot, "draw Fig. 5 (3D scatter inside the unit sphere) from the CSV");
  app.add_option("--plot-file", o->plot_path, "where --plot writes the PNG")
      ->check(outputFile())
      ->capture_default_str();
  app.add_flag("--quiet", o->quiet, "no progress line on stderr");
  if (const std::optional<int> code = parseArguments(app, args, out, err)) return code;
  o->config.progress = !o->quiet;
  return std::nullopt;
}

int run(const Options& o, std::ostream& out, nlohmann::json* report, std::ostream& err) {
  namespace tri = quatfeat::triangulation;
  try {
    const tri::InitBoundResult result = tri::runInitBound(o.config);
    tri::printTable(out, result);
    const nlohmann::json j = tri::toJson(result);
    if (report != nullptr) *report = j;
    output::writeJson(j, o.json_path);
    tri::writeCsv(o.csv_path, result);
    out << "wrote " << o.json_path << ", " << o.csv_path << std::endl;
    if (o.plot && !runPlotScript("init_bound_plots.py", {o.csv_path, o.plot_path})) {
      return kExitFailure;
    }
    return kExitSuccess;
  } catch (const std::exception& e) {
    return reportError(kName, e, err);
  }
}

}  // namespace quatfeat::apps::init_bound
