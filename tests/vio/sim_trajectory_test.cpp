// The simulated flight: the reference path, the envelope (altitudes, speeds), the agreement
// of the IMU with the truth, determinism and the bookkeeping of SimRun.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "vio/imu_model.hpp"
#include "vio/simulator.hpp"

namespace quatfeat::vio {
namespace {

// Strapdown integration of noise-free IMU samples: classical RK4 over each sample interval
// with the body rate and specific force taken from the cubic through the four nearest
// samples (a fourth-order scheme, so its own error is far below the tolerance). Truth and
// IMU agree only if the samples are the body-frame rate and a - g of the same motion at the
// same instants; a one-sample shift or a frame or sign error shows as metres.
struct Strapdown {
  Eigen::Quaterniond q;  // R_GB
  Eigen::Vector3d v, p;
};

void cubicInputs(const std::vector<ImuSample>& s, std::size_t k, double tau, Eigen::Vector3d* w,
                 Eigen::Vector3d* f) {
  std::size_t i0 = k == 0 ? 0 : k - 1;
  if (i0 + 3 >= s.size()) i0 = s.size() - 4;
  const double x = tau + static_cast<double>(k - i0);  // nodes at 0, 1, 2, 3
  w->setZero();
  f->setZero();
  for (int i = 0; i < 4; ++i) {
    double L = 1.0;
    for (int j = 0; j < 4; ++j) {
      if (j != i) L *= (x - j) / static_cast<double>(i - j);
    }
    *w += L * s[i0 + static_cast<std::size_t>(i)].gyro;
    *f += L * s[i0 + static_cast<std::size_t>(i)].accel;
  }
}

// Integrates from truth[0] through imu, returning the state at every sample.
std::vector<Strapdown> integrate(const SimRun& run, const std::vector<ImuSample>& imu) {
  const double dt = 1.0 / run.imu_rate;
  const Eigen::Vector3d g(0.0, 0.0, -run.gravity);
  std::vector<Strapdown> out;
  Strapdown x{Eigen::Quaterniond(run.truth[0].R_GB), run.truth[0].v_G_B, run.truth[0].p_G_B};
  out.push_back(x);
  for (std::size_t k = 0; k + 1 < imu.size(); ++k) {
    auto deriv = [&](const Eigen::Vector4d& q, const Eigen::Vector3d& /*v*/, double tau,
                     Eigen::Vector4d* dq, Eigen::Vector3d* dv) {
      Eigen::Vector3d w, f;
      cubicInputs(imu, k, tau, &w, &f);
      const Eigen::Vector3d qv = q.head<3>();
      dq->head<3>() = 0.5 * (q(3) * w + qv.cross(w));  // Hamilton q (x) [w/2; 0]
      (*dq)(3) = -0.5 * qv.dot(w);
      *dv = Eigen::Quaterniond(q / q.norm()).toRotationMatrix() * f + g;
    };
    const Eigen::Vector4d q0 = x.q.coeffs();
    Eigen::Vector4d k1q, k2q, k3q, k4q;
    Eigen::Vector3d k1v, k2v, k3v, k4v;
    deriv(q0, x.v, 0.0, &k1q, &k1v);
    deriv(q0 + 0.5 * dt * k1q, x.v + 0.5 * dt * k1v, 0.5, &k2q, &k2v);
    deriv(q0 + 0.5 * dt * k2q, x.v + 0.5 * dt * k2v, 0.5, &k3q, &k3v);
    deriv(q0 + dt * k3q, x.v + dt * k3v, 1.0, &k4q, &k4v);
    x.p += dt * x.v + dt * dt / 6.0 * (k1v + k2v + k3v);  // p' = v at the RK4 stages
    x.v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    const Eigen::Vector4d q1 = q0 + dt / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
    x.q = Eigen::Quaterniond(q1 / q1.norm());
    out.push_back(x);
  }
  return out;
}

struct Errors {
  double position = 0.0, velocity = 0.0, rotation = 0.0;  // max over the run
};

Errors compare(const SimRun& run, const std::vector<Strapdown>& xs) {
  Errors e;
  for (std::size_t k = 0; k < xs.size(); ++k) {
    const TruthState& t = run.truth[k];
    e.position = std::max(e.position, (xs[k].p - t.p_G_B).norm());
    e.velocity = std::max(e.velocity, (xs[k].v - t.v_G_B).norm());
    const Eigen::AngleAxisd d(Eigen::Matrix3d(t.R_GB.transpose() * xs[k].q.toRotationMatrix()));
    e.rotation = std::max(e.rotation, std::abs(d.angle()));
  }
  return e;
}

// The EKF integrates the IMU, so truth and IMU must agree. One minute, three
// seeds: the noise-free IMU reproduces the truth to 0.1 mm (measured: below 1 micrometre)
// and 0.1 microradian; a 1 mm attitude-equivalent error would need 6e-8 rad of drift.
TEST(VioSimTrajectory, NoiseFreeImuIntegratesToTheTruth) {
  SimConfig config = SimConfig().noiseFree();
  config.duration = 60.0;
  for (int r = 0; r < 3; ++r) {
    SCOPED_TRACE("run " + std::to_string(r));
    const SimRun run = simulate(config, runSeed(config, r));
    const Errors e = compare(run, integrate(run, run.imu));
    EXPECT_LT(e.position, 1e-4);
    EXPECT_LT(e.velocity, 1e-5);
    EXPECT_LT(e.rotation, 1e-7);
    EXPECT_GT(run.distance_flown, 100.0);  // it did fly

    // The check has teeth: the same samples one step late drift by metres.
    std::vector<ImuSample> late(run.imu.begin() + 1, run.imu.end());
    late.push_back(run.imu.back());
    EXPECT_GT(compare(run, integrate(run, late)).position, 0.1);
  }
}

// The record's bookkeeping: times, camera frames on IMU samples, contract fields.
TEST(VioSimTrajectory, RunHasConsistentTimesAndFields) {
  SimConfig config;
  config.duration = 10.0;
  const SimRun run = simulate(config, 5);
  const std::size_t n = 10 * 200 + 1;
  ASSERT_EQ(run.imu.size(), n);
  ASSERT_EQ(run.truth.size(), n);
  ASSERT_EQ(run.frames.size(), 10u * 20u + 1u);
  for (std::size_t k = 0; k < n; ++k) {
    EXPECT_DOUBLE_EQ(run.imu[k].t, static_cast<double>(k) / 200.0);
    EXPECT_DOUBLE_EQ(run.truth[k].t, run.imu[k].t);
    EXPECT_LT(
        (run.truth[k].R_GB.transpose() * run.truth[k].R_GB - Eigen::Matrix3d::Identity()).norm(),
        1e-12);
  }
  for (std::size_t i = 0; i < run.frames.size(); ++i) {
    EXPECT_DOUBLE_EQ(run.frames[i].t, run.imu[10 * i].t);  // a camera time is an IMU time
  }
  EXPECT_EQ(run.imu_rate, 200.0);
  EXPECT_EQ(run.camera_rate, 20.0);
  EXPECT_EQ(run.gravity, 9.81);
  EXPECT_NEAR(run.bearing_sigma, 0.04 * 3.14159265358979323846 / 180.0, 1e-15);
  EXPECT_EQ(run.R_CB, config.camera.R_CB());
  EXPECT_EQ(run.imu_noise.gyro_noise_density, config.imu_noise.gyro_noise_density);
  double length = 0.0;
  for (std::size_t k = 1; k < n; ++k) {
    length += (run.truth[k].p_G_B - run.truth[k - 1].p_G_B).norm();
  }
  EXPECT_NEAR(run.distance_flown, length, 1e-9 * length);
}

// The IMU errors of a noisy run are exactly the truth's biases plus white noise: the same
// seed without noise gives the true rate and specific force (the path does not depend on
// the noise streams), and the residual minus the bias has the per-sample sigma.
TEST(VioSimTrajectory, ImuErrorsAreTheTruthBiasesPlusWhiteNoise) {
  SimConfig config;
  config.duration = 60.0;
  const SimRun noisy = simulate(config, 9);
  const SimRun clean = simulate(config.noiseFree(), 9);
  const ImuDiscreteNoise d = discretize(config.imu_noise, config.imu_rate);
  double sg = 0.0, sa = 0.0, walk_g = 0.0, walk_a = 0.0;
  const std::size_t n = noisy.imu.size();
  for (std::size_t k = 0; k < n; ++k) {
    ASSERT_EQ(clean.truth[k].p_G_B, noisy.truth[k].p_G_B);
    sg += (noisy.imu[k].gyro - clean.imu[k].gyro - noisy.truth[k].b_g).squaredNorm();
    sa += (noisy.imu[k].accel - clean.imu[k].accel - noisy.truth[k].b_a).squaredNorm();
    if (k > 0) {
      walk_g += (noisy.truth[k].b_g - noisy.truth[k - 1].b_g).squaredNorm();
      walk_a += (noisy.truth[k].b_a - noisy.truth[k - 1].b_a).squaredNorm();
    }
  }
  // 36000 squares each: the sample sd has relative sd 1/sqrt(2 * 36000) = 0.4 %; 3 %
  // is over 5 of them.
  const double count = 3.0 * static_cast<double>(n);
  EXPECT_NEAR(std::sqrt(sg / count), d.gyro_sigma, 0.03 * d.gyro_sigma);
  EXPECT_NEAR(std::sqrt(sa / count), d.accel_sigma, 0.03 * d.accel_sigma);
  EXPECT_NEAR(std::sqrt(walk_g / (count - 3.0)), d.gyro_bias_step, 0.03 * d.gyro_bias_step);
  EXPECT_NEAR(std::sqrt(walk_a / (count - 3.0)), d.accel_bias_step, 0.03 * d.accel_bias_step);
  EXPECT_GT(noisy.truth[0].b_g.norm(), 0.0);  // turn-on bias present
  EXPECT_EQ(clean.truth[0].b_g, Eigen::Vector3d::Zero());
}

// The paper's envelope over the ten default runs of 180 s: altitude 50-140 m, speeds from
// a few m/s to about 15 m/s. Measured figures are in docs/vio_simulator.md.
TEST(VioSimTrajectory, DefaultRunsStayInTheEnvelope) {
  // The flight depends only on the path stream of the seed, not on the sensors: a 1 Hz
  // nadir camera keeps this test fast (also under the sanitizers).
  SimConfig config = SimConfig().noiseFree();
  config.camera.pitch_below_horizon_deg = 90.0;
  config.camera.rate = 1.0;
  double lowest = 1e9, highest = -1e9, slowest = 1e9, fastest = 0.0;
  std::printf("run  altitude [m]     speed [m/s]        flown [m]\n");
  for (int r = 0; r < config.runs; ++r) {
    const SimRun run = simulate(config, runSeed(config, r));
    double lo = 1e9, hi = -1e9, slow = 1e9, fast = 0.0;
    for (const TruthState& t : run.truth) {
      lo = std::min(lo, t.p_G_B.z());
      hi = std::max(hi, t.p_G_B.z());
      slow = std::min(slow, t.v_G_B.norm());
      fast = std::max(fast, t.v_G_B.norm());
    }
    std::printf("%3d  %5.1f - %5.1f    %5.2f - %5.2f    %6.0f\n", r, lo, hi, slow, fast,
                run.distance_flown);
    lowest = std::min(lowest, lo);
    highest = std::max(highest, hi);
    slowest = std::min(slowest, slow);
    fastest = std::max(fastest, fast);
  }
  EXPECT_GE(lowest, config.quad.min_altitude);
  EXPECT_LE(highest, config.quad.max_altitude);
  EXPECT_LE(fastest, config.quad.max_speed);
  EXPECT_GE(slowest, 1.0);
  // and they use the envelope, not a corner of it
  EXPECT_GT(fastest, 12.0);
  EXPECT_LT(slowest, 6.0);
  EXPECT_LT(lowest, 70.0);
  EXPECT_GT(highest, 120.0);
}

TEST(VioSimTrajectory, SameSeedSameRunOtherSeedOtherRun) {
  SimConfig config;
  config.duration = 20.0;
  const SimRun a = simulate(config, 3), b = simulate(config, 3), c = simulate(config, 4);
  ASSERT_EQ(a.imu.size(), b.imu.size());
  for (std::size_t k = 0; k < a.imu.size(); ++k) {
    ASSERT_EQ(a.imu[k].gyro, b.imu[k].gyro);
    ASSERT_EQ(a.imu[k].accel, b.imu[k].accel);
    ASSERT_EQ(a.truth[k].p_G_B, b.truth[k].p_G_B);
    ASSERT_EQ(a.truth[k].R_GB, b.truth[k].R_GB);
    ASSERT_EQ(a.truth[k].b_a, b.truth[k].b_a);
  }
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (std::size_t i = 0; i < a.frames.size(); ++i) {
    ASSERT_EQ(a.frames[i].observations.size(), b.frames[i].observations.size());
    for (std::size_t j = 0; j < a.frames[i].observations.size(); ++j) {
      ASSERT_EQ(a.frames[i].observations[j].id, b.frames[i].observations[j].id);
      ASSERT_EQ(a.frames[i].observations[j].bearing, b.frames[i].observations[j].bearing);
    }
  }
  EXPECT_GT((a.truth.back().p_G_B - c.truth.back().p_G_B).norm(), 1.0);
  EXPECT_NE(a.imu[0].gyro, c.imu[0].gyro);
}

// The reference path's velocity and acceleration are the derivatives of its position
// (central differences), including across knots.
TEST(VioSimTrajectory, ReferencePathDerivativesMatchDifferences) {
  const QuadcopterConfig qc;
  const ReferencePath path(qc, 0.0, 60.0, 11);
  const double h = 1e-4;
  for (double t = 0.0; t < 60.0; t += 0.37) {
    const ReferencePath::Sample s = path.evaluate(t);
    const ReferencePath::Sample sp = path.evaluate(t + h), sm = path.evaluate(t - h);
    EXPECT_LT((s.v - (sp.p - sm.p) / (2 * h)).norm(), 1e-6) << "t = " << t;
    EXPECT_LT((s.a - (sp.v - sm.v) / (2 * h)).norm(), 1e-6) << "t = " << t;
  }
  // Continuity across a knot (every segment_duration seconds).
  const double knot = 5.0 * qc.segment_duration;
  const ReferencePath::Sample l = path.evaluate(knot - 1e-9), r = path.evaluate(knot + 1e-9);
  EXPECT_LT((l.p - r.p).norm(), 1e-6);
  EXPECT_LT((l.a - r.a).norm(), 1e-6);
}

}  // namespace
}  // namespace quatfeat::vio
