// Shared command-line conventions of the quatfeat apps (CLI11 underneath).
//
// Every app is a module in src/ with the same three parts, so that its main() is one call
// and the Python package and the fuzzers drive exactly the code the executable runs:
//   struct Options;                                     // every flag's value
//   std::optional<int> parse(args, Options*, out, err); // flags -> Options, or an exit code
//   int run(const Options&, out, report, err);          // the work; exit code, JSON report
//
// Exit codes, the same in every app: 0 success; 1 failure (a solve, an output file or a
// plot that could not be made); 2 bad input (a flag out of range, a malformed or
// unreadable input file), with one message naming the flag or file.
#pragma once

#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace quatfeat::apps {

inline constexpr int kExitSuccess = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitBadInput = 2;

/// argv[1..argc-1] as strings.
std::vector<std::string> arguments(int argc, char** argv);

/// Parses args (without the program name) into app. Returns std::nullopt when the program
/// should go on; otherwise the exit code: 0 after --help (the help went to out), or
/// kExitBadInput after "<app name>: <message>" and a hint went to err. Never throws for
/// bad flags.
std::optional<int> parseArguments(CLI::App& app, const std::vector<std::string>& args,
                                  std::ostream& out, std::ostream& err);

/// A CLI11 check that a number is finite and in [lo, hi] (CLI::Range lets nan through).
CLI::Validator finiteRange(double lo, double hi);

/// The exit code of an exception that ended a run: kExitBadInput for
/// std::invalid_argument (and the input-file errors derived from it), kExitFailure
/// otherwise; "<name>: <what>" goes to err.
int reportError(const std::string& name, const std::exception& e, std::ostream& err);

}  // namespace quatfeat::apps
