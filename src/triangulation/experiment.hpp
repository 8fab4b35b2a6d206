// Test 1 of the paper (section IV-A, docs/math.md section 6.1): triangulating one feature from
// two cameras with each point parameterization, many noisy trials per depth.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/chi_square.hpp"

namespace quatfeat::triangulation {

using stats::AneesBand;
using stats::aneesBand;
using stats::chiSquareQuantile;

/// The parameterizations compared. kSphere exists only when built with Ceres.
enum class Parameterization { kCartesian, kInverseDepth, kQuaternion, kSphere };

/// "cartesian", "inverse_depth", "quaternion", "sphere" (the names of the JSON output).
const char* parameterizationName(Parameterization p);
/// Inverse of parameterizationName; false for an unknown or unavailable name.
bool parseParameterization(const std::string& name, Parameterization* p);
/// True when the sphere baseline was compiled in (Ceres found).
bool sphereAvailable();
/// All parameterizations of this build, in the order above.
std::vector<Parameterization> availableParameterizations();

/// Every knob of Test 1; the defaults are the paper's.
struct Test1Config {
  double baseline = 1.0;                      ///< camera 2 sits at [baseline 0 0]
  std::vector<double> depths{10, 100, 1000};  ///< true feature depth d (z in camera 1)
  double noise = 1e-4;                        ///< sigma of eq. 37, normalized coordinates
  long trials = 500;                          ///< per depth
  double lambda = 1e-5;                       ///< eq. 38
  int iterations = 100;                       ///< LM iterations
  double init_factor = 10.0;                  ///< initial depth = init_factor * d
  std::uint64_t seed = 1;
  int threads = 1;
  /// The feature's lateral position [x y] in units of the baseline (0.5: midway between
  /// the cameras).
  double feature_x = 0.5;
  double feature_y = 0.0;
  /// Converged: the squared Mahalanobis distance of the final point from the true point
  /// (see TrialRecord::truth_mahalanobis2) is at most chi2inv(converge_probability, 3).
  double converge_probability = 0.9999;
  double confidence = 0.95;  ///< of the two-sided ANEES band
  std::vector<Parameterization> parameterizations = availableParameterizations();
  bool progress = false;  ///< progress bar on stderr
};

/// Throws std::invalid_argument naming the field when a value is out of range.
void validate(const Test1Config& config);

/// One trial of one parameterization.
struct TrialRecord {
  long trial = 0;
  /// Final linearization valid (the point never landed on a camera's principal plane).
  bool ok = false;
  bool converged = false;
  /// The first iteration from which on the estimate stayed converged; -1 if not converged.
  int iterations_to_converge = -1;
  /// nativeError(truth, estimate) in the parameterization's own error state.
  Eigen::Vector3d native_error = Eigen::Vector3d::Constant(std::nan(""));
  /// eq. 39 at the final estimate; NaN when J^T J is not positive definite.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Constant(std::nan(""));
  bool covariance_valid = false;
  /// NEES = e^T P^-1 e, computed as e^T (J^T J) e / sigma^2 (no inverse needed).
  double nees = std::nan("");
  /// The paper's "transformed back into Cartesian coordinates" check (end of IV-A): NEES of
  /// the point error p^ - p with the covariance moved to Cartesian coordinates linearly,
  /// J P J^T, J = d point / d delta = [I / w, -h / w^2] homogeneousJacobian(). NaN when the
  /// estimate is at infinity or the covariance is invalid.
  double nees_cartesian = std::nan("");
  /// The convergence test statistic: (q^ - q)^T I_q (q^ - q), with q = [x/z, y/z, 1/z]
  /// the inverse-depth coordinates of camera 1 of the final and the true point and I_q the
  /// Fisher information of the two measurements at the TRUE point. It judges the point
  /// against the truth, not the estimate's own covariance, and is the same for every
  /// parameterization that reaches the same point (the MLE is invariant). For this
  /// geometry the measurements are linear in q, so at the MLE it is exactly chi2(3).
  double truth_mahalanobis2 = std::nan("");
  /// |z^ - z| / z, with z^ = X_z / X_w of the final homogeneous point (inf at X_w = 0).
  double rel_depth_error = std::nan("");
};

/// The summary of one (depth, parameterization) cell.
struct CellResult {
  double depth = 0;
  Parameterization parameterization = Parameterization::kQuaternion;
  long trials = 0;
  long converged = 0;
  double converged_fraction = 0;
  long failed = 0;              ///< trials whose linearization failed (excluded from NEES)
  double anees = std::nan("");  ///< mean NEES over the trials with a NEES
  long anees_trials = 0;
  AneesBand anees_band;
  bool anees_inside = false;
  double anees_converged = std::nan("");  ///< mean NEES over the converged trials only
  /// Mean of TrialRecord::nees_cartesian, its band and whether it lies inside.
  double anees_cartesian = std::nan("");
  long anees_cartesian_trials = 0;
  AneesBand anees_cartesian_band;
  bool anees_cartesian_inside = false;
  Eigen::Vector3d rms_native_error = Eigen::Vector3d::Constant(std::nan(""));
  double median_rel_depth_error = std::nan("");
  double median_iterations = std::nan("");  ///< over converged trials; NaN if none
  double seconds = 0;                       ///< wall time of the cell's LM runs
  std::vector<TrialRecord> records;         ///< in trial order
};

struct Test1Result {
  Test1Config config;
  double converge_threshold = 0;  ///< chi2inv(converge_probability, 3)
  std::vector<CellResult> cells;  ///< depth-major, parameterizations in config order
  double seconds = 0;             ///< wall time of all LM runs
  double cpu_seconds = 0;         ///< process CPU time of the same (all threads)
};

/// Runs Test 1. Trial t at depth index i draws its noise from RandomStream(seed, i, t),
/// the same for every parameterization, so the result is identical for any thread count.
/// Throws std::invalid_argument on a bad config.
Test1Result runTest1(const Test1Config& config);

}  // namespace quatfeat::triangulation
