// Tangential (decentering) distortion on top of the BAL camera's radial one, for COLMAP's
// OPENCV cameras (docs/colmap.md). In BAL's image frame, p = -P_xy / P_z = (a, b), the pixel
// is u = f (d p + t(p)) with d = 1 + k1 |p|^2 + k2 |p|^4 and
//   t(p) = (2 q1 a b + q2 (r2 + 2 a^2),  q1 (r2 + 2 b^2) + 2 q2 a b),   r2 = |p|^2,
// OpenCV's form; COLMAP's p1, p2 (image y down) are q1 = -p1, q2 = p2 here (y up).
#pragma once

#include <cmath>
#include <optional>

#include <Eigen/Core>

#include "quatfeat/bal_camera.hpp"

namespace quatfeat::bundle_adjustment {

/// The tangential coefficients of one camera; zero for every camera but OPENCV ones.
struct Tangential {
  double q1 = 0.0;
  double q2 = 0.0;

  bool none() const { return q1 == 0.0 && q2 == 0.0; }

  /// m = d p + t(p), the pixel before the focal length (u = f m) for the camera's k1, k2, and
  /// dm/dp in *J when given. The one place the distortion is written.
  Eigen::Vector2d distort(const BalCamera& camera, const Eigen::Vector2d& p,
                          Eigen::Matrix2d* J = nullptr) const {
    const double a = p.x(), b = p.y(), r2 = a * a + b * b;
    const double k1 = camera.k1(), k2 = camera.k2();
    const double d = 1.0 + r2 * (k1 + k2 * r2);
    if (J != nullptr) {
      Eigen::Matrix2d T;                                              // dt/dp
      T << 2.0 * q1 * b + 6.0 * q2 * a, 2.0 * q1 * a + 2.0 * q2 * b,  //
          2.0 * q1 * a + 2.0 * q2 * b, 6.0 * q1 * b + 2.0 * q2 * a;
      *J = d * Eigen::Matrix2d::Identity() + 2.0 * (k1 + 2.0 * k2 * r2) * p * p.transpose() + T;
    }
    const Eigen::Vector2d t(2.0 * q1 * a * b + q2 * (r2 + 2.0 * a * a),
                            q1 * (r2 + 2.0 * b * b) + 2.0 * q2 * a * b);
    return d * p + t;
  }

  /// The pixel of camera point P, and du/dP in *J when given; false when P_z == 0 (as
  /// BalCamera::projectCameraPoint, which this is when none()).
  bool project(const BalCamera& camera, const Eigen::Vector3d& P, Eigen::Vector2d* u,
               Eigen::Matrix<double, 2, 3>* J = nullptr) const {
    if (none())
      return J != nullptr ? camera.projectCameraPoint(P, u, J) : camera.projectCameraPoint(P, u);
    if (P(2) == 0.0) return false;
    const Eigen::Vector2d p = -P.head<2>() / P(2);
    Eigen::Matrix2d dm_dp;
    *u = camera.focal() * distort(camera, p, J != nullptr ? &dm_dp : nullptr);
    if (J != nullptr) {
      // dp/dP, the BAL pixel Jacobian of f = 1 without distortion.
      const Eigen::Matrix<double, 2, 3> dp_dP =
          internal::balPixelJacobian(1.0, 0.0, 0.0, p.x(), p.y(), p.squaredNorm(), 1.0, 1.0 / P(2));
      *J = camera.focal() * dm_dp * dp_dP;
    }
    return true;
  }

  /// The normalized image point p of pixel u (BalCamera::undistort when none()): the radial
  /// inverse, then Newton's method on both coordinates. Empty where BalCamera::undistort is,
  /// or when Newton's method does not reach u to 1e-12 (relative).
  std::optional<Eigen::Vector2d> undistort(const BalCamera& camera,
                                           const Eigen::Vector2d& u) const {
    std::optional<Eigen::Vector2d> p = camera.undistort(u);
    if (!p || none()) return p;
    const Eigen::Vector2d target = u / camera.focal();
    const double tolerance = 1e-12 * (1.0 + target.norm());
    for (int i = 0; i < 30; ++i) {
      Eigen::Matrix2d J;
      const Eigen::Vector2d g = distort(camera, *p, &J) - target;
      if (g.norm() <= tolerance) return p;
      const double det = J.determinant();
      if (!(std::abs(det) > 0.0) || !std::isfinite(det)) return std::nullopt;
      *p -= J.inverse() * g;
      if (!p->allFinite()) return std::nullopt;
    }
    return std::nullopt;
  }
};

}  // namespace quatfeat::bundle_adjustment
