#include "vio/evaluation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <limits>
#include <random>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "common/chi_square.hpp"
#include "common/output.hpp"
#include "quatfeat/constants.hpp"
#include "quatfeat/jpl.hpp"

namespace quatfeat::vio {

Eigen::Vector2d aneesBounds(int runs, int dof, double confidence) {
  if (runs < 1 || dof < 1 || !(confidence > 0.0 && confidence < 1.0)) {
    throw std::invalid_argument("aneesBounds: need runs >= 1, dof >= 1, 0 < confidence < 1");
  }
  const stats::AneesBand band = stats::aneesBand(dof, runs, confidence);
  return Eigen::Vector2d(band.lo, band.hi);
}

// ---------------------------------------------------------------- runs

ImuState initialEstimate(const SimRun& run, const EkfConfig& config, std::uint64_t seed) {
  if (run.truth.empty()) throw std::invalid_argument("initialEstimate: the run has no truth");
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  ImuState x = ImuState::FromTruth(run.truth.front());
  Vector15 d = Vector15::Zero();
  const double sigmas[3] = {config.sigma_attitude0, config.sigma_velocity0, config.sigma_position0};
  const int blocks[3] = {kTheta, kVel, kPos};
  for (int b = 0; b < 3; ++b) {
    for (int i = 0; i < 3; ++i) d(blocks[b] + i) = sigmas[b] * n(rng);
  }
  // truth = estimate (+) d  =>  estimate = truth (+) (-d) to first order; exact for the
  // additive parts, and the attitude draw is symmetric anyway.
  x = x.boxplus(-d);
  x.b_g.setZero();
  x.b_a.setZero();
  return x;
}

namespace {

EvalSample score(const TruthState& truth, const ImuState& x, const Matrix15& P, double t) {
  EvalSample s;
  s.t = t;
  const ImuState xt = ImuState::FromTruth(truth);
  s.p_err = xt.p_G - x.p_G;
  s.theta_err = attitudeError(xt.R_BG, x.R_BG);
  const Eigen::Matrix3d Ppp = P.block<3, 3>(kPos, kPos);
  const Eigen::Matrix3d Ptt = P.block<3, 3>(kTheta, kTheta);
  s.sigma_p = Ppp.diagonal().cwiseSqrt();
  s.sigma_theta = Ptt.diagonal().cwiseSqrt();
  s.nees_p = s.p_err.dot(Ppp.ldlt().solve(s.p_err));
  s.nees_theta = s.theta_err.dot(Ptt.ldlt().solve(s.theta_err));
  s.R_GB_est = x.R_BG.transpose();
  s.p_est = x.p_G;
  return s;
}

}  // namespace

RunResult runFilter(const SimRun& run, const std::string& filter, const EkfConfig& config,
                    const RunOptions& options) {
  const SensorSetup sensors = SensorSetup::FromSimRun(run, config);
  std::unique_ptr<VioFilter> ekf = makeFilter(filter, config, sensors);
  RunResult result;
  result.filter = ekf->name();
  if (run.imu.empty() || run.truth.size() != run.imu.size()) {
    throw std::invalid_argument("runFilter: the run needs one truth state per IMU sample");
  }
  result.duration = run.imu.back().t - run.imu.front().t;
  result.distance = run.distance_flown;
  result.samples.reserve(run.frames.size());

  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  if (options.observer != nullptr) ekf->setLinearizationObserver(options.observer);
  ekf->initialize(initialEstimate(run, config, options.init_seed),
                  initialImuCovariance(config, sensors.imu.noise));
  std::size_t next_frame = 0;
  const std::size_t n = run.imu.size();
  for (std::size_t k = 0; k < n; ++k) {
    const double t = run.imu[k].t;
    // Frames are taken at IMU times (sim_types.hpp); match them with half a step of slack.
    const double half_step = 0.5 / run.imu_rate;
    while (next_frame < run.frames.size() && run.frames[next_frame].t < t - half_step) ++next_frame;
    if (next_frame < run.frames.size() && std::abs(run.frames[next_frame].t - t) <= half_step) {
      const FrameReport report = ekf->processFrame(run.frames[next_frame]);
      const Matrix15 P = ekf->imuCovariance();
      EvalSample s = score(run.truth[k], ekf->imuState(), P, t);
      s.features = report.tracked_after;
      if (options.on_frame) options.on_frame(s, ekf->imuState(), P);
      result.samples.push_back(s);
      ++next_frame;
    }
    if (k + 1 < n) {
      ImuSample sample = run.imu[k];
      if (options.trapezoid) {
        sample.gyro = 0.5 * (run.imu[k].gyro + run.imu[k + 1].gyro);
        sample.accel = 0.5 * (run.imu[k].accel + run.imu[k + 1].accel);
      }
      ekf->propagate(sample, run.imu[k + 1].t - t);
    }
  }
  result.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  result.cpu_seconds = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  result.stats = ekf->stats();
  return result;
}

// ---------------------------------------------------------------- summaries

FilterSummary summarize(const std::vector<RunResult>& runs, TimeSeries* series) {
  if (runs.empty()) throw std::invalid_argument("summarize: no runs");
  const std::size_t T = runs.front().samples.size();
  for (const RunResult& r : runs) {
    if (r.samples.size() != T) throw std::invalid_argument("summarize: runs differ in length");
  }
  FilterSummary s;
  s.name = runs.front().filter;
  s.runs = static_cast<int>(runs.size());
  s.anees_bounds = aneesBounds(s.runs, 3);
  const double N = static_cast<double>(runs.size());
  TimeSeries ts;
  double sum_p2 = 0.0, sum_t2 = 0.0, sum_anees_p = 0.0, sum_anees_t = 0.0, features = 0.0;
  int in_p = 0, in_t = 0;
  for (std::size_t i = 0; i < T; ++i) {
    double p2 = 0.0, t2 = 0.0, np = 0.0, nt = 0.0;
    for (const RunResult& r : runs) {
      const EvalSample& e = r.samples[i];
      p2 += e.p_err.squaredNorm();
      t2 += e.theta_err.squaredNorm();
      np += e.nees_p;
      nt += e.nees_theta;
      features += e.features;
    }
    ts.t.push_back(runs.front().samples[i].t);
    ts.rmse_p.push_back(std::sqrt(p2 / N));
    ts.rmse_theta_deg.push_back(std::sqrt(t2 / N) * 180.0 / kPi<double>);
    ts.anees_p.push_back(np / N);
    ts.anees_theta.push_back(nt / N);
    sum_p2 += p2;
    sum_t2 += t2;
    sum_anees_p += np / N;
    sum_anees_t += nt / N;
    in_p += (np / N >= s.anees_bounds(0) && np / N <= s.anees_bounds(1));
    in_t += (nt / N >= s.anees_bounds(0) && nt / N <= s.anees_bounds(1));
  }
  const double total = N * static_cast<double>(T);
  s.position_rmse = std::sqrt(sum_p2 / total);
  s.orientation_rmse_deg = std::sqrt(sum_t2 / total) * 180.0 / kPi<double>;
  s.anees_position = sum_anees_p / static_cast<double>(T);
  s.anees_orientation = sum_anees_t / static_cast<double>(T);
  s.fraction_in_band_position = static_cast<double>(in_p) / static_cast<double>(T);
  s.fraction_in_band_orientation = static_cast<double>(in_t) / static_cast<double>(T);
  s.mean_features = features / total;
  FilterStats sum;
  for (const RunResult& r : runs) {
    if (!r.samples.empty() && r.distance > 0.0) {
      s.final_drift_percent += 100.0 * r.samples.back().p_err.norm() / r.distance / N;
    }
    s.wall_seconds += r.wall_seconds;
    s.cpu_seconds += r.cpu_seconds;
    s.data_seconds += r.duration;
    sum.imu_seconds += r.stats.imu_seconds;
    sum.imu_steps += r.stats.imu_steps;
    sum.propagation_seconds += r.stats.propagation_seconds;
    sum.propagations += r.stats.propagations;
    sum.update_seconds += r.stats.update_seconds;
    sum.updates += r.stats.updates;
    sum.management_seconds += r.stats.management_seconds;
    sum.measurements_used += r.stats.measurements_used;
    sum.measurements_young += r.stats.measurements_young;
    sum.features_dropped_far += r.stats.features_dropped_far;
    sum.features_skipped_far += r.stats.features_skipped_far;
  }
  s.features_dropped_far_per_run = static_cast<double>(sum.features_dropped_far) / N;
  s.features_skipped_far_per_run = static_cast<double>(sum.features_skipped_far) / N;
  s.young_measurement_fraction =
      sum.measurements_used > 0
          ? static_cast<double>(sum.measurements_young) / static_cast<double>(sum.measurements_used)
          : 0.0;
  s.real_time_factor = s.wall_seconds > 0.0 ? s.data_seconds / s.wall_seconds : 0.0;
  s.real_time_factor_cpu = s.cpu_seconds > 0.0 ? s.data_seconds / s.cpu_seconds : 0.0;
  auto per = [](double seconds, std::int64_t count) {
    return count > 0 ? 1e6 * seconds / static_cast<double>(count) : 0.0;
  };
  s.us_per_imu_step = per(sum.imu_seconds, sum.imu_steps);
  s.us_per_propagation = per(sum.propagation_seconds, sum.propagations);
  s.us_per_update = per(sum.update_seconds, sum.updates);
  s.us_per_frame_management = per(sum.management_seconds, sum.propagations);
  if (series != nullptr) *series = ts;
  return s;
}

// ---------------------------------------------------------------- files

using output::finishWriting;
using output::openForWriting;

void writeTum(const std::string& path, const std::vector<double>& t,
              const std::vector<Eigen::Matrix3d>& R_GB, const std::vector<Eigen::Vector3d>& p_G) {
  std::ofstream out = openForWriting(path);
  char line[256];
  for (std::size_t i = 0; i < t.size(); ++i) {
    // Hamilton quaternion of the body-to-world rotation, as TUM (and evo) expect.
    Eigen::Quaterniond q(R_GB[i]);
    q.normalize();
    std::snprintf(line, sizeof(line), "%.6f %.9f %.9f %.9f %.12f %.12f %.12f %.12f\n", t[i],
                  p_G[i](0), p_G[i](1), p_G[i](2), q.x(), q.y(), q.z(), q.w());
    out << line;
  }
  finishWriting(out, path);
}

void writeTumEstimate(const std::string& path, const RunResult& run) {
  std::vector<double> t;
  std::vector<Eigen::Matrix3d> R;
  std::vector<Eigen::Vector3d> p;
  for (const EvalSample& s : run.samples) {
    t.push_back(s.t);
    R.push_back(s.R_GB_est);
    p.push_back(s.p_est);
  }
  writeTum(path, t, R, p);
}

void writeTumTruth(const std::string& path, const SimRun& sim, const RunResult& run) {
  std::vector<double> t;
  std::vector<Eigen::Matrix3d> R;
  std::vector<Eigen::Vector3d> p;
  std::size_t k = 0;
  for (const EvalSample& s : run.samples) {
    while (k < sim.truth.size() && sim.truth[k].t < s.t - 0.5 / sim.imu_rate) ++k;
    if (k >= sim.truth.size()) break;
    t.push_back(sim.truth[k].t);
    R.push_back(sim.truth[k].R_GB);
    p.push_back(sim.truth[k].p_G_B);
  }
  writeTum(path, t, R, p);
}

void writeRunCsv(const std::string& path, const RunResult& run) {
  std::ofstream out = openForWriting(path);
  out << "t,ex,ey,ez,sx3,sy3,sz3,etx_deg,ety_deg,etz_deg,stx3_deg,sty3_deg,stz3_deg,nees_p,nees_"
         "theta,features,"
         "px,py,pz\n";
  const double deg = 180.0 / kPi<double>;
  char line[512];
  for (const EvalSample& s : run.samples) {
    std::snprintf(line, sizeof(line),
                  "%.4f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%d,%."
                  "4f,%.4f,%.4f\n",
                  s.t, s.p_err(0), s.p_err(1), s.p_err(2), 3 * s.sigma_p(0), 3 * s.sigma_p(1),
                  3 * s.sigma_p(2), deg * s.theta_err(0), deg * s.theta_err(1),
                  deg * s.theta_err(2), 3 * deg * s.sigma_theta(0), 3 * deg * s.sigma_theta(1),
                  3 * deg * s.sigma_theta(2), s.nees_p, s.nees_theta, s.features, s.p_est(0),
                  s.p_est(1), s.p_est(2));
    out << line;
  }
  finishWriting(out, path);
}

void writeSeriesCsv(const std::string& path, const TimeSeries& series,
                    const Eigen::Vector2d& bounds) {
  std::ofstream out = openForWriting(path);
  out << "t,rmse_p,rmse_theta_deg,anees_p,anees_theta,band_lo,band_hi\n";
  char line[256];
  for (std::size_t i = 0; i < series.t.size(); ++i) {
    std::snprintf(line, sizeof(line), "%.4f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n", series.t[i],
                  series.rmse_p[i], series.rmse_theta_deg[i], series.anees_p[i],
                  series.anees_theta[i], bounds(0), bounds(1));
    out << line;
  }
  finishWriting(out, path);
}

}  // namespace quatfeat::vio
