// The filter's linearization observer (LinearizationObserver) and the local observability
// matrix built from it (vio/observability.hpp, docs/observability.md): the reported Phi
// and Q are the covariance propagation the filter applied, the observer changes nothing,
// the rank and alignment are right on a matrix with a known nullspace, and along a short
// flight the observability-constrained filter's O has the unobservable directions in its
// nullspace while the standard filter's sees yaw.
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "vio/ekf.hpp"
#include "vio/ekf_test_support.hpp"
#include "vio/evaluation.hpp"
#include "vio/observability.hpp"
#include "vio/simulator.hpp"

namespace quatfeat::vio {
namespace {

/// Keeps copies of what the filter reported.
struct Copying : LinearizationObserver {
  std::vector<Eigen::MatrixXd> Phi, Q, P_after, H, T;
  std::vector<std::vector<std::int64_t>> ids_before, ids_after;
  void onPropagation(const Propagation& p) override {
    Phi.push_back(p.Phi);
    Q.push_back(p.Q);
    P_after.push_back(p.P_after);
    ids_before.push_back(p.ids_before);
    ids_after.push_back(p.ids_after);
  }
  void onUpdate(const Update& u) override { H.push_back(u.H); }
  void onConstraint(const Constraint& c) override { T.push_back(c.T); }
};

template <typename Model>
class VioObservabilityHook : public ::testing::Test {};
using Models = ::testing::Types<InverseDepthCameraModel, QuaternionCameraModel,
                                QuaternionGlobalModel, CartesianCameraModel>;
TYPED_TEST_SUITE(VioObservabilityHook, Models);

TYPED_TEST(VioObservabilityHook, PhiAndQReproduceTheCovariancePropagation) {
  std::mt19937 rng(7);
  const SensorSetup sensors = test::testSensors();
  const ImuState x = test::randomImuState(rng);
  std::vector<typename Ekf<TypeParam>::Track> tracks;
  const double depths[] = {4.0, 40.0, 900.0};
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d dir(0.2 * (k - 1), 0.1 * k - 0.1, 1.0);
    tracks.push_back({100 + k, test::makeFeature<TypeParam>(dir, depths[k], x, sensors.R_CB), 0});
  }
  Ekf<TypeParam> ekf(EkfConfig(), sensors);
  Copying seen;
  ekf.setLinearizationObserver(&seen);
  ekf.resetState(x, tracks, test::randomCovariance(rng, kImuDim + 9, 0.05));
  for (int interval = 0; interval < 3; ++interval) {
    for (int s = 0; s < 10; ++s) ekf.propagate(test::randomSample(rng), 0.005);
    const Eigen::MatrixXd P_before = ekf.covariance();
    ekf.flushPropagation();
    ASSERT_EQ(seen.Phi.size(), static_cast<std::size_t>(interval + 1));
    const Eigen::MatrixXd& Phi = seen.Phi.back();
    ASSERT_EQ(Phi.rows(), ekf.covariance().rows());
    ASSERT_EQ(Phi.cols(), P_before.rows());
    const Eigen::MatrixXd expected = Phi * P_before * Phi.transpose() + seen.Q.back();
    EXPECT_LT((expected - ekf.covariance()).norm(), 1e-10 * expected.norm())
        << "interval " << interval;
    EXPECT_EQ(seen.P_after.back(), ekf.covariance());
    EXPECT_EQ(seen.ids_after.back(), (std::vector<std::int64_t>{100, 101, 102}));
    // The noise is a covariance: symmetric and positive semi-definite.
    const Eigen::MatrixXd& Q = seen.Q.back();
    EXPECT_LT((Q - Q.transpose()).norm(), 1e-15 * (1.0 + Q.norm()));
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Q).eigenvalues().minCoeff(),
              -1e-12 * Q.norm());
  }
}

/// A short flight of the default scenario.
const SimRun& shortFlight() {
  static const SimRun run = [] {
    SimConfig sim;
    sim.duration = 4.0;
    sim.runs = 1;
    return simulate(sim, runSeed(sim, 0));
  }();
  return run;
}

TEST(VioObservabilityHook, TheObserverChangesNoResult) {
  for (const bool oc : {true, false}) {
    EkfConfig config;
    config.observability_constrained = oc;
    RunOptions plain;
    RunOptions observed;
    Copying seen;
    observed.observer = &seen;
    const RunResult a = runFilter(shortFlight(), "quaternion_global", config, plain);
    const RunResult b = runFilter(shortFlight(), "quaternion_global", config, observed);
    ASSERT_EQ(a.samples.size(), b.samples.size());
    for (std::size_t i = 0; i < a.samples.size(); ++i) {
      ASSERT_EQ(a.samples[i].p_err, b.samples[i].p_err) << "image " << i;
      ASSERT_EQ(a.samples[i].theta_err, b.samples[i].theta_err) << "image " << i;
      ASSERT_EQ(a.samples[i].sigma_p, b.samples[i].sigma_p) << "image " << i;
    }
    EXPECT_EQ(seen.Phi.size(), a.samples.size() - 1);  // every image after the first
    EXPECT_FALSE(seen.H.empty());
    EXPECT_EQ(seen.T.empty(), !oc);  // constraints only with the OC linearization
  }
}

TEST(VioObservabilityRank, ConstructedMatrixWithAKnownNullspace) {
  std::mt19937 rng(3);
  std::normal_distribution<double> nd(0.0, 1.0);
  const int rows = 30, cols = 8;
  Eigen::MatrixXd G1(rows, rows), G2(cols, cols);
  for (int i = 0; i < rows * rows; ++i) G1.data()[i] = nd(rng);
  for (int i = 0; i < cols * cols; ++i) G2.data()[i] = nd(rng);
  const Eigen::MatrixXd U = Eigen::HouseholderQR<Eigen::MatrixXd>(G1).householderQ();
  const Eigen::MatrixXd V = Eigen::HouseholderQR<Eigen::MatrixXd>(G2).householderQ();
  Eigen::VectorXd s(cols);
  s << 3.0, 1.0, 1e-2, 1e-5, 1e-7, 0.0, 0.0, 0.0;  // a 3-dimensional nullspace
  const Eigen::MatrixXd A = U.leftCols(cols) * s.asDiagonal() * V.transpose();

  const RankResult r = numericalRank(A, 1e-9);
  EXPECT_EQ(r.rank, 5);
  EXPECT_EQ(r.nullspace_dim, 3);
  EXPECT_NEAR(r.relative_singular(4), 1e-7 / 3.0, 1e-12);
  EXPECT_EQ(numericalRank(A, 1e-4).rank, 3);  // the threshold decides about 1e-5 and 1e-7

  // N: a mix of the true nullspace vectors, so that only its span is known.
  Eigen::MatrixXd M(3, 3);
  M << 1.0, 2.0, 0.0, 0.5, -1.0, 3.0, 0.0, 1.0, 1.0;
  const NullspaceAlignment good = nullspaceAlignment(A, r, V.rightCols(3) * M);
  EXPECT_LT(good.principal_angles.maxCoeff(), 1e-6);
  EXPECT_LT(good.residual.maxCoeff(), 1e-14);
  // N with one observable direction in it: one principal angle of 90 degrees and that
  // column's residual of its singular value.
  Eigen::MatrixXd bad = V.rightCols(3);
  bad.col(0) = V.col(1);
  const NullspaceAlignment wrong = nullspaceAlignment(A, r, bad);
  EXPECT_NEAR(wrong.principal_angles.maxCoeff(), M_PI / 2.0, 1e-6);
  EXPECT_NEAR(wrong.residual(0), 1.0 / 3.0, 1e-12);

  Eigen::MatrixXd nan = A;
  nan(0, 0) = std::nan("");
  EXPECT_THROW(numericalRank(nan, 1e-9), std::invalid_argument);
  EXPECT_THROW(numericalRank(A, 0.0), std::invalid_argument);
  EXPECT_THROW(ObservabilityRecorder(0, 1e-9), std::invalid_argument);
}

/// The largest |O n| / (sigma_max |n|) over the windows of a result, for column j of N.
double maxResidual(const ObservabilityResult& r, int j) {
  double m = 0.0;
  for (const ObservabilityWindow& w : r.windows) m = std::max(m, w.residual[j]);
  return m;
}

double minResidual(const ObservabilityResult& r, int j) {
  double m = 1e300;
  for (const ObservabilityWindow& w : r.windows) m = std::min(m, w.residual[j]);
  return m;
}

class VioObservabilityFlight : public ::testing::TestWithParam<const char*> {};

TEST_P(VioObservabilityFlight, OcKeepsTheNullspaceStandardSeesYaw) {
  EkfConfig config;
  config.observability_constrained = true;
  const ObservabilityResult oc = analyseFlight(shortFlight(), GetParam(), config, 11, 10, 1e-12);
  config.observability_constrained = false;
  const ObservabilityResult st = analyseFlight(shortFlight(), GetParam(), config, 11, 10, 1e-12);
  ASSERT_GE(oc.windows.size(), 5u);
  ASSERT_EQ(oc.windows.size(), st.windows.size());
  for (int j = 0; j < 3; ++j) {  // translation: unobservable in both
    EXPECT_LT(maxResidual(oc, j), 1e-12) << "position axis " << j;
    EXPECT_LT(maxResidual(st, j), 1e-12) << "position axis " << j;
  }
  EXPECT_LT(maxResidual(oc, 3), 1e-10);  // yaw: O N = 0 to rounding with the constraint
  EXPECT_GT(minResidual(st, 3), 1e-8);   // and clearly not without it (measured >= 4.9e-7)
  for (const ObservabilityWindow& w : oc.windows) {
    EXPECT_EQ(w.nullspace_dim, 4) << "window at " << w.t0;
    EXPECT_LT(w.max_principal_angle, 1e-3) << "window at " << w.t0;
  }
  for (const ObservabilityWindow& w : st.windows) {
    EXPECT_EQ(w.nullspace_dim, 3) << "window at " << w.t0;
  }
  ASSERT_EQ(oc.samples.size(), shortFlight().frames.size());
  // The yaw sigma with the rest known (u^T P^-1 u at each prior): with the constraint no
  // step lowers it; without, the global-axes filter's does (camera-frame ones did not on
  // the flights measured, docs/observability.md).
  int oc_decreases = 0, st_decreases = 0;
  for (std::size_t i = 2; i < oc.samples.size(); ++i) {
    oc_decreases += oc.samples[i].yaw_information_sigma <
                    oc.samples[i - 1].yaw_information_sigma * (1.0 - 1e-9);
    st_decreases += st.samples[i].yaw_information_sigma <
                    st.samples[i - 1].yaw_information_sigma * (1.0 - 1e-9);
  }
  EXPECT_EQ(oc_decreases, 0);
  if (std::string(GetParam()) == "quaternion_global") {
    EXPECT_GT(st_decreases, 0);
  }
  EXPECT_TRUE(std::isnan(oc.samples[0].yaw_information_sigma));  // no propagation before it
  EXPECT_GT(oc.samples[1].yaw_information_sigma, 0.0);
}

INSTANTIATE_TEST_SUITE_P(Filters, VioObservabilityFlight,
                         ::testing::Values("inverse_depth", "quaternion_global"));

}  // namespace
}  // namespace quatfeat::vio
