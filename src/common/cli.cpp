#include "common/cli.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <system_error>

namespace quatfeat::apps {

std::vector<std::string> arguments(int argc, char** argv) {
  std::vector<std::string> args;
  for (int i = 1; i < argc; ++i) args.emplace_back(argv[i]);
  return args;
}

std::optional<int> parseArguments(CLI::App& app, const std::vector<std::string>& args,
                                  std::ostream& out, std::ostream& err) {
  // CLI11 takes a vector in reverse order (it pops from the back).
  std::vector<std::string> reversed(args.rbegin(), args.rend());
  try {
    app.parse(reversed);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e, out, err);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e, out, err);
  } catch (const CLI::ParseError& e) {
    err << app.get_name() << ": " << e.what() << "\n"
        << "Run '" << app.get_name() << " --help' for the flags and their ranges.\n";
    return kExitBadInput;
  }
  return std::nullopt;
}

CLI::Validator finiteRange(double lo, double hi) {
  std::ostringstream range;
  range << "[" << lo << ", " << hi << "]";
  return {[lo, hi, bounds = range.str()](std::string& value) -> std::string {
            char* end = nullptr;
            const double v = std::strtod(value.c_str(), &end);
            if (end == value.c_str() || *end != '\0' || !std::isfinite(v) || v < lo || v > hi) {
              return "Value " + value + " is not a finite number in " + bounds;
            }
            return "";
          },
          "in " + range.str()};
}

std::string outputFileProblem(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path dir = fs::path(path).parent_path();
  if (!dir.empty() && !fs::is_directory(dir, ec)) {
    return "the folder " + dir.string() + " does not exist";
  }
  if (fs::is_directory(path, ec)) return path + " is a folder";
  return "";
}

CLI::Validator outputFile() {
  return {[](std::string& value) { return outputFileProblem(value); },
          "FILE in an existing folder"};
}

CLI::Validator outputFolder() {
  return {[](std::string& value) -> std::string {
            namespace fs = std::filesystem;
            std::error_code ec;
            if (fs::exists(value, ec) && !fs::is_directory(value, ec)) {
              return value + " is a file, not a folder";
            }
            return "";
          },
          "FOLDER"};
}

CLI::Option* addOnOff(CLI::App& app, const std::string& flag, bool* value,
                      const std::string& help) {
  return app
      .add_option_function<std::string>(
          flag, [value](const std::string& given) { *value = given == "on"; }, help)
      ->check(CLI::IsMember({"on", "off"}))
      ->default_str(*value ? "on" : "off");
}

int reportError(const std::string& name, const std::exception& e, std::ostream& err) {
  err << name << ": " << e.what() << "\n";
  return dynamic_cast<const std::invalid_argument*>(&e) != nullptr ? kExitBadInput : kExitFailure;
}

}  // namespace quatfeat::apps
