#include "common/output.hpp"

#include <filesystem>
#include <stdexcept>
#include <system_error>

namespace quatfeat::output {

std::ofstream openForWriting(const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  return out;
}

void finishWriting(std::ofstream& out, const std::string& path) {
  out.close();
  if (!out) throw std::runtime_error("error while writing " + path);
}

void writeJson(const nlohmann::json& json, const std::string& path) {
  std::ofstream out = openForWriting(path);
  out << json.dump(2) << "\n";
  finishWriting(out, path);
}

void makeDirectories(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) throw std::runtime_error("cannot create directory " + path + ": " + ec.message());
}

}  // namespace quatfeat::output
