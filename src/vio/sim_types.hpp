// The data contract between the VIO simulator (simulator.hpp) and the filters (ekf.hpp).
//
// Frames: G global (z up, gravity -9.81 z), B body (IMU), C camera. The body and camera
// origins coincide (paper IV-C); the camera is rotated against the body by R_CB.
// Rotations are stored as matrices: R_XY maps Y-coordinates to X-coordinates.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "quatfeat/constants.hpp"

namespace quatfeat::vio {

/// One IMU sample: what the sensor reports at time t (body frame, noisy, biased).
/// accel is specific force (a - g), so a resting IMU reads +9.81 along body "up".
struct ImuSample {
  double t = 0.0;
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();   // rad/s
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  // m/s^2
};

/// One feature seen in one image. Correspondences are given by id.
struct FeatureObservation {
  std::int64_t id = 0;
  Eigen::Vector3d bearing = Eigen::Vector3d::UnitZ();    // noisy unit bearing, camera frame
  Eigen::Vector2d normalized = Eigen::Vector2d::Zero();  // bearing x/z, y/z (same noise)
};

/// All observations of one image at time t (a camera time is also an IMU time).
struct CameraFrame {
  double t = 0.0;
  std::vector<FeatureObservation> observations;
};

/// The true state at time t.
struct TruthState {
  double t = 0.0;
  Eigen::Matrix3d R_GB = Eigen::Matrix3d::Identity();  // body attitude (B -> G)
  Eigen::Vector3d p_G_B = Eigen::Vector3d::Zero();     // body position in G
  Eigen::Vector3d v_G_B = Eigen::Vector3d::Zero();     // body velocity in G
  Eigen::Vector3d b_g = Eigen::Vector3d::Zero();       // gyro bias (rad/s)
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();       // accel bias (m/s^2)
};

/// Continuous-time IMU noise densities (see ImuNoise::Adis16448() for values and sources).
struct ImuNoise {
  double gyro_noise_density = 0.0;   // rad/s/sqrt(Hz)
  double accel_noise_density = 0.0;  // m/s^2/sqrt(Hz)
  double gyro_bias_walk = 0.0;       // rad/s^2/sqrt(Hz)
  double accel_bias_walk = 0.0;      // m/s^3/sqrt(Hz)
  double gyro_turn_on_sigma = 0.0;   // rad/s, initial bias 1 sigma
  double accel_turn_on_sigma = 0.0;  // m/s^2, initial bias 1 sigma

  /// The ADIS16448 as the paper simulates it (IV-C: the datasheet's noise and bias
  /// repeatability, higher-order errors off). Values and sources, docs/math.md section 7:
  /// - white noise: datasheet densities, gyro 0.0135 deg/s/sqrt(Hz) (quoted in
  ///   github.com/ethz-asl/kalibr/issues/63), accel 0.23 mg/sqrt(Hz);
  /// - bias random walk: the datasheet gives only in-run stability (14.5 deg/h), so the walk
  ///   densities are rotors_simulator's ADIS16448 defaults (gazebo_imu_plugin.h), gyro
  ///   3.8785e-5 rad/s^2/sqrt(Hz), accel 6e-3 m/s^3/sqrt(Hz), as a pure random walk (its
  ///   1000 s / 300 s correlation times are a higher-order error, off);
  /// - turn-on bias: datasheet repeatability, gyro 0.5 deg/s, accel about 20 mg (the same
  ///   figures rotors_simulator uses as turn-on sigmas).
  /// Defined inline below.
  static ImuNoise Adis16448();
};

inline ImuNoise ImuNoise::Adis16448() {
  constexpr double kDegToRad = kPi<double> / 180.0;
  constexpr double kStandardGravity = 9.80665;  // m/s^2 per g, for the mg figures
  ImuNoise n;
  n.gyro_noise_density = 0.0135 * kDegToRad;           // 2.356e-4 rad/s/sqrt(Hz)
  n.accel_noise_density = 0.23e-3 * kStandardGravity;  // 2.256e-3 m/s^2/sqrt(Hz)
  n.gyro_bias_walk = 3.8785e-5;                        // rad/s^2/sqrt(Hz)
  n.accel_bias_walk = 6.0e-3;                          // m/s^3/sqrt(Hz)
  n.gyro_turn_on_sigma = 0.5 * kDegToRad;              // 8.727e-3 rad/s
  n.accel_turn_on_sigma = 20e-3 * kStandardGravity;    // 0.196 m/s^2
  return n;
}

/// One simulated run: everything a filter gets, and the truth to score it.
struct SimRun {
  double imu_rate = 200.0;                             // Hz
  double camera_rate = 20.0;                           // Hz
  double gravity = 9.81;                               // m/s^2, along -z of G
  Eigen::Matrix3d R_CB = Eigen::Matrix3d::Identity();  // body -> camera rotation
  double bearing_sigma = 0.0;                          // rad, 1 sigma per axis of the bearing
  ImuNoise imu_noise;                                  // what the IMU was simulated with
  std::vector<ImuSample> imu;                          // at imu_rate, imu[0].t == truth[0].t
  std::vector<TruthState> truth;                       // one per IMU sample, same times
  std::vector<CameraFrame> frames;                     // at camera_rate
  double distance_flown = 0.0;                         // m, path length of the truth
};

}  // namespace quatfeat::vio
