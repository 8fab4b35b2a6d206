// The registry of the apps: one entry per app module of src/ (common/cli.hpp has their
// contract), so that the executables' mains, the Python package and the CLI fuzzer read one
// list instead of naming the apps by hand. The list is in registry.cpp; adding an app is one
// entry there (and its apps/<name>/ folder with a one-line main()).
#pragma once

#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace quatfeat::apps {

/// Where an app call stopped: in parse() (--help, a bad flag) or after run().
enum class Stage { kParse, kRun };

/// One app. `parse` checks the flags only (the module's parse(), never its run()): std::nullopt
/// for "would go on", otherwise the exit code. `call` is what the executable does: parse(),
/// then run() when parse() said go on; it returns the exit code, fills *report (when given)
/// with the run's JSON report and *stage (when given) with where it stopped.
struct AppEntry {
  using Parse = std::optional<int> (*)(const std::vector<std::string>& args, std::ostream& out,
                                       std::ostream& err);
  using Call = int (*)(const std::vector<std::string>& args, std::ostream& out, std::ostream& err,
                       nlohmann::json* report, Stage* stage);

  const char* name;        // the Python package's and the registry's name, e.g. "bundle_adjust"
  const char* executable;  // the executable apps/ builds, e.g. "quatfeat-bundle-adjust"
  const char* summary;     // one line
  Parse parse;
  Call call;
};

/// The entry of a module with the contract of common/cli.hpp: Options, parse and run.
template <typename Options,
          std::optional<int> (*ParseFn)(const std::vector<std::string>&, Options*, std::ostream&,
                                        std::ostream&),
          int (*RunFn)(const Options&, std::ostream&, nlohmann::json*, std::ostream&)>
AppEntry makeApp(const char* name, const char* executable, const char* summary) {
  const AppEntry::Parse parse = [](const std::vector<std::string>& args, std::ostream& out,
                                   std::ostream& err) {
    Options options;
    return ParseFn(args, &options, out, err);
  };
  const AppEntry::Call call = [](const std::vector<std::string>& args, std::ostream& out,
                                 std::ostream& err, nlohmann::json* report, Stage* stage) {
    Options options;
    if (const std::optional<int> code = ParseFn(args, &options, out, err)) {
      if (stage != nullptr) *stage = Stage::kParse;
      return *code;
    }
    if (stage != nullptr) *stage = Stage::kRun;
    return RunFn(options, out, report, err);
  };
  return AppEntry{name, executable, summary, parse, call};
}

/// Every app this build has (the bundle-adjustment ones only with Ceres), in a stable order.
const std::vector<AppEntry>& apps();

/// The entry named `name` (AppEntry::name), or nullptr.
const AppEntry* findApp(std::string_view name);

/// An executable's main(): runs the app named `name` with argv[1..] exactly as its module's
/// parse() and run() do, on std::cout and std::cerr; returns the exit code.
int runMain(std::string_view name, int argc, char** argv);

}  // namespace quatfeat::apps
