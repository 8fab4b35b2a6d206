// CheiralInverseDepthManifold and CheiralityActiveSet with anchored inverse-depth points
// (bal_inverse_depth.hpp): Ceres' manifold invariants inside the half-space side * rho >= 0,
// the clamp at rho = 0, holding at infinity by its own tests, and small solves in which the
// Euclidean block sends a point through infinity.
#include <cmath>
#include <random>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <ceres/ceres.h>
// No include guard and a file-level namespace: included exactly once, here.
#include <ceres/manifold_test_utils.h>

#include "quatfeat/ceres.hpp"
#include "quatfeat/ceres/cheiral_manifold.hpp"
#include "cheiral_test_problem.hpp"
#include "support/test_utils.hpp"

namespace quatfeat {
namespace {

using ceres::HasCorrectMinusJacobianAt;
using ceres::HasCorrectPlusJacobianAt;
using ceres::HasCorrectRightMultiplyByPlusJacobianAt;
using ceres::MinusPlusIsIdentityAt;
using ceres::MinusPlusJacobianIsIdentityAt;
using ceres::PlusMinusIsIdentityAt;
using ceres::Vector;
using ceres::XMinusXIsZeroAt;
using ceres::XPlusZeroIsXAt;

using RowMajor3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

// [alpha, beta, rho] with alpha, beta ~ N(0, 0.5) and side * rho uniform in [lo, hi].
Eigen::Vector3d randomPoint(test::Random& rng, double side, double lo, double hi) {
  std::normal_distribution<double> n(0.0, 0.5);
  std::uniform_real_distribution<double> u(lo, hi);
  return Eigen::Vector3d(n(rng.engine()), n(rng.engine()), side * u(rng.engine()));
}

Eigen::Vector3d plus(const ceres::Manifold& manifold, const Eigen::Vector3d& x,
                     const Eigen::Vector3d& d) {
  Eigen::Vector3d r;
  EXPECT_TRUE(manifold.Plus(x.data(), d.data(), r.data()));
  return r;
}

RowMajor3 plusJacobian(const ceres::Manifold& manifold, const Eigen::Vector3d& x) {
  RowMajor3 J;
  EXPECT_TRUE(manifold.PlusJacobian(x.data(), J.data()));
  return J;
}

TEST(CeresCheiralInverseDepthManifold, InvariantsHoldInsideTheDomain) {
  test::Random rng(5);
  for (const double side : {1.0, -1.0}) {
    const CheiralInverseDepthManifold manifold(side);
    // A manifold that can be held, held: inside the domain it is the same manifold.
    const bool held = true;
    const CheiralInverseDepthManifold holdable(side, &held);
    EXPECT_EQ(manifold.AmbientSize(), 3);
    EXPECT_EQ(manifold.TangentSize(), 3);
    EXPECT_EQ(manifold.side(), side);
    EXPECT_EQ(holdable.side(), side);
    int checked = 0;
    while (checked < 300) {
      const Eigen::Vector3d x = randomPoint(rng, side, 0.1, 2.0);
      const Eigen::Vector3d y = randomPoint(rng, side, 0.0, 2.0);
      const Eigen::Vector3d delta = 0.3 * rng.gaussian3();
      // Ceres' matchers also take Plus(x, delta) and numeric derivatives near x: stay clear
      // of the boundary so that no step there is clamped.
      if (side * (x(2) + delta(2)) < 0.05 || side * (x(2) - delta(2)) < 0.05) continue;
      SCOPED_TRACE(side);
      EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, Vector(x), Vector(delta), Vector(y), 1e-9);
      {  // the macro declares its locals: one scope each
        EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(holdable, Vector(x), Vector(delta), Vector(y), 1e-9);
      }
      ++checked;
    }
  }
}

TEST(CeresCheiralInverseDepthManifold, PlusIsEuclideanUnlessRhoWouldCross) {
  for (const double side : {1.0, -1.0}) {
    SCOPED_TRACE(side);
    const CheiralInverseDepthManifold manifold(side);
    const Eigen::Vector3d x(0.1, -0.2, side * 0.3);
    // Steps that keep side * rho >= 0: x + d, bit for bit.
    for (const double d_rho : {0.5, 0.0, -0.2}) {
      const Eigen::Vector3d d(0.05, 0.07, side * d_rho);
      const Eigen::Vector3d r = plus(manifold, x, d);
      EXPECT_EQ(r(0), x(0) + d(0));
      EXPECT_EQ(r(1), x(1) + d(1));
      EXPECT_EQ(r(2), x(2) + d(2));
    }
    // Steps that would cross: rho stops at exactly 0, alpha and beta take the whole step.
    for (const double d_rho : {-0.3, -0.30000001, -0.5, -7.0, -1e300}) {
      const Eigen::Vector3d d(0.05, 0.07, side * d_rho);
      const Eigen::Vector3d r = plus(manifold, x, d);
      EXPECT_EQ(r(0), x(0) + d(0));
      EXPECT_EQ(r(1), x(1) + d(1));
      EXPECT_EQ(r(2), 0.0) << d_rho;
      // Minus then gives the step to the boundary point.
      Eigen::Vector3d back;
      ASSERT_TRUE(manifold.Minus(r.data(), x.data(), back.data()));
      EXPECT_EQ(back(0), (x(0) + d(0)) - x(0));
      EXPECT_EQ(back(1), (x(1) + d(1)) - x(1));
      EXPECT_EQ(back(2), -x(2));
    }
    // At infinity, an outward step stays there and an inward one leaves.
    const Eigen::Vector3d at_infinity(0.1, -0.2, 0.0);
    EXPECT_EQ(plus(manifold, at_infinity, Eigen::Vector3d(0.0, 0.0, -side * 0.1))(2), 0.0);
    EXPECT_EQ(plus(manifold, at_infinity, Eigen::Vector3d(0.0, 0.0, side * 0.1))(2), side * 0.1);
    // The Jacobians of the stateless manifold are the identity everywhere.
    EXPECT_EQ(plusJacobian(manifold, x), RowMajor3::Identity());
    EXPECT_EQ(plusJacobian(manifold, at_infinity), RowMajor3::Identity());
  }
}

TEST(CeresCheiralInverseDepthManifold, NeverLeavesTheDomain) {
  test::Random rng(17);
  std::uniform_int_distribution<int> exponent(-3, 12);
  std::bernoulli_distribution on_boundary(0.2);
  for (const double side : {1.0, -1.0}) {
    const CheiralInverseDepthManifold manifold(side);
    const bool held = true;
    const CheiralInverseDepthManifold holdable(side, &held);
    int clamped = 0;
    for (int i = 0; i < 5000; ++i) {
      Eigen::Vector3d x = randomPoint(rng, side, 0.0, 3.0);
      if (on_boundary(rng.engine())) x(2) = 0.0;
      const Eigen::Vector3d d =
          Eigen::Vector3d(std::pow(10.0, exponent(rng.engine())) * rng.gaussian3());
      for (const CheiralInverseDepthManifold* m : {&manifold, &holdable}) {
        const Eigen::Vector3d r = plus(*m, x, d);
        ASSERT_TRUE(r.allFinite()) << x.transpose() << " + " << d.transpose();
        ASSERT_GE(side * r(2), 0.0) << x.transpose() << " + " << d.transpose();
        if (side < 0.0) {
          ASSERT_LE(r(2), 0.0);
        }
        EXPECT_EQ(r(0), x(0) + d(0));
        EXPECT_EQ(r(1), x(1) + d(1));
        if (r(2) == 0.0 && x(2) + d(2) != 0.0) ++clamped;
      }
    }
    EXPECT_GT(clamped, 2000);
  }
}

TEST(CeresCheiralInverseDepthManifold, HeldPointKeepsRhoAtZero) {
  for (const double side : {1.0, -1.0}) {
    SCOPED_TRACE(side);
    bool held = false;
    const CheiralInverseDepthManifold manifold(side, &held);
    const Eigen::Vector3d x(0.1, -0.2, 0.0);
    const Eigen::Vector3d inward(0.03, -0.04, side * 0.5);
    // Not held: the identity, and a step inward reaches finite depth.
    EXPECT_EQ(plusJacobian(manifold, x), RowMajor3::Identity());
    EXPECT_EQ(plus(manifold, x, inward), Eigen::Vector3d(x + inward));

    held = true;
    RowMajor3 expected = RowMajor3::Identity();
    expected(2, 2) = 0.0;
    const RowMajor3 J = plusJacobian(manifold, x);
    EXPECT_EQ(J, expected);
    // RightMultiplyByPlusJacobian is A J with that J.
    const Eigen::Matrix<double, 2, 3, Eigen::RowMajor> A =
        (Eigen::Matrix<double, 2, 3, Eigen::RowMajor>() << 1, -2, 3, -5, 6, -7).finished();
    Eigen::Matrix<double, 2, 3, Eigen::RowMajor> AJ;
    ASSERT_TRUE(manifold.RightMultiplyByPlusJacobian(x.data(), 2, A.data(), AJ.data()));
    const Eigen::Matrix<double, 2, 3, Eigen::RowMajor> expected_AJ = A * J;
    EXPECT_EQ(AJ, expected_AJ);
    // Ceres' own checks of the held Jacobians (the numeric derivative of Plus included).
    EXPECT_THAT(manifold, HasCorrectPlusJacobianAt(Vector(x), 1e-9));
    EXPECT_THAT(manifold, HasCorrectRightMultiplyByPlusJacobianAt(Vector(x), 1e-12));
    // Plus drops the step's rho, whatever its sign; alpha and beta move.
    for (const double d_rho : {-0.5, 0.0, 0.5}) {
      const Eigen::Vector3d d(0.03, -0.04, d_rho);
      const Eigen::Vector3d r = plus(manifold, x, d);
      EXPECT_EQ(r(0), x(0) + d(0));
      EXPECT_EQ(r(1), x(1) + d(1));
      EXPECT_EQ(r(2), 0.0);
    }
    // A point off the boundary is never held.
    const Eigen::Vector3d finite(0.1, -0.2, side * 1e-3);
    EXPECT_EQ(plusJacobian(manifold, finite), RowMajor3::Identity());
    ASSERT_TRUE(manifold.RightMultiplyByPlusJacobian(finite.data(), 2, A.data(), AJ.data()));
    EXPECT_EQ(AJ, A);
    EXPECT_EQ(plus(manifold, finite, inward), Eigen::Vector3d(finite + inward));
    // Released: the identity again.
    held = false;
    EXPECT_EQ(plusJacobian(manifold, x), RowMajor3::Identity());
    EXPECT_EQ(plus(manifold, x, inward), Eigen::Vector3d(x + inward));
  }
  // The stateless manifold is never held.
  const CheiralInverseDepthManifold shared(1.0);
  const Eigen::Vector3d x(0.1, -0.2, 0.0);
  EXPECT_EQ(plusJacobian(shared, x), RowMajor3::Identity());
  EXPECT_EQ(plus(shared, x, Eigen::Vector3d(0.0, 0.0, 0.5))(2), 0.5);
}

// Three cameras on the x axis observing the homogeneous `truth` exactly; the inverse-depth
// point q, anchored in camera 0, starts at `start`.
struct TinyProblem {
  std::vector<std::vector<double>> cameras;
  Eigen::Vector3d q;
  std::vector<Eigen::Vector2d> observations;

  TinyProblem(const Eigen::Vector4d& truth, const Eigen::Vector3d& start) : q(start) {
    cameras = test::cheiralTestCameras();
    for (auto& c : cameras) {
      double u[2] = {0.0, 0.0};
      EXPECT_TRUE(balProjectHomogeneous(c.data(), truth.data(), truth(3), u));
      observations.emplace_back(u[0], u[1]);
    }
  }

  // The inverse-depth point of X in the anchor camera.
  Eigen::Vector3d inverseDepthOf(const Eigen::Vector4d& X) const {
    Eigen::Vector3d r = Eigen::Vector3d::Constant(std::nan(""));
    EXPECT_TRUE(inverseDepthFromHomogeneous(cameras[0].data(), X, &r));
    return r;
  }

  // Solves with the point added to the active set on `side`, or without one with a
  // Euclidean block; returns the summary.
  ceres::Solver::Summary solve(CheiralityActiveSet* active_set, double side = 1.0) {
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(active_set != nullptr ? active_set->problemOptions(po) : po);
    problem.AddResidualBlock(
        new BalInverseDepthAnchorAnalyticCost(observations[0].x(), observations[0].y()), nullptr,
        cameras[0].data(), q.data());
    for (std::size_t i = 1; i < cameras.size(); ++i) {
      problem.AddResidualBlock(
          new BalInverseDepthAnalyticCost(observations[i].x(), observations[i].y()), nullptr,
          cameras[i].data(), cameras[0].data(), q.data());
    }
    for (auto& c : cameras) problem.SetParameterBlockConstant(c.data());
    if (active_set != nullptr) active_set->addInverseDepthPoint(&problem, q.data(), side);
    return test::solveTinyProblem(&problem);
  }
};

using test::kBehind;
using test::kFarInFront;

TEST(CeresCheiralInverseDepthManifold, EuclideanBlockCrossesInfinityButCheiralDoesNot) {
  TinyProblem plain_problem(kBehind, Eigen::Vector3d::Zero());
  plain_problem.q = plain_problem.inverseDepthOf(kFarInFront);
  ASSERT_GT(plain_problem.q(2), 0.0);
  const Eigen::Vector3d start = plain_problem.q;
  const Eigen::Vector3d behind = plain_problem.inverseDepthOf(kBehind);
  ASSERT_LT(behind(2), 0.0);
  const ceres::Solver::Summary plain_summary = plain_problem.solve(nullptr);
  EXPECT_LT(plain_problem.q(2), 0.0) << plain_problem.q.transpose();
  EXPECT_LT(plain_summary.final_cost, 1e-16) << plain_summary.message;
  EXPECT_LE((plain_problem.q - behind).norm(), 1e-9 * behind.norm()) << plain_problem.q.transpose();

  TinyProblem cheiral_problem(kBehind, start);
  CheiralityActiveSet active_set;
  const ceres::Solver::Summary summary = cheiral_problem.solve(&active_set);
  EXPECT_EQ(cheiral_problem.q(2), 0.0);  // stopped at infinity, exactly
  EXPECT_EQ(active_set.numHeld(), 1);
  EXPECT_TRUE(active_set.isHeld(cheiral_problem.q.data()));
  EXPECT_EQ(summary.termination_type, ceres::CONVERGENCE) << summary.message;
  // The constrained optimum: a point at infinity projects alike in these three cameras (pure
  // translations), at the anchor's normalized point [alpha, beta]; the best one is the mean
  // observation, -(0.3, 0.2)/400 in normalized coordinates.
  EXPECT_NEAR(cheiral_problem.q(0), -0.3 / 400.0, 1e-12) << cheiral_problem.q.transpose();
  EXPECT_NEAR(cheiral_problem.q(1), -0.2 / 400.0, 1e-12) << cheiral_problem.q.transpose();
}

TEST(CeresCheiralInverseDepthManifold, PointAtInfinityComesBackToFiniteDepth) {
  // Truth at depth 10 in front; start exactly at infinity along the anchor's true ray.
  const Eigen::Vector4d truth = Eigen::Vector4d(0.5, -0.3, -10.0, 1.0).normalized();
  TinyProblem problem(truth, Eigen::Vector3d::Zero());
  const Eigen::Vector3d q_true = problem.inverseDepthOf(truth);
  ASSERT_GT(q_true(2), 0.0);
  problem.q << q_true(0), q_true(1), 0.0;
  CheiralityActiveSet active_set;
  const ceres::Solver::Summary summary = problem.solve(&active_set);
  EXPECT_LT(summary.final_cost, 1e-16) << summary.message;
  EXPECT_LE((problem.q - q_true).norm(), 1e-8 * q_true.norm()) << problem.q.transpose();
  EXPECT_EQ(active_set.numHeld(), 0);
  EXPECT_FALSE(active_set.isHeld(problem.q.data()));
}

TEST(CeresCheiralInverseDepthManifold, TruePointAtInfinityIsReachedFromFiniteDepth) {
  const Eigen::Vector4d truth(0.1, 0.05, -1.0, 0.0);
  TinyProblem problem(truth.normalized(), Eigen::Vector3d::Zero());
  problem.q = problem.inverseDepthOf(Eigen::Vector4d(0.1, 0.05, -1.0, 0.25));
  ASSERT_GT(problem.q(2), 0.0);
  CheiralityActiveSet active_set;
  const ceres::Solver::Summary summary = problem.solve(&active_set);
  EXPECT_LT(summary.final_cost, 1e-16) << summary.message;
  EXPECT_GE(problem.q(2), 0.0);
  EXPECT_LT(problem.q(2), 1e-8);
  // The anchor's normalized point of the direction: -P/P_z = (0.1, 0.05).
  EXPECT_NEAR(problem.q(0), 0.1, 1e-9);
  EXPECT_NEAR(problem.q(1), 0.05, 1e-9);
}

TEST(CeresCheiralInverseDepthManifold, PointBehindItsAnchorStaysBehind) {
  // Side -1: a point stored behind its anchor (rho < 0) whose observations are of a far
  // point in front cannot cross to it; it stops at infinity, held.
  const Eigen::Vector4d in_front = Eigen::Vector4d(-0.3, -0.2, -400.0, 1.0).normalized();
  TinyProblem problem(in_front, Eigen::Vector3d::Zero());
  problem.q = problem.inverseDepthOf(Eigen::Vector4d(0.3, 0.2, 400.0, 1.0));
  ASSERT_LT(problem.q(2), 0.0);
  CheiralityActiveSet active_set;
  const ceres::Solver::Summary summary = problem.solve(&active_set, -1.0);
  EXPECT_EQ(problem.q(2), 0.0);
  EXPECT_EQ(active_set.numHeld(), 1);
  EXPECT_TRUE(active_set.isHeld(problem.q.data()));
  EXPECT_EQ(summary.termination_type, ceres::CONVERGENCE) << summary.message;
}

}  // namespace
}  // namespace quatfeat
