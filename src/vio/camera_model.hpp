// The simulated monocular camera (paper IV-C): a pinhole with a square 40 degree field of
// view, pitched below the horizon, 0.04 degree (1 sigma) bearing noise, seeing point
// features scattered on the ground plane z = 0 of G. Correspondences are the feature ids.
//
// Camera frame C: z along the optical axis, x to the right of the image, y down the image.
// Body frame B: x forward, y left, z up. With the optical axis pitched by theta below the
// body's x-y plane (theta = pitch_below_horizon_deg):
//
//   z_C = cos(theta) x_B - sin(theta) z_B,   x_C = -y_B,   y_C = -sin(theta) x_B - cos(theta) z_B
//
// and R_CB (B-coordinates to C-coordinates) has these three vectors as its rows.
// theta = 90 degrees looks straight down.
#pragma once

#include <cstdint>
#include <functional>
#include <random>

#include <Eigen/Core>

#include "vio/sim_types.hpp"

namespace quatfeat::vio {

struct CameraConfig {
  double rate = 20.0;                     // Hz; imu_rate / rate must be an integer
  double fov_deg = 40.0;                  // full angle across each side of the square image
  double pitch_below_horizon_deg = 30.0;  // optical axis below the body x-y plane
  double bearing_sigma_deg = 0.04;        // 1 sigma per tangent axis of the unit bearing
  /// Ground density: this many features in view on average when looking straight down
  /// from nadir_altitude: density = features_in_nadir_view / (2 h tan(fov/2))^2.
  double features_in_nadir_view = 20.0;
  double nadir_altitude = 95.0;  // m, the middle of the 50-140 m band
  double max_range = 600.0;      // m, features farther away are not detected
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
  /// Features per square metre of ground (the formula above).
  double featureDensity() const;
  /// Body -> camera rotation (see the file comment).
  Eigen::Matrix3d R_CB() const;
  double bearingSigma() const;    // rad
  double halfFovTangent() const;  // tan(fov/2): |x/z| and |y/z| limits of the image
};

/// Features on the ground plane, generated lazily and deterministically per square cell:
/// each cell holds Poisson(density * cell^2) points, uniform in the cell, drawn from a
/// generator seeded by (seed, cell), so any region of an unbounded world can be listed in
/// any order and gives the same features. Ids encode (cell x, cell y, index in cell).
class GroundFeatures {
 public:
  /// Throws std::invalid_argument unless density is finite and > 0.
  GroundFeatures(double density, std::uint64_t seed);
  /// Calls fn(id, p_G) for every feature with x in [x_min, x_max], y in [y_min, y_max].
  void forEachInBox(double x_min, double x_max, double y_min, double y_max,
                    const std::function<void(std::int64_t, const Eigen::Vector3d&)>& fn) const;
  /// The position of feature id. Throws std::invalid_argument for an id that does not exist.
  Eigen::Vector3d position(std::int64_t id) const;
  double cellSize() const { return cell_; }

 private:
  template <typename Fn>
  void forEachInCell(std::int64_t ix, std::int64_t iy, Fn&& fn) const;
  double cell_;
  std::uint64_t seed_;
};

/// Renders camera frames: every ground feature in front of the camera, inside the image
/// and within max_range is observed, with its bearing perturbed by isotropic tangent noise.
class CameraModel {
 public:
  /// Throws std::invalid_argument on a bad config.
  CameraModel(const CameraConfig& config, std::uint64_t feature_seed, std::uint64_t noise_seed);

  /// The frame at time t for the body pose (R_GB, p_G_B); the camera centre is p_G_B.
  CameraFrame observe(double t, const Eigen::Matrix3d& R_GB, const Eigen::Vector3d& p_G_B);
  /// The number of features in view at this pose, without noise and without storing them.
  int countInView(const Eigen::Matrix3d& R_GB, const Eigen::Vector3d& p_G_B) const;

  const GroundFeatures& features() const { return features_; }
  const Eigen::Matrix3d& R_CB() const { return R_CB_; }
  const CameraConfig& config() const { return config_; }

 private:
  template <typename Fn>
  void forEachVisible(const Eigen::Matrix3d& R_GB, const Eigen::Vector3d& p_G_B, Fn&& fn) const;

  CameraConfig config_;
  Eigen::Matrix3d R_CB_;
  double tan_half_;
  double sigma_;
  GroundFeatures features_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace quatfeat::vio
