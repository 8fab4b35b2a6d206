// The filter's image interval (ImuInterval): appending IMU steps composes their transitions
// and noises as the dense products Phi_2 Phi_1 and Phi_2 Q_1 Phi_2^T + Q_2, and reset()
// empties the interval and moves its start.
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "vio/ekf_test_support.hpp"
#include "vio/imu_interval.hpp"

namespace quatfeat::vio {
namespace {

/// Transitions and noises of consecutive IMU steps from a random state (imuStep()'s, so with
/// the block structure imuTransitionTimes() relies on).
struct Steps {
  ImuState x0;
  std::vector<Matrix15> Phi;
  std::vector<Matrix15> Q;
};

Steps randomSteps(unsigned seed, int count) {
  std::mt19937 rng(seed);
  const SensorSetup sensors = test::testSensors();
  Steps s;
  s.x0 = test::randomImuState(rng);
  ImuState x = s.x0;
  for (int i = 0; i < count; ++i) {
    Matrix15 Phi, Q;
    x = imuStep(x, test::randomSample(rng), 0.005, sensors.imu, &Phi, &Q);
    s.Phi.push_back(Phi);
    s.Q.push_back(Q);
  }
  return s;
}

bool sameState(const ImuState& a, const ImuState& b) {
  return a.R_BG == b.R_BG && a.b_g == b.b_g && a.v_G == b.v_G && a.b_a == b.b_a && a.p_G == b.p_G;
}

TEST(VioEkfImuInterval, ConstructedEmpty) {
  const ImuInterval interval;
  EXPECT_FALSE(interval.pending());
  EXPECT_TRUE(interval.Phi() == Matrix15::Identity());
  EXPECT_TRUE(interval.Q() == Matrix15::Zero());
  std::mt19937 rng(3);
  const ImuState x = test::randomImuState(rng);
  const ImuInterval at_x(x);
  EXPECT_FALSE(at_x.pending());
  EXPECT_TRUE(sameState(at_x.start(), x));
  EXPECT_TRUE(at_x.Phi() == Matrix15::Identity());
  EXPECT_TRUE(at_x.Q() == Matrix15::Zero());
}

TEST(VioEkfImuInterval, PendingAfterOneStepWithThatStep) {
  const Steps s = randomSteps(5, 1);
  ImuInterval interval(s.x0);
  interval.accumulate(s.Phi[0], s.Q[0]);
  EXPECT_TRUE(interval.pending());
  EXPECT_TRUE(sameState(interval.start(), s.x0));  // appending does not move the start
  // From the empty interval: Phi I = Phi and Phi 0 Phi^T + Q = Q.
  EXPECT_TRUE(interval.Phi().isApprox(s.Phi[0], 1e-14));
  EXPECT_TRUE(interval.Q().isApprox(s.Q[0], 1e-14));
}

TEST(VioEkfImuInterval, ComposesStepsAsDenseProducts) {
  const Steps s = randomSteps(11, 3);
  ImuInterval interval(s.x0);
  Matrix15 Phi = Matrix15::Identity();
  Matrix15 Q = Matrix15::Zero();
  for (std::size_t i = 0; i < s.Phi.size(); ++i) {
    interval.accumulate(s.Phi[i], s.Q[i]);
    // The dense reference: Phi_ij <- Phi_i Phi_ij, Q_ij <- Phi_i Q_ij Phi_i^T + Q_i.
    Phi = (s.Phi[i] * Phi).eval();
    Q = (s.Phi[i] * Q * s.Phi[i].transpose() + s.Q[i]).eval();
    EXPECT_TRUE(interval.Phi().isApprox(Phi, 1e-12)) << "after step " << i;
    EXPECT_TRUE(interval.Q().isApprox(Q, 1e-12)) << "after step " << i;
  }
  // The steps do not commute: the order matters and is Phi_2 Phi_1 (later steps on the
  // left), so the test tells the two apart.
  const Matrix15 wrong_order = s.Phi[0] * s.Phi[1] * s.Phi[2];
  EXPECT_FALSE(interval.Phi().isApprox(wrong_order, 1e-9));
  EXPECT_TRUE(interval.Q().isApprox(interval.Q().transpose(), 1e-12));
}

TEST(VioEkfImuInterval, ResetEmptiesAndMovesTheStart) {
  const Steps s = randomSteps(17, 2);
  ImuInterval interval(s.x0);
  interval.accumulate(s.Phi[0], s.Q[0]);
  interval.accumulate(s.Phi[1], s.Q[1]);
  std::mt19937 rng(19);
  const ImuState x1 = test::randomImuState(rng);
  interval.reset(x1);
  EXPECT_FALSE(interval.pending());
  EXPECT_TRUE(sameState(interval.start(), x1));
  EXPECT_TRUE(interval.Phi() == Matrix15::Identity());
  EXPECT_TRUE(interval.Q() == Matrix15::Zero());
  // And accumulates afresh from there.
  interval.accumulate(s.Phi[1], s.Q[1]);
  EXPECT_TRUE(interval.pending());
  EXPECT_TRUE(interval.Phi().isApprox(s.Phi[1], 1e-14));
  EXPECT_TRUE(interval.Q().isApprox(s.Q[1], 1e-14));
}

}  // namespace
}  // namespace quatfeat::vio
