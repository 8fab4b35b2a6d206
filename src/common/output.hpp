// Writing the apps' results: numbers for JSON and CSV, tables, and files opened and closed
// with errors that name the path. Every app and report module writes through these.
#pragma once

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace quatfeat::output {

/// A JSON number, or null when not finite (JSON has no NaN or infinity).
inline nlohmann::json number(double x) {
  if (!std::isfinite(x)) return nullptr;
  return x;
}

inline nlohmann::json vector3(const Eigen::Vector3d& v) {
  return {number(v(0)), number(v(1)), number(v(2))};
}

/// A 3x3 matrix as a nested list of rows.
inline nlohmann::json matrix3(const Eigen::Matrix3d& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) rows.push_back(vector3(m.row(i).transpose()));
  return rows;
}

/// printf-style formatting into a std::string (tables read better this way).
/// The callers pass literals; clang's -Wformat-security cannot see that through the
/// template when there are no arguments.
template <typename... Args>
std::string format(const char* fmt, Args... args) {
  char buf[512];
#if defined(__clang__)
#pragma clang diagnostic push
#pragma clang diagnostic ignored "-Wformat-security"
#endif
  std::snprintf(buf, sizeof(buf), fmt, args...);
#if defined(__clang__)
#pragma clang diagnostic pop
#endif
  return buf;
}

/// Full precision; nan / inf / -inf spelled so that numpy reads them back.
inline std::string csvNumber(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  std::ostringstream os;
  os << std::setprecision(17) << x;
  return os.str();
}

/// Opens path for writing; throws std::runtime_error("cannot write <path>") on failure.
std::ofstream openForWriting(const std::string& path);

/// Closes out; throws std::runtime_error("error while writing <path>") when any write failed.
void finishWriting(std::ofstream& out, const std::string& path);

/// Writes json (pretty, 2 spaces) to path, with the errors of openForWriting/finishWriting.
void writeJson(const nlohmann::json& json, const std::string& path);

/// Creates the directory (and parents); throws std::runtime_error naming it on failure.
void makeDirectories(const std::string& path);

}  // namespace quatfeat::output
