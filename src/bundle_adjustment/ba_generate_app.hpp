// quatfeat-ba-generate as a library: hard synthetic bundle-adjustment problems
// (bundle_adjustment/stress_problem.hpp) written as BAL files for quatfeat-ba-benchmark and
// quatfeat-bundle-adjust. apps/ba_generate's main() runs it (the conventions are in
// common/cli.hpp).
#pragma once

#include <iosfwd>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bundle_adjustment/stress_problem.hpp"

namespace quatfeat::apps::ba_generate {

inline constexpr const char* kName = "quatfeat-ba-generate";

/// Every flag's value; the defaults are the flags' defaults.
struct Options {
  bundle_adjustment::StressOptions generator;
  std::string output;
  std::string truth;
  std::string json;
  bool quiet = false;
};

/// Parses the flags (args without the program name) into *options and checks them, the
/// folders of the output paths included. std::nullopt: go on; otherwise the exit code (0
/// after --help, 2 after a bad flag or path, the message on err).
std::optional<int> parse(const std::vector<std::string>& args, Options* options,
                         std::ostream& out = std::cout, std::ostream& err = std::cerr);

/// Makes the problem, writes --output (and --truth, --json) and prints what it made to out.
/// *report (when given) receives the document --json writes. Returns the exit code.
int run(const Options& options, std::ostream& out = std::cout, nlohmann::json* report = nullptr,
        std::ostream& err = std::cerr);

}  // namespace quatfeat::apps::ba_generate
