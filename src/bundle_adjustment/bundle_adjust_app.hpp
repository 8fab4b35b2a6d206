// quatfeat-bundle-adjust as a library: bundle adjustment of a BAL problem, a COLMAP model (or
// a synthetic problem) with the points as Cartesian, inverse-depth, feature-quaternion or
// SphereManifold<4> parameters. apps/bundle_adjust's main() and the Python package's
// bundle_adjust() both run it (the conventions are in common/cli.hpp).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bundle_adjustment/bundle_adjuster.hpp"

namespace quatfeat::apps::bundle_adjust {

inline constexpr const char* kName = "quatfeat-bundle-adjust";

/// Every flag's value; the defaults are the flags' defaults.
struct Options {
  std::string bal;
  std::string colmap;  // a COLMAP sparse model folder (text or binary) instead of --bal
  std::string output;  // with --colmap: the folder the adjusted model is written to
  bool overwrite = false;
  bool refine_intrinsics = false;
  /// The solve (points, Jacobians, cheirality, structure-first, keep-in-front,
  /// hold-at-infinity, fix-cameras, structure solver, iterations, threads, linear solver,
  /// loss, verbose), typed; the flags' defaults are SolveOptions'.
  bundle_adjustment::SolveOptions solve;
  std::optional<double> perturb_depth;
  std::uint32_t seed = 1;
  std::string json;
  std::string csv;
  std::string points_csv;
  std::string output_bal;  // the adjusted problem as a BAL file (any input)
  std::string truth;       // with --bal: a BAL file of the true cameras (scored against)
  std::string plot;
  bool compare_unperturbed = false;
  int synthetic_cameras = 8;
  int synthetic_points = 300;
  double noise = 0.5;
  bool quiet = false;
};

/// Parses the flags (args without the program name) into *options. std::nullopt: go on;
/// otherwise the exit code (0 after --help, 2 after a bad flag, the message on err).
std::optional<int> parse(const std::vector<std::string>& args, Options* options,
                         std::ostream& out = std::cout, std::ostream& err = std::cerr);

/// Reads (or makes) the problem, solves it, prints the table to out and writes the files
/// the flags ask for. *report (when given) receives the document --json writes. Returns
/// the exit code.
int run(const Options& options, std::ostream& out = std::cout, nlohmann::json* report = nullptr,
        std::ostream& err = std::cerr);

}  // namespace quatfeat::apps::bundle_adjust
