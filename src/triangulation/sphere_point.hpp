// The homogeneous-point baseline of Test 1: a unit 4-vector X = [h; w] (point h / w)
// updated with Ceres' SphereManifold<4> (Householder chart), wrapped in the point
// parameterization interface of include/quatfeat/parameterizations.hpp so that the one
// Levenberg-Marquardt template serves it too. Only with Ceres (QUATFEAT_TRIANGULATION_HAVE_SPHERE).
//
// Tangent scaling (docs/math.md section 8): Ceres 2.1's Plus rotates by |delta|/2, 2.2's by
// |delta|. Everything here (update, Jacobian, native error) goes through the same installed
// SphereManifold, so the estimator is self-consistent either way, but native errors and
// covariances of this parameterization must not be compared across Ceres versions.
#pragma once

#ifdef QUATFEAT_TRIANGULATION_HAVE_SPHERE

#include <cmath>
#include <stdexcept>

#include <Eigen/Core>
#include <ceres/sphere_manifold.h>

#include "quatfeat/parameterizations.hpp"

namespace quatfeat::triangulation {

class SpherePoint {
 public:
  using Scalar = double;
  using Vector3 = Eigen::Vector3d;
  using Vector4 = Eigen::Vector4d;
  using Matrix3 = Eigen::Matrix3d;
  using Matrix43 = Eigen::Matrix<double, 4, 3>;
  static constexpr int kAmbientSize = 4;
  static constexpr int kTangentSize = 3;

  SpherePoint() : x_(0.0, 0.0, 0.0, 1.0) {}

  /// X / |X|. Throws std::invalid_argument on zero norm or non-finite input.
  static SpherePoint FromHomogeneous(const Vector4& X) {
    const double n = X.norm();
    if (!(n > 0.0) || !X.allFinite()) {
      throw std::invalid_argument(
          "quatfeat::triangulation::SpherePoint: need a finite, non-zero 4-vector");
    }
    return SpherePoint(X / n);
  }
  /// [p; 1] / |[p; 1]|. Throws std::invalid_argument if p is not finite.
  static SpherePoint FromPoint(const Vector3& p) {
    Vector4 X;
    X << p, 1.0;
    return FromHomogeneous(X);
  }
  static const char* name() { return "sphere"; }

  /// SphereManifold<4>::Plus(x, delta).
  SpherePoint boxplus(const Vector3& delta) const {
    Vector4 out;
    manifold().Plus(x_.data(), delta.data(), out.data());
    return SpherePoint(out);
  }
  /// SphereManifold<4>::Minus(this, x): x.boxplus(d) == *this. Does not identify X with -X.
  Vector3 boxminus(const SpherePoint& x) const {
    Vector3 d;
    manifold().Minus(x_.data(), x.x_.data(), d.data());
    return d;
  }
  const Vector4& homogeneous() const { return x_; }
  /// SphereManifold<4>::PlusJacobian at this point (Ceres stores it row-major).
  Matrix43 homogeneousJacobian() const {
    Eigen::Matrix<double, 4, 3, Eigen::RowMajor> J;
    manifold().PlusJacobian(x_.data(), J.data());
    return J;
  }
  /// h / w. Domain: w != 0.
  Vector3 point() const { return x_.head<3>() / x_(3); }
  /// d point() / d delta = [I / w, -h / w^2] homogeneousJacobian(). Domain: w != 0.
  Matrix3 pointJacobian() const {
    Eigen::Matrix<double, 3, 4> D;
    D.leftCols<3>() = Matrix3::Identity() / x_(3);
    D.col(3) = -x_.head<3>() / (x_(3) * x_(3));
    return D * homogeneousJacobian();
  }

 private:
  explicit SpherePoint(const Vector4& unit) : x_(unit) {}
  static const ceres::SphereManifold<4>& manifold() {
    static const ceres::SphereManifold<4> m;
    return m;
  }
  Vector4 x_;
};

/// The native error of the sphere estimate: SphereManifold Minus(truth, estimate), with the
/// truth's sign chosen on the estimate's hemisphere first (X and -X are the same point),
/// as quatfeat::nativeError does for the feature quaternion.
inline Eigen::Vector3d nativeError(const SpherePoint& truth, const SpherePoint& estimate) {
  const SpherePoint t = truth.homogeneous().dot(estimate.homogeneous()) < 0.0
                            ? SpherePoint::FromHomogeneous(-truth.homogeneous())
                            : truth;
  return t.boxminus(estimate);
}

static_assert(isPointParameterization<SpherePoint>);

}  // namespace quatfeat::triangulation

#endif  // QUATFEAT_TRIANGULATION_HAVE_SPHERE
