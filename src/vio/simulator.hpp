// The VIO simulator (paper IV-C; docs/vio_simulator.md): a quadcopter flying a random waypoint
// path, an ADIS16448 IMU and a downward-pitched monocular camera over a ground plane of
// point features. simulate() returns everything in the SimRun contract of sim_types.hpp.
//
// Timing: the closed loop is integrated with RK4 at imu_rate * substeps (substeps =
// ceil(internal_rate / imu_rate)); IMU samples and truth are taken at t_k = k / imu_rate,
// k = 0 .. round(duration * imu_rate); a camera frame is taken at every
// (imu_rate / camera.rate)-th IMU sample, starting with k = 0. The flight starts `warmup`
// seconds before t = 0 so that the controller has settled when the record begins.
#pragma once

#include <cstdint>

#include "vio/camera_model.hpp"
#include "vio/quadcopter.hpp"
#include "vio/sim_types.hpp"

namespace quatfeat::vio {

struct SimConfig {
  double duration = 180.0;        // s of record per run
  double imu_rate = 200.0;        // Hz
  double internal_rate = 1000.0;  // Hz, at least; the RK4 step divides the IMU period
  double warmup = 3.0;            // s flown before the record starts
  double gravity = 9.81;          // m/s^2 along -z of G
  int runs = 10;                  // trajectories; run k uses seed + k
  std::uint64_t seed = 1;
  ImuNoise imu_noise = ImuNoise::Adis16448();
  QuadcopterConfig quad;
  CameraConfig camera;

  /// Throws std::invalid_argument with a message naming the bad field and its value.
  void validate() const;
  /// The same set-up with every noise source off (IMU noise, biases, bearing noise).
  SimConfig noiseFree() const;
};

/// One run with the given seed (the path, the world, the IMU and camera noise all follow
/// from it). Throws std::invalid_argument on a bad config, and when the frames would hold
/// more than 2e7 observations (the memory budget of a run).
SimRun simulate(const SimConfig& config, std::uint64_t seed);

/// The seed of run k of config: config.seed + k.
std::uint64_t runSeed(const SimConfig& config, int k);

/// The ground feature positions of the world of a run with this seed and camera config
/// (features are generated lazily, so this is cheap to construct).
GroundFeatures groundFeatures(const SimConfig& config, std::uint64_t seed);

}  // namespace quatfeat::vio
