// quatfeat-vio as a library: the paper's Test 3 (section IV-C), simulated quadcopter
// flights each run through the EKF variants. apps/vio's main() runs it (the conventions are
// in common/cli.hpp).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "vio/ekf.hpp"
#include "vio/simulator.hpp"

namespace quatfeat::apps::vio {

inline constexpr const char* kName = "quatfeat-vio";

/// Every flag's value; the defaults are the flags' defaults. Most flags set sim and ekf
/// directly; parse() turns the few kept apart (seed, runs, degrees, the cut-off) into them.
struct Options {
  quatfeat::vio::SimConfig sim;
  quatfeat::vio::EkfConfig ekf;
  std::vector<std::string> filters = quatfeat::vio::defaultFilterNames();
  double max_feature_depth = 0.0;  // --max-feature-depth; 0: not given (no cut-off)
  std::string json_path;
  std::string out_dir = "vio_out";
  std::string config_path;
  bool plot = false;
  bool zoh = false;
  bool quiet = false;
  double sigma_attitude0_deg = 0.0;  // parse() starts it at ekf's default
  std::uint64_t seed = quatfeat::vio::SimConfig().seed;
  int runs = quatfeat::vio::SimConfig().runs;
};

/// Parses the flags (args without the program name; --config FILE adds the file's flags
/// before them) into *options and validates the configuration. std::nullopt: go on;
/// otherwise the exit code (0 after --help, 2 after a bad flag or config, message on err).
std::optional<int> parse(const std::vector<std::string>& args, Options* options,
                         std::ostream& out = std::cout, std::ostream& err = std::cerr);

/// Simulates the flights, runs the filters, prints the tables to out and writes the JSON,
/// CSV, TUM trajectories and (with --plot) Fig. 6. *report (when given) receives the
/// summary JSON. Returns the exit code.
int run(const Options& options, std::ostream& out = std::cout, nlohmann::json* report = nullptr,
        std::ostream& err = std::cerr);

}  // namespace quatfeat::apps::vio
