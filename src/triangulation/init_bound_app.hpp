// quatfeat-init-bound as a library: the paper's Test 2 (section IV-B), the error of a
// feature quaternion initialized at infinity along its first bearing. apps/init_bound's
// main() and the Python package's init_bound() both run it (conventions: common/cli.hpp).
#pragma once

#include <iosfwd>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "triangulation/init_bound.hpp"

namespace quatfeat::apps::init_bound {

inline constexpr const char* kName = "quatfeat-init-bound";

/// Every flag's value; the defaults are the flags' defaults.
struct Options {
  quatfeat::triangulation::InitBoundConfig config;
  std::string json_path = "init_bound.json";
  std::string csv_path = "init_bound_samples.csv";
  bool plot = false;
  std::string plot_path = "fig5_init_bound.png";
  bool quiet = false;
};

/// Parses the flags (args without the program name) into *options. std::nullopt: go on;
/// otherwise the exit code (0 after --help, 2 after a bad flag, the message on err).
std::optional<int> parse(const std::vector<std::string>& args, Options* options,
                         std::ostream& out = std::cout, std::ostream& err = std::cerr);

/// Runs Test 2, prints the table to out, writes the JSON, the CSV and (with --plot) Fig. 5.
/// *report (when given) receives the JSON document. Returns the exit code.
int run(const Options& options, std::ostream& out = std::cout, nlohmann::json* report = nullptr,
        std::ostream& err = std::cerr);

}  // namespace quatfeat::apps::init_bound
