// Tangential distortion on top of the BAL camera (tangential.hpp): the pixel, its Jacobian
// against central differences, the undistortion's round trip, and BAL's own camera when
// there is none.
#include "bundle_adjustment/tangential.hpp"

#include <array>
#include <cmath>
#include <optional>
#include <random>

#include <gtest/gtest.h>

namespace quatfeat::bundle_adjustment {
namespace {

// A BAL camera block: a small rotation, a translation, f, k1, k2.
std::array<double, kBalCameraSize> cameraBlock(double f, double k1, double k2) {
  return {0.05, -0.1, 0.02, 0.3, -0.2, 1.5, f, k1, k2};
}

// OpenCV's distortion written from its definition in COLMAP's frame (y down): x = (p_x, -p_y),
// then back to BAL's frame, u = f (x_d, -y_d).
Eigen::Vector2d opencvPixel(double f, double k1, double k2, double p1, double p2,
                            const Eigen::Vector2d& p_bal) {
  const double x = p_bal.x(), y = -p_bal.y(), r2 = x * x + y * y;
  const double d = 1.0 + k1 * r2 + k2 * r2 * r2;
  const double xd = d * x + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
  const double yd = d * y + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
  return {f * xd, -f * yd};
}

TEST(BundleAdjustmentTangential, PixelIsOpenCvsWithQ1MinusP1) {
  const auto block = cameraBlock(700.0, -0.08, 0.02);
  const BalCamera camera(block.data());
  const Tangential t{-0.003, 0.0015};  // COLMAP p1 = 0.003, p2 = 0.0015
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d P(0.6 * uniform(rng), 0.5 * uniform(rng), -2.0 - uniform(rng));
    Eigen::Vector2d u;
    ASSERT_TRUE(t.project(camera, P, &u));
    const Eigen::Vector2d p = -P.head<2>() / P(2);
    EXPECT_LT((u - opencvPixel(700.0, -0.08, 0.02, 0.003, 0.0015, p)).norm(), 1e-10);
  }
}

TEST(BundleAdjustmentTangential, JacobianMatchesCentralDifferences) {
  const auto block = cameraBlock(650.0, -0.12, 0.03);
  const BalCamera camera(block.data());
  const Tangential t{0.004, -0.002};
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (int i = 0; i < 50; ++i) {
    // In front and behind (P_z of either sign), near the axis and off it.
    const double z = (i % 2 == 0 ? -1.0 : 1.0) * (1.0 + 2.0 * std::abs(uniform(rng)));
    const Eigen::Vector3d P(0.7 * uniform(rng), 0.6 * uniform(rng), z);
    Eigen::Vector2d u;
    Eigen::Matrix<double, 2, 3> J;
    ASSERT_TRUE(t.project(camera, P, &u, &J));
    for (int k = 0; k < 3; ++k) {
      const double h = 1e-6;
      Eigen::Vector3d Pp = P, Pm = P;
      Pp(k) += h;
      Pm(k) -= h;
      Eigen::Vector2d up, um;
      ASSERT_TRUE(t.project(camera, Pp, &up));
      ASSERT_TRUE(t.project(camera, Pm, &um));
      const Eigen::Vector2d numeric = (up - um) / (2.0 * h);
      EXPECT_LT((J.col(k) - numeric).norm(), 1e-6 * (1.0 + numeric.norm())) << i << " " << k;
    }
  }
  Eigen::Vector2d u;
  EXPECT_FALSE(t.project(camera, Eigen::Vector3d(1.0, 2.0, 0.0), &u));  // the principal plane
}

TEST(BundleAdjustmentTangential, UndistortInvertsTheProjection) {
  const auto block = cameraBlock(800.0, -0.1, 0.02);
  const BalCamera camera(block.data());
  const Tangential t{-0.002, 0.003};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector2d p(0.6 * uniform(rng), 0.45 * uniform(rng));
    Eigen::Vector2d u;
    ASSERT_TRUE(t.project(camera, Eigen::Vector3d(p.x(), p.y(), -1.0), &u));
    const std::optional<Eigen::Vector2d> back = t.undistort(camera, u);
    ASSERT_TRUE(back.has_value()) << i;
    EXPECT_LT((*back - p).norm(), 1e-11) << i;
  }
}

// No tangential terms: BalCamera's own projection and undistortion, bit for bit.
TEST(BundleAdjustmentTangential, NoneIsBalsOwnCamera) {
  const auto block = cameraBlock(500.0, 0.05, -0.01);
  const BalCamera camera(block.data());
  const Tangential none;
  ASSERT_TRUE(none.none());
  const Eigen::Vector3d P(0.3, -0.2, -1.7);
  Eigen::Vector2d a, b;
  Eigen::Matrix<double, 2, 3> Ja, Jb;
  ASSERT_TRUE(none.project(camera, P, &a, &Ja));
  ASSERT_TRUE(camera.projectCameraPoint(P, &b, &Jb));
  EXPECT_EQ(a, b);
  EXPECT_EQ(Ja, Jb);
  EXPECT_EQ(*none.undistort(camera, a), *camera.undistort(a));
}

}  // namespace
}  // namespace quatfeat::bundle_adjustment
