// The question the paper leaves open at the end of section IV-A: over which depth/baseline
// ratios and noise levels does each parameterization still converge, and stay consistent?
#pragma once

#include <vector>

#include "triangulation/experiment.hpp"

namespace quatfeat::triangulation {

struct SweepConfig {
  /// Everything but depths and noise (baseline, trials, lambda, iterations, init factor,
  /// seed, threads, parameterizations, thresholds) comes from here.
  Test1Config base;
  /// Depth/baseline ratios: depth = ratio * base.baseline. Default: half decades 1 .. 1e6.
  std::vector<double> ratios{1,   3.16227766016838, 10,  31.6227766016838, 100, 316.227766016838,
                             1e3, 3162.27766016838, 1e4, 31622.7766016838, 1e5, 316227.766016838,
                             1e6};
  std::vector<double> noises{1e-5, 1e-4, 1e-3, 1e-2, 1e-1};
  /// A cell "converges" when at least this fraction of its trials converged.
  double min_converged_fraction = 0.95;
};

/// Throws std::invalid_argument naming the field when a value is out of range.
void validate(const SweepConfig& config);

/// One (noise, ratio, parameterization) cell, without the per-trial records.
struct SweepCell {
  double noise = 0;
  double ratio = 0;
  Parameterization parameterization = Parameterization::kQuaternion;
  long trials = 0;
  double converged_fraction = 0;
  double anees = 0;
  AneesBand anees_band;
  bool converges = false;             ///< converged_fraction >= min_converged_fraction
  bool consistent = false;            ///< ANEES inside its band
  double anees_cartesian = 0;         ///< CellResult::anees_cartesian
  bool consistent_cartesian = false;  ///< ... inside its band
  double median_rel_depth_error = 0;
};

/// Where along the ratio grid one test fails, for one (parameterization, noise).
struct SweepFailures {
  double first_ratio = 0;  ///< the smallest failing ratio (NaN: none fails)
  /// The smallest ratio from which on every larger grid ratio fails too (NaN: the largest
  /// ratio passes). With 95% bands about 1 cell in 20 fails the consistency test by chance,
  /// so this "failing tail" is the robust boundary and first_ratio can be a fluke.
  double tail_from_ratio = 0;
  int count = 0;  ///< failing ratios in all
};

/// The boundaries of one (parameterization, noise) row of the grid.
struct SweepBoundary {
  Parameterization parameterization = Parameterization::kQuaternion;
  double noise = 0;
  SweepFailures nonconverging;           ///< SweepCell::converges is false
  SweepFailures inconsistent;            ///< native ANEES outside its band
  SweepFailures cartesian_inconsistent;  ///< Cartesian-converted ANEES outside its band
};

struct SweepResult {
  SweepConfig config;
  std::vector<SweepCell> cells;  ///< noise-major, then ratio, then parameterization
  std::vector<SweepBoundary> boundaries;
  double seconds = 0;
};

/// Runs Test 1 at every (noise, ratio) of the grid. Seeding as runTest1: the ratio index
/// plays the depth index, so every noise level sees the same underlying random numbers.
SweepResult runSweep(const SweepConfig& config);

}  // namespace quatfeat::triangulation
