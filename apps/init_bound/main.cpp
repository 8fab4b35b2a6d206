// quatfeat-init-bound: the paper's Test 2 (section IV-B): the error of a feature quaternion
// initialized at infinity along its first bearing is bounded by the unit sphere (eq. 36),
// with covariance 5/18 I. A thin main over src/triangulation/init_bound.
#include <exception>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "common/cli.hpp"
#include "common/plot.hpp"
#include "triangulation/init_bound.hpp"

int main(int argc, char** argv) {
  namespace tri = quatfeat::triangulation;
  CLI::App app{
      "Test 2 of Maley and Huang (section IV-B): random features f = [u sin(phi); cos(phi)], "
      "estimates f0 = [u0; 0]; the error quaternion's vector part (eq. 30-31) lies in the unit "
      "sphere (eq. 36) and has covariance 5/18 I.",
      "quatfeat-init-bound"};
  tri::InitBoundConfig config;
  std::string json_path = "init_bound.json";
  std::string csv_path = "init_bound_samples.csv";
  bool plot = false;
  std::string plot_path = "fig5_init_bound.png";
  app.add_option("--samples", config.samples, "number of random features N")
      ->check(CLI::Range(1L, 1000000000L))
      ->capture_default_str();
  app.add_option("--seed", config.seed, "random seed")->capture_default_str();
  app.add_option("--json", json_path, "where to write the results JSON")->capture_default_str();
  app.add_option("--csv", csv_path, "CSV of the first --csv-samples samples (Fig. 5)")
      ->capture_default_str();
  app.add_option("--csv-samples", config.keep_samples, "how many samples go to the CSV")
      ->check(CLI::Range(0L, 1000000L))
      ->capture_default_str();
  app.add_flag("--plot", plot, "draw Fig. 5 (3D scatter inside the unit sphere) from the CSV");
  app.add_option("--plot-file", plot_path, "where --plot writes the PNG")->capture_default_str();

  int exit_code = 0;
  if (!quatfeat::apps::parseCommandLine(app, argc, argv, &exit_code)) return exit_code;
  try {
    const tri::InitBoundResult result = tri::runInitBound(config);
    tri::printTable(std::cout, result);
    quatfeat::apps::writeJson(tri::toJson(result), json_path);
    tri::writeCsv(csv_path, result);
    std::cout << "wrote " << json_path << ", " << csv_path << std::endl;
    if (plot && !quatfeat::apps::runPlotScript("init_bound_plots.py", {csv_path, plot_path}))
      return 1;
    return 0;
  } catch (const std::invalid_argument& e) {
    std::cerr << "quatfeat-init-bound: " << e.what() << "\n";
    return quatfeat::apps::kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "quatfeat-init-bound: " << e.what() << "\n";
    return 1;
  }
}
