// Shared helpers of the core tests: the scalar types they are typed over, seeded random
// draws and per-scalar tolerances.
#pragma once

#include <cmath>
#include <random>
#include <type_traits>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "support/numeric_jacobian.hpp"
#include "quatfeat/quatfeat.hpp"

namespace quatfeat {
namespace test {

using ScalarTypes = ::testing::Types<float, double>;

/// Unit roundoff-scaled tolerance for values of order 1 computed in a few operations.
template <typename Scalar>
double valueTolerance() {
  return std::is_same<Scalar, float>::value ? 2e-6 : 1e-14;
}

/// Base fixture of the typed core tests: the types and tolerances for one Scalar.
template <typename ScalarT>
class TypedFixture : public ::testing::Test {
 public:
  using Scalar = ScalarT;
  using FQ = FeatureQuaternion<Scalar>;
  using V2 = Eigen::Matrix<Scalar, 2, 1>;
  using V3 = Eigen::Matrix<Scalar, 3, 1>;
  using V4 = Eigen::Matrix<Scalar, 4, 1>;
  using V6 = Eigen::Matrix<Scalar, 6, 1>;
  using M3 = Eigen::Matrix<Scalar, 3, 3>;
  using M23 = Eigen::Matrix<Scalar, 2, 3>;
  static double tol() { return valueTolerance<Scalar>(); }
  static double jtol() { return jacobianTolerance<Scalar>(); }
};

/// A seeded generator; every draw is made in double and cast, so float and double tests
/// see the same geometry.
class Random {
 public:
  explicit Random(unsigned seed) : gen_(seed) {}

  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(gen_);
  }
  double normal() { return std::normal_distribution<double>(0.0, 1.0)(gen_); }

  Eigen::Vector3d gaussian3() { return Eigen::Vector3d(normal(), normal(), normal()); }
  Eigen::Vector3d unitVector() {
    for (;;) {
      const Eigen::Vector3d g = gaussian3();
      if (g.norm() > 1e-6) return g.normalized();
    }
  }
  Eigen::Vector4d unitQuaternion() {
    for (;;) {
      const Eigen::Vector4d g(normal(), normal(), normal(), normal());
      if (g.norm() > 1e-6) return g.normalized();
    }
  }
  /// A uniformly random rotation matrix.
  Eigen::Matrix3d rotation() { return Eigen::Quaterniond(unitQuaternion()).toRotationMatrix(); }

  template <typename Scalar>
  Eigen::Matrix<Scalar, 3, 1> unitVector() {
    return unitVector().cast<Scalar>();
  }
  template <typename Scalar>
  FeatureQuaternion<Scalar> feature() {
    return FeatureQuaternion<Scalar>::FromCoeffs(unitQuaternion().cast<Scalar>());
  }
  template <typename Scalar>
  Eigen::Matrix<Scalar, 3, 3> rotation() {
    // Re-orthonormalize after the cast so float rotations are rotations to float precision.
    const Eigen::Quaternion<Scalar> q(unitQuaternion().cast<Scalar>());
    return q.normalized().toRotationMatrix();
  }

  std::mt19937& engine() { return gen_; }

 private:
  std::mt19937 gen_;
};

/// The depths every conversion and Jacobian is checked at (1e-3 to 1e9; docs/math.md).
inline const double kDepths[] = {1e-3, 1e-2, 0.1, 1.0, 10.0, 1e2, 1e3, 1e5, 1e7, 1e9};

}  // namespace test
}  // namespace quatfeat
