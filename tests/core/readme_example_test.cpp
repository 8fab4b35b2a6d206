// The README's usage example, compiled and run: the text between the markers is pasted
// verbatim into README.md, so keep it short (<= 25 lines) and self-contained.
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <quatfeat/quatfeat.hpp>

namespace {

TEST(CoreReadmeExample, BearingTransformProjectUpdate) {
  // [readme-example-begin]
  using namespace quatfeat;
  const PinholeCamera<double> cam(450.0, 450.0, 320.0, 240.0);
  // Camera A first sees the feature at pixel (365, 217.5): start it at infinity (eq. 29).
  const Eigen::Vector2d xn = cam.toNormalized(Eigen::Vector2d(365.0, 217.5));
  FeatureQuaterniond f = initializeFromBearing(Eigen::Vector3d(xn.x(), xn.y(), 1.0));
  Eigen::Matrix3d P = initialCovariance<double>();  // 0.5317 I, for boxplus errors
  // Camera B: 1 m to the right of A (p_A_B, in A), turned 5 degrees (R_BA); it sees the
  // feature at (358.97, 217.42). One EKF update with B's measurement:
  const Eigen::Matrix3d R_BA =
      Eigen::AngleAxisd(0.087, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d p_A_B(1.0, 0.0, 0.0);
  const Eigen::Vector2d z_B(358.97, 217.42);
  Eigen::Matrix3d J_g_f;  // d g~ / d f~ (eq. 22)
  const FeatureQuaterniond g = transform(f, R_BA, p_A_B, &J_g_f);
  Eigen::Matrix<double, 2, 3> J_y_g;  // eq. 24
  const Projection<double> y = cam.project(g, &J_y_g);
  if (y.valid()) {  // in front of B and off its principal plane
    const Eigen::Matrix<double, 2, 3> H = J_y_g * J_g_f;
    const Eigen::Matrix2d S = H * P * H.transpose() + Eigen::Matrix2d::Identity();  // 1 px^2 noise
    const Eigen::Matrix<double, 3, 2> K = P * H.transpose() * S.inverse();
    f = f.boxplus(K * (z_B - y.y));  // left JPL update with a 3-vector (eq. 8)
    P = (Eigen::Matrix3d::Identity() - K * H) * P;
  }
  // [readme-example-end]

  // What the example achieves, checked: B's measurement is the projection of the point
  // at depth 10 along A's bearing (so the numbers in the snippet are consistent), and
  // after the update the feature reprojects closer to z_B, has left infinity, and its
  // covariance has shrunk.
  const Eigen::Vector3d u0 = Eigen::Vector3d(xn.x(), xn.y(), 1.0).normalized();
  const quatfeat::Projection<double> truth_in_b = cam.project(
      quatfeat::transform(quatfeat::FeatureQuaterniond::FromPoint(10.0 * u0), R_BA, p_A_B));
  EXPECT_LT((truth_in_b.y - z_B).norm(), 0.01);
  const quatfeat::Projection<double> after = cam.project(quatfeat::transform(f, R_BA, p_A_B));
  ASSERT_TRUE(y.valid());
  ASSERT_TRUE(after.valid());
  EXPECT_LT((after.y - z_B).norm(), 0.5 * (y.y - z_B).norm());
  EXPECT_FALSE(f.isAtInfinity(1e-6));
  EXPECT_LT(P.trace(), initialCovariance<double>().trace());
}

}  // namespace
