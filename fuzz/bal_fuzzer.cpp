// quatfeat-fuzz-bal: the BAL reader on arbitrary bytes, as plain text and as bzip2 data.
// Only BalParseError may escape; a problem that parses satisfies what parseBal checks.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "bundle_adjustment/bal_problem.hpp"
#include "fuzz_check.hpp"

namespace {

namespace ba = quatfeat::bundle_adjustment;
using quatfeat::fuzz::require;

// Decompressed text beyond this is an error here: a small bzip2 input can stand for
// gigabytes, which is not what this target looks for.
constexpr std::size_t kMaxText = std::size_t{64} << 20;

void checkParsed(const ba::BalProblem& p) {
  require(p.numCameras() >= 1 && p.numPoints() >= 1 && p.numObservations() >= 1,
          "a parsed problem has cameras, points and observations");
  require(p.cameras.size() == static_cast<std::size_t>(p.numCameras()) * quatfeat::kBalCameraSize,
          "whole cameras");
  for (const auto& o : p.observations) {
    require(o.camera >= 0 && o.camera < p.numCameras(), "camera index in range");
    require(o.point >= 0 && o.point < p.numPoints(), "point index in range");
    require(std::isfinite(o.x) && std::isfinite(o.y), "finite observation");
  }
  for (double c : p.cameras) require(std::isfinite(c), "finite camera parameter");
  for (const auto& X : p.points) require(X.allFinite() && X(3) == 1.0, "finite point, w = 1");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    checkParsed(ba::parseBal(bytes, "fuzz.txt"));
  } catch (const ba::BalParseError&) {
  }
  try {
    checkParsed(ba::parseBalBz2(bytes, "fuzz.txt.bz2", kMaxText));
  } catch (const ba::BalParseError&) {
  }
  return 0;
}
