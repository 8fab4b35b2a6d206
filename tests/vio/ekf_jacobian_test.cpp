// Every Jacobian of the VIO filter against central differences taken through the filter's
// own error states (ImuState::boxplus and the feature's boxplus/boxminus).
#include <random>

#include <gtest/gtest.h>

#include "support/numeric_jacobian.hpp"
#include "vio/ekf.hpp"
#include "vio/ekf_test_support.hpp"

namespace quatfeat::vio {
namespace {

using quatfeat::test::jacobianNear;
using quatfeat::test::numericJacobianWith;
using test::JointState;

constexpr double kTol = 2e-6;

auto imuPlus = [](const ImuState& x, const Vector15& d) { return x.boxplus(d); };
auto imuMinus = [](const ImuState& y, const ImuState& y0) { return y.boxminus(y0); };

TEST(VioEkfJacobian, ImuStepTransitionMatchesNumeric) {
  std::mt19937 rng(11);
  ImuModel model;
  model.noise = test::testNoise();
  for (double dt : {0.005, 0.05}) {
    for (int trial = 0; trial < 5; ++trial) {
      const ImuState x = test::randomImuState(rng);
      const ImuSample s = test::randomSample(rng);
      Matrix15 Phi;
      imuStep(x, s, dt, model, &Phi);
      const auto fn = [&](const ImuState& a) { return imuStep(a, s, dt, model); };
      const Matrix15 num = numericJacobianWith<kImuDim, kImuDim, double>(fn, x, imuPlus, imuMinus);
      EXPECT_TRUE(jacobianNear(Phi, num, kTol)) << "dt " << dt << " trial " << trial;
    }
  }
}

TEST(VioEkfJacobian, ImuStepNoiseMatchesNumeric) {
  // Q = var_g G_g G_g^T + var_a G_a G_a^T + bias walks, with G the derivative of the step
  // with respect to the measurement noise (omega_m = omega + b_g + n_g).
  std::mt19937 rng(12);
  ImuModel model;
  model.noise = test::testNoise();
  const double dt = 0.02;
  for (int trial = 0; trial < 5; ++trial) {
    const ImuState x = test::randomImuState(rng);
    const ImuSample s = test::randomSample(rng);
    Matrix15 Q;
    imuStep(x, s, dt, model, nullptr, &Q);
    auto gyroFn = [&](const Eigen::Vector3d& n) {
      ImuSample t = s;
      t.gyro -= n;  // true rate omega_m - n: the noise the filter does not see
      return imuStep(x, t, dt, model);
    };
    auto accelFn = [&](const Eigen::Vector3d& n) {
      ImuSample t = s;
      t.accel -= n;
      return imuStep(x, t, dt, model);
    };
    auto vecPlus = [](const Eigen::Vector3d& a, const Eigen::Vector3d& d) {
      return Eigen::Vector3d(a + d);
    };
    const Eigen::Matrix<double, 15, 3> Gg = numericJacobianWith<kImuDim, 3, double>(
        gyroFn, Eigen::Vector3d::Zero().eval(), vecPlus, imuMinus);
    const Eigen::Matrix<double, 15, 3> Ga = numericJacobianWith<kImuDim, 3, double>(
        accelFn, Eigen::Vector3d::Zero().eval(), vecPlus, imuMinus);
    const double vg = std::pow(model.noise.gyro_noise_density, 2) / dt;
    const double va = std::pow(model.noise.accel_noise_density, 2) / dt;
    Matrix15 Qn = vg * Gg * Gg.transpose() + va * Ga * Ga.transpose();
    Qn.block<3, 3>(kGyroBias, kGyroBias) +=
        std::pow(model.noise.gyro_bias_walk, 2) * dt * Eigen::Matrix3d::Identity();
    Qn.block<3, 3>(kAccelBias, kAccelBias) +=
        std::pow(model.noise.accel_bias_walk, 2) * dt * Eigen::Matrix3d::Identity();
    // Q's entries are tiny: compare relative to its own scale.
    const double scale = Qn.cwiseAbs().maxCoeff();
    EXPECT_TRUE(jacobianNear(Q / scale, Qn / scale, 1e-5)) << "trial " << trial;
  }
}

/// The relative pose in transform()'s error convention: [theta~; p~] with
/// R = so3Exp(-theta~) R^, p = p^ + p~.
Eigen::Matrix<double, 6, 1> poseError(const RelativeMotion& m, const RelativeMotion& m0) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = attitudeError(m.R_KJ, m0.R_KJ);
  e.tail<3>() = m.p_J_K - m0.p_J_K;
  return e;
}

TEST(VioEkfJacobian, RelativeMotionMatchesNumeric) {
  std::mt19937 rng(13);
  const Eigen::Matrix3d R_CB = test::testR_CB();
  for (bool global : {false, true}) {
    for (int trial = 0; trial < 5; ++trial) {
      const ImuState xi = test::randomImuState(rng);
      const ImuState xj = test::randomImuState(rng);
      const RelativeMotion m = relativeMotion(xi, xj, R_CB, global);
      const auto fi = [&](const ImuState& a) { return relativeMotion(a, xj, R_CB, global); };
      const auto fj = [&](const ImuState& a) { return relativeMotion(xi, a, R_CB, global); };
      const auto Ai = numericJacobianWith<6, kImuDim, double>(fi, xi, imuPlus, poseError);
      const auto Bj = numericJacobianWith<6, kImuDim, double>(fj, xj, imuPlus, poseError);
      EXPECT_TRUE(jacobianNear(m.A, Ai, kTol)) << "global " << global;
      EXPECT_TRUE(jacobianNear(m.B, Bj, kTol)) << "global " << global;
    }
  }
}

TEST(VioEkfJacobian, GlobalAttitudeJacobianMatchesNumeric) {
  // f(theta): the global-axes feature of a point held fixed in the body frame, when the
  // attitude is R_BG = so3Exp(-theta) R^_BG; its chart error against f(0), by central
  // differences in theta. Points at infinity (b = 0, also the initialization f0 = [u_G; 0],
  // where the Jacobian is [u_G x]^2 R^_GB), near and far, and b < 0.
  std::mt19937 rng(16);
  for (int trial = 0; trial < 5; ++trial) {
    const ImuState x = test::randomImuState(rng);
    const Eigen::Vector3d u_B = test::randomVector(rng, 1.0).normalized();
    for (const double depth : {0.0, 1e-3, 1.0, 30.0, 1e4, 1e9}) {
      for (const double sign : {1.0, -1.0}) {
        // [v_B; b] in body axes; its global-axes quaternion is [R_GB v_B; b].
        const FeatureQuaternion<double> f_B =
            depth > 0.0 ? FeatureQuaternion<double>::FromBearingDepth(u_B, depth)
                        : FeatureQuaternion<double>::FromBearing(u_B);
        const Eigen::Vector4d c_B = sign * f_B.coeffs();
        const auto fn = [&](const Eigen::Vector3d& theta) {
          const Eigen::Matrix3d R_GB = (so3Exp(Eigen::Vector3d(-theta)) * x.R_BG).transpose();
          Eigen::Vector4d c;
          c << R_GB * c_B.head<3>(), c_B(3);
          return FeatureQuaternion<double>::FromUnitCoeffsUnchecked(c);
        };
        const FeatureQuaternion<double> f = fn(Eigen::Vector3d::Zero());
        const auto plus = [](const Eigen::Vector3d& a, const Eigen::Vector3d& d) {
          return Eigen::Vector3d(a + d);
        };
        const auto minus = [](const FeatureQuaternion<double>& a,
                              const FeatureQuaternion<double>& b) { return a.boxminus(b); };
        const auto num =
            numericJacobianWith<3, 3, double>(fn, Eigen::Vector3d::Zero().eval(), plus, minus);
        const Eigen::Matrix3d G = globalAttitudeJacobian(f, x.R_BG);
        EXPECT_TRUE(jacobianNear(G, num, kTol)) << "depth " << depth << " sign " << sign;
        if (depth == 0.0) {
          const Eigen::Matrix3d Su = skew(f.vec());
          EXPECT_TRUE(jacobianNear(G, Su * Su * x.R_BG.transpose(), 1e-12));
        }
      }
    }
  }
}

TEST(VioEkfJacobian, GlobalInitializationJointCovarianceMatchesNumeric) {
  // The filter's joint covariance after initializing two global-axes features in one image
  // against its derivation: each feature's error is d_a = J_a dx + (bearing error), J_a the
  // central-difference Jacobian of FromBearing(R_GB(x) R_BC u_C) through ImuState::boxplus
  // (its attitude columns; the rest are zero). So P_ax = J_a P_xx (with every IMU state the
  // attitude is correlated with), P_ab = J_a P_xx J_b^T, and P_aa - J_a P_xx J_a^T is the
  // bearing model's own covariance.
  std::mt19937 rng(18);
  for (int trial = 0; trial < 3; ++trial) {
    const ImuState x = test::randomImuState(rng);
    const Matrix15 P0 = test::randomCovariance(rng, kImuDim, 0.01);
    SensorSetup sensors;
    sensors.imu.noise = test::testNoise();
    sensors.R_CB = so3Exp(test::randomVector(rng, 1.0));
    sensors.bearing_sigma = 1e-3;
    const EkfConfig config;
    QuaternionGlobalEkf ekf(config, sensors);
    ekf.resetState(x, {}, P0);
    CameraFrame frame;
    for (int id = 1; id <= 2; ++id) {
      FeatureObservation obs;
      obs.id = id;
      obs.bearing = (Eigen::Vector3d::UnitZ() + 0.3 * test::randomVector(rng, 1.0)).normalized();
      obs.normalized = obs.bearing.head<2>() / obs.bearing(2);
      frame.observations.push_back(obs);
    }
    ASSERT_EQ(ekf.processFrame(frame).initialized, 2);
    const Eigen::MatrixXd& P = ekf.covariance();
    std::vector<Eigen::Matrix<double, 3, kImuDim>> J;
    for (const auto& track : ekf.tracks()) {
      const Eigen::Vector3d u_C = frame.observations[track.id - 1].bearing;
      const auto fn = [&](const ImuState& a) {
        return FeatureQuaternion<double>::FromBearing(a.R_BG.transpose() *
                                                      sensors.R_CB.transpose() * u_C);
      };
      const auto minus = [](const FeatureQuaternion<double>& a,
                            const FeatureQuaternion<double>& b) { return a.boxminus(b); };
      J.push_back(numericJacobianWith<3, kImuDim, double>(fn, x, imuPlus, minus));
    }
    const double tol = 1e-6 * P0.norm();
    for (int a = 0; a < 2; ++a) {
      const Eigen::Index fa = kImuDim + 3 * a;
      const Eigen::Matrix<double, 3, kImuDim> P_ax = P.block<3, kImuDim>(fa, 0);
      EXPECT_LT((P_ax - J[a] * P0).norm(), tol) << "trial " << trial << " feature " << a;
      const Eigen::Matrix3d own = P.block<3, 3>(fa, fa) - J[a] * P0 * J[a].transpose();
      Eigen::Matrix3d P_ff;
      QuaternionGlobalModel::initialize(ekf.tracks()[a].f.vec(), sensors.bearing_sigma, config.init,
                                        &P_ff);
      EXPECT_LT((own - P_ff).norm(), tol) << "trial " << trial << " feature " << a;
    }
    const Eigen::Matrix3d P_01 = P.block<3, 3>(kImuDim, kImuDim + 3);
    EXPECT_LT((P_01 - J[0] * P0 * J[1].transpose()).norm(), tol) << "trial " << trial;
  }
}

template <typename Model>
class VioEkfModelJacobian : public ::testing::Test {};
using Models = ::testing::Types<InverseDepthCameraModel, QuaternionCameraModel,
                                QuaternionGlobalModel, CartesianCameraModel>;
TYPED_TEST_SUITE(VioEkfModelJacobian, Models);

TYPED_TEST(VioEkfModelJacobian, FeatureMoveMatchesNumeric) {
  using Model = TypeParam;
  using Feature = typename Model::Feature;
  std::mt19937 rng(14);
  const Eigen::Matrix3d R_CB = test::testR_CB();
  const ImuState x = test::randomImuState(rng);
  const std::vector<double> depths = {0.5, 20.0, 300.0, 1e5, -1.0};
  for (double depth : depths) {
    if (depth < 0.0 && std::is_same_v<Feature, InverseDepthPoint<double>>) continue;
    for (int trial = 0; trial < 3; ++trial) {
      const Eigen::Vector3d dir(0.3 * (trial - 1), -0.2, 1.0);
      const Feature f = test::makeFeature<Model>(dir, depth, x, R_CB);
      // A small motion between images, as the filter sees it.
      const Eigen::Matrix3d R = so3Exp(test::randomVector(rng, 0.05));
      const Eigen::Vector3d p = test::randomVector(rng, 0.3);
      Feature g;
      Eigen::Matrix3d J_g_f;
      Eigen::Matrix<double, 3, 6> J_g_pose;
      ASSERT_TRUE(Model::move(f, R, p, &g, &J_g_f, &J_g_pose));
      Feature scratch;
      Eigen::Matrix3d Jf_unused;
      Eigen::Matrix<double, 3, 6> Jp_unused;
      const auto featMinus = [](const Feature& a, const Feature& b) { return a.boxminus(b); };
      const auto byF = [&](const Feature& a) {
        Model::move(a, R, p, &scratch, &Jf_unused, &Jp_unused);
        return scratch;
      };
      const auto featPlus = [](const Feature& a, const Eigen::Vector3d& d) { return a.boxplus(d); };
      const auto numF = numericJacobianWith<3, 3, double>(byF, f, featPlus, featMinus);
      EXPECT_TRUE(jacobianNear(J_g_f, numF, kTol)) << "depth " << depth;
      using Pose = Eigen::Matrix<double, 6, 1>;
      const auto byPose = [&](const Pose& e) {
        Model::move(f, Eigen::Matrix3d(so3Exp(Eigen::Vector3d(-e.head<3>())) * R),
                    Eigen::Vector3d(p + e.tail<3>()), &scratch, &Jf_unused, &Jp_unused);
        return scratch;
      };
      const auto posePlus = [](const Pose& a, const Pose& d) { return Pose(a + d); };
      const auto numP =
          numericJacobianWith<3, 6, double>(byPose, Pose::Zero().eval(), posePlus, featMinus);
      EXPECT_TRUE(jacobianNear(J_g_pose, numP, kTol)) << "depth " << depth;
    }
  }
}

TYPED_TEST(VioEkfModelJacobian, MeasurementMatchesNumeric) {
  using Model = TypeParam;
  using Feature = typename Model::Feature;
  using Joint = JointState<Feature>;
  constexpr int kDim = kImuDim + 3;
  std::mt19937 rng(15);
  const Eigen::Matrix3d R_CB = test::testR_CB();
  for (double depth : {5.0, 150.0, 1e4, -1.0}) {
    if (depth < 0.0 && std::is_same_v<Feature, InverseDepthPoint<double>>) continue;
    for (int trial = 0; trial < 3; ++trial) {
      Joint s;
      s.x = test::randomImuState(rng);
      s.f.push_back(test::makeFeature<Model>(Eigen::Vector3d(0.2 * trial - 0.2, 0.15, 1.0), depth,
                                             s.x, R_CB));
      Eigen::Vector2d y;
      Eigen::Matrix<double, 2, 3> H_f, H_t;
      ASSERT_TRUE(predictMeasurement<Model>(s.f[0], s.x, R_CB, &y, &H_f, &H_t));
      Eigen::Matrix<double, 2, kDim> H = Eigen::Matrix<double, 2, kDim>::Zero();
      H.template block<2, 3>(0, kTheta) = H_t;
      H.template block<2, 3>(0, kImuDim) = H_f;
      const auto fn = [&](const Joint& a) {
        Eigen::Vector2d ya;
        Eigen::Matrix<double, 2, 3> A, B;
        predictMeasurement<Model>(a.f[0], a.x, R_CB, &ya, &A, &B);
        return ya;
      };
      const auto plus = [](const Joint& a, const Eigen::Matrix<double, kDim, 1>& d) {
        return a.boxplus(d);
      };
      const auto minus = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
        return Eigen::Vector2d(a - b);
      };
      const auto num = numericJacobianWith<2, kDim, double>(fn, s, plus, minus);
      EXPECT_TRUE(jacobianNear(H, num, kTol)) << "depth " << depth;
    }
  }
}

}  // namespace
}  // namespace quatfeat::vio
