// The IMU part of the VIO filter's image interval (ekf.hpp): the IMU state at the last image,
// where the interval starts, and the 15x15 error-state transition Phi_ij and discrete noise
// Q_ij accumulated over the IMU steps since. The filter moves only the mean of the IMU state
// at IMU rate; the features and the covariance move once per image with what is held here
// (docs/vio.md "How the filter works").
#pragma once

#include "vio/imu_state.hpp"

namespace quatfeat::vio {

/// One integrated image interval i -> j of IMU steps: the start state x_i, the composed
/// transition Phi_ij = Phi_m ... Phi_1 (d x~_j / d x~_i) and the noise
/// Q_ij = sum_k Phi_m..k+1 Q_k Phi_m..k+1^T of the steps k = 1..m appended since the last
/// reset(). Empty (Phi_ij = I, Q_ij = 0, not pending) after reset() and on construction.
class ImuInterval {
 public:
  /// An empty interval starting at a default ImuState.
  ImuInterval() = default;
  /// An empty interval starting at start.
  explicit ImuInterval(const ImuState& start) : start_(start) {}

  /// Starts a new, empty interval at start (the IMU state at the image just processed):
  /// Phi_ij = I, Q_ij = 0, not pending.
  void reset(const ImuState& start) {
    start_ = start;
    Phi_.setIdentity();
    Q_.setZero();
    pending_ = false;
  }

  /// Appends one IMU step with transition Phi and discrete noise Q (imuStep()'s, so with its
  /// block structure): Phi_ij <- Phi Phi_ij, Q_ij <- Phi Q_ij Phi^T + Q, the products through
  /// imuTransitionTimes() (Phi Q_ij Phi^T as Phi (Phi Q_ij)^T, Q_ij being symmetric). The
  /// interval is pending afterwards.
  void accumulate(const Matrix15& Phi, const Matrix15& Q) {
    Phi_ = imuTransitionTimes(Phi, Phi_);
    const Matrix15 PhiQ = imuTransitionTimes(Phi, Q_);
    Q_ = imuTransitionTimes(Phi, PhiQ.transpose()) + Q;
    pending_ = true;
  }

  /// The IMU state x_i at the start of the interval (the last image).
  const ImuState& start() const { return start_; }
  /// The accumulated transition Phi_ij of the IMU error state, start to now (I when empty).
  const Matrix15& Phi() const { return Phi_; }
  /// The accumulated discrete process noise Q_ij of the IMU error state (0 when empty).
  const Matrix15& Q() const { return Q_; }
  /// Whether a step was appended since the last reset(): the filter then has a propagation
  /// of the features and the covariance to apply.
  bool pending() const { return pending_; }

 private:
  ImuState start_;
  Matrix15 Phi_ = Matrix15::Identity();
  Matrix15 Q_ = Matrix15::Zero();
  bool pending_ = false;
};

}  // namespace quatfeat::vio
