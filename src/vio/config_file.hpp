// The quatfeat-vio --config file: a JSON object of flag: value pairs turned into
// command-line arguments, so the app parses one argument list.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace quatfeat::vio {

/// An unreadable or malformed config file. what() names the file.
class ConfigFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The arguments a config file's JSON text stands for, keys in sorted order (a key given
/// twice: the last value): each key k (a flag name without "--") with value
/// - true: "--k"; false: nothing;
/// - a string s: "--k=s"; a number: "--k=<number as JSON>";
/// - an array: "--k" followed by one argument per element (strings as they are, anything
///   else as JSON).
/// Throws ConfigFileError "<name>: ..." for malformed JSON, a text that is not an object,
/// a key "config" (a config cannot name another) and any other value (null, object).
std::vector<std::string> configFileArguments(const std::string& json_text, const std::string& name);

/// The command-line arguments `args` (without the program name) with the arguments of
/// their --config FILE (or --config=FILE; the last one counts) inserted before them, so
/// that the command line wins (options take the last value). Without --config, args
/// unchanged. Throws ConfigFileError: "cannot read config file <path>" or
/// configFileArguments' errors.
std::vector<std::string> expandConfigFile(const std::vector<std::string>& args);

}  // namespace quatfeat::vio
