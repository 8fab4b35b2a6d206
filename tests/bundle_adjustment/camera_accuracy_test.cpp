// cameraAccuracy: the gauge taken out (a similarity of the world leaves every error at 0),
// known errors measured as made, and bad input refused.
#include "bundle_adjustment/camera_accuracy.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "quatfeat/bal_camera.hpp"
#include "quatfeat/so3.hpp"

namespace quatfeat::bundle_adjustment {
namespace {

constexpr double kDegree = 3.14159265358979323846 / 180.0;

// A BAL block with rotation R, centre c and focal length f (t = -R c).
void setCamera(std::vector<double>* cameras, int i, const Eigen::Matrix3d& R,
               const Eigen::Vector3d& c, double f) {
  double* block = cameras->data() + kBalCameraSize * i;
  const Eigen::Vector3d omega = so3Log(R);
  const Eigen::Vector3d t = -(R * c);
  for (int k = 0; k < 3; ++k) {
    block[k] = omega(k);
    block[3 + k] = t(k);
  }
  block[6] = f;
  block[7] = 0.01 * i;
  block[8] = 0.0;
}

Eigen::Matrix3d randomRotation(std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return so3Exp(Eigen::Vector3d(n(*rng), n(*rng), n(*rng)));
}

// Cameras along a nearly straight path (the hard case for centre-only alignment).
std::vector<double> truthCameras(int n, std::mt19937* rng) {
  std::vector<double> cameras(static_cast<std::size_t>(kBalCameraSize * n));
  std::normal_distribution<double> small(0.0, 0.05);
  for (int i = 0; i < n; ++i) {
    setCamera(&cameras, i, randomRotation(rng), Eigen::Vector3d(1.5 * i, small(*rng), small(*rng)),
              800.0 + 10.0 * i);
  }
  return cameras;
}

// The cameras of the world x' = (Q^T (x - t)) / s, in which x = s Q x' + t: rotation R Q,
// centre Q^T (c - t) / s.
std::vector<double> inOtherWorld(const std::vector<double>& cameras, double s,
                                 const Eigen::Matrix3d& Q, const Eigen::Vector3d& t) {
  std::vector<double> moved = cameras;
  for (int i = 0; i < static_cast<int>(cameras.size()) / kBalCameraSize; ++i) {
    const BalCamera c(cameras.data() + kBalCameraSize * i);
    setCamera(&moved, i, c.rotation() * Q, Q.transpose() * (c.centre() - t) / s, c.focal());
    moved[static_cast<std::size_t>(kBalCameraSize * i + 7)] = c.k1();
  }
  return moved;
}

TEST(BundleAdjustmentCameraAccuracy, TheTruthItselfHasNoError) {
  std::mt19937 rng(3);
  const std::vector<double> truth = truthCameras(6, &rng);
  const CameraAccuracy a = cameraAccuracy(truth, truth);
  EXPECT_LT(a.rotation_error_deg, 1e-9);
  EXPECT_LT(a.rotation_error_max_deg, 1e-9);
  EXPECT_LT(a.centre_error_rel, 1e-12);
  EXPECT_EQ(a.focal_error_rel, 0.0);
}

TEST(BundleAdjustmentCameraAccuracy, ASimilarityOfTheWorldIsNoError) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const std::vector<double> truth = truthCameras(8, &rng);
    const Eigen::Matrix3d Q = randomRotation(&rng);
    const double s = std::exp(std::uniform_real_distribution<double>(-3.0, 3.0)(rng));
    const Eigen::Vector3d t = 10.0 * Eigen::Vector3d::Random();
    const CameraAccuracy a = cameraAccuracy(inOtherWorld(truth, s, Q, t), truth);
    EXPECT_LT(a.rotation_error_max_deg, 1e-8) << trial;
    EXPECT_LT(a.centre_error_rel, 1e-10) << trial;
    EXPECT_LT(a.focal_error_rel, 1e-14) << trial;
  }
}

// Six cameras turned by 0.3 deg about the world axes in opposite pairs (R' = R Exp(+-a u)),
// the seventh exact: sum R_true^T R' is symmetric positive definite, so the alignment is the
// identity and each camera keeps its own error; the same under any gauge.
TEST(BundleAdjustmentCameraAccuracy, ErrorsAreMeasuredAsMadeInAnyGauge) {
  std::mt19937 rng(5);
  const int n = 7;
  const std::vector<double> truth = truthCameras(n, &rng);
  std::vector<double> turned = truth;
  const double angle = 0.3 * kDegree;
  for (int i = 0; i < 6; ++i) {
    const BalCamera c(truth.data() + kBalCameraSize * i);
    const Eigen::Vector3d axis = Eigen::Vector3d::Unit(i / 2) * (i % 2 == 0 ? angle : -angle);
    setCamera(&turned, i, c.rotation() * so3Exp(axis), c.centre(),
              c.focal() * (i < 4 ? 1.02 : 1.0));
  }
  const CameraAccuracy a = cameraAccuracy(turned, truth);
  EXPECT_NEAR(a.rotation_error_deg, 0.3 * 6.0 / 7.0, 1e-9);
  EXPECT_NEAR(a.rotation_error_max_deg, 0.3, 1e-9);
  EXPECT_LT(a.centre_error_rel, 1e-12);
  EXPECT_NEAR(a.focal_error_rel, 0.02, 1e-12);  // 4 of 7 cameras 2% off: the median
  const CameraAccuracy b = cameraAccuracy(
      inOtherWorld(turned, 0.1, randomRotation(&rng), Eigen::Vector3d(4, 5, 6)), truth);
  EXPECT_NEAR(b.rotation_error_deg, a.rotation_error_deg, 1e-8);
  EXPECT_NEAR(b.rotation_error_max_deg, a.rotation_error_max_deg, 1e-8);
  EXPECT_LT(b.centre_error_rel, 1e-9);
  EXPECT_NEAR(b.focal_error_rel, a.focal_error_rel, 1e-12);
}

// One centre moved by d along the path's normal with the rotations exact: Q = I, and the
// least-squares scale and shift leave an RMS error that is a known fraction of d.
TEST(BundleAdjustmentCameraAccuracy, OneMovedCentre) {
  const int n = 5;
  std::vector<double> truth(static_cast<std::size_t>(kBalCameraSize * n));
  for (int i = 0; i < n; ++i) {
    setCamera(&truth, i, Eigen::Matrix3d::Identity(), Eigen::Vector3d(i, 0.0, 0.0), 500.0);
  }
  std::vector<double> moved = truth;
  const double d = 0.1;
  setCamera(&moved, 2, Eigen::Matrix3d::Identity(), Eigen::Vector3d(2.0, d, 0.0), 500.0);
  const CameraAccuracy a = cameraAccuracy(moved, truth);
  EXPECT_LT(a.rotation_error_max_deg, 1e-12);
  // True centres x = 0..4 on the x axis: spread^2 = 4 + 1 + 0 + 1 + 4 = 10. The estimate's
  // centres less their mean have x = i - 2 and y = -d/5 (4d/5 for i = 2): sum x.y = 10 and
  // sum x.x = 10 + 4 d^2/5, so s = 10 / (10 + 4 d^2 / 5), and the residuals ((s - 1)(i - 2),
  // s y_i) sum to 10 (s - 1)^2 + s^2 4 d^2 / 5.
  const double s = 10.0 / (10.0 + 0.8 * d * d);
  const double sum = 10.0 * (s - 1.0) * (s - 1.0) + s * s * 0.8 * d * d;
  EXPECT_NEAR(a.centre_error_rel, std::sqrt(sum / 10.0), 1e-12);
}

TEST(BundleAdjustmentCameraAccuracy, RefusesBadInput) {
  std::mt19937 rng(1);
  const std::vector<double> truth = truthCameras(3, &rng);
  std::vector<double> shorter(truth.begin(), truth.end() - kBalCameraSize);
  EXPECT_THROW(cameraAccuracy(shorter, truth), std::invalid_argument);
  std::vector<double> partial(truth.begin(), truth.end() - 1);
  EXPECT_THROW(cameraAccuracy(partial, partial), std::invalid_argument);
  const std::vector<double> one(truth.begin(), truth.begin() + kBalCameraSize);
  EXPECT_THROW(cameraAccuracy(one, one), std::invalid_argument);
  std::vector<double> nan = truth;
  nan[4] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(cameraAccuracy(nan, truth), std::invalid_argument);
  EXPECT_THROW(cameraAccuracy(truth, nan), std::invalid_argument);
  std::vector<double> zero_focal = truth;
  zero_focal[6] = 0.0;
  EXPECT_THROW(cameraAccuracy(truth, zero_focal), std::invalid_argument);
  std::vector<double> same_place(truth.size());
  for (int i = 0; i < 3; ++i) {
    setCamera(&same_place, i, randomRotation(&rng), Eigen::Vector3d(1, 2, 3), 600.0);
  }
  EXPECT_THROW(cameraAccuracy(truth, same_place), std::invalid_argument);
}

}  // namespace
}  // namespace quatfeat::bundle_adjustment
