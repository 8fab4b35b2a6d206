// quatfeat: the BAL camera (Bundle Adjustment in the Large; docs/math.md section 9) as one
// read-only view over its 9 numbers: rotation, centre, the camera point of a homogeneous
// point, the side of the camera it lies on (sideOf), projection and undistortion. Eigen only.
#pragma once

#include <cmath>
#include <optional>

#include <Eigen/Core>

#include "quatfeat/cheirality.hpp"
#include "quatfeat/projection.hpp"
#include "quatfeat/so3.hpp"

namespace quatfeat {

namespace internal {
/// du/dP of the BAL pixel u = f d p at the camera point P, from p = -P_xy / P_z (px, py),
/// r2 = |p|^2, d = 1 + k1 r2 + k2 r2^2 and iz = 1 / P_z: du/dp = f (d I + 2 (k1 + 2 k2 r2)
/// p p^T) times dp/dP = -perspectiveJacobian(-p, 1/P_z). Shared by BalCamera and the
/// analytic costs (ceres/internal/bal_evaluate.hpp), which have px, py, r2, d at hand.
inline Eigen::Matrix<double, 2, 3> balPixelJacobian(double f, double k1, double k2, double px,
                                                    double py, double r2, double d, double iz) {
  const double g = 2.0 * f * (k1 + 2.0 * k2 * r2);
  Eigen::Matrix2d M;
  M << f * d + g * px * px, g * px * py,  //
      g * px * py, f * d + g * py * py;
  return M * (-perspectiveJacobian(Eigen::Vector2d(-px, -py), iz));
}
}  // namespace internal

/// The BAL camera block: [angle-axis omega (3), translation t (3), f, k1, k2].
inline constexpr int kBalCameraSize = 9;

/// What a BAL cost function requires of the side of its camera on which the point lies.
enum class BalSide {
  /// Either side: the residual of X and -X is the same, and a point behind the camera
  /// projects like one in front (the default).
  kAny,
  /// Strictly in front (sideOf(X_C, -1) == Side::kInFront, a point at infinity by its
  /// direction). Elsewhere Evaluate returns false, which Ceres treats as an infinite cost:
  /// a trial step that would carry the point behind the camera, onto its principal plane
  /// or past it along the plane at infinity is rejected and the trust region shrinks
  /// (docs/cheirality.md section 7).
  kInFront,
};

/// Whether a BAL camera point P = R x + t w with depth component Pz and weight w meets
/// `required` (BAL cameras look down -z: in front when -Pz w > 0, or Pz < 0 at w = 0).
/// Templated so that ceres::Jet passes through (the test reads the values only).
template <typename T>
bool balMeets(BalSide required, const T& Pz, const T& w) {
  return required == BalSide::kAny || sideOfDepth(T(-Pz), w) == Side::kInFront;
}

/// A view of one BAL camera block (it does not copy: the block must outlive the view).
/// P = R x + t w for a homogeneous point X = [x; w], p = -P_xy / P_z, and the pixel
/// u = f (1 + k1 |p|^2 + k2 |p|^4) p (origin at the image centre).
class BalCamera {
 public:
  explicit BalCamera(const double* block) : c_(block) {}

  Eigen::Map<const Eigen::Vector3d> omega() const { return Eigen::Map<const Eigen::Vector3d>(c_); }
  Eigen::Map<const Eigen::Vector3d> translation() const {
    return Eigen::Map<const Eigen::Vector3d>(c_ + 3);
  }
  double focal() const { return c_[6]; }
  double k1() const { return c_[7]; }
  double k2() const { return c_[8]; }

  /// R = Exp(omega) (so3.hpp).
  Eigen::Matrix3d rotation() const { return so3Exp(omega()); }
  /// The centre -R^T t in world coordinates.
  Eigen::Vector3d centre() const { return -(rotation().transpose() * translation()); }
  /// P = R x + t w.
  Eigen::Vector3d cameraPoint(const Eigen::Vector4d& X) const {
    return rotation() * X.head<3>() + X(3) * translation();
  }
  /// The side of the camera X lies on: sideOf([P; w], -1), invariant to the scale of X and
  /// to its sign when w != 0; a point at infinity takes the side of its direction.
  Side side(const Eigen::Vector4d& X) const {
    Eigen::Vector4d X_C;
    X_C << cameraPoint(X), X(3);
    return sideOf(X_C, -1);
  }
  bool inFront(const Eigen::Vector4d& X) const { return side(X) == Side::kInFront; }
  /// The camera's front half-space on the hemisphere w >= 0 (cheiralRepresentative): n with
  /// n . X = -P_z, positive exactly when X is in front (inFront(X)). frontPlane(R, t, -1).
  Eigen::Vector4d frontPlane() const {
    return quatfeat::frontPlane(rotation(), Eigen::Vector3d(translation()), -1);
  }

  /// The pixel of X; false (u untouched) when P_z == 0, where there is none. Either side of
  /// the camera projects (p is invariant to the scale of X, sign included).
  bool project(const Eigen::Vector4d& X, Eigen::Vector2d* u) const {
    return projectCameraPoint(cameraPoint(X), u);
  }
  /// The pixel of the camera point P (cameraPoint of some X); false when P_z == 0.
  bool projectCameraPoint(const Eigen::Vector3d& P, Eigen::Vector2d* u) const {
    if (P(2) == 0.0) return false;
    const Eigen::Vector2d p = -P.head<2>() / P(2);
    const double r2 = p.squaredNorm();
    *u = focal() * (1.0 + r2 * (k1() + k2() * r2)) * p;
    return true;
  }
  /// The same, with du/dP (2x3) in *J.
  bool projectCameraPoint(const Eigen::Vector3d& P, Eigen::Vector2d* u,
                          Eigen::Matrix<double, 2, 3>* J) const {
    if (!projectCameraPoint(P, u)) return false;
    const Eigen::Vector2d p = -P.head<2>() / P(2);
    const double r2 = p.squaredNorm();
    *J = internal::balPixelJacobian(focal(), k1(), k2(), p.x(), p.y(), r2,
                                    1.0 + r2 * (k1() + k2() * r2), 1.0 / P(2));
    return true;
  }

  /// The normalized image point p of pixel u, inverting the distortion by Newton's method on
  /// the radius. Empty when f is not finite and > 0, or when no radius near the pixel's maps
  /// to it (the polynomial folds back before it).
  std::optional<Eigen::Vector2d> undistort(const Eigen::Vector2d& u) const {
    const double f = focal();
    if (!(std::isfinite(f) && f > 0.0)) return std::nullopt;
    const Eigen::Vector2d pd = u / f;  // distorted normalized point
    const double rd = pd.norm();
    if (rd == 0.0) return Eigen::Vector2d::Zero();
    const double a = k1(), b = k2();
    // g(r) = r (1 + a r^2 + b r^4) - rd = 0, from r = rd.
    double r = rd;
    for (int i = 0; i < 20; ++i) {
      const double r2 = r * r;
      const double g = r * (1.0 + r2 * (a + b * r2)) - rd;
      const double dg = 1.0 + r2 * (3.0 * a + 5.0 * b * r2);
      if (!(dg > 0.0)) return std::nullopt;  // past the fold of the polynomial
      const double step = g / dg;
      r -= step;
      if (std::abs(step) <= 1e-15 * rd) break;
    }
    const double r2 = r * r;
    if (!(r > 0.0) || std::abs(r * (1.0 + r2 * (a + b * r2)) - rd) > 1e-9 * rd) {
      return std::nullopt;
    }
    return Eigen::Vector2d(pd * (r / rd));
  }

 private:
  const double* c_;
};

}  // namespace quatfeat
