#include "vio/imu_model.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "vio/sim_check.hpp"

namespace quatfeat::vio {

void validateImuNoise(const ImuNoise& noise, const char* what) {
  const std::string w = what;
  requireNonNegative(w + ".gyro_noise_density", noise.gyro_noise_density);
  requireNonNegative(w + ".accel_noise_density", noise.accel_noise_density);
  requireNonNegative(w + ".gyro_bias_walk", noise.gyro_bias_walk);
  requireNonNegative(w + ".accel_bias_walk", noise.accel_bias_walk);
  requireNonNegative(w + ".gyro_turn_on_sigma", noise.gyro_turn_on_sigma);
  requireNonNegative(w + ".accel_turn_on_sigma", noise.accel_turn_on_sigma);
}

ImuDiscreteNoise discretize(const ImuNoise& noise, double rate) {
  validateImuNoise(noise);
  requirePositive("IMU rate", rate);
  const double sqrt_rate = std::sqrt(rate);
  const double sqrt_dt = 1.0 / sqrt_rate;
  ImuDiscreteNoise d;
  d.gyro_sigma = noise.gyro_noise_density * sqrt_rate;
  d.accel_sigma = noise.accel_noise_density * sqrt_rate;
  d.gyro_bias_step = noise.gyro_bias_walk * sqrt_dt;
  d.accel_bias_step = noise.accel_bias_walk * sqrt_dt;
  return d;
}

ImuModel::ImuModel(const ImuNoise& noise, double rate, std::uint64_t seed)
    : sigma_(discretize(noise, rate)), rng_(seed) {
  b_g_ = noise.gyro_turn_on_sigma * gaussian3();
  b_a_ = noise.accel_turn_on_sigma * gaussian3();
}

Eigen::Vector3d ImuModel::gaussian3() {
  // Three separate statements: the order of the draws is then fixed by the language.
  Eigen::Vector3d n;
  n(0) = normal_(rng_);
  n(1) = normal_(rng_);
  n(2) = normal_(rng_);
  return n;
}

ImuSample ImuModel::measure(double t, const Eigen::Vector3d& omega_B, const Eigen::Vector3d& f_B) {
  ImuSample s;
  s.t = t;
  s.gyro = omega_B + b_g_ + sigma_.gyro_sigma * gaussian3();
  s.accel = f_B + b_a_ + sigma_.accel_sigma * gaussian3();
  // Discrete random walk: b_k+1 = b_k + W sqrt(dt) n_k, the form an EKF propagates.
  b_g_ += sigma_.gyro_bias_step * gaussian3();
  b_a_ += sigma_.accel_bias_step * gaussian3();
  return s;
}

}  // namespace quatfeat::vio
