// The simulated ADIS16448 (docs/math.md section 7): the factory's figures, the discretization,
// and Allan variances of long static records against the configured densities.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "vio/imu_model.hpp"

namespace quatfeat::vio {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(VioSimImu, Adis16448FactoryHasTheDatasheetFigures) {
  const ImuNoise n = ImuNoise::Adis16448();
  // docs/math.md section 7, to the digits printed there.
  EXPECT_NEAR(n.gyro_noise_density, 2.356e-4, 0.001e-4);
  EXPECT_NEAR(n.accel_noise_density, 2.26e-3, 0.01e-3);
  EXPECT_DOUBLE_EQ(n.gyro_bias_walk, 3.8785e-5);
  EXPECT_DOUBLE_EQ(n.accel_bias_walk, 6e-3);
  EXPECT_NEAR(n.gyro_turn_on_sigma, 0.5 * kPi / 180.0, 1e-12);
  EXPECT_NEAR(n.accel_turn_on_sigma, 0.196, 0.001);
  // The white gyro noise is the datasheet's angular random walk in other units:
  // 0.66 deg/sqrt(h) = 0.011 deg/sqrt(s), which the 0.0135 deg/s/sqrt(Hz) density rounds to
  // within the datasheet's own spread (about 20 %).
  EXPECT_NEAR(n.gyro_noise_density * 180.0 / kPi, 0.66 / 60.0, 0.25 * 0.66 / 60.0);
}

TEST(VioSimImu, DiscretizationScalesWithTheRate) {
  const ImuNoise n = ImuNoise::Adis16448();
  for (const double rate : {100.0, 200.0, 819.2}) {
    const ImuDiscreteNoise d = discretize(n, rate);
    EXPECT_NEAR(d.gyro_sigma, n.gyro_noise_density * std::sqrt(rate), 1e-15);
    EXPECT_NEAR(d.accel_sigma, n.accel_noise_density * std::sqrt(rate), 1e-15);
    EXPECT_NEAR(d.gyro_bias_step, n.gyro_bias_walk / std::sqrt(rate), 1e-15);
    EXPECT_NEAR(d.accel_bias_step, n.accel_bias_walk / std::sqrt(rate), 1e-15);
  }
}

TEST(VioSimImu, NoiseFreeModelReturnsTheTruth) {
  ImuModel imu(ImuNoise{}, 200.0, 3);
  const Eigen::Vector3d w(0.1, -0.2, 0.3), f(0.5, 0.0, 9.81);
  for (int k = 0; k < 10; ++k) {
    const ImuSample s = imu.measure(0.005 * k, w, f);
    EXPECT_EQ(s.gyro, w);
    EXPECT_EQ(s.accel, f);
    EXPECT_DOUBLE_EQ(s.t, 0.005 * k);
  }
}

// Non-overlapping Allan variance of one channel at several cluster sizes m, streamed so
// that records of hours need no storage: AVAR(m) = sum (ybar_i+1 - ybar_i)^2 / (2 (M - 1)).
class AllanAccumulator {
 public:
  explicit AllanAccumulator(std::vector<long> m) : m_(std::move(m)), s_(m_.size()) {}
  void add(double y) {
    for (std::size_t i = 0; i < m_.size(); ++i) {
      State& s = s_[i];
      s.sum += y;
      if (++s.count == m_[i]) {
        const double mean = s.sum / static_cast<double>(m_[i]);
        if (s.have_prev) {
          s.sum_sq += (mean - s.prev) * (mean - s.prev);
          ++s.diffs;
        }
        s.prev = mean;
        s.have_prev = true;
        s.sum = 0.0;
        s.count = 0;
      }
    }
  }
  double avar(std::size_t i) const {
    return s_[i].sum_sq / (2.0 * static_cast<double>(s_[i].diffs));
  }
  long diffs(std::size_t i) const { return s_[i].diffs; }

 private:
  struct State {
    double sum = 0.0, prev = 0.0, sum_sq = 0.0;
    long count = 0, diffs = 0;
    bool have_prev = false;
  };
  std::vector<long> m_;
  std::vector<State> s_;
};

// Expected Allan variance of the discrete model at cluster size m (derived for this test):
// white samples of sigma s give s^2 / m; a discrete random walk with step q gives
// q^2 (2 m^2 + 1) / (6 m), i.e. the continuous W^2 tau / 3 plus a W^2 dt / (6 m) correction.
double expectedAvar(double sigma, double step, long m) {
  const double md = static_cast<double>(m);
  return sigma * sigma / md + step * step * (2.0 * md * md + 1.0) / (6.0 * md);
}

// Relative standard deviation of the non-overlapping estimator from `diffs` differences.
// The successive differences d_i are Gaussian with lag-1 correlation rho = -1/2 (white) or
// +1/4 (random walk), and only lag 1; Var(mean d^2) = (2 + 4 rho^2) E[d^2]^2 / diffs, so the
// relative sd is sqrt(3 / diffs) (white) or sqrt(2.25 / diffs) (walk). The larger is used.
double relativeSd(long diffs) { return std::sqrt(3.0 / static_cast<double>(diffs)); }

struct AllanResult {
  std::vector<double> gyro_ratio, accel_ratio;  // measured / expected, pooled over axes
  std::vector<double> gyro_sd, accel_sd;        // relative sd of the pooled ratio
  std::vector<double> gyro_avar;                // measured, mean over the axes
};

// A static record (zero rate, constant specific force) of `seconds` at `rate`.
AllanResult staticAllan(const ImuNoise& noise, double rate, double seconds,
                        const std::vector<long>& m, std::uint64_t seed) {
  ImuModel imu(noise, rate, seed);
  std::vector<AllanAccumulator> acc(6, AllanAccumulator(m));
  const auto n = static_cast<long>(seconds * rate);
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero(), up(0.0, 0.0, 9.81);
  for (long k = 0; k < n; ++k) {
    const ImuSample s = imu.measure(static_cast<double>(k) / rate, zero, up);
    for (int a = 0; a < 3; ++a) {
      acc[static_cast<std::size_t>(a)].add(s.gyro(a));
      acc[static_cast<std::size_t>(a + 3)].add(s.accel(a));
    }
  }
  const ImuDiscreteNoise d = discretize(noise, rate);
  AllanResult r;
  for (std::size_t i = 0; i < m.size(); ++i) {
    double g = 0.0, a = 0.0, raw = 0.0;
    for (std::size_t c = 0; c < 3; ++c) {
      raw += acc[c].avar(i) / 3.0;
      g += acc[c].avar(i) / expectedAvar(d.gyro_sigma, d.gyro_bias_step, m[i]) / 3.0;
      a += acc[c + 3].avar(i) / expectedAvar(d.accel_sigma, d.accel_bias_step, m[i]) / 3.0;
    }
    r.gyro_avar.push_back(raw);
    r.gyro_ratio.push_back(g);
    r.accel_ratio.push_back(a);
    // Three independent axes pooled: the sd shrinks by sqrt(3).
    r.gyro_sd.push_back(relativeSd(acc[0].diffs(i)) / std::sqrt(3.0));
    r.accel_sd.push_back(relativeSd(acc[3].diffs(i)) / std::sqrt(3.0));
  }
  return r;
}

// Four hours at 200 Hz. Short clusters (5 ms, 50 ms) are white-noise dominated and pin the
// noise densities to a fraction of a percent; 50 s clusters are bias-walk dominated (gyro:
// white part 4 % of the total, accel 0.02 %) and pin the walk variances to about 30 %
// (287 differences: the price of a test that runs in a second).
// Tolerances are 5 standard deviations of the estimator (see relativeSd).
TEST(VioSimImu, AllanVarianceOfStaticRecordMatchesDensities) {
  const ImuNoise noise = ImuNoise::Adis16448();
  const std::vector<long> m = {1, 10, 10000};
  const AllanResult r = staticAllan(noise, 200.0, 4.0 * 3600.0, m, 42);
  for (std::size_t i = 0; i < m.size(); ++i) {
    SCOPED_TRACE("cluster of " + std::to_string(m[i]) + " samples");
    EXPECT_NEAR(r.gyro_ratio[i], 1.0, 5.0 * r.gyro_sd[i]);
    EXPECT_NEAR(r.accel_ratio[i], 1.0, 5.0 * r.accel_sd[i]);
  }
  // The slopes, against the continuous densities: AVAR = N^2 / tau falls with slope -1 at
  // short tau; at 50 s the gyro record is far above the white-noise line and on the walk's
  // W^2 tau / 3 line.
  const double n2 = noise.gyro_noise_density * noise.gyro_noise_density;
  const double w2 = noise.gyro_bias_walk * noise.gyro_bias_walk;
  EXPECT_NEAR(r.gyro_avar[0] * 0.005, n2, 5.0 * r.gyro_sd[0] * n2);
  EXPECT_NEAR(std::log10(r.gyro_avar[1] / r.gyro_avar[0]), -1.0, 0.01);
  EXPECT_GT(r.gyro_avar[2], 10.0 * n2 / 50.0);
  EXPECT_NEAR(r.gyro_avar[2], w2 * 50.0 / 3.0 + n2 / 50.0, 5.0 * r.gyro_sd[2] * w2 * 50.0 / 3.0);
}

// The same densities must come out whatever the sampling rate (the per-sample sigma scales
// with sqrt(rate)): ten minutes at 100 Hz and at 1 kHz, clusters of one sample and of 0.1 s.
TEST(VioSimImu, WhiteNoiseDensityIsRateIndependent) {
  const ImuNoise noise = ImuNoise::Adis16448();
  for (const double rate : {100.0, 1000.0}) {
    SCOPED_TRACE("rate " + std::to_string(rate));
    const AllanResult r = staticAllan(noise, rate, 600.0, {1, static_cast<long>(0.1 * rate)}, 7);
    for (std::size_t i = 0; i < 2; ++i) {
      EXPECT_NEAR(r.gyro_ratio[i], 1.0, 5.0 * r.gyro_sd[i]);
      EXPECT_NEAR(r.accel_ratio[i], 1.0, 5.0 * r.accel_sd[i]);
    }
    // Density units: AVAR(tau) tau = N^2 at one sample, tau = 1 / rate.
    const double n2 = noise.gyro_noise_density * noise.gyro_noise_density;
    EXPECT_NEAR(r.gyro_avar[0] / rate, n2, 5.0 * r.gyro_sd[0] * n2);
  }
}

// Turn-on biases: 2000 IMUs, 6000 draws per sensor; the sample sd has a relative sd of
// 1/sqrt(2 n) = 0.9 %, so a 5 % tolerance is over 5 standard deviations.
TEST(VioSimImu, TurnOnBiasSpreadMatchesRepeatability) {
  const ImuNoise noise = ImuNoise::Adis16448();
  double sg = 0.0, sa = 0.0, mg = 0.0;
  const int n = 2000;
  for (int i = 0; i < n; ++i) {
    const ImuModel imu(noise, 200.0, 1000 + static_cast<std::uint64_t>(i));
    sg += imu.gyroBias().squaredNorm();
    sa += imu.accelBias().squaredNorm();
    mg += imu.gyroBias().sum();
  }
  EXPECT_NEAR(std::sqrt(sg / (3.0 * n)), noise.gyro_turn_on_sigma, 0.05 * noise.gyro_turn_on_sigma);
  EXPECT_NEAR(std::sqrt(sa / (3.0 * n)), noise.accel_turn_on_sigma,
              0.05 * noise.accel_turn_on_sigma);
  EXPECT_NEAR(mg / (3.0 * n), 0.0, 5.0 * noise.gyro_turn_on_sigma / std::sqrt(3.0 * n));
}

TEST(VioSimImu, BadNoiseFiguresThrow) {
  ImuNoise n = ImuNoise::Adis16448();
  n.gyro_bias_walk = -1.0;
  EXPECT_THROW(ImuModel(n, 200.0, 1), std::invalid_argument);
  n = ImuNoise::Adis16448();
  n.accel_noise_density = std::nan("");
  EXPECT_THROW(discretize(n, 200.0), std::invalid_argument);
  EXPECT_THROW(ImuModel(ImuNoise::Adis16448(), 0.0, 1), std::invalid_argument);
  EXPECT_THROW(ImuModel(ImuNoise::Adis16448(), -200.0, 1), std::invalid_argument);
}

}  // namespace
}  // namespace quatfeat::vio
