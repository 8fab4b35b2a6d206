// Statistical consistency of the filter on the simulator's data (fixed seeds): IMU-only
// propagation drifts as its covariance says (Monte Carlo NEES), and a short run of every
// variant keeps its position NEES inside the chi^2 band.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "vio/ekf.hpp"
#include "vio/evaluation.hpp"
#include "vio/simulator.hpp"

namespace quatfeat::vio {
namespace {

TEST(VioEkfConsistency, PropagationOnlyDriftMatchesCovariance) {
  // M flights without camera updates: the error of the dead-reckoned state at a few times,
  // normalized by the filter's own covariance, must have ANEES inside the 95% band of M runs
  // (3 dof each for position, velocity, attitude). A covariance that is too small (say a
  // missing noise term) or too large (double counting) fails this.
  constexpr int kRuns = 24;
  SimConfig sim;
  sim.duration = 12.0;
  EkfConfig config;
  const std::vector<double> check_times = {2.0, 6.0, 12.0};
  std::vector<double> nees_p(check_times.size(), 0.0), nees_v(check_times.size(), 0.0),
      nees_t(check_times.size(), 0.0);
  for (int k = 0; k < kRuns; ++k) {
    const SimRun run = simulate(sim, 1000 + k);
    const SensorSetup sensors = SensorSetup::FromSimRun(run, config);
    QuaternionCameraEkf ekf(config, sensors);
    ekf.initialize(initialEstimate(run, config, 77 + k),
                   initialImuCovariance(config, sensors.imu.noise));
    std::size_t c = 0;
    for (std::size_t i = 0; i + 1 < run.imu.size() && c < check_times.size(); ++i) {
      ImuSample s = run.imu[i];
      s.gyro = 0.5 * (run.imu[i].gyro + run.imu[i + 1].gyro);
      s.accel = 0.5 * (run.imu[i].accel + run.imu[i + 1].accel);
      ekf.propagate(s, run.imu[i + 1].t - run.imu[i].t);
      if (std::abs(run.imu[i + 1].t - check_times[c]) < 1e-9) {
        const Matrix15 P = ekf.imuCovariance();
        const Vector15 e = ImuState::FromTruth(run.truth[i + 1]).boxminus(ekf.imuState());
        auto nees = [&](int at) {
          const Eigen::Vector3d d = e.segment<3>(at);
          return d.dot(P.block<3, 3>(at, at).ldlt().solve(d));
        };
        nees_p[c] += nees(kPos) / kRuns;
        nees_v[c] += nees(kVel) / kRuns;
        nees_t[c] += nees(kTheta) / kRuns;
        ++c;
      }
    }
    ASSERT_EQ(c, check_times.size());
  }
  const Eigen::Vector2d band = aneesBounds(kRuns, 3);
  for (std::size_t c = 0; c < check_times.size(); ++c) {
    SCOPED_TRACE("t = " + std::to_string(check_times[c]));
    EXPECT_GT(nees_p[c], band(0));
    EXPECT_LT(nees_p[c], band(1));
    EXPECT_GT(nees_v[c], band(0));
    EXPECT_LT(nees_v[c], band(1));
    EXPECT_GT(nees_t[c], band(0));
    EXPECT_LT(nees_t[c], band(1));
  }
}

class VioEkfShortRun : public ::testing::TestWithParam<const char*> {
 protected:
  static void SetUpTestSuite() {
    SimConfig sim;
    sim.duration = 20.0;
    runs_ = new std::vector<SimRun>;
    for (int k = 0; k < kRuns; ++k) runs_->push_back(simulate(sim, 600 + k));
  }
  static void TearDownTestSuite() {
    delete runs_;
    runs_ = nullptr;
  }
  static constexpr int kRuns = 3;
  static std::vector<SimRun>* runs_;
};
std::vector<SimRun>* VioEkfShortRun::runs_ = nullptr;

TEST_P(VioEkfShortRun, PositionNeesWithinBandAndErrorSmall) {
  const std::string name = GetParam();
  EkfConfig config;
  std::vector<RunResult> results;
  for (int k = 0; k < kRuns; ++k) {
    RunOptions options;
    options.init_seed = 31 + k;
    results.push_back(runFilter((*runs_)[k], name, config, options));
    EXPECT_EQ(results.back().filter, name);
  }
  const FilterSummary s = summarize(results);
  const Eigen::Vector2d band = aneesBounds(kRuns, 3);
  EXPECT_GT(s.anees_position, band(0)) << name;
  EXPECT_LT(s.anees_position, band(1)) << name;
  EXPECT_GT(s.fraction_in_band_position, 0.5) << name;
  EXPECT_LT(s.anees_orientation, band(1)) << name;
  // Vision must help: 20 s of dead reckoning with this IMU drifts by tens of metres
  // (turn-on accel bias 0.2 m/s^2), the filter stays within a few metres.
  EXPECT_LT(s.position_rmse, 3.0) << name;
  EXPECT_LT(s.orientation_rmse_deg, 1.0) << name;
  EXPECT_GT(s.mean_features, 15.0) << name;
  EXPECT_LE(s.mean_features, config.max_features) << name;
}

INSTANTIATE_TEST_SUITE_P(Variants, VioEkfShortRun,
                         ::testing::Values("inverse_depth", "quaternion_camera",
                                           "quaternion_global"));

TEST(VioEkfShortRunEarlyGyroBias, GlobalAxesStayInsideTheBandLikeTheCameraFrame) {
  // Flights 500-502 with initial-error seeds 31-33: one starts with a gyro turn-on bias of
  // 0.023 rad/s (2.6 sigma), so the attitude error is tens of mrad within the first second,
  // while every feature is young. quaternion_global left the band here (position ANEES 12.6
  // against 6.34) while its young features corrected the attitude; with the young-feature
  // rule taken in the camera frame (restrictYoungGain()) it must stay inside, like
  // quaternion_camera.
  constexpr int kRuns = 3;
  SimConfig sim;
  sim.duration = 20.0;
  std::vector<SimRun> runs;
  for (int k = 0; k < kRuns; ++k) runs.push_back(simulate(sim, 500 + k));
  const Eigen::Vector2d band = aneesBounds(kRuns, 3);
  for (const char* name : {"quaternion_camera", "quaternion_global"}) {
    std::vector<RunResult> results;
    for (int k = 0; k < kRuns; ++k) {
      RunOptions options;
      options.init_seed = 31 + k;
      results.push_back(runFilter(runs[k], name, EkfConfig{}, options));
    }
    const FilterSummary s = summarize(results);
    EXPECT_LT(s.anees_position, band(1)) << name;
    EXPECT_LT(s.anees_orientation, band(1)) << name;
  }
}

}  // namespace
}  // namespace quatfeat::vio
