// Scoring the VIO filters against the simulator's truth: the run loop, errors, NEES and
// their chi^2 bands, summaries, CSV and TUM output (the paper's Test 3; docs/vio.md).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "vio/ekf.hpp"
#include "vio/sim_types.hpp"

namespace quatfeat::vio {

/// The two-sided `confidence` band of the ANEES of `runs` runs of a dof-dimensional error:
/// [chi2_{runs dof}((1 - c)/2), chi2_{runs dof}((1 + c)/2)] / runs.
Eigen::Vector2d aneesBounds(int runs, int dof, double confidence = 0.95);

// ---- one run of one filter ----

/// The filter's error at one image time (truth minus estimate, in the filter's error
/// state: theta with R_BG_true = so3Exp(-theta) R_BG_est, p in G).
struct EvalSample {
  double t = 0.0;
  Eigen::Vector3d p_err = Eigen::Vector3d::Zero();
  Eigen::Vector3d theta_err = Eigen::Vector3d::Zero();    // rad
  Eigen::Vector3d sigma_p = Eigen::Vector3d::Zero();      // 1 sigma per axis (m)
  Eigen::Vector3d sigma_theta = Eigen::Vector3d::Zero();  // rad
  double nees_p = 0.0;                                    // p_err^T P_pp^-1 p_err, 3 dof
  double nees_theta = 0.0;                                // 3 dof
  Eigen::Matrix3d R_GB_est = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_est = Eigen::Vector3d::Zero();
  int features = 0;  // tracked after the update
};

struct RunResult {
  std::string filter;
  std::vector<EvalSample> samples;  // one per camera frame
  double duration = 0.0;            // s of data
  double distance = 0.0;            // m flown (truth)
  double wall_seconds = 0.0;        // filter loop, steady_clock
  double cpu_seconds = 0.0;         // filter loop, process CPU time (std::clock)
  FilterStats stats;
};

/// Options of the run loop.
struct RunOptions {
  /// IMU samples are instantaneous (simulator.hpp); the step k -> k+1 uses their mean
  /// (trapezoid) when true, the sample at k (zero-order hold) when false.
  bool trapezoid = true;
  /// Seed of the initial-state error (drawn from the initial covariance; the same for
  /// every filter given the same seed).
  std::uint64_t init_seed = 1;
  /// When set, receives the filter's linearizations (VioFilter::setLinearizationObserver).
  LinearizationObserver* observer = nullptr;
  /// When set, called at every image after the filter's update and scoring, with the
  /// sample, the estimate and the IMU block of P at that time.
  std::function<void(const EvalSample&, const ImuState&, const Matrix15&)> on_frame;
};

/// The initial estimate: truth[0] with attitude, velocity and position errors drawn from
/// the config's sigmas and zero biases (their error is the simulated turn-on bias).
ImuState initialEstimate(const SimRun& run, const EkfConfig& config, std::uint64_t seed);

/// Runs the named filter over the run and scores it at every image time.
/// Throws std::invalid_argument for an unknown filter or a bad config.
RunResult runFilter(const SimRun& run, const std::string& filter, const EkfConfig& config,
                    const RunOptions& options);

// ---- summaries over runs ----

struct FilterSummary {
  std::string name;
  int runs = 0;
  double position_rmse = 0.0;         // m, over all runs and image times
  double orientation_rmse_deg = 0.0;  // deg
  double anees_position = 0.0;        // time average of the per-time ANEES over runs
  double anees_orientation = 0.0;
  Eigen::Vector2d anees_bounds = Eigen::Vector2d::Zero();  // 95% band for `runs` runs, 3 dof
  double fraction_in_band_position = 0.0;  // of image times whose ANEES is in the band
  double fraction_in_band_orientation = 0.0;
  double final_drift_percent = 0.0;   // mean over runs of |p_err(end)| / distance * 100
  double wall_seconds = 0.0;          // sum over runs
  double data_seconds = 0.0;          // sum over runs
  double real_time_factor = 0.0;      // data_seconds / wall_seconds
  double cpu_seconds = 0.0;           // sum over runs
  double real_time_factor_cpu = 0.0;  // data_seconds / cpu_seconds (insensitive to other load)
  double us_per_imu_step = 0.0;       // microseconds, filter's own timers
  double us_per_propagation = 0.0;    // image-rate feature + covariance propagation
  double us_per_update = 0.0;         // batch update
  double us_per_frame_management = 0.0;
  double mean_features = 0.0;
  double young_measurement_fraction = 0.0;    // of the used measurements, from young features
  double features_dropped_far_per_run = 0.0;  // FilterStats::features_dropped_far, mean
  double features_skipped_far_per_run = 0.0;  // FilterStats::features_skipped_far, mean
};

/// Per-time aggregate over runs (runs must have the same image times).
struct TimeSeries {
  std::vector<double> t, rmse_p, rmse_theta_deg, anees_p, anees_theta;
};

/// Summarizes runs of one filter. Throws std::invalid_argument if runs is empty or the
/// runs have different image times.
FilterSummary summarize(const std::vector<RunResult>& runs, TimeSeries* series = nullptr);

// ---- files ----

/// TUM trajectory: "timestamp tx ty tz qx qy qz qw", the Hamilton quaternion of R_GB
/// (body to world). Throws std::runtime_error naming the path on failure.
void writeTum(const std::string& path, const std::vector<double>& t,
              const std::vector<Eigen::Matrix3d>& R_GB, const std::vector<Eigen::Vector3d>& p_G);
/// The estimate of a run as TUM.
void writeTumEstimate(const std::string& path, const RunResult& run);
/// The truth at the run's image times as TUM.
void writeTumTruth(const std::string& path, const SimRun& sim, const RunResult& run);
/// Per-time errors, 3 sigma bounds and NEES of a run.
void writeRunCsv(const std::string& path, const RunResult& run);
/// Per-time RMSE and ANEES over runs, with the band.
void writeSeriesCsv(const std::string& path, const TimeSeries& series,
                    const Eigen::Vector2d& bounds);

}  // namespace quatfeat::vio
