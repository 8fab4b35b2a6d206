// FeatureQuaternionManifold against Ceres' own invariant matchers (docs/math.md section 8) and
// against the library's boxplus/boxminus/F, which it must reproduce exactly.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <ceres/manifold.h>
// No include guard and a file-level namespace: included exactly once, here.
#include <ceres/manifold_test_utils.h>

#include "quatfeat/ceres.hpp"
#include "support/test_utils.hpp"

namespace quatfeat {
namespace {

using ceres::Vector;  // the dynamic vectors the matchers take
// EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD names its matchers unqualified.
using ceres::HasCorrectMinusJacobianAt;
using ceres::HasCorrectPlusJacobianAt;
using ceres::HasCorrectRightMultiplyByPlusJacobianAt;
using ceres::MinusPlusIsIdentityAt;
using ceres::MinusPlusJacobianIsIdentityAt;
using ceres::PlusMinusIsIdentityAt;
using ceres::XMinusXIsZeroAt;
using ceres::XPlusZeroIsXAt;

constexpr double kTolerance = 1e-9;

Vector toVector(const Eigen::Vector4d& v) { return Vector(v); }
Vector toVector(const Eigen::Vector3d& v) { return Vector(v); }

// A point at infinity: b = 0 exactly.
Eigen::Vector4d randomAtInfinity(test::Random& rng) {
  Eigen::Vector4d v;
  v << rng.unitVector(), 0.0;
  return v;
}

void expectInvariants(const Eigen::Vector4d& x, const Eigen::Vector3d& delta,
                      const Eigen::Vector4d& y) {
  const FeatureQuaternionManifold manifold;
  const Vector xv = toVector(x);
  const Vector dv = toVector(delta);
  const Vector yv = toVector(y);
  { EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, xv, dv, yv, kTolerance); }
}

TEST(CeresFeatureQuaternionManifold, Sizes) {
  const FeatureQuaternionManifold manifold;
  EXPECT_EQ(manifold.AmbientSize(), 4);
  EXPECT_EQ(manifold.TangentSize(), 3);
}

TEST(CeresFeatureQuaternionManifold, InvariantsHoldAtRandomPoints) {
  test::Random rng(20261212);
  std::uniform_real_distribution<double> angle(0.0, 3.0);  // |delta| < pi
  for (int trial = 0; trial < 1000; ++trial) {
    const Eigen::Vector4d x = rng.unitQuaternion();
    const Eigen::Vector3d delta = angle(rng.engine()) * rng.unitVector();
    const Eigen::Vector4d y = rng.unitQuaternion();
    SCOPED_TRACE(trial);
    expectInvariants(x, delta, y);
  }
}

TEST(CeresFeatureQuaternionManifold, InvariantsHoldForZeroAndNearLimitDeltas) {
  test::Random rng(7);
  // |delta| = pi is where Log wraps; pi - 1e-5 still returns delta to 1e-9.
  const double magnitudes[] = {0.0, 1e-4, 0.1, M_PI / 2.0, M_PI - 1e-3, M_PI - 1e-5};
  for (const double m : magnitudes) {
    for (int trial = 0; trial < 50; ++trial) {
      const Eigen::Vector4d x = rng.unitQuaternion();
      const Eigen::Vector4d y = rng.unitQuaternion();
      SCOPED_TRACE(m);
      expectInvariants(x, m * rng.unitVector(), y);
    }
  }
}

// For |delta| = 1e-8 the relative tolerance 1e-9 asks Minus(Plus(x, delta), x) for an
// absolute error of 1e-17, below the rounding of the stored unit quaternion Plus returns
// (half an ulp of its coefficients, ~5e-17): no unit-quaternion manifold can meet it in
// double precision, Ceres' EigenQuaternionManifold included (checked below). Tiny deltas
// are therefore held to an absolute 8 ulps, and every delta-independent invariant
// (Jacobians, Plus(x, 0), Minus(x, x)) to 1e-9 as everywhere else.
TEST(CeresFeatureQuaternionManifold, InvariantsHoldForTinyDeltasToRounding) {
  test::Random rng(8);
  for (const double m : {1e-8, 1e-12}) {
    const double tolerance = 8.0 * std::numeric_limits<double>::epsilon() / m;
    for (int trial = 0; trial < 50; ++trial) {
      const FeatureQuaternionManifold manifold;
      const Vector x = toVector(rng.unitQuaternion());
      const Vector delta = toVector(Eigen::Vector3d(m * rng.unitVector()));
      const Vector y = toVector(rng.unitQuaternion());
      SCOPED_TRACE(m);
      { EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, x, delta, y, tolerance); }
      { EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, x, Vector(Vector::Zero(3)), y, kTolerance); }
    }
  }
}

// The round trip at |delta| = 1e-8 is as accurate as Ceres' own quaternion manifold's.
TEST(CeresFeatureQuaternionManifold, TinyDeltaRoundTripAsAccurateAsCeresQuaternion) {
  test::Random rng(10);
  const FeatureQuaternionManifold ours;
  const ceres::EigenQuaternionManifold theirs;
  double worst_ours = 0.0;
  double worst_theirs = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector4d x = rng.unitQuaternion();
    const Eigen::Vector3d delta = 1e-8 * rng.unitVector();
    Eigen::Vector4d y;
    Eigen::Vector3d back;
    ours.Plus(x.data(), delta.data(), y.data());
    ours.Minus(y.data(), x.data(), back.data());
    worst_ours = std::max(worst_ours, (back - delta).norm());
    theirs.Plus(x.data(), delta.data(), y.data());
    theirs.Minus(y.data(), x.data(), back.data());
    worst_theirs = std::max(worst_theirs, (back - delta).norm());
  }
  EXPECT_LT(worst_ours, 8.0 * std::numeric_limits<double>::epsilon());
  EXPECT_LE(worst_ours, 2.0 * worst_theirs);
}

TEST(CeresFeatureQuaternionManifold, InvariantsHoldAtInfinity) {
  test::Random rng(11);
  std::uniform_real_distribution<double> angle(0.0, 3.0);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector4d x = randomAtInfinity(rng);
    const Eigen::Vector4d y = (trial % 2 == 0) ? randomAtInfinity(rng) : rng.unitQuaternion();
    SCOPED_TRACE(trial);
    expectInvariants(x, angle(rng.engine()) * rng.unitVector(), y);
    // The reverse: a finite x, y at infinity.
    expectInvariants(rng.unitQuaternion(), angle(rng.engine()) * rng.unitVector(), x);
  }
}

TEST(CeresFeatureQuaternionManifold, InvariantsHoldAtSpecialPoints) {
  // The frame origin [0 0 0 1], its antipode, y = -x (the same point, Log angle pi) and
  // y = x.
  test::Random rng(3);
  const Eigen::Vector4d origin(0.0, 0.0, 0.0, 1.0);
  const Eigen::Vector4d x = rng.unitQuaternion();
  expectInvariants(origin, Eigen::Vector3d(0.3, -0.2, 0.1), -origin);
  expectInvariants(-origin, Eigen::Vector3d(1e-8, 0.0, 0.0), origin);
  expectInvariants(x, Eigen::Vector3d::Zero(), -x);
  expectInvariants(x, Eigen::Vector3d(0.0, 0.0, 0.5), x);
}

// Plus is the library's boxplus and Minus its boxminus, bit for bit; the Jacobians are F
// and F^T.
TEST(CeresFeatureQuaternionManifold, MatchesLibraryExactly) {
  test::Random rng(5);
  std::uniform_real_distribution<double> angle(0.0, 3.0);
  const FeatureQuaternionManifold manifold;
  for (int trial = 0; trial < 500; ++trial) {
    const Eigen::Vector4d x = (trial % 5 == 0) ? randomAtInfinity(rng) : rng.unitQuaternion();
    const Eigen::Vector4d y = rng.unitQuaternion();
    const Eigen::Vector3d delta = angle(rng.engine()) * rng.unitVector();
    const FeatureQuaterniond fx = FeatureQuaterniond::FromUnitCoeffsUnchecked(x);
    const FeatureQuaterniond fy = FeatureQuaterniond::FromUnitCoeffsUnchecked(y);

    Eigen::Vector4d plus;
    ASSERT_TRUE(manifold.Plus(x.data(), delta.data(), plus.data()));
    const Eigen::Vector4d expected_plus = fx.boxplus(delta).coeffs();
    for (int i = 0; i < 4; ++i) EXPECT_EQ(plus(i), expected_plus(i));
    // In place (x_plus_delta aliasing x) gives the same.
    Eigen::Vector4d in_place = x;
    ASSERT_TRUE(manifold.Plus(in_place.data(), delta.data(), in_place.data()));
    EXPECT_EQ(in_place, plus);

    Eigen::Vector3d minus;
    ASSERT_TRUE(manifold.Minus(y.data(), x.data(), minus.data()));
    const Eigen::Vector3d expected_minus = fy.boxminus(fx);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(minus(i), expected_minus(i));

    Eigen::Matrix<double, 4, 3, Eigen::RowMajor> plus_jacobian;
    ASSERT_TRUE(manifold.PlusJacobian(x.data(), plus_jacobian.data()));
    EXPECT_EQ(plus_jacobian, fx.plusJacobian());

    Eigen::Matrix<double, 3, 4, Eigen::RowMajor> minus_jacobian;
    ASSERT_TRUE(manifold.MinusJacobian(x.data(), minus_jacobian.data()));
    EXPECT_EQ(minus_jacobian, fx.minusJacobian());
  }
}

// boxplus' Newton-step renormalization keeps the norm at 1 to rounding over many steps.
TEST(CeresFeatureQuaternionManifold, RepeatedPlusStaysUnit) {
  test::Random rng(12);
  std::uniform_real_distribution<double> angle(0.0, 3.0);
  const FeatureQuaternionManifold manifold;
  Eigen::Vector4d x = rng.unitQuaternion();
  double worst = 0.0;
  for (int step = 0; step < 100000; ++step) {
    const Eigen::Vector3d delta = angle(rng.engine()) * rng.unitVector();
    Eigen::Vector4d next;
    ASSERT_TRUE(manifold.Plus(x.data(), delta.data(), next.data()));
    x = next;
    worst = std::max(worst, std::abs(x.norm() - 1.0));
  }
  EXPECT_LT(worst, 8.0 * std::numeric_limits<double>::epsilon());
}

TEST(CeresFeatureQuaternionManifold, RightMultiplyByPlusJacobianHandlesAnyRowCount) {
  test::Random rng(9);
  const FeatureQuaternionManifold manifold;
  const Eigen::Vector4d x = rng.unitQuaternion();
  // Zero rows: nothing is read or written.
  double untouched = 42.0;
  EXPECT_TRUE(manifold.RightMultiplyByPlusJacobian(x.data(), 0, nullptr, &untouched));
  EXPECT_EQ(untouched, 42.0);

  const Eigen::Matrix<double, 4, 3> F =
      FeatureQuaterniond::FromUnitCoeffsUnchecked(x).plusJacobian();
  for (int rows = 1; rows <= 9; ++rows) {
    using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    const RowMajor A = RowMajor::Random(rows, 4);
    RowMajor AF(rows, 3);
    ASSERT_TRUE(manifold.RightMultiplyByPlusJacobian(x.data(), rows, A.data(), AF.data()));
    EXPECT_LT((AF - A * F).norm(), 1e-14 * (1.0 + A.norm()));
  }
}

}  // namespace
}  // namespace quatfeat
