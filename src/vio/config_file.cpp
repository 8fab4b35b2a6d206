#include "vio/config_file.hpp"

#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace quatfeat::vio {

std::vector<std::string> configFileArguments(const std::string& json_text,
                                             const std::string& name) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for 1e999
    throw ConfigFileError(name + ": malformed JSON: " + e.what());
  }
  if (!j.is_object()) {
    throw ConfigFileError(name + ": the config must be a JSON object of flag: value");
  }
  std::vector<std::string> args;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string flag = "--" + it.key();
    if (it.key() == "config") {
      throw ConfigFileError(name + ": a config file cannot name another config");
    }
    const nlohmann::json& v = it.value();
    if (v.is_boolean()) {
      if (v.get<bool>()) args.push_back(flag);
    } else if (v.is_array()) {
      args.push_back(flag);
      for (const auto& e : v) args.push_back(e.is_string() ? e.get<std::string>() : e.dump());
    } else if (v.is_string()) {
      args.push_back(flag + "=" + v.get<std::string>());
    } else if (v.is_number()) {
      args.push_back(flag + "=" + v.dump());
    } else {
      throw ConfigFileError(name + ": value of '" + it.key() +
                            "' must be a number, string, boolean or array");
    }
  }
  return args;
}

std::vector<std::string> expandConfigFile(const std::vector<std::string>& args) {
  std::string path;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--config" && i + 1 < args.size()) path = args[i + 1];
    if (a.rfind("--config=", 0) == 0) path = a.substr(9);
  }
  if (path.empty()) return args;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigFileError("cannot read config file " + path);
  std::ostringstream text;
  text << in.rdbuf();
  const std::vector<std::string> extra = configFileArguments(text.str(), path);
  std::vector<std::string> expanded = args;
  expanded.insert(expanded.begin(), extra.begin(), extra.end());
  return expanded;
}

}  // namespace quatfeat::vio
