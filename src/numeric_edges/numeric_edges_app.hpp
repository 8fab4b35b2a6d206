// quatfeat-numeric-edges as a library: the accuracy of the feature quaternion's operations
// in float and double at their numeric edges (docs/numeric_edges.md). apps/numeric_edges'
// main() runs it (the conventions are in common/cli.hpp).
#pragma once

#include <iosfwd>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "numeric_edges/edges_report.hpp"

namespace quatfeat::apps::numeric_edges {

inline constexpr const char* kName = "quatfeat-numeric-edges";

/// Every flag's value; the defaults are the flags' defaults.
struct Options {
  quatfeat::numeric_edges::EdgesConfig config;
  std::string json_path = "numeric_edges.json";
  std::string markdown_path;
  bool quiet = false;
};

/// Parses the flags (args without the program name) into *options. std::nullopt: go on;
/// otherwise the exit code (0 after --help, 2 after a bad flag, the message on err).
std::optional<int> parse(const std::vector<std::string>& args, Options* options,
                         std::ostream& out = std::cout, std::ostream& err = std::cerr);

/// Measures every edge, prints the table to out, writes the JSON and (with --markdown) the
/// Markdown tables. *report (when given) receives the JSON document. Returns the exit code.
int run(const Options& options, std::ostream& out = std::cout, nlohmann::json* report = nullptr,
        std::ostream& err = std::cerr);

}  // namespace quatfeat::apps::numeric_edges
