// The local observability of the VIO filters, measured on what they linearized
// (docs/observability.md): over a window of W images starting at image k0, the local
// observability matrix of the prior state at k0,
//   O = [H_k0; H_k1 Phi(k1, k0); ...],   Phi(k, k0) the transitions the filter applied
// (with the observability constraint's T when it is on), restricted to the IMU error and the
// features alive at k0; its numerical rank and nullspace against the four directions theory
// leaves unobservable (global position, yaw about gravity); and the yaw and position sigmas
// the filter holds along the flight.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "vio/ekf.hpp"
#include "vio/evaluation.hpp"
#include "vio/sim_types.hpp"

namespace quatfeat::vio {

/// The rank of a matrix by its singular values: rank = #{sigma_i > threshold sigma_max}.
struct RankResult {
  int rank = 0;
  int nullspace_dim = 0;              ///< columns - rank
  Eigen::VectorXd relative_singular;  ///< sigma_i / sigma_max, descending (min(rows, cols))
  Eigen::MatrixXd V;                  ///< right singular vectors, columns as sigma
};

/// SVD of A (rows >= 1, cols >= 1, finite; throws std::invalid_argument otherwise) and the
/// rank at the relative threshold (finite, in (0, 1)). A with fewer rows than columns has
/// at least cols - rows nullspace dimensions (the missing singular values count as 0).
RankResult numericalRank(const Eigen::MatrixXd& A, double threshold);

/// How a numerical nullspace lines up with the theoretical one N (cols x d, full column
/// rank): the principal angles between span(N) and the span of the right singular vectors
/// of the max(d, nullspace_dim) smallest singular values (the numerical nullspace when it
/// has at least d dimensions: the angles are then 0 when span(N) lies in it), and
/// |A n_j| / (sigma_max |n_j|) per column of N.
struct NullspaceAlignment {
  Eigen::VectorXd principal_angles;  ///< rad, ascending (d of them)
  Eigen::VectorXd residual;          ///< |A n_j| / (sigma_max |n_j|), per column of N
};

NullspaceAlignment nullspaceAlignment(const Eigen::MatrixXd& A, const RankResult& svd,
                                      const Eigen::MatrixXd& N);

/// One window's figures, in the scaled coordinates (columns of O times the prior 1 sigmas at
/// k0, so that every column is in units of its own uncertainty).
struct ObservabilityWindow {
  double t0 = 0.0;            ///< time of image k0 (s)
  int images = 0;             ///< W
  int rows = 0;               ///< measurement rows of O
  int columns = 0;            ///< 15 + 3 features
  int features = 0;           ///< features alive at k0 and measured in >= 2 images of the window
  int features_left_out = 0;  ///< alive at k0 but measured in fewer than 2 images
  int rank = 0;
  int nullspace_dim = 0;
  /// The smallest relative singular values, ascending (up to 8; the missing ones of a
  /// wide O count as 0).
  std::vector<double> smallest_singular;
  double max_principal_angle = 0.0;  ///< rad, span(N) against the numerical nullspace
  std::array<double, 4> residual{};  ///< |O n| / (sigma_max |n|): p_x, p_y, p_z, yaw
};

/// Builds O over consecutive windows of `window` images from the filter's linearizations
/// (attach with VioFilter::setLinearizationObserver) and analyses each at `threshold`.
/// A window starts at an image-interval propagation (its prior is the state at k0) and
/// holds the updates of W images. Features added after k0 have no columns (their rows are
/// left out), features dropped give no rows afterwards; features of k0 measured in fewer
/// than two images of the window are left out of the analysis, columns and rows (their
/// distance, or all of them, would be unobservable for want of measurements).
class ObservabilityRecorder final : public LinearizationObserver {
 public:
  /// window >= 1 and threshold in (0, 1), else std::invalid_argument.
  ObservabilityRecorder(int window, double threshold);

  void onPropagation(const Propagation& propagation) override;
  void onUpdate(const Update& update) override;
  void onConstraint(const Constraint& constraint) override;

  /// The time of the image just processed (the run loop's): dates the window it started.
  void setTime(double t);
  /// Analyses the window in progress if it has its W images (call after the last image).
  void finishRun();
  const std::vector<ObservabilityWindow>& windows() const { return windows_; }
  /// At every image-interval propagation, 1 / sqrt(u^T P^-1 u) for the yaw direction u
  /// (yawNullspace(), attitude part of unit norm) and P at the new prior: the yaw sigma
  /// with the rest of the state known. Updates cannot lower it (H u = 0), nor can a
  /// transition that maps u to the next u; the standard linearization's can.
  const std::vector<double>& yawInformationSigma() const { return yaw_information_sigma_; }
  /// Windows left out: O not finite (a diverged filter) or without rows.
  int skippedWindows() const { return skipped_; }
  /// The matrix O and the nullspace N of the window in progress, unscaled (for tests).
  Eigen::MatrixXd currentO() const;
  const Eigen::MatrixXd& currentN() const { return N_; }

 private:
  /// Keeps the rows of Phi_k of the window's features that are among ids (in ids' order,
  /// which keeps the relative order) and returns the state indices of [IMU; those
  /// features] in a state over ids.
  std::vector<Eigen::Index> select(const std::vector<std::int64_t>& ids);
  void start(const Propagation& propagation);
  void finish();

  int window_;
  double threshold_;
  bool active_ = false;
  int images_ = 0;
  double t0_ = 0.0;
  std::vector<std::int64_t> ids_;  // the window's features still alive, in track order
  std::vector<int> column_of_;     // their feature index at k0
  Eigen::MatrixXd Phi_k_;          // rows: [IMU; ids_], columns: the state at k0
  std::vector<Eigen::MatrixXd> rows_;
  Eigen::VectorXd scale_;         // 1 sigma of each column at k0
  Eigen::MatrixXd N_;             // [e_px, e_py, e_pz, yaw] at k0
  std::vector<int> measured_;     // images in which each feature of k0 was measured
  std::vector<int> row_feature_;  // the feature of k0 of each row pair of rows_
  std::vector<ObservabilityWindow> windows_;
  int skipped_ = 0;
  std::vector<double> yaw_information_sigma_;
};

/// What the filter believes along the unobservable directions at one image: the global
/// yaw error is psi = (R_BG z)^T theta (the attitude part of yawNullspace(), unit norm),
/// its sigma sqrt(w^T P_theta w); position: sqrt(trace P_pp / 3).
struct UnobservableSample {
  double t = 0.0;
  double yaw_sigma = 0.0;       ///< rad
  double yaw_error = 0.0;       ///< rad, truth minus estimate along psi
  double position_sigma = 0.0;  ///< m, RMS of the three axes
  /// rad, ObservabilityRecorder::yawInformationSigma() at this image's prior (NaN at the
  /// first image, which has no propagation before it)
  double yaw_information_sigma = std::numeric_limits<double>::quiet_NaN();
};

UnobservableSample unobservableSample(const EvalSample& sample, const ImuState& x,
                                      const Matrix15& P);

/// One filter and linearization over one simulated flight.
struct ObservabilityResult {
  std::string filter;
  std::string linearization;  ///< "oc" or "standard"
  std::vector<ObservabilityWindow> windows;
  int skipped_windows = 0;
  std::vector<UnobservableSample> samples;  ///< one per image
};

/// Runs filter `name` over `run` with `config` (its observability_constrained decides the
/// linearization) and records both.
ObservabilityResult analyseFlight(const SimRun& run, const std::string& name,
                                  const EkfConfig& config, std::uint64_t init_seed, int window,
                                  double threshold);

}  // namespace quatfeat::vio
