#include "vio/vio_app.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <exception>
#include <filesystem>
#include <map>
#include <ostream>
#include <stdexcept>

#include <CLI/CLI.hpp>

#include "common/cli.hpp"
#include "common/output.hpp"
#include "common/plot.hpp"
#include "common/progress.hpp"
#include "quatfeat/constants.hpp"
#include "vio/config_file.hpp"
#include "vio/evaluation.hpp"

namespace quatfeat::apps::vio {
namespace {

using namespace quatfeat::vio;
using output::format;
constexpr double kDeg = quatfeat::kPi<double> / 180.0;

// One quantity of a filter's summary: its JSON name (FilterSummary's member of that name),
// its label and value in the text table (empty label: JSON only) and its JSON value.
struct SummaryItem {
  const char* key;
  const char* label;
  std::string text;
  nlohmann::json value;
};

// The one list of a FilterSummary's quantities, in the text table's order, from which the
// table and the JSON are both written. A text value may show a JSON-only quantity beside its
// own (the ANEES band, the CPU seconds). The far cut-off's counts only with --max-feature-depth
// (so that the default JSON keeps its keys).
std::vector<SummaryItem> summaryItems(const FilterSummary& s, bool far_cutoff) {
  const auto band = [&s](double anees, double inside) {
    return format("%12.3f   band [%.3f, %.3f], %.0f%% of times inside", anees, s.anees_bounds(0),
                  s.anees_bounds(1), 100.0 * inside);
  };
  std::vector<SummaryItem> items = {
      {"name", "", s.name, s.name},
      {"runs", "", std::to_string(s.runs), s.runs},
      {"position_rmse", "position RMSE", format("%12.3f m", s.position_rmse), s.position_rmse},
      {"orientation_rmse_deg", "orientation RMSE", format("%12.4f deg", s.orientation_rmse_deg),
       s.orientation_rmse_deg},
      {"anees_position", "ANEES position (3 dof)",
       band(s.anees_position, s.fraction_in_band_position), s.anees_position},
      {"anees_orientation", "ANEES orientation (3 dof)",
       band(s.anees_orientation, s.fraction_in_band_orientation), s.anees_orientation},
      {"anees_bounds", "", "", {s.anees_bounds(0), s.anees_bounds(1)}},
      {"fraction_in_band_position", "", "", s.fraction_in_band_position},
      {"fraction_in_band_orientation", "", "", s.fraction_in_band_orientation},
      {"final_drift_percent", "final drift / distance flown",
       format("%12.3f %%", s.final_drift_percent), s.final_drift_percent},
      {"mean_features", "mean tracked features", format("%12.1f", s.mean_features),
       s.mean_features},
      {"young_measurement_fraction", "measurements from young features",
       format("%12.1f %%", 100.0 * s.young_measurement_fraction), s.young_measurement_fraction}};
  if (far_cutoff) {
    items.push_back({"features_dropped_far_per_run", "features dropped beyond the cut-off",
                     format("%12.1f per run  (%.1f not initialized)",
                            s.features_dropped_far_per_run, s.features_skipped_far_per_run),
                     s.features_dropped_far_per_run});
    items.push_back({"features_skipped_far_per_run", "", "", s.features_skipped_far_per_run});
  }
  const std::vector<SummaryItem> timing = {
      {"wall_seconds", "run time",
       format("%12.2f s for %.0f s of data", s.wall_seconds, s.data_seconds), s.wall_seconds},
      {"data_seconds", "", "", s.data_seconds},
      {"real_time_factor", "real-time factor (wall clock)", format("%12.1f x", s.real_time_factor),
       s.real_time_factor},
      {"real_time_factor_cpu", "real-time factor (CPU time)",
       format("%12.1f x   (%.2f s CPU)", s.real_time_factor_cpu, s.cpu_seconds),
       s.real_time_factor_cpu},
      {"cpu_seconds", "", "", s.cpu_seconds},
      {"us_per_imu_step", "per IMU step (mean + Phi, Q)", format("%12.2f us", s.us_per_imu_step),
       s.us_per_imu_step},
      {"us_per_propagation", "per image propagation (feat + P)",
       format("%12.2f us", s.us_per_propagation), s.us_per_propagation},
      {"us_per_update", "per update (gate + gain + P)", format("%12.2f us", s.us_per_update),
       s.us_per_update},
      {"us_per_frame_management", "per image management (marg/init)",
       format("%12.2f us", s.us_per_frame_management), s.us_per_frame_management}};
  items.insert(items.end(), timing.begin(), timing.end());
  return items;
}

void printTable(std::ostream& out, const FilterSummary& s, int runs, double duration,
                bool far_cutoff) {
  out << format("\n== %s  (%d run%s x %.0f s)\n", s.name.c_str(), runs, runs == 1 ? "" : "s",
                duration);
  for (const SummaryItem& item : summaryItems(s, far_cutoff)) {
    if (item.label[0] != '\0') out << format("  %-34s %s\n", item.label, item.text.c_str());
  }
}

nlohmann::json summaryJson(const FilterSummary& s, bool far_cutoff) {
  nlohmann::json j = nlohmann::json::object();
  for (const SummaryItem& item : summaryItems(s, far_cutoff)) j[item.key] = item.value;
  return j;
}

// The names of --quat-init-chart (EkfConfig's init.quaternion_chart) and --quat-init
// (init.quaternion_measured_bearing), as the flags and the JSON's config write them.
constexpr std::array<EnumName<InitialErrorChart>, 2> kQuatChartNames{{
    {InitialErrorChart::kLogChart, "log"},
    {InitialErrorChart::kVectorPart, "vector"},
}};
constexpr std::array<EnumName<bool>, 2> kQuatInitNames{{
    {true, "measured"},
    {false, "isotropic"},
}};

// Whether `file` is directly in the folder `out` (which run() makes before it writes).
bool insideOutFolder(const std::string& file, const std::string& out) {
  namespace fs = std::filesystem;
  return fs::absolute(file).lexically_normal().parent_path() ==
         (fs::absolute(out) / "").lexically_normal().parent_path();
}

void addFlags(CLI::App& app, Options* o) {
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  app.add_option("--config", o->config_path, "JSON file of flag: value pairs (command line wins)");
  app.add_option("--runs", o->runs, "number of simulated trajectories")
      ->check(CLI::Range(1, 200))
      ->capture_default_str();
  app.add_option("--seed", o->seed, "seed of run 0 (run k uses seed + k)")->capture_default_str();
  app.add_option("--duration", o->sim.duration, "seconds of data per run")
      ->check(CLI::Range(1.0, 3600.0))
      ->capture_default_str();
  app.add_option("--json", o->json_path,
                 "write the summary JSON here (its folder exists or is --out)");
  app.add_option("--out", o->out_dir, "output folder: CSV, TUM trajectories, plots")
      ->check(outputFolder())
      ->capture_default_str();
  app.add_flag("--plot", o->plot, "draw Fig. 6 (trajectories, RMSE and NEES vs time) into --out");
  app.add_option("--filters", o->filters,
                 "filters to run (default: the paper's three; cartesian, the XYZ baseline, only "
                 "when named)")
      ->check(CLI::IsMember(filterNames()))
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->expected(1, 4);
  app.add_option("--max-feature-depth", o->max_feature_depth,
                 "far-feature cut-off (m): drop a feature once the filter holds it to be "
                 "beyond this; default none (docs/vio.md \"Far features\")")
      ->check(finiteRange(1e-3, 1e6));
  app.add_option("--max-feature-depth-sigmas", o->ekf.max_feature_depth_sigmas,
                 "the cut-off tests the near end rho + K sigma(rho) of the inverse distance; 0: "
                 "the point estimate")
      ->check(finiteRange(0.0, 10.0))
      ->capture_default_str();
  // Simulator
  app.add_option("--imu-rate", o->sim.imu_rate, "IMU rate (Hz)")
      ->check(CLI::Range(10.0, 2000.0))
      ->capture_default_str();
  app.add_option("--internal-rate", o->sim.internal_rate, "simulator integration rate (Hz)")
      ->check(CLI::Range(10.0, 20000.0))
      ->capture_default_str();
  app.add_option("--camera-rate", o->sim.camera.rate,
                 "camera rate (Hz); imu-rate / camera-rate must be an integer")
      ->check(CLI::Range(0.1, 200.0))
      ->capture_default_str();
  app.add_option("--fov-deg", o->sim.camera.fov_deg, "camera field of view (deg)")
      ->check(CLI::Range(1.0, 170.0))
      ->capture_default_str();
  app.add_option("--pitch-deg", o->sim.camera.pitch_below_horizon_deg,
                 "camera pitch below the horizon (deg)")
      ->check(CLI::Range(-90.0, 90.0))
      ->capture_default_str();
  app.add_option("--bearing-sigma-deg", o->sim.camera.bearing_sigma_deg,
                 "bearing noise, 1 sigma (deg)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--features-in-view", o->sim.camera.features_in_nadir_view,
                 "features in view looking straight down")
      ->check(CLI::Range(1.0, 1000.0))
      ->capture_default_str();
  app.add_option("--max-range", o->sim.camera.max_range,
                 "features farther than this are not detected (m)")
      ->check(CLI::Range(1.0, 5000.0))
      ->capture_default_str();
  app.add_option("--min-altitude", o->sim.quad.min_altitude, "lowest altitude of the path (m)")
      ->check(CLI::Range(1.0, 1000.0))
      ->capture_default_str();
  app.add_option("--max-altitude", o->sim.quad.max_altitude, "highest altitude of the path (m)")
      ->check(CLI::Range(1.0, 1000.0))
      ->capture_default_str();
  app.add_option("--min-speed", o->sim.quad.min_speed, "slowest segment speed (m/s)")
      ->check(CLI::Range(0.01, 100.0))
      ->capture_default_str();
  app.add_option("--max-speed", o->sim.quad.max_speed, "fastest segment speed (m/s)")
      ->check(CLI::Range(0.01, 100.0))
      ->capture_default_str();
  app.add_option("--gyro-noise", o->sim.imu_noise.gyro_noise_density,
                 "gyro noise density (rad/s/sqrt(Hz))")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--accel-noise", o->sim.imu_noise.accel_noise_density,
                 "accel noise density (m/s^2/sqrt(Hz))")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--gyro-bias-walk", o->sim.imu_noise.gyro_bias_walk,
                 "gyro bias random walk (rad/s^2/sqrt(Hz))")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--accel-bias-walk", o->sim.imu_noise.accel_bias_walk,
                 "accel bias random walk (m/s^3/sqrt(Hz))")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--gyro-turn-on", o->sim.imu_noise.gyro_turn_on_sigma,
                 "gyro turn-on bias sigma (rad/s)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--accel-turn-on", o->sim.imu_noise.accel_turn_on_sigma,
                 "accel turn-on bias sigma (m/s^2)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  // Filter
  app.add_option("--max-features", o->ekf.max_features, "cap on tracked features")
      ->check(CLI::Range(0, 500))
      ->capture_default_str();
  app.add_option("--gate-prob", o->ekf.gate_probability,
                 "chi^2 gate probability per feature (2 dof)")
      ->check(CLI::Range(0.5, 0.999999999))
      ->capture_default_str();
  app.add_option("--max-rejections", o->ekf.max_gate_rejections,
                 "consecutive gate rejections before a track is dropped")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_option("--rho0", o->ekf.init.inverse_depth_rho0, "inverse depth: initial rho (1/m)")
      ->check(CLI::Range(-10.0, 10.0))
      ->capture_default_str();
  app.add_option("--sigma-rho", o->ekf.init.inverse_depth_sigma_rho,
                 "inverse depth: initial sigma of rho (1/m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--cart-depth0", o->ekf.init.cartesian_depth0,
                 "cartesian: initial depth along the first bearing (m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--cart-sigma-depth", o->ekf.init.cartesian_sigma_depth,
                 "cartesian: initial 1 sigma of that depth (m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  addChoice(app, "--quat-init-chart", &o->ekf.init.quaternion_chart, kQuatChartNames,
            "quaternion initial covariance: log (0.5317 I, the boxplus chart) or vector (5/18 "
            "I, the paper's)");
  addChoice(app, "--quat-init", &o->ekf.init.quaternion_measured_bearing, kQuatInitNames,
            "quaternion initial covariance: measured (initialCovariance along the bearing, "
            "bearing noise across it) or isotropic (the paper's initialCovariance on all axes)");
  app.add_option("--imu-noise-scale", o->ekf.imu_noise_scale, "filter's IMU noise / simulated")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--bearing-noise-scale", o->ekf.bearing_sigma_scale,
                 "filter's bearing noise / simulated")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--sigma-attitude0-deg", o->sigma_attitude0_deg, "initial attitude sigma (deg)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--sigma-velocity0", o->ekf.sigma_velocity0, "initial velocity sigma (m/s)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--sigma-position0", o->ekf.sigma_position0, "initial position sigma (m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  addChoice(app, "--linearization", &o->ekf.observability_constrained, kLinearizationNames,
            "oc: observability-constrained (the update does not add yaw information); "
            "standard: plain EKF Jacobians");
  app.add_option("--mature-ratio", o->ekf.mature_ratio,
                 "young features (sigma(rho)/rho above this) correct only young features; 0: off "
                 "(plain EKF)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_flag("--zoh", o->zoh, "hold each IMU sample over its step instead of the trapezoid");

  app.add_flag("--quiet", o->quiet, "no progress line on stderr");
}

}  // namespace

std::optional<int> parse(const std::vector<std::string>& args, Options* o, std::ostream& out,
                         std::ostream& err) {
  std::vector<std::string> expanded;
  try {
    expanded = expandConfigFile(args);
  } catch (const ConfigFileError& e) {
    err << kName << ": " << e.what() << "\n";
    return kExitBadInput;
  }
  o->sigma_attitude0_deg = o->ekf.sigma_attitude0 / kDeg;
  CLI::App app{
      "quatfeat-vio: simulated quadcopter VIO with an EKF over three feature "
      "parameterizations (paper Test 3, section IV-C) and a Cartesian XYZ baseline",
      kName};
  addFlags(app, o);
  if (const std::optional<int> code = parseArguments(app, expanded, out, err)) return code;
  o->sim.seed = o->seed;
  o->sim.runs = o->runs;
  o->ekf.sigma_attitude0 = o->sigma_attitude0_deg * kDeg;
  if (o->max_feature_depth > 0.0) o->ekf.max_feature_depth = o->max_feature_depth;
  if (!o->json_path.empty() && !insideOutFolder(o->json_path, o->out_dir)) {
    const std::string problem = outputFileProblem(o->json_path);
    if (!problem.empty()) {
      err << kName << ": --json: " << problem << "\n";
      return kExitBadInput;
    }
  }
  try {
    o->sim.validate();
    o->ekf.validate();
    if (o->sim.camera.bearing_sigma_deg <= 0.0) {
      throw std::invalid_argument(
          "--bearing-sigma-deg must be > 0 for the filter's measurement noise");
    }
  } catch (const std::exception& e) {
    return reportError(kName, e, err);
  }
  return std::nullopt;
}

int run(const Options& o, std::ostream& out, nlohmann::json* report, std::ostream& err) {
  const SimConfig& sim = o.sim;
  const EkfConfig& ekf = o.ekf;
  const std::vector<std::string>& filters = o.filters;
  const std::string& out_dir = o.out_dir;
  const bool zoh = o.zoh;
  const int runs = sim.runs;
  const std::uint64_t seed = sim.seed;
  try {
    output::makeDirectories(out_dir);
    std::map<std::string, std::vector<RunResult>> results;
    RunOptions options;
    options.trapezoid = !zoh;
    Progress progress(kName, static_cast<std::size_t>(runs) * (filters.size() + 1), !o.quiet);
    double sim_seconds = 0.0;  // wall clock spent in simulate(), all runs
    for (int k = 0; k < runs; ++k) {
      const auto sim_t0 = std::chrono::steady_clock::now();
      const SimRun run = simulate(sim, runSeed(sim, k));
      sim_seconds +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - sim_t0).count();
      progress.advance();
      const std::string run_dir = out_dir + "/run_" + std::to_string(k);
      output::makeDirectories(run_dir);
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
      const bool far_cutoff = ekf.max_feature_depth.has_value();
      printTable(out, s, runs, sim.duration, far_cutoff);
      writeSeriesCsv(out_dir + "/" + name + "_series.csv", series, s.anees_bounds);
      json["filters"].push_back(summaryJson(s, far_cutoff));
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
                      {"quat_init_chart", nameOf(kQuatChartNames, ekf.init.quaternion_chart)},
                      {"quat_init", nameOf(kQuatInitNames, ekf.init.quaternion_measured_bearing)},
                      {"trapezoid", !zoh},
                      {"linearization", linearizationName(ekf.observability_constrained)},
                      {"mature_ratio", ekf.mature_ratio}};
    if (ekf.max_feature_depth) {
      json["config"]["max_feature_depth"] = *ekf.max_feature_depth;
      json["config"]["max_feature_depth_sigmas"] = ekf.max_feature_depth_sigmas;
    }
    if (std::find(filters.begin(), filters.end(), CartesianCameraModel::name()) != filters.end()) {
      json["config"]["cart_depth0"] = ekf.init.cartesian_depth0;
      json["config"]["cart_sigma_depth"] = ekf.init.cartesian_sigma_depth;
    }
    json["out"] = out_dir;
    json["sim_seconds"] = sim_seconds;
    out << format("\nsimulator: %.2f s wall clock for %d run%s (%.3f s per run)\n", sim_seconds,
                  runs, runs == 1 ? "" : "s", sim_seconds / runs);
    output::writeJson(json, out_dir + "/summary.json");
    if (report != nullptr) *report = json;
    if (!o.json_path.empty()) output::writeJson(json, o.json_path);
    out << format(
        "\nwrote %s/{summary.json, <filter>_series.csv, run_<k>/{groundtruth,<filter>}.tum, "
        "run_<k>/<filter>.csv}\n",
        out_dir.c_str());
    if (o.plot) {
      std::vector<std::string> plot_args = {out_dir};
      plot_args.insert(plot_args.end(), filters.begin(), filters.end());
      out.flush();  // the plot script shares stdout
      if (!runPlotScript("vio_plots.py", plot_args)) return kExitFailure;
      out << format("wrote %s/fig6_vio.png\n", out_dir.c_str());
    }
  } catch (const std::exception& e) {
    return reportError(kName, e, err);
  }
  return kExitSuccess;
}

}  // namespace quatfeat::apps::vio
