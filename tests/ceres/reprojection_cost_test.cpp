// The reprojection cost functions: analytic against autodiff Jacobians on random and
// extreme inputs, tangent Jacobians against central differences through the manifolds,
// and small problems with a point at infinity that must solve.
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "cost_function_checks.hpp"
#include "quatfeat/ceres.hpp"
#include "support/test_utils.hpp"

namespace quatfeat {
namespace {

using quatfeat::test::expectSameEvaluation;
using quatfeat::test::expectTangentJacobiansMatchCentralDifferences;

// ---------------------------------------------------------------- BAL model ---------

// A BAL camera with rotation angle `angle` about a random axis, and the homogeneous
// point that lies `depth` in front of it (BAL cameras look down -z) at a random
// off-axis direction.
struct BalCase {
  double camera[kBalCameraSize];
  Eigen::Vector4d X;  // unit homogeneous point
  Eigen::Vector3d cartesian;
  Eigen::Vector2d observed;
};

BalCase makeBalCase(test::Random& rng, double angle, double depth) {
  std::normal_distribution<double> n(0.0, 1.0);
  BalCase c;
  const Eigen::Vector3d omega = angle * rng.unitVector();
  for (int i = 0; i < 3; ++i) c.camera[i] = omega(i);
  for (int i = 3; i < 6; ++i) c.camera[i] = n(rng.engine());
  c.camera[6] = 500.0 + 50.0 * n(rng.engine());
  c.camera[7] = 0.05 * n(rng.engine());
  c.camera[8] = 0.01 * n(rng.engine());
  const Eigen::Vector3d P(0.3 * n(rng.engine()), 0.3 * n(rng.engine()),
                          -1.0);  // in the camera frame
  const Eigen::Matrix3d R = so3Exp(omega);
  const Eigen::Vector3d t(c.camera[3], c.camera[4], c.camera[5]);
  if (std::isinf(depth)) {
    c.X << R.transpose() * P.normalized(), 0.0;  // P_h = R x at w = 0
    c.cartesian = R.transpose() * (1e12 * P - t);
  } else {
    c.cartesian = R.transpose() * (depth * P - t);
    c.X << c.cartesian, 1.0;
    c.X.normalize();
  }
  c.observed << 10.0 * n(rng.engine()), 10.0 * n(rng.engine());
  return c;
}

void checkBalCase(BalCase c, bool central_differences) {
  const FeatureQuaternionManifold quaternion;
  const ceres::SphereManifold<4> sphere;
  {
    const BalHomogeneousAnalyticCost analytic(c.observed(0), c.observed(1));
    std::unique_ptr<ceres::CostFunction> autodiff(
        BalHomogeneousReprojection::Create(c.observed(0), c.observed(1)));
    const std::vector<double*> blocks{c.camera, c.X.data()};
    expectSameEvaluation(analytic, *autodiff, blocks, 1e-10);
    if (central_differences) {
      expectTangentJacobiansMatchCentralDifferences(analytic, blocks, {nullptr, &quaternion}, 1e-6,
                                                    1e-6);
      expectTangentJacobiansMatchCentralDifferences(analytic, blocks, {nullptr, &sphere}, 1e-6,
                                                    1e-6);
    }
  }
  if (c.X(3) != 0.0) {
    const BalCartesianAnalyticCost analytic(c.observed(0), c.observed(1));
    std::unique_ptr<ceres::CostFunction> autodiff(
        BalCartesianReprojection::Create(c.observed(0), c.observed(1)));
    const std::vector<double*> blocks{c.camera, c.cartesian.data()};
    expectSameEvaluation(analytic, *autodiff, blocks, 1e-10);
    if (central_differences) {
      expectTangentJacobiansMatchCentralDifferences(analytic, blocks, {nullptr, nullptr}, 1e-6,
                                                    1e-6);
    }
  }
}

TEST(CeresBalReprojection, AnalyticMatchesAutodiffAtRandomInputs) {
  test::Random rng(101);
  std::uniform_real_distribution<double> angle(0.0, 3.0);
  std::uniform_real_distribution<double> log_depth(0.0, 3.0);
  for (int trial = 0; trial < 200; ++trial) {
    SCOPED_TRACE(trial);
    checkBalCase(makeBalCase(rng, angle(rng.engine()), std::pow(10.0, log_depth(rng.engine()))),
                 true);
  }
}

TEST(CeresBalReprojection, AnalyticMatchesAutodiffAtExtremeInputs) {
  test::Random rng(102);
  const double angles[] = {0.0, 1e-10, 1e-7, 1e-4, M_PI - 1e-6, M_PI};
  const double depths[] = {1e-3, 1.0, 1e4, 1e9, INFINITY};
  for (const double a : angles) {
    for (const double d : depths) {
      SCOPED_TRACE(::testing::Message() << "angle " << a << " depth " << d);
      BalCase c = makeBalCase(rng, a, d);
      checkBalCase(c, false);
      // The same point with b < 0 (f and -f are the same point).
      c.X = -c.X;
      checkBalCase(c, false);
    }
  }
}

TEST(CeresBalReprojection, HomogeneousAndCartesianAgreeAndScaleCancels) {
  test::Random rng(103);
  const BalCase c = makeBalCase(rng, 0.7, 20.0);
  double r_cartesian[2], r_homogeneous[2], r_negated[2];
  const BalCartesianAnalyticCost cartesian(c.observed(0), c.observed(1));
  const BalHomogeneousAnalyticCost homogeneous(c.observed(0), c.observed(1));
  const double* b1[] = {c.camera, c.cartesian.data()};
  ASSERT_TRUE(cartesian.Evaluate(b1, r_cartesian, nullptr));
  const Eigen::Vector4d X = c.X;
  const Eigen::Vector4d minus_X = -3.0 * c.X;
  const double* b2[] = {c.camera, X.data()};
  const double* b3[] = {c.camera, minus_X.data()};
  ASSERT_TRUE(homogeneous.Evaluate(b2, r_homogeneous, nullptr));
  ASSERT_TRUE(homogeneous.Evaluate(b3, r_negated, nullptr));
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(r_homogeneous[i], r_cartesian[i], 1e-9);
    EXPECT_NEAR(r_negated[i], r_cartesian[i], 1e-9);
  }
}

TEST(CeresBalReprojection, PointOnCameraPlaneFailsEvaluation) {
  double camera[kBalCameraSize] = {0, 0, 0, 0, 0, 0, 500, 0, 0};
  const Eigen::Vector4d X(1.0, 0.0, 0.0, 1.0);  // P_z = 0
  const BalHomogeneousAnalyticCost cost(0.0, 0.0);
  const double* blocks[] = {camera, X.data()};
  double residual[2];
  EXPECT_FALSE(cost.Evaluate(blocks, residual, nullptr));
}

// Fixed cameras observe a point at infinity exactly; from a finite start at depth 5 the
// feature quaternion reaches it (b -> 0) and the cost goes to zero.
TEST(CeresBalReprojection, TinyProblemWithPointAtInfinitySolves) {
  const Eigen::Vector3d direction = Eigen::Vector3d(0.2, -0.1, -1.0).normalized();
  std::vector<std::array<double, kBalCameraSize>> cameras = {
      {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 500.0, 0.0, 0.0},
      {0.05, -0.02, 0.01, 1.0, 0.0, 0.0, 500.0, 0.0, 0.0},
      {-0.03, 0.04, 0.0, 0.0, 1.0, 0.2, 500.0, 0.0, 0.0},
      {0.0, 0.1, -0.05, -1.0, -0.5, 0.0, 500.0, 0.0, 0.0}};
  Eigen::Vector4d X_true;
  X_true << direction, 0.0;
  Eigen::Vector4d X;
  X << 5.0 * Eigen::Vector3d(0.25, -0.05, -1.0), 1.0;
  X.normalize();

  ceres::Problem problem;
  for (auto& camera : cameras) {
    double u[2];
    ASSERT_TRUE(balProjectHomogeneous(camera.data(), X_true.data(), X_true(3), u));
    problem.AddResidualBlock(new BalHomogeneousAnalyticCost(u[0], u[1]), nullptr, camera.data(),
                             X.data());
    problem.SetParameterBlockConstant(camera.data());
  }
  problem.SetManifold(X.data(), new FeatureQuaternionManifold);
  const ceres::Solver::Summary summary = test::solveToConvergence(&problem);
  EXPECT_LT(summary.final_cost, 1e-16) << summary.BriefReport();
  EXPECT_NEAR(X.norm(), 1.0, 1e-12);
  EXPECT_LT(std::abs(X(3)), 1e-8);  // at infinity
  EXPECT_GT(std::abs(X.head<3>().normalized().dot(direction)), 1.0 - 1e-12);
}

// ---------------------------------------------------------------- posed camera -------

struct PosedCase {
  Eigen::Vector4d q_CW;  // [x y z w]
  Eigen::Vector3d p_W_C;
  Eigen::Vector4d f;
  Eigen::Vector2d observed;
};

PosedCase makePosedCase(test::Random& rng, double angle, double depth) {
  std::normal_distribution<double> n(0.0, 1.0);
  PosedCase c;
  const Eigen::Vector3d axis = rng.unitVector();
  const Eigen::Quaterniond q(Eigen::AngleAxisd(angle, axis));
  c.q_CW = q.coeffs();
  c.p_W_C = Eigen::Vector3d(n(rng.engine()), n(rng.engine()), n(rng.engine()));
  const Eigen::Vector3d P_C(0.3 * n(rng.engine()), 0.3 * n(rng.engine()), 1.0);  // in front: +z
  const Eigen::Vector3d dir_W = q.toRotationMatrix().transpose() * P_C;
  if (std::isinf(depth)) {
    c.f = FeatureQuaterniond::FromBearing(dir_W).coeffs();
  } else {
    c.f = FeatureQuaterniond::FromPoint(c.p_W_C + depth * dir_W).coeffs();
  }
  c.observed << 0.1 * n(rng.engine()), 0.1 * n(rng.engine());
  return c;
}

void checkPosedCase(PosedCase c, bool central_differences) {
  const FeatureReprojectionAnalyticCost analytic(c.observed, 0.01);
  std::unique_ptr<ceres::CostFunction> autodiff(FeatureReprojection::Create(c.observed, 0.01));
  const std::vector<double*> blocks{c.q_CW.data(), c.p_W_C.data(), c.f.data()};
  expectSameEvaluation(analytic, *autodiff, blocks, 1e-10);
  if (central_differences) {
    const ceres::EigenQuaternionManifold rotation;
    const FeatureQuaternionManifold point;
    expectTangentJacobiansMatchCentralDifferences(analytic, blocks, {&rotation, nullptr, &point},
                                                  1e-6, 1e-6);
  }
}

TEST(CeresFeatureReprojection, AnalyticMatchesAutodiffAtRandomInputs) {
  test::Random rng(201);
  std::uniform_real_distribution<double> angle(0.0, 6.0);
  std::uniform_real_distribution<double> log_depth(0.0, 3.0);
  for (int trial = 0; trial < 200; ++trial) {
    SCOPED_TRACE(trial);
    checkPosedCase(makePosedCase(rng, angle(rng.engine()), std::pow(10.0, log_depth(rng.engine()))),
                   true);
  }
}

TEST(CeresFeatureReprojection, AnalyticMatchesAutodiffAtExtremeInputs) {
  test::Random rng(202);
  const double angles[] = {0.0, 1e-9, M_PI - 1e-6, M_PI};
  const double depths[] = {1e-3, 1.0, 1e6, 1e9, INFINITY};
  for (const double a : angles) {
    for (const double d : depths) {
      SCOPED_TRACE(::testing::Message() << "angle " << a << " depth " << d);
      PosedCase c = makePosedCase(rng, a, d);
      checkPosedCase(c, d == INFINITY);
      c.f = -c.f;  // b < 0: the same point
      checkPosedCase(c, d == INFINITY);
    }
  }
}

TEST(CeresFeatureReprojection, TinyProblemWithPointAtInfinitySolves) {
  const Eigen::Vector3d direction = Eigen::Vector3d(-0.1, 0.15, 1.0).normalized();
  struct Camera {
    Eigen::Vector4d q;
    Eigen::Vector3d p;
  };
  std::vector<Camera> cameras;
  const Eigen::Vector3d centres[] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0.3}, {-1, -0.5, 0}};
  const Eigen::Vector3d axes[] = {{0, 1, 0}, {1, 0, 0}, {0, 0, 1}, {1, 1, 0}};
  for (int i = 0; i < 4; ++i) {
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.05 * i, axes[i].normalized()));
    cameras.push_back({q.coeffs(), centres[i]});
  }
  Eigen::Vector4d f = FeatureQuaterniond::FromPoint(Eigen::Vector3d(0.0, 0.0, 4.0)).coeffs();
  const FeatureQuaterniond truth = FeatureQuaterniond::FromBearing(direction);
  ceres::Problem problem;
  for (auto& cam : cameras) {
    const Eigen::Matrix3d R =
        Eigen::Quaterniond(cam.q(3), cam.q(0), cam.q(1), cam.q(2)).toRotationMatrix();
    const Projection<double> y = projectHomogeneous(truth.coeffs(), R, cam.p);
    ASSERT_TRUE(y.valid());
    problem.AddResidualBlock(new FeatureReprojectionAnalyticCost(y.y, 1e-3), nullptr, cam.q.data(),
                             cam.p.data(), f.data());
    problem.SetParameterBlockConstant(cam.q.data());
    problem.SetParameterBlockConstant(cam.p.data());
  }
  problem.SetManifold(f.data(), new FeatureQuaternionManifold);
  const ceres::Solver::Summary summary = test::solveToConvergence(&problem);
  EXPECT_LT(summary.final_cost, 1e-16) << summary.BriefReport();
  EXPECT_LT(std::abs(f(3)), 1e-8);
  EXPECT_GT(std::abs(f.head<3>().normalized().dot(direction)), 1.0 - 1e-12);
}

}  // namespace
}  // namespace quatfeat
