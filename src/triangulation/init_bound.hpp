// Test 2 of the paper (section IV-B, docs/math.md sections 5 and 6.2): the error of a feature
// quaternion initialized without depth, f^0 = [u0; 0] (eq. 29), is bounded by the unit
// sphere (eq. 36) and has covariance 5/18 I (eq. 30-31) in the paper's vector-part error.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace quatfeat::triangulation {

struct InitBoundConfig {
  long samples = 1000000;
  std::uint64_t seed = 1;
  long keep_samples = 100;  ///< how many samples to keep for the CSV / Fig. 5
  bool progress = false;    ///< a progress line on stderr
};

/// One sample of the experiment.
struct InitBoundSample {
  Eigen::Vector3d u;   ///< true direction (uniform on the sphere)
  double phi = 0;      ///< uniform in [-2 pi, 2 pi]; f = [u sin(phi); cos(phi)] (eq. 6)
  Eigen::Vector3d u0;  ///< the measured bearing of f^0 = [u0; 0] (uniform, independent of u)
  Eigen::Vector3d v;   ///< vector part of f (x)JPL f^0^-1 (eq. 30-31)
  Eigen::Vector3d d;   ///< f.shortestBoxminus(f^0): the error in quatfeat's Log chart
  /// |v|^2 - (1 - sin^2(phi) cos^2(theta)), theta the angle between u and u0: eq. 36 says 0.
  double eq36_residual = 0;
};

struct InitBoundResult {
  InitBoundConfig config;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  ///< E[v v^T] (sample second moment)
  Eigen::Matrix3d covariance_standard_error = Eigen::Matrix3d::Zero();  ///< Monte Carlo 1-sigma
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();                       ///< E[v] (0 in theory)
  double max_norm = 0;                                                  ///< max |v|, <= 1 by eq. 36
  double max_eq36_residual = 0;                                         ///< max |eq36_residual|
  double analytic = 0;  ///< 5/18 (kInitialVectorPartVariance)
  Eigen::Matrix3d log_chart_covariance = Eigen::Matrix3d::Zero();  ///< E[d d^T]
  double log_chart_analytic = 0;                                   ///< kInitialLogChartVariance
  double max_log_chart_norm = 0;                                   ///< max |d|, <= pi/2
  std::vector<InitBoundSample> kept;  ///< the first keep_samples samples
  double seconds = 0;
};

/// Runs Test 2. Throws std::invalid_argument for samples < 1 or keep_samples < 0.
InitBoundResult runInitBound(const InitBoundConfig& config);

void printTable(std::ostream& os, const InitBoundResult& result);
/// {"samples", "covariance" (3x3 nested list), "max_norm", "analytic", ...extra keys}.
nlohmann::json toJson(const InitBoundResult& result);
/// One row per kept sample. Throws std::runtime_error naming the file on failure.
void writeCsv(const std::string& path, const InitBoundResult& result);

}  // namespace quatfeat::triangulation
