#include "common/cli.hpp"

#include <filesystem>
#include <fstream>
#include <iostream>
#include <stdexcept>

namespace quatfeat::apps {

bool parseCommandLine(CLI::App& app, int argc, char** argv, int* exit_code) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    *exit_code = app.exit(e);
    return false;
  } catch (const CLI::CallForAllHelp& e) {
    *exit_code = app.exit(e);
    return false;
  } catch (const CLI::ParseError& e) {
    std::cerr << app.get_name() << ": " << e.what() << "\n"
              << "Run '" << app.get_name() << " --help' for the flags and their ranges.\n";
    *exit_code = kExitBadInput;
    return false;
  }
  return true;
}

void writeJson(const nlohmann::json& json, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  out << json.dump(2) << "\n";
  if (!out) throw std::runtime_error("error while writing " + path);
}

void makeDirectories(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) throw std::runtime_error("cannot create directory " + path + ": " + ec.message());
}

}  // namespace quatfeat::apps
