// Shared command-line conventions of the quatfeat apps (CLI11 underneath):
// bad flags and out-of-range values print one clear message and exit with code 2.
#pragma once

#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

namespace quatfeat::apps {

/// Exit code for bad input (flags, files).
inline constexpr int kExitBadInput = 2;

/// Parses argv with app. On --help returns 0 through *exit_code; on an error prints
/// "<app name>: <message>" and a hint to stderr and sets *exit_code to kExitBadInput.
/// Returns true when the program should go on.
bool parseCommandLine(CLI::App& app, int argc, char** argv, int* exit_code);

/// Writes json (pretty, 2 spaces) to path. Throws std::runtime_error naming the path when
/// the file cannot be written.
void writeJson(const nlohmann::json& json, const std::string& path);

/// Creates the directory (and parents); throws std::runtime_error naming it on failure.
void makeDirectories(const std::string& path);

}  // namespace quatfeat::apps
