// quatfeat-vio: the paper's Test 3 (section IV-C). Simulates N quadcopter flights and runs
// each through the three EKF variants (inverse depth, quaternion in the camera frame,
// quaternion with global axes), then prints accuracy, consistency and speed per filter and
// writes JSON, per-time CSV and TUM trajectories. Thin main over src/vio.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "common/cli.hpp"
#include "quatfeat/constants.hpp"
#include "common/plot.hpp"
#include "common/progress.hpp"
#include "vio/config_file.hpp"
#include "vio/ekf.hpp"
#include "vio/evaluation.hpp"
#include "vio/simulator.hpp"

namespace {

using namespace quatfeat;
using namespace quatfeat::vio;
constexpr double kDeg = quatfeat::kPi<double> / 180.0;

void printTable(const FilterSummary& s, int runs, double duration) {
  std::printf("\n== %s  (%d run%s x %.0f s)\n", s.name.c_str(), runs, runs == 1 ? "" : "s",
              duration);
  std::printf("  %-34s %12.3f m\n", "position RMSE", s.position_rmse);
  std::printf("  %-34s %12.4f deg\n", "orientation RMSE", s.orientation_rmse_deg);
  std::printf("  %-34s %12.3f   band [%.3f, %.3f], %.0f%% of times inside\n",
              "ANEES position (3 dof)", s.anees_position, s.anees_bounds(0), s.anees_bounds(1),
              100.0 * s.fraction_in_band_position);
  std::printf("  %-34s %12.3f   band [%.3f, %.3f], %.0f%% of times inside\n",
              "ANEES orientation (3 dof)", s.anees_orientation, s.anees_bounds(0),
              s.anees_bounds(1), 100.0 * s.fraction_in_band_orientation);
  std::printf("  %-34s %12.3f %%\n", "final drift / distance flown", s.final_drift_percent);
  std::printf("  %-34s %12.1f\n", "mean tracked features", s.mean_features);
  std::printf("  %-34s %12.1f %%\n", "measurements from young features",
              100.0 * s.young_measurement_fraction);
  std::printf("  %-34s %12.2f s for %.0f s of data\n", "run time", s.wall_seconds, s.data_seconds);
  std::printf("  %-34s %12.1f x\n", "real-time factor (wall clock)", s.real_time_factor);
  std::printf("  %-34s %12.1f x   (%.2f s CPU)\n", "real-time factor (CPU time)",
              s.real_time_factor_cpu, s.cpu_seconds);
  std::printf("  %-34s %12.2f us\n", "per IMU step (mean + Phi, Q)", s.us_per_imu_step);
  std::printf("  %-34s %12.2f us\n", "per image propagation (feat + P)", s.us_per_propagation);
  std::printf("  %-34s %12.2f us\n", "per update (gate + Joseph)", s.us_per_update);
  std::printf("  %-34s %12.2f us\n", "per image management (marg/init)", s.us_per_frame_management);
}

nlohmann::json summaryJson(const FilterSummary& s) {
  return {{"name", s.name},
          {"runs", s.runs},
          {"position_rmse", s.position_rmse},
          {"orientation_rmse_deg", s.orientation_rmse_deg},
          {"anees_position", s.anees_position},
          {"anees_orientation", s.anees_orientation},
          {"young_measurement_fraction", s.young_measurement_fraction},
          {"anees_bounds", {s.anees_bounds(0), s.anees_bounds(1)}},
          {"fraction_in_band_position", s.fraction_in_band_position},
          {"fraction_in_band_orientation", s.fraction_in_band_orientation},
          {"final_drift_percent", s.final_drift_percent},
          {"mean_features", s.mean_features},
          {"wall_seconds", s.wall_seconds},
          {"data_seconds", s.data_seconds},
          {"real_time_factor", s.real_time_factor},
          {"cpu_seconds", s.cpu_seconds},
          {"real_time_factor_cpu", s.real_time_factor_cpu},
          {"us_per_imu_step", s.us_per_imu_step},
          {"us_per_propagation", s.us_per_propagation},
          {"us_per_update", s.us_per_update},
          {"us_per_frame_management", s.us_per_frame_management}};
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args;
  try {
    args = expandConfigFile(std::vector<std::string>(argv, argv + argc));
  } catch (const ConfigFileError& e) {
    std::cerr << "quatfeat-vio: " << e.what() << "\n";
    return apps::kExitBadInput;
  }

  SimConfig sim;
  EkfConfig ekf;
  std::vector<std::string> filters = filterNames();
  std::string json_path, out_dir = "vio_out", config_path, quat_chart = "log",
                         quat_init = "measured", linearization = "oc";
  bool plot = false, zoh = false;
  double sigma_attitude0_deg = ekf.sigma_attitude0 / kDeg;
  std::uint64_t seed = sim.seed;
  int runs = sim.runs;

  CLI::App app{
      "quatfeat-vio: simulated quadcopter VIO with an EKF over three feature "
      "parameterizations (paper Test 3, section IV-C)",
      "quatfeat-vio"};
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  app.add_option("--config", config_path, "JSON file of flag: value pairs (command line wins)");
  app.add_option("--runs", runs, "number of simulated trajectories")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_option("--seed", seed, "seed of run 0 (run k uses seed + k)")->capture_default_str();
  app.add_option("--duration", sim.duration, "seconds of data per run")
      ->check(CLI::Range(1.0, 36000.0))
      ->capture_default_str();
  app.add_option("--json", json_path, "write the summary JSON here");
  app.add_option("--out", out_dir, "output folder: CSV, TUM trajectories, plots")
      ->capture_default_str();
  app.add_flag("--plot", plot, "draw Fig. 6 (trajectories, RMSE and NEES vs time) into --out");
  app.add_option("--filters", filters, "filters to run")
      ->check(CLI::IsMember(filterNames()))
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->expected(1, 3);
  // Simulator
  app.add_option("--imu-rate", sim.imu_rate, "IMU rate (Hz)")
      ->check(CLI::Range(10.0, 10000.0))
      ->capture_default_str();
  app.add_option("--internal-rate", sim.internal_rate, "simulator integration rate (Hz)")
      ->check(CLI::Range(10.0, 100000.0))
      ->capture_default_str();
  app.add_option("--camera-rate", sim.camera.rate,
                 "camera rate (Hz); imu-rate / camera-rate must be an integer")
      ->check(CLI::Range(0.1, 1000.0))
      ->capture_default_str();
  app.add_option("--fov-deg", sim.camera.fov_deg, "camera field of view (deg)")
      ->check(CLI::Range(1.0, 170.0))
      ->capture_default_str();
  app.add_option("--pitch-deg", sim.camera.pitch_below_horizon_deg,
                 "camera pitch below the horizon (deg)")
      ->check(CLI::Range(-90.0, 90.0))
      ->capture_default_str();
  app.add_option("--bearing-sigma-deg", sim.camera.bearing_sigma_deg,
                 "bearing noise, 1 sigma (deg)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--features-in-view", sim.camera.features_in_nadir_view,
                 "features in view looking straight down")
      ->check(CLI::Range(1.0, 10000.0))
      ->capture_default_str();
  app.add_option("--max-range", sim.camera.max_range,
                 "features farther than this are not detected (m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--min-altitude", sim.quad.min_altitude, "lowest altitude of the path (m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-altitude", sim.quad.max_altitude, "highest altitude of the path (m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--min-speed", sim.quad.min_speed, "slowest segment speed (m/s)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-speed", sim.quad.max_speed, "fastest segment speed (m/s)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--gyro-noise", sim.imu_noise.gyro_noise_density,
                 "gyro noise density (rad/s/sqrt(Hz))")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--accel-noise", sim.imu_noise.accel_noise_density,
                 "accel noise density (m/s^2/sqrt(Hz))")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--gyro-bias-walk", sim.imu_noise.gyro_bias_walk,
                 "gyro bias random walk (rad/s^2/sqrt(Hz))")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--accel-bias-walk", sim.imu_noise.accel_bias_walk,
                 "accel bias random walk (m/s^3/sqrt(Hz))")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--gyro-turn-on", sim.imu_noise.gyro_turn_on_sigma,
                 "gyro turn-on bias sigma (rad/s)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--accel-turn-on", sim.imu_noise.accel_turn_on_sigma,
                 "accel turn-on bias sigma (m/s^2)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  // Filter
  app.add_option("--max-features", ekf.max_features, "cap on tracked features")
      ->check(CLI::Range(0, 500))
      ->capture_default_str();
  app.add_option("--gate-prob", ekf.gate_probability, "chi^2 gate probability per feature (2 dof)")
      ->check(CLI::Range(0.5, 0.999999999))
      ->capture_default_str();
  app.add_option("--max-rejections", ekf.max_gate_rejections,
                 "consecutive gate rejections before a track is dropped")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_option("--rho0", ekf.init.inverse_depth_rho0, "inverse depth: initial rho (1/m)")
      ->check(CLI::Range(-10.0, 10.0))
      ->capture_default_str();
  app.add_option("--sigma-rho", ekf.init.inverse_depth_sigma_rho,
                 "inverse depth: initial sigma of rho (1/m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--quat-init-chart", quat_chart,
                 "quaternion initial covariance: log (0.5317 I, the boxplus chart) or vector (5/18 "
                 "I, the paper's)")
      ->check(CLI::IsMember({"log", "vector"}))
      ->capture_default_str();
  app.add_option("--quat-init", quat_init,
                 "quaternion initial covariance: measured (initialCovariance along the bearing, "
                 "bearing noise "
                 "across it) or isotropic (the paper's initialCovariance on all axes)")
      ->check(CLI::IsMember({"measured", "isotropic"}))
      ->capture_default_str();
  app.add_option("--imu-noise-scale", ekf.imu_noise_scale, "filter's IMU noise / simulated")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--bearing-noise-scale", ekf.bearing_sigma_scale,
                 "filter's bearing noise / simulated")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--sigma-attitude0-deg", sigma_attitude0_deg, "initial attitude sigma (deg)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--sigma-velocity0", ekf.sigma_velocity0, "initial velocity sigma (m/s)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--sigma-position0", ekf.sigma_position0, "initial position sigma (m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--linearization", linearization,
                 "oc: observability-constrained (the update does not add yaw information); "
                 "standard: plain EKF Jacobians")
      ->check(CLI::IsMember({"oc", "standard"}))
      ->capture_default_str();
  app.add_option("--mature-ratio", ekf.mature_ratio,
                 "young features (sigma(rho)/rho above this) correct only young features; 0: off "
                 "(plain EKF)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_flag("--zoh", zoh, "hold each IMU sample over its step instead of the trapezoid");

  std::vector<char*> cargv;
  for (std::string& a : args) cargv.push_back(a.data());
  int exit_code = 0;
  if (!apps::parseCommandLine(app, static_cast<int>(cargv.size()), cargv.data(), &exit_code))
    return exit_code;

  sim.seed = seed;
  sim.runs = runs;
  ekf.sigma_attitude0 = sigma_attitude0_deg * kDeg;
  ekf.observability_constrained = linearization == "oc";
  ekf.init.quaternion_measured_bearing = quat_init == "measured";
  ekf.init.quaternion_chart =
      quat_chart == "vector" ? InitialErrorChart::kVectorPart : InitialErrorChart::kLogChart;
  try {
    sim.validate();
    ekf.validate();
    if (sim.camera.bearing_sigma_deg <= 0.0) {
      throw std::invalid_argument(
          "--bearing-sigma-deg must be > 0 for the filter's measurement noise");
    }
  } catch (const std::invalid_argument& e) {
    std::cerr << "quatfeat-vio: " << e.what() << "\n";
    return apps::kExitBadInput;
  }

  try {
    apps::makeDirectories(out_dir);
    std::map<std::string, std::vector<RunResult>> results;
    RunOptions options;
    options.trapezoid = !zoh;
    apps::Progress progress("quatfeat-vio", static_cast<std::size_t>(runs) * (filters.size() + 1));
    double sim_seconds = 0.0;  // wall clock spent in simulate(), all runs
    for (int k = 0; k < runs; ++k) {
      const auto sim_t0 = std::chrono::steady_clock::now();
      const SimRun run = simulate(sim, runSeed(sim, k));
      sim_seconds +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - sim_t0).count();
      progress.advance();
      const std::string run_dir = out_dir + "/run_" + std::to_string(k);
      apps::makeDirectories(run_dir);
      options.init_seed = runSeed(sim, k) * 7919u + 17u;
      for (const std::string& name : filters) {
        RunResult r = runFilter(run, name, ekf, options);
        if (name == filters.front()) writeTumTruth(run_dir + "/groundtruth.tum", run, r);
        writeTumEstimate(run_dir + "/" + name + ".tum", r);
        writeRunCsv(run_dir + "/" + name + ".csv", r);
        // Keep only what the summary needs.
        for (EvalSample& s : r.samples) s.R_GB_est = Eigen::Matrix3d::Identity();
        results[name].push_back(std::move(r));
        progress.advance();
      }
    }
    progress.finish();

    nlohmann::json json;
    json["filters"] = nlohmann::json::array();
    for (const std::string& name : filters) {
      TimeSeries series;
      const FilterSummary s = summarize(results[name], &series);
      printTable(s, runs, sim.duration);
      writeSeriesCsv(out_dir + "/" + name + "_series.csv", series, s.anees_bounds);
      json["filters"].push_back(summaryJson(s));
    }
    json["config"] = {{"runs", runs},
                      {"seed", seed},
                      {"duration", sim.duration},
                      {"imu_rate", sim.imu_rate},
                      {"camera_rate", sim.camera.rate},
                      {"max_features", ekf.max_features},
                      {"gate_probability", ekf.gate_probability},
                      {"rho0", ekf.init.inverse_depth_rho0},
                      {"sigma_rho", ekf.init.inverse_depth_sigma_rho},
                      {"quat_init_chart", quat_chart},
                      {"quat_init", quat_init},
                      {"trapezoid", !zoh},
                      {"linearization", linearization},
                      {"mature_ratio", ekf.mature_ratio}};
    json["out"] = out_dir;
    json["sim_seconds"] = sim_seconds;
    std::printf("\nsimulator: %.2f s wall clock for %d run%s (%.3f s per run)\n", sim_seconds, runs,
                runs == 1 ? "" : "s", sim_seconds / runs);
    apps::writeJson(json, out_dir + "/summary.json");
    if (!json_path.empty()) apps::writeJson(json, json_path);
    std::printf(
        "\nwrote %s/{summary.json, <filter>_series.csv, run_<k>/{groundtruth,<filter>}.tum, "
        "run_<k>/<filter>.csv}\n",
        out_dir.c_str());
    if (plot) {
      std::vector<std::string> plot_args = {out_dir};
      plot_args.insert(plot_args.end(), filters.begin(), filters.end());
      if (apps::runPlotScript("vio_plots.py", plot_args))
        std::printf("wrote %s/fig6_vio.png\n", out_dir.c_str());
    }
  } catch (const std::invalid_argument& e) {
    std::cerr << "quatfeat-vio: " << e.what() << "\n";
    return apps::kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "quatfeat-vio: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
