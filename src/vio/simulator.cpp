#include "vio/simulator.hpp"

#include <algorithm>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "vio/imu_model.hpp"
#include "vio/sim_check.hpp"

namespace quatfeat::vio {

namespace {

// Independent random streams per purpose, so that changing e.g. the camera noise leaves
// the path and the IMU noise of a seed unchanged.
enum class Stream : std::uint64_t { kPath = 1, kImu = 2, kCameraNoise = 3, kFeatures = 4 };

std::uint64_t streamSeed(std::uint64_t seed, Stream s) {
  // SplitMix64 finalizer of (seed, stream).
  std::uint64_t z =
      seed * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(s) * 0xD1B54A32D192ED03ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// Integer ratio a / b, or throw naming what.
int integerRatio(const std::string& what, double a, double b) {
  const double r = a / b;
  const double n = std::round(r);
  if (!(n >= 1.0 && std::abs(r - n) <= 1e-9 * n)) {
    failConfig(what, "must be an integer >= 1 (got " + std::to_string(r) + ")");
  }
  return static_cast<int>(n);
}

// A run keeps every observation (about 50 bytes each; the default run has about 10^5).
constexpr std::size_t kMaxObservationsPerRun = 20'000'000;

}  // namespace

void SimConfig::validate() const {
  requirePositive("duration", duration);
  requirePositive("imu_rate", imu_rate);
  requirePositive("internal_rate", internal_rate);
  requireNonNegative("warmup", warmup);
  requirePositive("gravity", gravity);
  if (runs < 1) failConfig("runs", "must be >= 1 (got " + std::to_string(runs) + ")");
  // Work and memory budgets (a run keeps every IMU sample, truth state and frame: about
  // 1 kB per IMU sample; the default is 36,000 samples a run, 360,000 in all).
  if (duration * imu_rate > 1e6) {
    failConfig("duration * imu_rate", "exceeds 1e6 IMU samples per run");
  }
  if (duration * std::max(internal_rate, imu_rate) > 1e7) {
    failConfig("duration * internal_rate", "exceeds 1e7 integration steps per run");
  }
  if (runs * duration * imu_rate > 2e7) {
    failConfig("runs * duration * imu_rate", "exceeds 2e7 IMU samples over all runs");
  }
  validateImuNoise(imu_noise, "imu_noise");
  quad.validate();
  camera.validate();
  integerRatio("imu_rate / camera.rate", imu_rate, camera.rate);
}

SimConfig SimConfig::noiseFree() const {
  SimConfig c = *this;
  c.imu_noise = ImuNoise{};
  c.camera.bearing_sigma_deg = 0.0;
  return c;
}

std::uint64_t runSeed(const SimConfig& config, int k) {
  return config.seed + static_cast<std::uint64_t>(k);
}

GroundFeatures groundFeatures(const SimConfig& config, std::uint64_t seed) {
  config.camera.validate();
  return GroundFeatures(config.camera.featureDensity(), streamSeed(seed, Stream::kFeatures));
}

SimRun simulate(const SimConfig& config, std::uint64_t seed) {
  config.validate();
  const int frame_every =
      integerRatio("imu_rate / camera.rate", config.imu_rate, config.camera.rate);
  const int substeps = static_cast<int>(std::ceil(config.internal_rate / config.imu_rate - 1e-9));
  const double dt_imu = 1.0 / config.imu_rate;
  const double h = dt_imu / substeps;
  const auto samples =
      static_cast<std::size_t>(std::llround(config.duration * config.imu_rate)) + 1;
  const auto warmup_samples = static_cast<long>(std::llround(config.warmup * config.imu_rate));
  const double t_begin = -static_cast<double>(warmup_samples) * dt_imu;
  const double t_end = static_cast<double>(samples - 1) * dt_imu;

  const ReferencePath path(config.quad, t_begin, t_end + 1.0, streamSeed(seed, Stream::kPath));
  const Quadcopter quad(config.quad, path, config.gravity);
  ImuModel imu(config.imu_noise, config.imu_rate, streamSeed(seed, Stream::kImu));
  CameraModel camera(config.camera, streamSeed(seed, Stream::kFeatures),
                     streamSeed(seed, Stream::kCameraNoise));

  SimRun run;
  run.imu_rate = config.imu_rate;
  run.camera_rate = config.camera.rate;
  run.gravity = config.gravity;
  run.R_CB = camera.R_CB();
  run.bearing_sigma = config.camera.bearingSigma();
  run.imu_noise = config.imu_noise;
  run.imu.reserve(samples);
  run.truth.reserve(samples);
  run.frames.reserve(samples / static_cast<std::size_t>(frame_every) + 1);

  std::size_t observations = 0;  // stored so far, against kMaxObservationsPerRun

  // Steps are counted in integers and times computed from them, so t_k is exactly k dt.
  QuadState x = quad.initialState(t_begin);
  ReferencePath::Sample ref = path.evaluate(t_begin);  // the path at the current step's start
  auto integrateSample = [&](long k) {                 // from sample k to k + 1
    for (int s = 0; s < substeps; ++s) {
      ReferencePath::Sample ref_end;
      x = quad.step(x, static_cast<double>(k) * dt_imu + s * h, h, ref, &ref_end);
      ref = ref_end;
    }
  };
  for (long k = -warmup_samples; k < 0; ++k) integrateSample(k);

  for (std::size_t k = 0; k < samples; ++k) {
    const double t = static_cast<double>(k) * dt_imu;
    TruthState truth;
    truth.t = t;
    truth.R_GB = x.q.toRotationMatrix();
    truth.p_G_B = x.p;
    truth.v_G_B = x.v;
    truth.b_g = imu.gyroBias();
    truth.b_a = imu.accelBias();
    run.imu.push_back(imu.measure(t, x.omega, quad.specificForce(x, t)));
    if (k % static_cast<std::size_t>(frame_every) == 0) {
      run.frames.push_back(camera.observe(t, truth.R_GB, truth.p_G_B));
      observations += run.frames.back().observations.size();
      if (observations > kMaxObservationsPerRun) {
        throw std::invalid_argument(
            "the simulated frames hold more than 2e7 feature observations (about 1 GB); lower "
            "--duration, --camera-rate, --features-in-view, --max-range or the altitudes");
      }
    }
    if (k > 0) run.distance_flown += (truth.p_G_B - run.truth.back().p_G_B).norm();
    run.truth.push_back(truth);
    if (k + 1 < samples) integrateSample(static_cast<long>(k));
  }
  return run;
}

}  // namespace quatfeat::vio
