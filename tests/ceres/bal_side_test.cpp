// The BAL camera view (quatfeat/bal_camera.hpp) and the costs that keep a point in front of
// their camera (BalSide::kInFront): the same residual and Jacobians as BalSide::kAny where
// the point is in front, a failed evaluation behind it, on its principal plane and past it
// along the plane at infinity; for homogeneous, Cartesian and inverse-depth points.
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "quatfeat/bal_camera.hpp"
#include "quatfeat/ceres.hpp"
#include "support/test_utils.hpp"

namespace quatfeat {
namespace {

// A random BAL camera (rotation up to 2 rad, translation ~ N(0, 1), f ~ 500, small k1, k2).
std::vector<double> randomCamera(test::Random& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> angle(0.0, 2.0);
  const Eigen::Vector3d omega = angle(rng.engine()) * rng.unitVector();
  return {omega(0),
          omega(1),
          omega(2),
          n(rng.engine()),
          n(rng.engine()),
          n(rng.engine()),
          500.0 + 50.0 * n(rng.engine()),
          0.05 * n(rng.engine()),
          0.01 * n(rng.engine())};
}

// The homogeneous world point whose camera point is P_C (weight w; w = 0: the direction).
Eigen::Vector4d worldPoint(const std::vector<double>& camera, const Eigen::Vector3d& P_C,
                           double w) {
  const BalCamera view(camera.data());
  const Eigen::Matrix3d R = view.rotation();
  Eigen::Vector4d X;
  X << R.transpose() * (P_C - w * view.translation()), w;
  return X;
}

// Evaluates `cost` at (camera, X) and says whether it succeeded; residual and the point's
// Jacobian into r and J.
bool evaluate(const ceres::CostFunction& cost, std::vector<double> camera, Eigen::Vector4d X,
              Eigen::Vector2d* r, Eigen::Matrix<double, 2, 4, Eigen::RowMajor>* J) {
  const double* parameters[] = {camera.data(), X.data()};
  double J_camera[2 * kBalCameraSize];
  double* jacobians[] = {J_camera, J->data()};
  return cost.Evaluate(parameters, r->data(), jacobians);
}

TEST(BalCamera, CentreSideAndProjectionAgreeWithCeres) {
  test::Random rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const std::vector<double> camera = randomCamera(rng);
    const BalCamera view(camera.data());
    Eigen::Matrix3d R;  // column-major, as Ceres writes it
    ceres::AngleAxisToRotationMatrix(camera.data(), R.data());
    EXPECT_LT((view.rotation() - R).norm(), 1e-14);
    const Eigen::Vector3d t(camera[3], camera[4], camera[5]);
    EXPECT_LT((view.centre() + R.transpose() * t).norm(), 1e-13 * (1.0 + t.norm()));

    Eigen::Vector4d X(n(rng.engine()), n(rng.engine()), n(rng.engine()), n(rng.engine()));
    const Eigen::Vector3d P = R * X.head<3>() + X(3) * t;
    const Side expected =
        -P(2) * X(3) > 0.0 ? Side::kInFront : Side::kBehind;  // BAL cameras look down -z
    EXPECT_EQ(view.side(X), expected);
    EXPECT_EQ(view.side(-2.5 * X), expected);  // scale and sign (w != 0) do not matter
    EXPECT_EQ(view.inFront(X), expected == Side::kInFront);

    Eigen::Vector2d u;
    double u_ceres[2];
    ASSERT_TRUE(view.project(X, &u));
    ASSERT_TRUE(balProjectHomogeneous(camera.data(), X.data(), X(3), u_ceres));
    EXPECT_LT((u - Eigen::Vector2d(u_ceres[0], u_ceres[1])).norm(), 1e-9 * (1.0 + u.norm()));
    // Undistortion inverts the distortion of the normalized point p = -P_xy / P_z where
    // the distortion is monotone in the radius (|p| < 0.5 with these k1, k2).
    if ((P.head<2>() / P(2)).norm() < 0.5) {
      const std::optional<Eigen::Vector2d> p = view.undistort(u);
      ASSERT_TRUE(p.has_value());
      EXPECT_LT((*p + P.head<2>() / P(2)).norm(), 1e-9);
    }
  }
}

TEST(BalCamera, PointsAtInfinityTakeTheSideOfTheirDirection) {
  test::Random rng(12);
  for (int trial = 0; trial < 50; ++trial) {
    const std::vector<double> camera = randomCamera(rng);
    const BalCamera view(camera.data());
    const Eigen::Vector3d d(0.3, -0.2, -1.0);  // seen: along -z in the camera
    const Eigen::Vector4d X = worldPoint(camera, d, 0.0);
    EXPECT_EQ(view.side(X), Side::kInFront);
    EXPECT_EQ(view.side(-X), Side::kBehind);  // the opposite direction
  }
}

// frontPlane: on the hemisphere w >= 0 its sign is the side, at finite depth and at infinity.
TEST(BalCamera, FrontPlaneIsPositiveExactlyInFront) {
  test::Random rng(13);
  std::normal_distribution<double> n(0.0, 1.0);
  int front = 0, behind = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const std::vector<double> camera = randomCamera(rng);
    const BalCamera view(camera.data());
    Eigen::Vector4d X(n(rng.engine()), n(rng.engine()), n(rng.engine()), n(rng.engine()));
    if (trial % 4 == 0) X(3) = 0.0;  // at infinity
    X = cheiralRepresentative(X);
    const double value = view.frontPlane().dot(X);
    EXPECT_EQ(value > 0.0, view.inFront(X));
    EXPECT_NEAR(value, -view.cameraPoint(X)(2), 1e-12 * (1.0 + X.norm()));
    (value > 0.0 ? front : behind) += 1;
  }
  EXPECT_GT(front, 100);
  EXPECT_GT(behind, 100);
}

// du/dP of projectCameraPoint against central differences, at depths 1e-3 to 1e9 in front
// of the camera and behind it, near the optical axis and far off it (|p| up to 0.6).
TEST(BalCamera, ProjectionJacobianMatchesCentralDifferences) {
  test::Random rng(13);
  std::uniform_real_distribution<double> offset(-0.42, 0.42);
  for (int trial = 0; trial < 40; ++trial) {
    const std::vector<double> camera = randomCamera(rng);
    const BalCamera view(camera.data());
    for (const double depth : {1e-3, 1.0, 1e3, 1e9, -1e-3, -1.0, -1e9}) {
      const Eigen::Vector3d P =
          depth * Eigen::Vector3d(offset(rng.engine()), offset(rng.engine()), -1.0);
      Eigen::Vector2d u, u_plain;
      Eigen::Matrix<double, 2, 3> J;
      ASSERT_TRUE(view.projectCameraPoint(P, &u, &J));
      ASSERT_TRUE(view.projectCameraPoint(P, &u_plain));
      EXPECT_EQ(u, u_plain);
      const double h = 1e-6 * std::abs(depth);
      Eigen::Matrix<double, 2, 3> J_numeric;
      for (int c = 0; c < 3; ++c) {
        Eigen::Vector3d step = Eigen::Vector3d::Zero();
        step(c) = h;
        Eigen::Vector2d plus, minus;
        ASSERT_TRUE(view.projectCameraPoint(P + step, &plus));
        ASSERT_TRUE(view.projectCameraPoint(P - step, &minus));
        J_numeric.col(c) = (plus - minus) / (2.0 * h);
      }
      EXPECT_LT((J - J_numeric).norm(), 1e-6 * J.norm()) << "depth " << depth;
    }
    Eigen::Vector2d u(7.0, 7.0);
    Eigen::Matrix<double, 2, 3> J = Eigen::Matrix<double, 2, 3>::Constant(7.0);
    EXPECT_FALSE(view.projectCameraPoint(Eigen::Vector3d(1.0, 2.0, 0.0), &u, &J));
    EXPECT_EQ(u, Eigen::Vector2d(7.0, 7.0));  // untouched on the principal plane
  }
}

// Depths from 1e-3 to 1e9 and infinity, both signs of the stored weight.
TEST(CeresBalSide, InFrontCostIsTheSameCostInFrontAndFailsElsewhere) {
  test::Random rng(13);
  std::normal_distribution<double> n(0.0, 1.0);
  const double inf = std::numeric_limits<double>::infinity();
  for (const double depth : {1e-3, 1.0, 30.0, 1e4, 1e9, inf}) {
    for (int trial = 0; trial < 40; ++trial) {
      SCOPED_TRACE("depth " + std::to_string(depth));
      const std::vector<double> camera = randomCamera(rng);
      const Eigen::Vector3d ray(0.4 * n(rng.engine()), 0.4 * n(rng.engine()), -1.0);
      const double w = std::isinf(depth) ? 0.0 : 1.0;
      const double scale = std::isinf(depth) ? 1.0 : depth;
      Eigen::Vector4d front = worldPoint(camera, scale * ray, w);
      front.normalize();
      // The mirror image: the same pixel from behind the camera.
      Eigen::Vector4d behind = worldPoint(camera, Eigen::Vector3d(-scale * ray), w);
      behind.normalize();
      const double ox = 5.0 * n(rng.engine()), oy = 5.0 * n(rng.engine());
      const BalHomogeneousAnalyticCost any(ox, oy);
      const BalHomogeneousAnalyticCost guarded(ox, oy, BalSide::kInFront);
      const std::unique_ptr<ceres::CostFunction> guarded_autodiff(
          BalHomogeneousReprojection::Create(ox, oy, BalSide::kInFront));
      Eigen::Vector2d r_any, r_guarded;
      Eigen::Matrix<double, 2, 4, Eigen::RowMajor> J_any, J_guarded;
      for (const double sign : {1.0, -1.0}) {  // X and -X are one point (w != 0)
        const Eigen::Vector4d X = sign * front;
        ASSERT_TRUE(evaluate(any, camera, X, &r_any, &J_any));
        if (w == 0.0 && sign < 0.0) {
          // At infinity -X is the opposite direction: behind.
          EXPECT_FALSE(evaluate(guarded, camera, X, &r_guarded, &J_guarded));
          EXPECT_FALSE(evaluate(*guarded_autodiff, camera, X, &r_guarded, &J_guarded));
          continue;
        }
        ASSERT_TRUE(evaluate(guarded, camera, X, &r_guarded, &J_guarded));
        EXPECT_EQ(r_any, r_guarded);  // bit for bit
        EXPECT_EQ(J_any, J_guarded);
        ASSERT_TRUE(evaluate(*guarded_autodiff, camera, X, &r_guarded, &J_guarded));
        EXPECT_LT((r_any - r_guarded).norm(), 1e-9 * (1.0 + r_any.norm()));
      }
      // Behind: the unguarded cost projects it (to the same pixel), the guarded ones fail.
      ASSERT_TRUE(evaluate(any, camera, behind, &r_guarded, &J_guarded));
      EXPECT_LT((r_guarded - r_any).norm(), 1e-6 * (1.0 + r_any.norm()));
      EXPECT_FALSE(evaluate(guarded, camera, behind, &r_guarded, &J_guarded));
      EXPECT_FALSE(evaluate(*guarded_autodiff, camera, behind, &r_guarded, &J_guarded));
      const double* parameters[] = {camera.data(), behind.data()};
      EXPECT_FALSE(guarded.Evaluate(parameters, r_guarded.data(), nullptr));  // residual only
    }
  }
}

TEST(CeresBalSide, CartesianPointsAreGuardedToo) {
  test::Random rng(14);
  const std::vector<double> camera = randomCamera(rng);
  const Eigen::Vector4d front = worldPoint(camera, Eigen::Vector3d(0.1, 0.2, -5.0), 1.0);
  const Eigen::Vector4d behind = worldPoint(camera, Eigen::Vector3d(0.1, 0.2, 5.0), 1.0);
  const BalCartesianAnalyticCost guarded(0.0, 0.0, BalSide::kInFront);
  const std::unique_ptr<ceres::CostFunction> autodiff(
      BalCartesianReprojection::Create(0.0, 0.0, BalSide::kInFront));
  double r[2];
  for (const ceres::CostFunction* cost :
       {static_cast<const ceres::CostFunction*>(&guarded),
        static_cast<const ceres::CostFunction*>(autodiff.get())}) {
    const double* in_front[] = {camera.data(), front.data()};
    const double* at_back[] = {camera.data(), behind.data()};
    EXPECT_TRUE(cost->Evaluate(in_front, r, nullptr));
    EXPECT_FALSE(cost->Evaluate(at_back, r, nullptr));
  }
}

TEST(CeresBalSide, InverseDepthCostsFollowTheSideOfTheirPoint) {
  test::Random rng(15);
  std::uniform_real_distribution<double> rho_of(-0.5, 0.5);
  int in_front = 0, behind = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const std::vector<double> anchor = randomCamera(rng);
    const std::vector<double> camera = randomCamera(rng);
    Eigen::Vector3d q(0.3 * rho_of(rng.engine()), 0.3 * rho_of(rng.engine()), rho_of(rng.engine()));
    if (trial % 10 == 0) q(2) = 0.0;  // at infinity on the anchor's ray
    const Eigen::Vector4d X = homogeneousFromInverseDepth(anchor.data(), q);
    double r[2];
    // The anchor's own observation: in front iff rho >= 0.
    const BalInverseDepthAnchorAnalyticCost anchor_cost(0.0, 0.0, BalSide::kInFront);
    const std::unique_ptr<ceres::CostFunction> anchor_autodiff(
        BalInverseDepthAnchorReprojection::Create(0.0, 0.0, BalSide::kInFront));
    const double* anchor_blocks[] = {anchor.data(), q.data()};
    EXPECT_EQ(anchor_cost.Evaluate(anchor_blocks, r, nullptr), q(2) >= 0.0);
    EXPECT_EQ(anchor_autodiff->Evaluate(anchor_blocks, r, nullptr), q(2) >= 0.0);
    EXPECT_EQ(BalCamera(anchor.data()).inFront(X), q(2) >= 0.0);
    // Another camera: the side of the homogeneous point the parameters stand for.
    const bool expected = BalCamera(camera.data()).inFront(X);
    (expected ? in_front : behind) += 1;
    const BalInverseDepthAnalyticCost cost(0.0, 0.0, BalSide::kInFront);
    const std::unique_ptr<ceres::CostFunction> autodiff(
        BalInverseDepthReprojection::Create(0.0, 0.0, BalSide::kInFront));
    const double* blocks[] = {camera.data(), anchor.data(), q.data()};
    EXPECT_EQ(cost.Evaluate(blocks, r, nullptr), expected);
    EXPECT_EQ(autodiff->Evaluate(blocks, r, nullptr), expected);
    const BalInverseDepthAnalyticCost any(0.0, 0.0);
    EXPECT_TRUE(any.Evaluate(blocks, r, nullptr));
  }
  // Both sides were tried.
  EXPECT_GT(in_front, 30);
  EXPECT_GT(behind, 30);
}

}  // namespace
}  // namespace quatfeat
