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

#include <array>
#include <cstddef>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/names.hpp"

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

/// A flag whose value is one of `names` (an enum's name list, common/names.hpp), stored into
/// *value by `parse` once CLI11 has checked it (so an unknown name is exit 2 with the allowed
/// names listed); --help shows the current value, by `name`.
template <typename E>
CLI::Option* addChoice(CLI::App& app, const std::string& flag, E* value,
                       const std::vector<std::string>& names, E (*parse)(const std::string&),
                       const char* (*name)(E), const std::string& help) {
  return app
      .add_option_function<std::string>(
          flag, [value, parse](const std::string& given) { *value = parse(given); }, help)
      ->check(CLI::IsMember(names))
      ->default_str(name(*value));
}

/// The list form of addChoice: one or more names, stored in the order given.
template <typename E>
CLI::Option* addChoices(CLI::App& app, const std::string& flag, std::vector<E>* values,
                        const std::vector<std::string>& names, E (*parse)(const std::string&),
                        const char* (*name)(E), const std::string& help) {
  std::string shown;
  for (const E v : *values) shown += (shown.empty() ? "" : " ") + std::string(name(v));
  return app
      .add_option_function<std::vector<std::string>>(
          flag,
          [values, parse](const std::vector<std::string>& given) {
            values->clear();
            for (const std::string& g : given) values->push_back(parse(g));
          },
          help)
      ->check(CLI::IsMember(names))
      ->default_str(shown);
}

/// The check of a flag naming a file the app writes: the file's folder exists and the path
/// is not a folder, so that a mistyped path is exit 2 from parse(), before any work
/// ("<flag>: the folder <dir> does not exist", "<flag>: <path> is a folder"). Whether the file
/// can really be written is found when it is written (exit 1).
CLI::Validator outputFile();

/// What outputFile() refuses in path ("the folder <dir> does not exist", "<path> is a
/// folder"), or "" when it passes: for an app whose output file may also go into a folder
/// that another of its flags makes, and which therefore checks it after parsing.
std::string outputFileProblem(const std::string& path);

/// The check of a flag naming a folder the app creates (with its parents) and writes into:
/// the path is not an existing file ("<flag>: <path> is a file, not a folder").
CLI::Validator outputFolder();

/// addChoice for a value whose names are one table of common/names.hpp (an enum, or a bool
/// with a name for each side): the flag stores the named value, lists the table's names as
/// the allowed ones, and --help shows the current value's name.
template <typename E, std::size_t N>
CLI::Option* addChoice(CLI::App& app, const std::string& flag, E* value,
                       const std::array<EnumName<E>, N>& table, const std::string& help) {
  return app
      .add_option_function<std::string>(
          flag,
          [value, &table, flag](const std::string& given) {
            *value = valueNamed(table, given, flag.c_str());
          },
          help)
      ->check(CLI::IsMember(namesOf(table)))
      ->default_str(nameOf(table, *value));
}

/// The list form of the table addChoice: one or more names, stored in the order given.
template <typename E, std::size_t N>
CLI::Option* addChoices(CLI::App& app, const std::string& flag, std::vector<E>* values,
                        const std::array<EnumName<E>, N>& table, const std::string& help) {
  std::string shown;
  for (const E v : *values) shown += (shown.empty() ? "" : " ") + std::string(nameOf(table, v));
  return app
      .add_option_function<std::vector<std::string>>(
          flag,
          [values, &table, flag](const std::vector<std::string>& given) {
            values->clear();
            for (const std::string& g : given)
              values->push_back(valueNamed(table, g, flag.c_str()));
          },
          help)
      ->check(CLI::IsMember(namesOf(table)))
      ->default_str(shown);
}

/// A flag taking "on" or "off", stored into *value; --help shows the current value.
CLI::Option* addOnOff(CLI::App& app, const std::string& flag, bool* value, const std::string& help);

/// The exit code of an exception that ended a run: kExitBadInput for
/// std::invalid_argument (and the input-file errors derived from it), kExitFailure
/// otherwise; "<name>: <what>" goes to err.
int reportError(const std::string& name, const std::exception& e, std::ostream& err);

}  // namespace quatfeat::apps
