// quatfeat-ba-benchmark as a library: how often each point parameterization converges to
// the best physically valid optimum of real bundle adjustment problems, from their own
// start and from seeded depth perturbations. apps/ba_benchmark's main() runs it (the
// conventions are in common/cli.hpp).
#pragma once

#include <iosfwd>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bundle_adjustment/benchmark.hpp"

namespace quatfeat::apps::ba_benchmark {

inline constexpr const char* kName = "quatfeat-ba-benchmark";

/// The benchmark options the flags set (typed, parsed by parse()), and the app's own flags.
struct Options {
  struct Flags {
    std::vector<std::string> bal;
    /// The true cameras of each --bal problem, in the same order (quatfeat-ba-generate's
    /// --truth files); empty: none.
    std::vector<std::string> truth;
    std::string json;
    std::string csv;
    std::string plot;
    bool quiet = false;
    /// > 0: also the cost of one iteration, every model at this many iterations of full
    /// bundle adjustment (measureIterationCost), `iteration_repetitions` times each.
    int iteration_cost = 0;
    int iteration_repetitions = 3;
  } flags;
  bundle_adjustment::BenchmarkOptions benchmark;
};

/// Parses the flags (args without the program name) into *options and checks them (the
/// output folders must exist). std::nullopt: go on; otherwise the exit code.
std::optional<int> parse(const std::vector<std::string>& args, Options* options,
                         std::ostream& out = std::cout, std::ostream& err = std::cerr);

/// Reads the problems, runs the benchmark, prints the table to out and writes the files
/// the flags ask for; *report (when given) receives the --json document. Returns the exit
/// code.
int run(const Options& options, std::ostream& out = std::cout, nlohmann::json* report = nullptr,
        std::ostream& err = std::cerr);

}  // namespace quatfeat::apps::ba_benchmark
