// The filter's batch update against a dense reference (K = P H^T S^-1 over the whole state,
// Joseph form), with and without the young-feature restriction of the gain, and the
// inverse-distance uncertainty that decides which features are young.
#include <cmath>
#include <limits>
#include <random>
#include <type_traits>

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "support/numeric_jacobian.hpp"
#include "vio/ekf.hpp"
#include "vio/ekf_test_support.hpp"

namespace quatfeat::vio {
namespace {

using test::JointState;

/// One image observing feature k (id k) along dirs[k] with noise of `sigma` across it.
CameraFrame noisyFrame(const std::vector<Eigen::Vector3d>& dirs, double sigma, std::mt19937& rng) {
  CameraFrame frame;
  std::normal_distribution<double> noise(0.0, sigma);
  for (std::size_t k = 0; k < dirs.size(); ++k) {
    FeatureObservation obs;
    obs.id = static_cast<std::int64_t>(k);
    obs.bearing = (dirs[k] + Eigen::Vector3d(noise(rng), noise(rng), 0.0)).normalized();
    obs.normalized = obs.bearing.head<2>() / obs.bearing(2);
    frame.observations.push_back(obs);
  }
  return frame;
}

template <typename Model>
class VioEkfUpdate : public ::testing::Test {
 protected:
  using Feature = typename Model::Feature;
  static constexpr int kFeatures = 4;
  static constexpr int kDim = kImuDim + 3 * kFeatures;

  void SetUp() override {
    std::mt19937 rng(51);
    sensors_ = test::testSensors();
    x_ = test::randomImuState(rng);
    const double depths[kFeatures] = {12.0, 90.0, 400.0, 30.0};
    for (int k = 0; k < kFeatures; ++k) {
      dirs_.push_back(Eigen::Vector3d(0.12 * (k - 1.5), 0.08 * (k % 2) - 0.04, 1.0).normalized());
      f_.push_back(test::makeFeature<Model>(dirs_.back(), depths[k], x_, sensors_.R_CB));
    }
    // IMU block and cross terms random; feature k's own block scaled so that features 0 and
    // 2 are mature (inverse distance known to about 1%) and 1 and 3 young (about 100%).
    P_ = test::randomCovariance(rng, kDim, 0.01);
    for (int k = 0; k < kFeatures; ++k) {
      const Eigen::Index fi = kImuDim + 3 * k;
      const double rel = inverseDistanceRelativeSigma(f_[k], P_.block<3, 3>(fi, fi));
      const double target = (k % 2 == 0) ? 0.01 : 1.0;
      const double s = target / rel;
      P_.middleRows<3>(fi) *= s;
      P_.middleCols<3>(fi) *= s;
    }
    frame_ = noisyFrame(dirs_, 2.0 * sensors_.bearing_sigma, rng);
  }

  /// The dense reference update; young features' gain rows restricted as documented in
  /// EkfConfig::mature_ratio when ratio > 0.
  void denseUpdate(double ratio, ImuState* x, std::vector<Feature>* f, Eigen::MatrixXd* P) const {
    const int m = 2 * kFeatures;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(m, kDim), R = Eigen::MatrixXd::Zero(m, m);
    Eigen::VectorXd r(m);
    for (int k = 0; k < kFeatures; ++k) {
      Eigen::Vector2d y = Eigen::Vector2d::Zero();
      Eigen::Matrix<double, 2, 3> H_f = Eigen::Matrix<double, 2, 3>::Zero(), H_t = H_f;
      EXPECT_TRUE(predictMeasurement<Model>(f_[k], x_, sensors_.R_CB, &y, &H_f, &H_t));
      H.block<2, 3>(2 * k, kImuDim + 3 * k) = H_f;
      H.block<2, 3>(2 * k, kTheta) = H_t;
      const Eigen::Vector3d& u = frame_.observations[k].bearing;
      Eigen::Matrix<double, 2, 3> D;
      D << 1.0 / u(2), 0.0, -u(0) / (u(2) * u(2)), 0.0, 1.0 / u(2), -u(1) / (u(2) * u(2));
      R.block<2, 2>(2 * k, 2 * k) = std::pow(sensors_.bearing_sigma, 2) * D * D.transpose();
      r.segment<2>(2 * k) = frame_.observations[k].normalized - y;
    }
    const Eigen::MatrixXd S = H * P_ * H.transpose() + R;
    Eigen::MatrixXd K = P_ * H.transpose() * S.inverse();
    if (ratio > 0.0) {
      std::vector<bool> young(kFeatures);
      for (int k = 0; k < kFeatures; ++k) {
        const Eigen::Index fi = kImuDim + 3 * k;
        young[k] = !(inverseDistanceRelativeSigma(f_[k], P_.block<3, 3>(fi, fi)) < ratio);
      }
      for (int k = 0; k < kFeatures; ++k) {
        if (!young[k]) continue;
        auto cols = K.middleCols<2>(2 * k);
        // The young features' points relative to the camera take their optimal correction
        // (in global axes at a fixed attitude: K_f - G K_theta); nothing else moves.
        for (int j = 0; j < kFeatures; ++j) {
          auto rows = cols.middleRows<3>(kImuDim + 3 * j);
          if (!young[j]) {
            rows.setZero();
          } else if constexpr (Model::kGlobalAxes) {
            rows -= globalAttitudeJacobian(f_[j], x_.R_BG) * cols.middleRows<3>(kTheta);
          }
        }
        cols.topRows<kImuDim>().setZero();
      }
    }
    const Eigen::VectorXd dx = K * r;
    const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(kDim, kDim) - K * H;
    *P = A * P_ * A.transpose() + K * R * K.transpose();
    *x = x_.boxplus(dx.head<kImuDim>());
    f->clear();
    for (int k = 0; k < kFeatures; ++k) f->push_back(f_[k].boxplus(dx.segment<3>(kImuDim + 3 * k)));
  }

  /// The filter's update of the same state and frame.
  Ekf<Model> filterUpdate(double ratio, EkfConfig config = EkfConfig{}) const {
    config.max_features = kFeatures;           // no new features
    config.observability_constrained = false;  // the reference has no constraint
    config.mature_ratio = ratio;
    Ekf<Model> ekf(config, sensors_);
    std::vector<typename Ekf<Model>::Track> tracks;
    for (int k = 0; k < kFeatures; ++k) tracks.push_back({k, f_[k], 0});
    ekf.resetState(x_, tracks, P_);
    const FrameReport report = ekf.processFrame(frame_);
    EXPECT_EQ(report.used, kFeatures);
    return ekf;
  }

  SensorSetup sensors_;
  ImuState x_;
  std::vector<Feature> f_;
  std::vector<Eigen::Vector3d> dirs_;
  Eigen::MatrixXd P_;
  CameraFrame frame_;
};

using Models = ::testing::Types<InverseDepthCameraModel, QuaternionCameraModel,
                                QuaternionGlobalModel, CartesianCameraModel>;
TYPED_TEST_SUITE(VioEkfUpdate, Models);

TYPED_TEST(VioEkfUpdate, BatchUpdateEqualsDenseReference) {
  for (const double ratio : {0.0, 0.1}) {
    ImuState x;
    std::vector<typename TypeParam::Feature> f;
    Eigen::MatrixXd P;
    this->denseUpdate(ratio, &x, &f, &P);
    const Ekf<TypeParam> ekf = this->filterUpdate(ratio);
    EXPECT_EQ(ekf.stats().measurements_young, ratio > 0.0 ? 2 : 0);
    const double scale = P.cwiseAbs().maxCoeff();
    EXPECT_LT((ekf.covariance() - P).cwiseAbs().maxCoeff(), 1e-9 * scale) << "ratio " << ratio;
    EXPECT_LT(ekf.imuState().boxminus(x).norm(), 1e-9) << "ratio " << ratio;
    for (int k = 0; k < TestFixture::kFeatures; ++k) {
      EXPECT_LT(ekf.tracks()[k].f.boxminus(f[k]).norm(), 1e-9)
          << "ratio " << ratio << " feature " << k;
    }
  }
}

TYPED_TEST(VioEkfUpdate, YoungFeaturesLeaveTheImuStateAndMatureFeaturesAlone) {
  // Only the young features' measurements: restrict the frame to features 1 and 3 would
  // marginalize 0 and 2, so instead make every feature young and compare with the prior.
  const double ratio = 1e-6;  // nothing is known to 1e-6: all young
  const Ekf<TypeParam> ekf = this->filterUpdate(ratio);
  EXPECT_EQ(ekf.stats().measurements_young, TestFixture::kFeatures);
  const Vector15 d = ekf.imuState().boxminus(this->x_);
  EXPECT_EQ(d.tail<kImuDim - kGyroBias>().norm(), 0.0);  // b_g, v, b_a, p untouched
  EXPECT_LT(d.head<3>().norm(), 1e-15);  // zero correction; rounding of the attitude log
  const Matrix15 P_II = ekf.covariance().template topLeftCorner<kImuDim, kImuDim>();
  const Matrix15 P_II0 = this->P_.template topLeftCorner<kImuDim, kImuDim>();
  EXPECT_LT((P_II - P_II0).cwiseAbs().maxCoeff(), 1e-12 * P_II0.cwiseAbs().maxCoeff());
  // The features did learn.
  for (int k = 0; k < TestFixture::kFeatures; ++k) {
    EXPECT_GT(ekf.tracks()[k].f.boxminus(this->f_[k]).norm(), 0.0) << "feature " << k;
  }
}

TYPED_TEST(VioEkfUpdate, InverseDistanceSigmaMatchesCentralDifferences) {
  using Feature = typename TypeParam::Feature;
  std::mt19937 rng(52);
  const Eigen::MatrixXd L = test::randomCovariance(rng, 3, 0.01);
  const Eigen::Matrix3d P_ff = L;
  for (int k = 0; k < TestFixture::kFeatures; ++k) {
    const Feature& f = this->f_[k];
    auto rho = [](const Feature& g) {
      const Eigen::Vector4d h = g.homogeneous();
      return h(3) / h.head<3>().norm();
    };
    Eigen::RowVector3d J;
    const double step = 1e-6;
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d e = step * Eigen::Vector3d::Unit(i);
      J(i) = (rho(f.boxplus(e)) - rho(f.boxplus(-e))) / (2.0 * step);
    }
    const double expected = std::sqrt(J * P_ff * J.transpose()) / rho(f);
    EXPECT_NEAR(inverseDistanceRelativeSigma(f, P_ff), expected, 1e-6 * expected)
        << "feature " << k;
  }
  // At infinity (quaternions: b = 0; inverse depth: rho = 0) nothing is known; a point
  // behind (rho < 0) is judged by |rho|, and a quaternion and its negative agree.
  const double inf = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d u = this->dirs_[0];
  if constexpr (std::is_same_v<Feature, InverseDepthPoint<double>>) {
    EXPECT_EQ(
        inverseDistanceRelativeSigma(Feature::FromCoeffs(Eigen::Vector3d(0.1, 0.0, 0.0)), P_ff),
        inf);
    const double behind =
        inverseDistanceRelativeSigma(Feature::FromCoeffs(Eigen::Vector3d(0.1, 0.0, -0.01)), P_ff);
    EXPECT_TRUE(std::isfinite(behind) && behind > 0.0);
  } else if constexpr (std::is_same_v<Feature, CartesianPoint<double>>) {
    EXPECT_TRUE(std::isfinite(inverseDistanceRelativeSigma(Feature::FromPoint(-20.0 * u), P_ff)));
  } else {
    EXPECT_EQ(inverseDistanceRelativeSigma(Feature::FromBearing(u), P_ff), inf);
    const Feature g = Feature::FromBearingDepth(u, 20.0);
    const Feature minus_g = Feature::FromUnitCoeffsUnchecked(-g.coeffs());
    EXPECT_TRUE(std::isfinite(inverseDistanceRelativeSigma(minus_g, P_ff)));
    EXPECT_NEAR(inverseDistanceRelativeSigma(minus_g, P_ff), inverseDistanceRelativeSigma(g, P_ff),
                1e-12 * inverseDistanceRelativeSigma(g, P_ff));
  }
}

TYPED_TEST(VioEkfUpdate, FarFeatureCutOffDropsWhatIsHeldBeyondIt) {
  // Depths 12, 90, 400, 30 m; features 0 and 2 known to 1% in inverse distance, 1 and 3 to
  // 100%. The update moves them little (the bearings are the true ones plus 2 sigma noise).
  const auto run = [&](std::optional<double> D, double sigmas) {
    EkfConfig config;
    config.max_feature_depth = D;
    config.max_feature_depth_sigmas = sigmas;
    const Ekf<TypeParam> ekf = this->filterUpdate(0.1, config);
    std::vector<std::int64_t> ids;
    for (const auto& t : ekf.tracks()) ids.push_back(t.id);
    // Dropped tracks are not initialized again, though seen and with room for them.
    EXPECT_EQ(ekf.stats().features_dropped_far,
              TestFixture::kFeatures - static_cast<int>(ids.size()));
    EXPECT_EQ(ekf.stats().features_initialized, 0);
    return ids;
  };
  using Ids = std::vector<std::int64_t>;
  EXPECT_EQ(run(std::nullopt, 2.0), (Ids{0, 1, 2, 3}));  // no cut-off
  // The point estimate: 90 and 400 m are beyond 50 m, 400 m beyond 200 m.
  EXPECT_EQ(run(50.0, 0.0), (Ids{0, 3}));
  EXPECT_EQ(run(200.0, 0.0), (Ids{0, 1, 3}));
  EXPECT_EQ(run(1000.0, 0.0), (Ids{0, 1, 2, 3}));
  // Near end at 2 sigma: feature 1 (90 m, 100%) may be as near as 30 m, so only 400 m
  // (1%: nearer than 393 m at 2 sigma) is beyond 50 m and 370 m; nothing is beyond 430 m.
  EXPECT_EQ(run(50.0, 2.0), (Ids{0, 1, 3}));
  EXPECT_EQ(run(370.0, 2.0), (Ids{0, 1, 3}));
  EXPECT_EQ(run(430.0, 2.0), (Ids{0, 1, 2, 3}));
}

template <typename Model>
Eigen::Vector2i featuresAfterFirstFrame(double D) {
  // A fresh filter seeing four new features: how many it initializes and how many it skips.
  EkfConfig config;
  config.max_feature_depth = D;
  Ekf<Model> ekf(config, test::testSensors());
  ekf.initialize(ImuState{}, Matrix15::Identity() * 1e-4);
  CameraFrame frame;
  for (int k = 0; k < 4; ++k) {
    FeatureObservation obs;
    obs.id = k;
    obs.bearing = Eigen::Vector3d(0.1 * k, -0.05, 1.0).normalized();
    obs.normalized = obs.bearing.head<2>() / obs.bearing(2);
    frame.observations.push_back(obs);
  }
  ekf.processFrame(frame);
  return {ekf.numFeatures(), static_cast<int>(ekf.stats().features_skipped_far)};
}

TEST(VioEkfFarFeatures, NewFeaturesBeyondTheCutOffAreNotInitialized) {
  // Inverse depth's prior rho = 0.005 +- 0.005 1/m is nearer than 67 m at 2 sigma; the
  // Cartesian prior 200 +- 100 m (sigma(rho) = 100 / 200^2 to first order) nearer than
  // 100 m; the quaternions' prior at infinity (b = 0) spans every depth, so it is kept.
  EXPECT_EQ(featuresAfterFirstFrame<InverseDepthCameraModel>(60.0), Eigen::Vector2i(0, 4));
  EXPECT_EQ(featuresAfterFirstFrame<InverseDepthCameraModel>(70.0), Eigen::Vector2i(4, 0));
  EXPECT_EQ(featuresAfterFirstFrame<CartesianCameraModel>(95.0), Eigen::Vector2i(0, 4));
  EXPECT_EQ(featuresAfterFirstFrame<CartesianCameraModel>(105.0), Eigen::Vector2i(4, 0));
  EXPECT_EQ(featuresAfterFirstFrame<QuaternionCameraModel>(60.0), Eigen::Vector2i(4, 0));
  EXPECT_EQ(featuresAfterFirstFrame<QuaternionGlobalModel>(60.0), Eigen::Vector2i(4, 0));
}

TEST(VioEkfFarFeatures, AtAndBeyondInfinityIsBeyondEveryDepth) {
  const Eigen::Matrix3d zero = Eigen::Matrix3d::Zero();
  const Eigen::Vector3d u = Eigen::Vector3d(0.1, -0.2, 1.0).normalized();
  using Quat = FeatureQuaternion<double>;
  EXPECT_TRUE(beyondDepth(Quat::FromBearing(u), zero, u(2), 1e6, 0.0));  // b = 0
  const Quat q = Quat::FromBearingDepth(u, 50.0);
  const Quat minus_q = Quat::FromUnitCoeffsUnchecked(-q.coeffs());  // the same point
  for (const double D : {40.0, 60.0}) {
    EXPECT_EQ(beyondDepth(q, zero, u(2), D, 0.0), D < 50.0);
    EXPECT_EQ(beyondDepth(minus_q, zero, -u(2), D, 0.0), D < 50.0);
  }
  // Beyond infinity: b < 0 with the point direction in front.
  EXPECT_TRUE(beyondDepth(Quat::FromInverseDepth(u, -1e-3), zero, u(2), 1e6, 0.0));
  using Id = InverseDepthPoint<double>;
  EXPECT_TRUE(beyondDepth(Id::FromCoeffs(Eigen::Vector3d(0.1, 0.0, 0.0)), zero, 1.0, 1e6, 0.0));
  EXPECT_TRUE(beyondDepth(Id::FromCoeffs(Eigen::Vector3d(0.1, 0.0, -0.01)), zero, 1.0, 1e6, 0.0));
  // Cartesian behind the camera.
  EXPECT_TRUE(
      beyondDepth(CartesianPoint<double>::FromPoint(-5.0 * u), zero, -5.0 * u(2), 1e6, 0.0));
}

TEST(VioEkfFarFeatures, ConfigRejectsBadCutOffs) {
  for (const double bad : {0.0, -1.0, std::numeric_limits<double>::infinity(),
                           std::numeric_limits<double>::quiet_NaN()}) {
    EkfConfig c;
    c.max_feature_depth = bad;
    EXPECT_THROW(c.validate(), std::invalid_argument) << bad;
    c = EkfConfig{};
    c.init.cartesian_sigma_depth = bad;
    EXPECT_THROW(c.validate(), std::invalid_argument) << bad;
    c = EkfConfig{};
    c.init.cartesian_depth0 = bad;
    EXPECT_THROW(c.validate(), std::invalid_argument) << bad;
  }
  EkfConfig c;
  c.max_feature_depth_sigmas = -1.0;
  EXPECT_THROW(c.validate(), std::invalid_argument);
}

TEST(VioEkfUpdateYoungRule, GlobalAxesCorrectLikeTheCameraFrame) {
  // The same estimate in both frames: global-axes features f_G and their camera-frame
  // images f_C = [R_CG v; b] (the camera is at the body origin), with the covariance mapped
  // by M = d (IMU, f_C) / d (IMU, f_G) (central differences through the error states). Every
  // feature young: both updates must hold the IMU state, and the corrected global features
  // must be the corrected camera-frame ones in global axes. Both frames see the same
  // measurement through Jacobians related by M, so this holds exactly, not only to first
  // order, up to the error of the central-difference M (checked to 1e-6 of each
  // correction), for points at 12 and 90 m and at infinity.
  std::mt19937 rng(57);
  const SensorSetup sensors = test::testSensors();
  const ImuState x = test::randomImuState(rng);
  const double depths[] = {12.0, 90.0, -1.0};
  constexpr int n = 3;
  test::JointState<FeatureQuaternion<double>> global;
  global.x = x;
  std::vector<Eigen::Vector3d> dirs;
  for (int k = 0; k < n; ++k) {
    dirs.push_back(Eigen::Vector3d(0.1 * (k - 1), 0.05 * k, 1.0).normalized());
    global.f.push_back(
        test::makeFeature<QuaternionGlobalModel>(dirs[k], depths[k], x, sensors.R_CB));
  }
  const auto toCamera = [&](const test::JointState<FeatureQuaternion<double>>& g) {
    test::JointState<FeatureQuaternion<double>> c;
    c.x = g.x;
    const Eigen::Matrix3d R_CG = sensors.R_CB * g.x.R_BG;
    for (const FeatureQuaternion<double>& f : g.f) {
      Eigen::Vector4d h = f.coeffs();
      h.head<3>() = R_CG * h.head<3>();
      c.f.push_back(FeatureQuaternion<double>::FromUnitCoeffsUnchecked(h));
    }
    return c;
  };
  constexpr int dim = kImuDim + 3 * n;
  const auto plus = [](const test::JointState<FeatureQuaternion<double>>& s,
                       const Eigen::Matrix<double, dim, 1>& d) { return s.boxplus(d); };
  const auto minus = [](const test::JointState<FeatureQuaternion<double>>& a,
                        const test::JointState<FeatureQuaternion<double>>& b) {
    return a.template boxminus<dim>(b);
  };
  const Eigen::Matrix<double, dim, dim> M =
      quatfeat::test::numericJacobianWith<dim, dim, double>(toCamera, global, plus, minus);
  const Eigen::MatrixXd P_G = test::randomCovariance(rng, dim, 0.01);
  const Eigen::MatrixXd P_C = M * P_G * M.transpose();
  const test::JointState<FeatureQuaternion<double>> camera = toCamera(global);

  const CameraFrame frame = noisyFrame(dirs, 2.0 * sensors.bearing_sigma, rng);
  EkfConfig config;
  config.max_features = n;
  config.mature_ratio = 1e-6;  // nothing is known to 1e-6: every feature young
  const auto update = [&](auto* ekf, const test::JointState<FeatureQuaternion<double>>& s,
                          const Eigen::MatrixXd& P) {
    std::vector<typename std::remove_pointer_t<decltype(ekf)>::Track> tracks;
    for (int k = 0; k < n; ++k) tracks.push_back({k, s.f[k], 0});
    ekf->resetState(s.x, tracks, P);
    EXPECT_EQ(ekf->processFrame(frame).used, n);
    EXPECT_EQ(ekf->stats().measurements_young, n);
    test::JointState<FeatureQuaternion<double>> out;
    out.x = ekf->imuState();
    for (const auto& t : ekf->tracks()) out.f.push_back(t.f);
    return out;
  };
  QuaternionGlobalEkf global_ekf(config, sensors);
  QuaternionCameraEkf camera_ekf(config, sensors);
  const auto global_after = update(&global_ekf, global, P_G);
  const auto camera_after = update(&camera_ekf, camera, P_C);
  EXPECT_LT(global_after.x.boxminus(x).norm(), 1e-15);
  EXPECT_LT(camera_after.x.boxminus(x).norm(), 1e-15);
  const auto mapped = toCamera(global_after);
  for (int k = 0; k < n; ++k) {
    const double moved = camera_after.f[k].boxminus(camera.f[k]).norm();
    EXPECT_GT(moved, 1e-6) << "feature " << k;  // the update did correct it
    EXPECT_LT(mapped.f[k].boxminus(camera_after.f[k]).norm(), 1e-6 * moved) << "feature " << k;
  }
}

}  // namespace
}  // namespace quatfeat::vio
