// The data contract between the VIO simulator (simulator.hpp) and the filters (ekf.hpp).
//
// Frames: G global (z up, gravity -9.81 z), B body (IMU), C camera. The body and camera
// origins coincide (paper IV-C); the camera is rotated against the body by R_CB.
// Rotations are stored as matrices: R_XY maps Y-coordinates to X-coordinates.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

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
  Eigen::Vector3d bearing = Eigen::Vector3d::UnitZ();  // noisy unit bearing, camera frame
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
  double gyro_noise_density = 0.0;    // rad/s/sqrt(Hz)
  double accel_noise_density = 0.0;   // m/s^2/sqrt(Hz)
  double gyro_bias_walk = 0.0;        // rad/s^2/sqrt(Hz)
  double accel_bias_walk = 0.0;       // m/s^3/sqrt(Hz)
  double gyro_turn_on_sigma = 0.0;    // rad/s, initial bias 1 sigma
  double accel_turn_on_sigma = 0.0;   // m/s^2, initial bias 1 sigma
};

/// One simulated run: everything a filter gets, and the truth to score it.
struct SimRun {
  double imu_rate = 200.0;                           // Hz
  double camera_rate = 20.0;                         // Hz
  double gravity = 9.81;                             // m/s^2, along -z of G
  Eigen::Matrix3d R_CB = Eigen::Matrix3d::Identity();  // body -> camera rotation
  double bearing_sigma = 0.0;                        // rad, 1 sigma per axis of the bearing
  ImuNoise imu_noise;                                // what the IMU was simulated with
  std::vector<ImuSample> imu;                        // at imu_rate, imu[0].t == truth[0].t
  std::vector<TruthState> truth;                     // one per IMU sample, same times
  std::vector<CameraFrame> frames;                   // at camera_rate
  double distance_flown = 0.0;                       // m, path length of the truth
};

}  // namespace quatfeat::vio
