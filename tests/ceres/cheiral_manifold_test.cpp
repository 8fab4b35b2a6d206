// CheiralFeatureQuaternionManifold and CheiralityActiveSet (docs/cheirality.md): Ceres'
// manifold invariants inside the hemisphere b >= 0, the boundary behaviour by its own tests,
// and small solves in which the unconstrained manifold sends a point through infinity.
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

Eigen::Vector4d randomHemisphere(test::Random& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector4d v(n(rng.engine()), n(rng.engine()), n(rng.engine()), n(rng.engine()));
  return cheiralRepresentative(Eigen::Vector4d(v / v.norm()));
}

TEST(CeresCheiralManifold, InvariantsHoldInsideTheHemisphere) {
  const CheiralFeatureQuaternionManifold manifold;
  // A manifold that can be held, held: inside the hemisphere it is the same manifold.
  const bool held = true;
  const CheiralFeatureQuaternionManifold holdable(&held);
  test::Random rng(5);
  int checked = 0;
  while (checked < 300) {
    const Eigen::Vector4d x = randomHemisphere(rng);
    const Eigen::Vector4d y = randomHemisphere(rng);
    const Eigen::Vector3d delta = 0.3 * rng.gaussian3();
    // Ceres' matchers also take Plus(x, +-delta) and numeric derivatives near x: stay
    // clear of the boundary so that no step there is stopped.
    if (x(3) < 0.5 || boxplusCoeffs(x, delta)(3) < 0.1 || boxplusCoeffs(x, -delta)(3) < 0.1) {
      continue;
    }
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, Vector(x), Vector(delta), Vector(y), 1e-9);
    {  // the macro declares its locals: one scope each
      EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(holdable, Vector(x), Vector(delta), Vector(y), 1e-9);
    }
    ++checked;
  }
}

TEST(CeresCheiralManifold, PlusIsFeatureQuaternionPlusUnlessTheStepCrossesInfinity) {
  const CheiralFeatureQuaternionManifold cheiral;
  const FeatureQuaternionManifold plain;
  test::Random rng(9);
  int same = 0, stopped = 0;
  for (int i = 0; i < 5000; ++i) {
    const Eigen::Vector4d x = randomHemisphere(rng);
    const Eigen::Vector3d d = 0.8 * rng.gaussian3();
    Eigen::Vector4d a, b;
    ASSERT_TRUE(cheiral.Plus(x.data(), d.data(), a.data()));
    ASSERT_TRUE(plain.Plus(x.data(), d.data(), b.data()));
    ASSERT_GE(a(3), 0.0);
    if (b(3) >= 0.0 && d.norm() < 3.0) {
      EXPECT_EQ(a, b);
      ++same;
    } else {
      EXPECT_EQ(a(3), 0.0);
      ++stopped;
    }
  }
  EXPECT_GT(same, 1000);
  EXPECT_GT(stopped, 500);
}

TEST(CeresCheiralManifold, OutOfDomainPointIsTreatedAsItsRepresentative) {
  const CheiralFeatureQuaternionManifold manifold;
  const Eigen::Vector4d x = Eigen::Vector4d(0.2, -0.1, 0.5, -0.8).normalized();
  const Eigen::Vector3d d(0.01, 0.02, -0.03);
  Eigen::Vector4d a, b;
  const Eigen::Vector4d minus_x = -x;
  manifold.Plus(x.data(), d.data(), a.data());
  manifold.Plus(minus_x.data(), d.data(), b.data());
  EXPECT_EQ(a, b);
  EXPECT_GT(a(3), 0.0);
}

TEST(CeresCheiralManifold, HeldPointMovesOnlyAlongThePlaneAtInfinity) {
  bool held = false;
  const CheiralFeatureQuaternionManifold manifold(&held);
  const Eigen::Vector4d x(0.6, 0.0, 0.8, 0.0);
  double J[12];
  double F[12];
  FeatureQuaternionManifold().PlusJacobian(x.data(), F);
  // Not held: the full F, and a step inward reaches finite depth.
  manifold.PlusJacobian(x.data(), J);
  for (int k = 0; k < 12; ++k) EXPECT_EQ(J[k], F[k]);
  const Eigen::Vector3d inward = -0.1 * x.head<3>();
  Eigen::Vector4d r;
  manifold.Plus(x.data(), inward.data(), r.data());
  EXPECT_GT(r(3), 0.0);
  held = true;
  manifold.PlusJacobian(x.data(), J);
  for (int k = 0; k < 9; ++k) EXPECT_EQ(J[k], F[k]);
  for (int k = 9; k < 12; ++k) EXPECT_EQ(J[k], 0.0);
  // RightMultiplyByPlusJacobian is A J with that J.
  const Eigen::Matrix<double, 2, 4, Eigen::RowMajor> A =
      (Eigen::Matrix<double, 2, 4, Eigen::RowMajor>() << 1, 2, 3, 4, -5, 6, -7, 8).finished();
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> AJ;
  manifold.RightMultiplyByPlusJacobian(x.data(), 2, A.data(), AJ.data());
  const Eigen::Map<const Eigen::Matrix<double, 4, 3, Eigen::RowMajor>> Jm(J);
  EXPECT_LE((AJ - A * Jm).norm(), 1e-15);
  // Ceres' own checks of the held Plus and its Jacobians (numeric derivatives of Plus).
  EXPECT_THAT(manifold, XPlusZeroIsXAt(Vector(x), 1e-14));
  EXPECT_THAT(manifold, HasCorrectPlusJacobianAt(Vector(x), 1e-9));
  EXPECT_THAT(manifold, HasCorrectRightMultiplyByPlusJacobianAt(Vector(x), 1e-12));
  // Plus keeps b exactly 0 whatever the step, and moves the direction by the tangential
  // part: it is cheiralBoxplus of a held point, bit for bit.
  const Eigen::Vector3d v = x.head<3>();
  const Eigen::Vector3d t(0.8, 0.0, -0.6);
  for (const double along : {-0.5, 0.0, 0.5}) {
    const Eigen::Vector3d d = along * v + 0.1 * t;
    manifold.Plus(x.data(), d.data(), r.data());
    EXPECT_EQ(r(3), 0.0);
    EXPECT_NEAR(r.norm(), 1.0, 1e-15);
    Eigen::Vector4d expected = boxplusCoeffs(x, Eigen::Vector3d(0.1 * t));
    EXPECT_LE((r.head<3>() - expected.head<3>().normalized()).norm(), 1e-15);
    bool stopped = false;
    EXPECT_EQ(r, cheiralBoxplus(x, d, AtInfinity::kHeld, &stopped));
    EXPECT_TRUE(stopped);
  }
  // A finite point is never held.
  const Eigen::Vector4d finite = Eigen::Vector4d(0.6, 0.0, 0.8, 1e-3).normalized();
  manifold.PlusJacobian(finite.data(), J);
  FeatureQuaternionManifold().PlusJacobian(finite.data(), F);
  for (int k = 0; k < 12; ++k) EXPECT_EQ(J[k], F[k]);
  // Released: the full F again, and the inward step leaves.
  held = false;
  manifold.PlusJacobian(x.data(), J);
  FeatureQuaternionManifold().PlusJacobian(x.data(), F);
  for (int k = 0; k < 12; ++k) EXPECT_EQ(J[k], F[k]);
  manifold.Plus(x.data(), inward.data(), r.data());
  EXPECT_GT(r(3), 0.0);
  // The stateless manifold is never held: its Plus is cheiralBoxplus of a free point.
  const CheiralFeatureQuaternionManifold stateless;
  stateless.PlusJacobian(x.data(), J);
  for (int k = 0; k < 12; ++k) EXPECT_EQ(J[k], F[k]);
  Eigen::Vector4d s;
  stateless.Plus(x.data(), inward.data(), s.data());
  EXPECT_EQ(s, r);
  EXPECT_EQ(s, cheiralBoxplus(x, inward, AtInfinity::kFree));
}

// Three cameras on the x axis observing `truth` exactly; the point block starts at `start`.
struct TinyProblem {
  std::vector<std::vector<double>> cameras;
  Eigen::Vector4d point;
  std::vector<Eigen::Vector2d> observations;

  TinyProblem(const Eigen::Vector4d& truth, const Eigen::Vector4d& start) : point(start) {
    cameras = test::cheiralTestCameras();
    for (auto& c : cameras) {
      double u[2] = {0.0, 0.0};
      EXPECT_TRUE(balProjectHomogeneous(c.data(), truth.data(), truth(3), u));
      observations.emplace_back(u[0], u[1]);
    }
  }

  // Solves with the given manifold, or with the point added to the active set; returns the
  // summary.
  ceres::Solver::Summary solve(ceres::Manifold* manifold, CheiralityActiveSet* active_set) {
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(active_set != nullptr ? active_set->problemOptions(po) : po);
    for (std::size_t i = 0; i < cameras.size(); ++i) {
      problem.AddResidualBlock(
          new BalHomogeneousAnalyticCost(observations[i].x(), observations[i].y()), nullptr,
          cameras[i].data(), point.data());
      problem.SetParameterBlockConstant(cameras[i].data());
    }
    if (active_set != nullptr) {
      active_set->addPoint(&problem, point.data());
    } else {
      problem.SetManifold(point.data(), manifold);
    }
    return test::solveTinyProblem(&problem);
  }
};

using test::kBehind;
using test::kFarInFront;

TEST(CeresCheiralManifold, UnconstrainedManifoldCrossesInfinityButCheiralDoesNot) {
  TinyProblem plain_problem(kBehind, kFarInFront);
  FeatureQuaternionManifold plain;
  plain_problem.solve(&plain, nullptr);
  const double* c = plain_problem.cameras[1].data();
  const auto sideIn = [&](const Eigen::Vector4d& X) {
    Eigen::Vector4d Xc;
    Xc << X.head<3>() + X(3) * Eigen::Vector3d(c[3], c[4], c[5]), X(3);
    return sideOf(Xc, -1);
  };
  ASSERT_EQ(sideIn(kFarInFront), Side::kInFront);
  EXPECT_EQ(sideIn(plain_problem.point), Side::kBehind);

  TinyProblem cheiral_problem(kBehind, kFarInFront);
  CheiralityActiveSet active_set;
  const ceres::Solver::Summary summary = cheiral_problem.solve(nullptr, &active_set);
  EXPECT_EQ(cheiral_problem.point(3), 0.0);  // stopped at infinity, exactly
  EXPECT_EQ(sideIn(cheiral_problem.point), Side::kInFront);
  EXPECT_EQ(active_set.numHeld(), 1);
  EXPECT_TRUE(active_set.isHeld(cheiral_problem.point.data()));
  EXPECT_EQ(summary.termination_type, ceres::CONVERGENCE) << summary.message;
  // The constrained optimum: a point at infinity projects alike in these three cameras (pure
  // translations), so the best direction fits the mean observation, -(0.3, 0.2)/400 in
  // normalized coordinates: the direction -(0.3, 0.2, 400), in front.
  const Eigen::Vector3d bearing = -Eigen::Vector3d(0.3, 0.2, 400.0).normalized();
  EXPECT_LE((cheiral_problem.point.head<3>() - bearing).norm(), 1e-9)
      << cheiral_problem.point.transpose();
}

TEST(CeresCheiralManifold, PointAtInfinityComesBackToFiniteDepth) {
  // Truth at depth 10 in front; start exactly at infinity along the true bearing.
  const Eigen::Vector4d truth = Eigen::Vector4d(0.5, -0.3, -10.0, 1.0).normalized();
  Eigen::Vector4d start;
  start << truth.head<3>().normalized(), 0.0;
  TinyProblem problem(truth, start);
  CheiralityActiveSet active_set;
  const ceres::Solver::Summary summary = problem.solve(nullptr, &active_set);
  EXPECT_LT(summary.final_cost, 1e-16) << summary.message;
  EXPECT_LE((problem.point - truth).norm(), 1e-8) << problem.point.transpose();
  EXPECT_EQ(active_set.numHeld(), 0);
  EXPECT_FALSE(active_set.isHeld(problem.point.data()));
}

TEST(CeresCheiralManifold, TruePointAtInfinityIsReachedFromFiniteDepth) {
  const Eigen::Vector4d truth(0.1, 0.05, -1.0, 0.0);
  const Eigen::Vector4d start = Eigen::Vector4d(0.1, 0.05, -1.0, 0.25).normalized();
  TinyProblem problem(truth.normalized(), start);
  CheiralityActiveSet active_set;
  const ceres::Solver::Summary summary = problem.solve(nullptr, &active_set);
  EXPECT_LT(summary.final_cost, 1e-16) << summary.message;
  EXPECT_GE(problem.point(3), 0.0);
  EXPECT_LT(problem.point(3), 1e-8);
}

}  // namespace
}  // namespace quatfeat
