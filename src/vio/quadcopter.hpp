// A low-fidelity quadcopter (paper IV-C): a rigid body with collective thrust along body z,
// linear rotor drag, and a geometric position/attitude controller that follows a smooth
// random waypoint path. Everything is a smooth function of (state, time), so the RK4
// solution, its body rate and its specific force agree to high order: integrating the
// noise-free IMU reproduces the truth.
//
// Frames: G global (x, y horizontal, z up), B body (x forward, y left, z up = thrust).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace quatfeat::vio {

/// Flight envelope, path shape and controller gains. All defaults are the paper's set-up
/// (altitudes 50-140 m, a few m/s to about 15 m/s).
struct QuadcopterConfig {
  double min_altitude = 50.0;     // m; the path's control points stay inside
  double max_altitude = 140.0;    // m  [min + margin, max - margin]
  double altitude_margin = 5.0;   // m, room for the tracking error
  double min_speed = 3.0;         // m/s, slowest horizontal speed of a path segment
  double max_speed = 15.0;        // m/s, fastest 3D speed of a path segment
  double max_climb_rate = 2.0;    // m/s
  double speed_change = 3.0;      // m/s, largest speed change between segments
  double climb_change = 1.0;      // m/s, largest climb-rate change between segments
  double max_turn_deg = 30.0;     // largest heading change between segments, < 45
  double segment_duration = 4.0;  // s between waypoints (B-spline knots)
  double drag = 0.1;              // 1/s, linear rotor drag on body x and y velocity
  double position_gain = 1.0;     // 1/s^2 (outer loop: critically damped at 1 rad/s)
  double velocity_gain = 2.0;     // 1/s
  double attitude_gain = 400.0;   // 1/s^2 (inner loop: 20 rad/s)
  double rate_gain = 40.0;        // 1/s
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

/// The reference: a uniform quintic B-spline whose control polygon is a random waypoint
/// path (segment speeds and headings drawn as bounded random walks). The curve stays in the
/// convex hull of its control points, so altitudes stay in the band, and its velocity in
/// the hull of the segment velocities, so speeds stay below max_speed.
class ReferencePath {
 public:
  struct Sample {
    Eigen::Vector3d p, v, a;  // position, velocity, acceleration in G
  };
  /// A path covering [t_begin, t_end] (outside it the end segments are extrapolated).
  /// Throws std::invalid_argument on a bad config.
  ReferencePath(const QuadcopterConfig& config, double t_begin, double t_end, std::uint64_t seed);
  Sample evaluate(double t) const;
  const std::vector<Eigen::Vector3d>& controlPoints() const { return P_; }

 private:
  static constexpr int kDegree = 5;
  double t0_;                       // time of knot 0
  double dt_;                       // knot spacing
  std::vector<Eigen::Vector3d> P_;  // control points (the waypoints)
  // Power-basis coefficients of segment j - kDegree: p(u) = sum_i c[i] u^i, u in [0, 1).
  std::vector<std::array<Eigen::Vector3d, kDegree + 1>> segments_;
};

/// The true state of the quadcopter.
struct QuadState {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();            // p_G_B
  Eigen::Vector3d v = Eigen::Vector3d::Zero();            // v_G_B
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();  // Hamilton, R_GB = q.toRotationMatrix()
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();        // body rate in B
};

/// The closed-loop dynamics and an RK4 integrator.
class Quadcopter {
 public:
  /// Keeps a reference to `path`, which must outlive the Quadcopter.
  Quadcopter(const QuadcopterConfig& config, const ReferencePath& path, double gravity);

  /// The state on the path at time t, level-ish and settled (attitude from the controller).
  QuadState initialState(double t) const;
  /// One RK4 step of length h from (x, t). The quaternion is renormalized.
  QuadState step(const QuadState& x, double t, double h) const;
  /// The same step with the path at t given (path().evaluate(t)); *ref_end receives the path
  /// at t + h for the next step, saving one of the three evaluations per step.
  QuadState step(const QuadState& x, double t, double h, const ReferencePath::Sample& ref_begin,
                 ReferencePath::Sample* ref_end) const;
  const ReferencePath& path() const { return path_; }
  /// The specific force f_B = R_BG (a - g) the accelerometer senses at (x, t).
  Eigen::Vector3d specificForce(const QuadState& x, double t) const;

 private:
  struct Derivative {
    Eigen::Vector3d p_dot, v_dot;
    Eigen::Vector4d q_dot;  // coeffs() order x y z w
    Eigen::Vector3d omega_dot;
  };
  struct Control {
    double thrust;             // per unit mass, along body z
    Eigen::Matrix3d R_GB_des;  // desired attitude
  };
  Control control(const Eigen::Vector3d& p, const Eigen::Vector3d& v, const Eigen::Matrix3d& R_GB,
                  const ReferencePath::Sample& ref) const;
  // ref: the path at the time of the derivative (step() evaluates it once per RK4 time).
  Derivative derivative(const Eigen::Vector3d& p, const Eigen::Vector3d& v,
                        const Eigen::Vector4d& q, const Eigen::Vector3d& omega,
                        const ReferencePath::Sample& ref) const;
  Eigen::Vector3d drag(const Eigen::Matrix3d& R_GB, const Eigen::Vector3d& v) const;

  QuadcopterConfig config_;
  const ReferencePath& path_;
  double gravity_;
};

}  // namespace quatfeat::vio
