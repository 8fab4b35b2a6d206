// Tables, JSON and CSV of Test 1 and of the sweep.
#pragma once

#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

#include "triangulation/experiment.hpp"
#include "triangulation/sweep.hpp"

namespace quatfeat::triangulation {

/// The readable table: one row per (depth, parameterization).
void printTable(std::ostream& os, const Test1Result& result);

/// {"config": {...}, "converge_threshold", "seconds",
///  "results": [{"depth", "parameterization", "trials", "converged_fraction", "anees",
///               "anees_bounds": [lo, hi], "median_rel_depth_error",
///               "rms_native_error": [3], "seconds", ...extra keys}, ...]}.
/// Non-finite numbers are written as null.
nlohmann::json toJson(const Test1Result& result);

/// Writes <dir>/trials.csv (one row per trial: native errors, 3-sigma bounds, covariance,
/// NEES, convergence) and <dir>/summary.csv (one row per cell). Creates dir.
/// Throws std::runtime_error naming the file on failure.
void writeCsv(const std::string& dir, const Test1Result& result);

void printTable(std::ostream& os, const SweepResult& result);
nlohmann::json toJson(const SweepResult& result);
/// Writes <dir>/sweep_cells.csv and <dir>/sweep_boundaries.csv. Creates dir.
void writeCsv(const std::string& dir, const SweepResult& result);

}  // namespace quatfeat::triangulation
