#include "triangulation/sweep.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "common/progress.hpp"

namespace quatfeat::triangulation {
namespace {

// Scans the grid ratios upward for one test (passes(ri) true when cell ri passes it).
template <typename Passes>
SweepFailures failures(std::size_t n, Passes passes, const std::vector<double>& ratios) {
  const double kNaN = std::numeric_limits<double>::quiet_NaN();
  SweepFailures f;
  f.first_ratio = kNaN;
  f.tail_from_ratio = kNaN;
  for (std::size_t ri = 0; ri < n; ++ri) {
    if (passes(ri)) continue;
    if (f.count++ == 0) f.first_ratio = ratios[ri];
  }
  for (std::size_t ri = n; ri > 0 && !passes(ri - 1); --ri) f.tail_from_ratio = ratios[ri - 1];
  return f;
}

}  // namespace

void validate(const SweepConfig& c) {
  auto require = [](bool ok, const char* what) {
    if (!ok)
      throw std::invalid_argument(std::string("quatfeat::triangulation::SweepConfig: ") + what);
  };
  require(!c.ratios.empty(), "need at least one ratio");
  for (double r : c.ratios) require(std::isfinite(r) && r > 0, "ratios must be finite and > 0");
  require(!c.noises.empty(), "need at least one noise level");
  for (double s : c.noises)
    require(std::isfinite(s) && s > 0, "noise levels must be finite and > 0");
  require(c.min_converged_fraction > 0 && c.min_converged_fraction <= 1,
          "min_converged_fraction must be in (0, 1]");
  validate(c.base);
}

SweepResult runSweep(const SweepConfig& config) {
  validate(config);
  SweepResult result;
  result.config = config;
  apps::Progress progress("sweep", config.noises.size(), config.base.progress);
  for (double noise : config.noises) {
    Test1Config c = config.base;
    c.noise = noise;
    c.progress = false;
    c.depths.clear();
    for (double r : config.ratios) c.depths.push_back(r * c.baseline);
    const Test1Result run = runTest1(c);
    result.seconds += run.seconds;
    const std::size_t first_cell = result.cells.size();
    for (std::size_t i = 0; i < run.cells.size(); ++i) {
      const CellResult& in = run.cells[i];
      SweepCell out;
      out.noise = noise;
      out.ratio = config.ratios[i / c.parameterizations.size()];
      out.parameterization = in.parameterization;
      out.trials = in.trials;
      out.converged_fraction = in.converged_fraction;
      out.anees = in.anees;
      out.anees_band = in.anees_band;
      out.converges = in.converged_fraction >= config.min_converged_fraction;
      out.consistent = in.anees_inside;
      out.anees_cartesian = in.anees_cartesian;
      out.consistent_cartesian = in.anees_cartesian_inside;
      out.median_rel_depth_error = in.median_rel_depth_error;
      result.cells.push_back(out);
    }
    for (std::size_t pi = 0; pi < c.parameterizations.size(); ++pi) {
      const auto at = [&](std::size_t ri) -> const SweepCell& {
        return result.cells[first_cell + ri * c.parameterizations.size() + pi];
      };
      const std::size_t n = config.ratios.size();
      SweepBoundary b;
      b.parameterization = c.parameterizations[pi];
      b.noise = noise;
      b.nonconverging = failures(
          n, [&](std::size_t ri) { return at(ri).converges; }, config.ratios);
      b.inconsistent = failures(
          n, [&](std::size_t ri) { return at(ri).consistent; }, config.ratios);
      b.cartesian_inconsistent = failures(
          n, [&](std::size_t ri) { return at(ri).consistent_cartesian; }, config.ratios);
      result.boundaries.push_back(b);
    }
    progress.advance();
  }
  progress.finish();
  return result;
}

}  // namespace quatfeat::triangulation
