#include "vio/sim_check.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace quatfeat::vio {

namespace {
std::string format(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}
}  // namespace

void failConfig(const std::string& name, const std::string& message) {
  throw std::invalid_argument("quatfeat::vio simulator: " + name + " " + message);
}

void requirePositive(const std::string& name, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    failConfig(name, "must be finite and > 0 (got " + format(value) + ")");
  }
}

void requireNonNegative(const std::string& name, double value) {
  if (!(std::isfinite(value) && value >= 0.0)) {
    failConfig(name, "must be finite and >= 0 (got " + format(value) + ")");
  }
}

void requireOpenRange(const std::string& name, double value, double lo, double hi) {
  if (!(std::isfinite(value) && value > lo && value < hi)) {
    failConfig(name,
               "must be in (" + format(lo) + ", " + format(hi) + ") (got " + format(value) + ")");
  }
}

void requireClosedRange(const std::string& name, double value, double lo, double hi) {
  if (!(std::isfinite(value) && value >= lo && value <= hi)) {
    failConfig(name,
               "must be in [" + format(lo) + ", " + format(hi) + "] (got " + format(value) + ")");
  }
}

}  // namespace quatfeat::vio
