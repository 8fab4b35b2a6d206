// The simulated IMU: true body rate and specific force plus white noise, a bias random walk
// and a turn-on bias (docs/math.md section 7; higher-order errors off, as in the paper, IV-C).
#pragma once

#include <cstdint>
#include <random>

#include <Eigen/Core>

#include "vio/sim_types.hpp"

namespace quatfeat::vio {

/// Throws std::invalid_argument unless every figure of `noise` is finite and >= 0
/// (zero turns that error source off). `what` prefixes the message.
void validateImuNoise(const ImuNoise& noise, const char* what = "ImuNoise");

/// The per-sample standard deviations of the continuous model sampled at `rate` Hz.
/// A sensor that averages white noise of density N over dt = 1/rate reports noise of
/// sigma N / sqrt(dt) = N sqrt(rate); a random walk of density W moves by W sqrt(dt) in dt.
struct ImuDiscreteNoise {
  double gyro_sigma = 0.0;       // rad/s per sample
  double accel_sigma = 0.0;      // m/s^2 per sample
  double gyro_bias_step = 0.0;   // rad/s per sample interval
  double accel_bias_step = 0.0;  // m/s^2 per sample interval
};
ImuDiscreteNoise discretize(const ImuNoise& noise, double rate);

/// Turns true body rates and specific forces into ImuSamples, sample by sample.
/// The biases are drawn at construction (turn-on) and walk once per measure() call, so the
/// bias reported by gyroBias()/accelBias() before a call is the one added to that sample.
class ImuModel {
 public:
  /// Throws std::invalid_argument for bad noise figures or a rate that is not finite > 0.
  ImuModel(const ImuNoise& noise, double rate, std::uint64_t seed);

  /// The sample at time t for true rate omega_B (rad/s) and specific force f_B (m/s^2).
  ImuSample measure(double t, const Eigen::Vector3d& omega_B, const Eigen::Vector3d& f_B);

  const Eigen::Vector3d& gyroBias() const { return b_g_; }
  const Eigen::Vector3d& accelBias() const { return b_a_; }
  const ImuDiscreteNoise& discreteNoise() const { return sigma_; }

 private:
  Eigen::Vector3d gaussian3();

  ImuDiscreteNoise sigma_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  Eigen::Vector3d b_g_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_a_ = Eigen::Vector3d::Zero();
};

}  // namespace quatfeat::vio
