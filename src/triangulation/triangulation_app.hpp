// quatfeat-triangulation as a library: the paper's Test 1 (two-view triangulation, section
// IV-A) and the depth/noise sweep. apps/triangulation's main() and the Python package's
// triangulation_experiment() both run it (the conventions are in common/cli.hpp).
#pragma once

#include <iosfwd>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "triangulation/experiment.hpp"
#include "triangulation/sweep.hpp"

namespace quatfeat::apps::triangulation {

inline constexpr const char* kName = "quatfeat-triangulation";

/// Every flag's value; the defaults are the flags' defaults.
struct Options {
  quatfeat::triangulation::Test1Config config;
  std::vector<std::string> parameterizations;  // names; parse() fills config's list
  std::string json_path = "triangulation.json";
  std::string csv_dir = "triangulation_csv";
  bool plot = false;
  bool quiet = false;
  bool run_sweep = false;
  quatfeat::triangulation::SweepConfig sweep;
  long sweep_trials = 200;
  std::string sweep_json = "triangulation_sweep.json";
};

/// Parses the flags (args without the program name) into *options. std::nullopt: go on;
/// otherwise the exit code (0 after --help, 2 after a bad flag, the message on err).
std::optional<int> parse(const std::vector<std::string>& args, Options* options,
                         std::ostream& out = std::cout, std::ostream& err = std::cerr);

/// Runs Test 1 (and the sweep with --sweep), prints the tables to out and writes the JSON,
/// CSV and plots. *report (when given) receives the Test 1 JSON document, with the sweep's
/// under "sweep" when it ran. Returns the exit code.
int run(const Options& options, std::ostream& out = std::cout, nlohmann::json* report = nullptr,
        std::ostream& err = std::cerr);

}  // namespace quatfeat::apps::triangulation
