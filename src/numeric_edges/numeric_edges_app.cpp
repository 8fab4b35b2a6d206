#include "numeric_edges/numeric_edges_app.hpp"

#include <exception>
#include <ostream>

#include <CLI/CLI.hpp>

#include "common/cli.hpp"
#include "common/output.hpp"

namespace quatfeat::apps::numeric_edges {

std::optional<int> parse(const std::vector<std::string>& args, Options* o, std::ostream& out,
                         std::ostream& err) {
  CLI::App app{
      "Measures boxplus/boxminus, point(), bearing()/inverseDepth(), the transform Jacobians, the "
      "projection and the Ceres manifold in float and double at depths 1e-30, 1e-6 ... 1e12, 1e39, "
      "at "
      "infinity, near the principal plane, for steps near pi and for tiny steps; prints the "
      "worst error per cell and whether float is usable (docs/numeric_edges.md).",
      kName};
  app.add_option("--samples", o->config.samples, "random samples per cell")
      ->check(CLI::Range(1L, 1000000L))
      ->capture_default_str();
  app.add_option("--seed", o->config.seed, "random seed")->capture_default_str();
  app.add_option("--threshold", o->config.threshold, "float is usable below this worst error")
      ->check(CLI::Range(1e-12, 1.0))
      ->capture_default_str();
  app.add_option("--json", o->json_path, "where to write the results JSON")
      ->check(outputFile())
      ->capture_default_str();
  app.add_option("--markdown", o->markdown_path,
                 "also write the Markdown tables: between the numeric-edges markers of an "
                 "existing file (the rest is kept), else as the whole file")
      ->check(outputFile());
  app.add_flag("--quiet", o->quiet, "no progress line on stderr");

  if (const std::optional<int> code = parseArguments(app, args, out, err)) return code;
  o->config.progress = !o->quiet;
  return std::nullopt;
}

int run(const Options& o, std::ostream& out, nlohmann::json* report, std::ostream& err) {
  namespace edges = quatfeat::numeric_edges;
  try {
    const edges::EdgesReport r = edges::runEdges(o.config);
    edges::printTable(out, r);
    const nlohmann::json j = edges::toJson(r);
    if (report != nullptr) *report = j;
    output::writeJson(j, o.json_path);
    out << "wrote " << o.json_path;
    if (!o.markdown_path.empty()) {
      edges::writeMarkdown(r, o.markdown_path);
      out << ", " << o.markdown_path;
    }
    out << std::endl;
    return kExitSuccess;
  } catch (const std::exception& e) {
    return reportError(kName, e, err);
  }
}

}  // namespace quatfeat::apps::numeric_edges
