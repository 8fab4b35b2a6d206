// quatfeat-observability as a library: the local observability matrix of each VIO filter
// and linearization along a simulated flight, its rank and nullspace against the four
// unobservable directions, and the yaw and position sigmas over time
// (docs/observability.md). apps/observability's main() runs it (conventions in
// common/cli.hpp).
#pragma once

#include <cstdint>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "vio/ekf.hpp"
#include "vio/simulator.hpp"

namespace quatfeat::apps::observability {

inline constexpr const char* kName = "quatfeat-observability";

struct Options {
  /// The flight: --seed and --duration (default 30 s), one run.
  quatfeat::vio::SimConfig sim = [] {
    quatfeat::vio::SimConfig c;
    c.duration = 30.0;
    c.runs = 1;
    return c;
  }();
  quatfeat::vio::EkfConfig ekf;
  std::vector<std::string> filters = quatfeat::vio::filterNames();
  /// EkfConfig::observability_constrained of each run, named by kLinearizationNames.
  std::vector<bool> linearizations = {true, false};
  int window = 20;           ///< images per window
  double threshold = 1e-12;  ///< relative singular-value threshold of the rank
  std::string json_path;
  std::string csv_path;
  std::string plot_path;
  bool quiet = false;
};

/// Flags (without the program name) into *options. std::nullopt: go on; otherwise the exit
/// code (0 after --help, 2 after a bad flag, with a message on err).
std::optional<int> parse(const std::vector<std::string>& args, Options* options,
                         std::ostream& out = std::cout, std::ostream& err = std::cerr);

/// Simulates the flight, runs every filter x linearization with the observer, prints the
/// table and writes the JSON, CSV and plot asked for. *report receives the JSON.
int run(const Options& options, std::ostream& out = std::cout, nlohmann::json* report = nullptr,
        std::ostream& err = std::cerr);

}  // namespace quatfeat::apps::observability
