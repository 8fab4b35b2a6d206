// quatfeat-numeric-edges: how accurate the feature quaternion's operations are, in float and
// double, at extreme depths, at infinity, near the principal plane, for steps near pi and
// for tiny steps (docs/numeric_edges.md). A thin main over src/numeric_edges.
#include <exception>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "common/cli.hpp"
#include "numeric_edges/edges.hpp"

int main(int argc, char** argv) {
  namespace edges = quatfeat::numeric_edges;
  CLI::App app{
      "Measures boxplus/boxminus, point(), bearing()/inverseDepth(), the transform Jacobians, the "
      "projection and the Ceres manifold in float and double at depths 1e-30, 1e-6 ... 1e12, 1e39, "
      "at "
      "infinity, near the principal plane, for steps near pi and for tiny steps; prints the "
      "worst error per cell and whether float is usable (docs/numeric_edges.md).",
      "quatfeat-numeric-edges"};
  edges::EdgesConfig config;
  std::string json_path = "numeric_edges.json";
  std::string markdown_path;
  bool quiet = false;
  app.add_option("--samples", config.samples, "random samples per cell")
      ->check(CLI::Range(1L, 1000000L))
      ->capture_default_str();
  app.add_option("--seed", config.seed, "random seed")->capture_default_str();
  app.add_option("--threshold", config.threshold, "float is usable below this worst error")
      ->check(CLI::Range(1e-12, 1.0))
      ->capture_default_str();
  app.add_option("--json", json_path, "where to write the results JSON")->capture_default_str();
  app.add_option("--markdown", markdown_path,
                 "also write the Markdown tables: between the numeric-edges markers of an "
                 "existing file (the rest is kept), else as the whole file");
  app.add_flag("--quiet", quiet, "no progress line on stderr");

  int exit_code = 0;
  if (!quatfeat::apps::parseCommandLine(app, argc, argv, &exit_code)) return exit_code;
  try {
    config.progress = !quiet;
    const edges::EdgesReport report = edges::runEdges(config);
    edges::printTable(std::cout, report);
    quatfeat::apps::writeJson(edges::toJson(report), json_path);
    std::cout << "wrote " << json_path;
    if (!markdown_path.empty()) {
      edges::writeMarkdown(report, markdown_path);
      std::cout << ", " << markdown_path;
    }
    std::cout << std::endl;
    return 0;
  } catch (const std::invalid_argument& e) {
    std::cerr << "quatfeat-numeric-edges: " << e.what() << "\n";
    return quatfeat::apps::kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "quatfeat-numeric-edges: " << e.what() << "\n";
    return 1;
  }
}
