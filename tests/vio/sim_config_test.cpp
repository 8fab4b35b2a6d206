// SimConfig::validate(): every bad value is rejected with a message that names the field.
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "vio/simulator.hpp"

namespace quatfeat::vio {
namespace {

struct BadCase {
  std::string field;  // must appear in the message
  std::function<void(SimConfig&)> spoil;
};

TEST(VioSimConfig, DefaultsAreValidAndThePapersSetUp) {
  const SimConfig c;
  EXPECT_NO_THROW(c.validate());
  EXPECT_EQ(c.runs, 10);
  EXPECT_EQ(c.imu_rate, 200.0);
  EXPECT_EQ(c.camera.rate, 20.0);
  EXPECT_EQ(c.camera.fov_deg, 40.0);
  EXPECT_EQ(c.camera.bearing_sigma_deg, 0.04);
  EXPECT_EQ(c.camera.features_in_nadir_view, 20.0);
  EXPECT_EQ(c.quad.min_altitude, 50.0);
  EXPECT_EQ(c.quad.max_altitude, 140.0);
  EXPECT_GT(c.camera.pitch_below_horizon_deg, 0.0);
  EXPECT_LT(c.camera.pitch_below_horizon_deg, 45.0);
  EXPECT_NO_THROW(c.noiseFree().validate());
}

TEST(VioSimConfig, BadValuesThrowNamingTheField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<BadCase> cases = {
      {"duration", [](SimConfig& c) { c.duration = 0.0; }},
      {"duration", [nan](SimConfig& c) { c.duration = nan; }},
      {"imu_rate", [](SimConfig& c) { c.imu_rate = -200.0; }},
      {"internal_rate", [inf](SimConfig& c) { c.internal_rate = inf; }},
      {"warmup", [](SimConfig& c) { c.warmup = -1.0; }},
      {"gravity", [](SimConfig& c) { c.gravity = 0.0; }},
      {"runs", [](SimConfig& c) { c.runs = 0; }},
      {"imu_noise.gyro_noise_density",
       [](SimConfig& c) { c.imu_noise.gyro_noise_density = -1e-4; }},
      {"imu_noise.accel_bias_walk", [nan](SimConfig& c) { c.imu_noise.accel_bias_walk = nan; }},
      {"imu_noise.gyro_turn_on_sigma", [](SimConfig& c) { c.imu_noise.gyro_turn_on_sigma = -1.0; }},
      {"camera.rate", [](SimConfig& c) { c.camera.rate = -20.0; }},
      {"imu_rate / camera.rate", [](SimConfig& c) { c.camera.rate = 30.0; }},
      {"imu_rate / camera.rate", [](SimConfig& c) { c.camera.rate = 400.0; }},
      {"camera.fov_deg", [](SimConfig& c) { c.camera.fov_deg = 0.0; }},
      {"camera.fov_deg", [](SimConfig& c) { c.camera.fov_deg = 180.0; }},
      {"camera.fov_deg", [](SimConfig& c) { c.camera.fov_deg = -40.0; }},
      {"camera.pitch_below_horizon_deg",
       [](SimConfig& c) { c.camera.pitch_below_horizon_deg = 91.0; }},
      {"camera.bearing_sigma_deg", [](SimConfig& c) { c.camera.bearing_sigma_deg = -0.04; }},
      {"camera.features_in_nadir_view",
       [](SimConfig& c) { c.camera.features_in_nadir_view = 0.0; }},
      {"camera.nadir_altitude", [](SimConfig& c) { c.camera.nadir_altitude = -95.0; }},
      {"camera.max_range", [](SimConfig& c) { c.camera.max_range = 0.0; }},
      {"quad.min_altitude", [](SimConfig& c) { c.quad.min_altitude = -50.0; }},
      {"quad.min_altitude/max_altitude", [](SimConfig& c) { c.quad.max_altitude = 40.0; }},
      {"quad.min_speed", [](SimConfig& c) { c.quad.min_speed = 0.0; }},
      {"quad.min_speed", [](SimConfig& c) { c.quad.min_speed = 20.0; }},
      {"quad.max_speed", [](SimConfig& c) { c.quad.max_speed = 1.0; }},
      {"quad.max_turn_deg", [](SimConfig& c) { c.quad.max_turn_deg = 50.0; }},
      {"quad.segment_duration", [](SimConfig& c) { c.quad.segment_duration = 0.0; }},
      {"quad.drag", [](SimConfig& c) { c.quad.drag = -0.1; }},
      {"quad.attitude_gain", [](SimConfig& c) { c.quad.attitude_gain = 0.0; }},
      // The work and memory budgets.
      {"duration * imu_rate", [](SimConfig& c) { c.duration = 5001.0; }},
      {"duration * internal_rate",
       [](SimConfig& c) {
         c.duration = 3600.0;
         c.internal_rate = 20000.0;
       }},
      {"runs * duration * imu_rate",
       [](SimConfig& c) {
         c.runs = 101;
         c.duration = 1000.0;
       }},
      {"camera.features_in_nadir_view/fov_deg/max_range",
       [](SimConfig& c) { c.camera.max_range = 10000.0; }},
  };
  for (const BadCase& bad : cases) {
    SimConfig c;
    bad.spoil(c);
    try {
      c.validate();
      ADD_FAILURE() << bad.field << ": no exception";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(bad.field), std::string::npos)
          << "message \"" << e.what() << "\" does not name " << bad.field;
    }
    EXPECT_THROW(simulate(c, 1), std::invalid_argument) << bad.field;
  }
}

TEST(VioSimConfig, MessagesSayWhatWasWrong) {
  SimConfig c;
  c.camera.fov_deg = 200.0;
  try {
    c.validate();
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "quatfeat::vio simulator: camera.fov_deg must be in (0, 180) (got 200)");
  }
}

// Rates that divide evenly are accepted, and the run has the requested sizes.
TEST(VioSimConfig, OtherRatesWork) {
  SimConfig c;
  c.duration = 2.0;
  c.imu_rate = 400.0;
  c.camera.rate = 10.0;
  c.internal_rate = 1000.0;  // 3 RK4 substeps of 1/1200 s
  const SimRun run = simulate(c, 2);
  EXPECT_EQ(run.imu.size(), 801u);
  EXPECT_EQ(run.frames.size(), 21u);
  EXPECT_DOUBLE_EQ(run.frames[3].t, 0.3);
}

}  // namespace
}  // namespace quatfeat::vio
