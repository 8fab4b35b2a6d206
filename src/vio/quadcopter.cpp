#include "vio/quadcopter.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <string>

#include "quatfeat/constants.hpp"
#include "vio/sim_check.hpp"

namespace quatfeat::vio {

namespace {

// Reflects x into [lo, hi] (a bounded random walk that does not stick to the bounds).
double reflect(double x, double lo, double hi) {
  if (x > hi) x = 2.0 * hi - x;
  if (x < lo) x = 2.0 * lo - x;
  return std::clamp(x, lo, hi);
}

// The uniform B-spline basis of degree K on one segment in the power basis:
// basis[m][i] is the coefficient of u^i in the weight of the segment's m-th control point.
// It is de Boor's algorithm run on polynomials in u instead of points: at level r the
// weight alpha = (u + K - i) / (K + 1 - r) is linear in u (uniform knots).
template <int K>
std::array<std::array<double, K + 1>, K + 1> uniformBasis() {
  using Poly = std::array<double, K + 1>;
  std::array<std::array<Poly, K + 1>, K + 1> d{};  // d[i][m]: polynomial weight of point m
  for (int i = 0; i <= K; ++i) d[i][i][0] = 1.0;
  auto mulLinear = [](const Poly& p, double c0, double c1) {
    Poly out{};
    for (int n = 0; n <= K; ++n) {
      out[n] = c0 * p[n] + (n > 0 ? c1 * p[n - 1] : 0.0);
    }
    return out;
  };
  for (int r = 1; r <= K; ++r) {
    for (int i = K; i >= r; --i) {
      const double a1 = 1.0 / static_cast<double>(K + 1 - r);
      const double a0 = static_cast<double>(K - i) * a1;
      for (int m = 0; m <= K; ++m) {
        const Poly left = mulLinear(d[i - 1][m], 1.0 - a0, -a1);
        const Poly right = mulLinear(d[i][m], a0, a1);
        for (int n = 0; n <= K; ++n) d[i][m][n] = left[n] + right[n];
      }
    }
  }
  return d[K];
}

// vee(R_des^T R - R^T R_des) / 2: the attitude error of the geometric controller, about
// the rotation angle for small errors (body frame).
Eigen::Vector3d attitudeError(const Eigen::Matrix3d& R_des, const Eigen::Matrix3d& R) {
  const Eigen::Matrix3d E = R_des.transpose() * R - R.transpose() * R_des;
  return 0.5 * Eigen::Vector3d(E(2, 1), E(0, 2), E(1, 0));
}

}  // namespace

void QuadcopterConfig::validate() const {
  requirePositive("quad.min_altitude", min_altitude);
  requirePositive("quad.max_altitude", max_altitude);
  requireNonNegative("quad.altitude_margin", altitude_margin);
  requirePositive("quad.min_speed", min_speed);
  requirePositive("quad.max_speed", max_speed);
  requireNonNegative("quad.max_climb_rate", max_climb_rate);
  requireNonNegative("quad.speed_change", speed_change);
  requireNonNegative("quad.climb_change", climb_change);
  // Below 45 degrees per segment the five segment velocities that shape the curve's
  // velocity span less than 180 degrees, so the heading (along the velocity) is defined.
  if (!(std::isfinite(max_turn_deg) && max_turn_deg >= 0.0 && max_turn_deg < 45.0)) {
    failConfig("quad.max_turn_deg",
               "must be in [0, 45) (got " + std::to_string(max_turn_deg) + ")");
  }
  requirePositive("quad.segment_duration", segment_duration);
  requireNonNegative("quad.drag", drag);
  requirePositive("quad.position_gain", position_gain);
  requirePositive("quad.velocity_gain", velocity_gain);
  requirePositive("quad.attitude_gain", attitude_gain);
  requirePositive("quad.rate_gain", rate_gain);
  const double band = max_altitude - min_altitude - 2.0 * altitude_margin;
  if (!(band > 2.0 * max_climb_rate * segment_duration)) {
    failConfig("quad.min_altitude/max_altitude",
               "leave no room: max - min - 2 margin must exceed 2 max_climb_rate "
               "segment_duration");
  }
  if (!(max_speed > max_climb_rate)) failConfig("quad.max_speed", "must exceed max_climb_rate");
  const double horizontal_max = std::sqrt(max_speed * max_speed - max_climb_rate * max_climb_rate);
  if (!(horizontal_max > min_speed)) {
    failConfig("quad.min_speed", "must be below sqrt(max_speed^2 - max_climb_rate^2)");
  }
}

ReferencePath::ReferencePath(const QuadcopterConfig& config, double t_begin, double t_end,
                             std::uint64_t seed)
    : dt_(config.segment_duration) {
  config.validate();
  if (!(std::isfinite(t_begin) && std::isfinite(t_end) && t_end > t_begin)) {
    failConfig("ReferencePath", "needs finite t_begin < t_end");
  }
  t0_ = t_begin - kDegree * dt_;
  const int n = static_cast<int>(std::ceil((t_end - t0_) / dt_)) + 2;

  std::mt19937_64 rng(seed);
  auto uniform = [&rng](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  const double z_lo = config.min_altitude + config.altitude_margin;
  const double z_hi = config.max_altitude - config.altitude_margin;
  const double s_hi = std::sqrt(config.max_speed * config.max_speed -
                                config.max_climb_rate * config.max_climb_rate);
  const double turn = config.max_turn_deg * kPi<double> / 180.0;
  double heading = uniform(0.0, 2.0 * kPi<double>);
  double speed = uniform(config.min_speed, s_hi);
  double climb = uniform(-config.max_climb_rate, config.max_climb_rate);

  P_.resize(static_cast<std::size_t>(n));
  P_[0] = Eigen::Vector3d(0.0, 0.0, uniform(z_lo, z_hi));
  for (std::size_t i = 1; i < P_.size(); ++i) {
    heading += uniform(-turn, turn);
    speed =
        reflect(speed + uniform(-config.speed_change, config.speed_change), config.min_speed, s_hi);
    climb = reflect(climb + uniform(-config.climb_change, config.climb_change),
                    -config.max_climb_rate, config.max_climb_rate);
    const double z = P_[i - 1].z() + climb * dt_;
    if (z < z_lo || z > z_hi) climb = -climb;  // the band is wider than two steps
    P_[i] = P_[i - 1] +
            dt_ * Eigen::Vector3d(speed * std::cos(heading), speed * std::sin(heading), climb);
  }
  // Each segment as a polynomial: evaluation is then three Horner schemes (the path is
  // evaluated twice per RK4 step, so this is on the simulator's hot path).
  const auto basis = uniformBasis<kDegree>();
  for (std::size_t j = kDegree; j < P_.size(); ++j) {
    std::array<Eigen::Vector3d, kDegree + 1> c;
    for (int n = 0; n <= kDegree; ++n) {
      c[n].setZero();
      for (int m = 0; m <= kDegree; ++m) c[n] += basis[m][n] * P_[j - kDegree + m];
    }
    segments_.push_back(c);
  }
}

ReferencePath::Sample ReferencePath::evaluate(double t) const {
  const double s = (t - t0_) / dt_;
  const int last = static_cast<int>(P_.size()) - 1;
  const int j = std::clamp(static_cast<int>(std::floor(s)), kDegree, last);
  const double u = s - j;
  const auto& c = segments_[static_cast<std::size_t>(j - kDegree)];
  Sample out;
  out.p = c[kDegree];
  out.v = kDegree * c[kDegree];
  out.a = kDegree * (kDegree - 1) * c[kDegree];
  for (int n = kDegree - 1; n >= 0; --n) {
    out.p = out.p * u + c[n];
    if (n >= 1) out.v = out.v * u + n * c[n];
    if (n >= 2) out.a = out.a * u + n * (n - 1) * c[n];
  }
  out.v /= dt_;
  out.a /= dt_ * dt_;
  return out;
}

Quadcopter::Quadcopter(const QuadcopterConfig& config, const ReferencePath& path, double gravity)
    : config_(config), path_(path), gravity_(gravity) {
  config_.validate();
  requirePositive("gravity", gravity);
}

Eigen::Vector3d Quadcopter::drag(const Eigen::Matrix3d& R_GB, const Eigen::Vector3d& v) const {
  // Rotor drag: opposes the body-x and body-y velocity, none along the thrust axis.
  Eigen::Vector3d v_B = R_GB.transpose() * v;
  v_B.z() = 0.0;
  return -config_.drag * (R_GB * v_B);
}

Quadcopter::Control Quadcopter::control(const Eigen::Vector3d& p, const Eigen::Vector3d& v,
                                        const Eigen::Matrix3d& R_GB,
                                        const ReferencePath::Sample& ref) const {
  // Desired thrust vector per unit mass: feed-forward acceleration, PD on the tracking
  // error, gravity and drag compensation (Lee, Leok, McClamroch 2010, without the rate
  // feed-forward: the inner loop is fast enough for a low-fidelity model).
  const Eigen::Vector3d F = ref.a - config_.position_gain * (p - ref.p) -
                            config_.velocity_gain * (v - ref.v) +
                            gravity_ * Eigen::Vector3d::UnitZ() - drag(R_GB, v);
  Control c;
  c.thrust = F.dot(R_GB.col(2));
  const Eigen::Vector3d z_des = F.normalized();
  // Heading along the reference velocity, so the camera looks where the path goes.
  const Eigen::Vector3d x_c = Eigen::Vector3d(ref.v.x(), ref.v.y(), 0.0).normalized();
  const Eigen::Vector3d y_des = z_des.cross(x_c).normalized();
  c.R_GB_des.col(0) = y_des.cross(z_des);
  c.R_GB_des.col(1) = y_des;
  c.R_GB_des.col(2) = z_des;
  return c;
}

Quadcopter::Derivative Quadcopter::derivative(const Eigen::Vector3d& p, const Eigen::Vector3d& v,
                                              const Eigen::Vector4d& q,
                                              const Eigen::Vector3d& omega,
                                              const ReferencePath::Sample& ref) const {
  const Eigen::Matrix3d R_GB = Eigen::Quaterniond(q / q.norm()).toRotationMatrix();
  const Control c = control(p, v, R_GB, ref);
  Derivative d;
  d.p_dot = v;
  d.v_dot = c.thrust * R_GB.col(2) + drag(R_GB, v) - gravity_ * Eigen::Vector3d::UnitZ();
  // Hamilton q_dot = q (x) [omega/2; 0] for a body-frame rate.
  const Eigen::Vector3d qv = q.head<3>();
  d.q_dot.head<3>() = 0.5 * (q(3) * omega + qv.cross(omega));
  d.q_dot(3) = -0.5 * qv.dot(omega);
  d.omega_dot =
      -config_.attitude_gain * attitudeError(c.R_GB_des, R_GB) - config_.rate_gain * omega;
  return d;
}

QuadState Quadcopter::initialState(double t) const {
  const ReferencePath::Sample ref = path_.evaluate(t);
  QuadState x;
  x.p = ref.p;
  x.v = ref.v;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  for (int i = 0; i < 3; ++i) R = control(x.p, x.v, R, ref).R_GB_des;  // drag depends on R
  x.q = Eigen::Quaterniond(R);
  x.omega.setZero();
  return x;
}

QuadState Quadcopter::step(const QuadState& x, double t, double h) const {
  ReferencePath::Sample unused;
  return step(x, t, h, path_.evaluate(t), &unused);
}

QuadState Quadcopter::step(const QuadState& x, double t, double h, const ReferencePath::Sample& r0,
                           ReferencePath::Sample* ref_end) const {
  const Eigen::Vector4d q0 = x.q.coeffs();
  const ReferencePath::Sample r_half = path_.evaluate(t + 0.5 * h);
  const ReferencePath::Sample& r1 = *ref_end = path_.evaluate(t + h);
  const Derivative k1 = derivative(x.p, x.v, q0, x.omega, r0);
  const Derivative k2 =
      derivative(x.p + 0.5 * h * k1.p_dot, x.v + 0.5 * h * k1.v_dot, q0 + 0.5 * h * k1.q_dot,
                 x.omega + 0.5 * h * k1.omega_dot, r_half);
  const Derivative k3 =
      derivative(x.p + 0.5 * h * k2.p_dot, x.v + 0.5 * h * k2.v_dot, q0 + 0.5 * h * k2.q_dot,
                 x.omega + 0.5 * h * k2.omega_dot, r_half);
  const Derivative k4 = derivative(x.p + h * k3.p_dot, x.v + h * k3.v_dot, q0 + h * k3.q_dot,
                                   x.omega + h * k3.omega_dot, r1);
  const double w = h / 6.0;
  QuadState y;
  y.p = x.p + w * (k1.p_dot + 2.0 * k2.p_dot + 2.0 * k3.p_dot + k4.p_dot);
  y.v = x.v + w * (k1.v_dot + 2.0 * k2.v_dot + 2.0 * k3.v_dot + k4.v_dot);
  const Eigen::Vector4d q1 = q0 + w * (k1.q_dot + 2.0 * k2.q_dot + 2.0 * k3.q_dot + k4.q_dot);
  y.q = Eigen::Quaterniond(q1 / q1.norm());
  y.omega = x.omega + w * (k1.omega_dot + 2.0 * k2.omega_dot + 2.0 * k3.omega_dot + k4.omega_dot);
  return y;
}

Eigen::Vector3d Quadcopter::specificForce(const QuadState& x, double t) const {
  const Eigen::Matrix3d R_GB = x.q.toRotationMatrix();
  const Control c = control(x.p, x.v, R_GB, path_.evaluate(t));
  // f = R_BG (v_dot + g e_z) = thrust e_z + R_BG drag: exactly what derivative() integrates.
  return c.thrust * Eigen::Vector3d::UnitZ() + R_GB.transpose() * drag(R_GB, x.v);
}

}  // namespace quatfeat::vio
