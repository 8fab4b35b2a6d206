#include "vio/observability_app.hpp"

#include <algorithm>
#include <exception>
#include <ostream>

#include <CLI/CLI.hpp>

#include "common/cli.hpp"
#include "common/output.hpp"
#include "common/plot.hpp"
#include "common/progress.hpp"
#include "quatfeat/constants.hpp"
#include "vio/observability.hpp"

namespace quatfeat::apps::observability {
namespace {

using namespace quatfeat::vio;
using output::format;
using output::number;
constexpr double kRadToDeg = 180.0 / quatfeat::kPi<double>;

/// The median of values (0 when empty).
double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  return values[mid];
}

/// What the table and the JSON say about one result.
struct Summary {
  int windows = 0;
  int rank_min = 0, rank_max = 0;
  int null_min = 0, null_max = 0;
  double null_median = 0.0;
  double angle_median_deg = 0.0, angle_max_deg = 0.0;
  double residual_position_max = 0.0;
  double residual_yaw_median = 0.0, residual_yaw_max = 0.0;
  double yaw_sigma_start = 0.0, yaw_sigma_end = 0.0;  // rad
  double yaw_nees = 0.0;                              // mean over images, 1 dof
  double position_sigma_end = 0.0;
  double info_sigma_start = 0.0, info_sigma_end = 0.0;  // rad, yaw with the rest known
};

Summary summarize(const ObservabilityResult& r) {
  Summary s;
  s.windows = static_cast<int>(r.windows.size());
  std::vector<double> nulls, angles, yaw_res;
  s.rank_min = s.null_min = 1 << 30;
  for (const ObservabilityWindow& w : r.windows) {
    s.rank_min = std::min(s.rank_min, w.rank);
    s.rank_max = std::max(s.rank_max, w.rank);
    s.null_min = std::min(s.null_min, w.nullspace_dim);
    s.null_max = std::max(s.null_max, w.nullspace_dim);
    nulls.push_back(w.nullspace_dim);
    angles.push_back(w.max_principal_angle * kRadToDeg);
    yaw_res.push_back(w.residual[3]);
    for (int j = 0; j < 3; ++j) {
      s.residual_position_max =
          std::max(s.residual_position_max, w.residual[static_cast<std::size_t>(j)]);
    }
  }
  if (r.windows.empty()) s.rank_min = s.null_min = 0;
  s.null_median = median(nulls);
  s.angle_median_deg = median(angles);
  s.angle_max_deg = angles.empty() ? 0.0 : *std::max_element(angles.begin(), angles.end());
  s.residual_yaw_median = median(yaw_res);
  s.residual_yaw_max = yaw_res.empty() ? 0.0 : *std::max_element(yaw_res.begin(), yaw_res.end());
  if (!r.samples.empty()) {
    s.yaw_sigma_start = r.samples.front().yaw_sigma;
    s.yaw_sigma_end = r.samples.back().yaw_sigma;
    s.position_sigma_end = r.samples.back().position_sigma;
    if (r.samples.size() > 1) s.info_sigma_start = r.samples[1].yaw_information_sigma;
    s.info_sigma_end = r.samples.back().yaw_information_sigma;
    double nees = 0.0;
    for (const UnobservableSample& u : r.samples) {
      nees += u.yaw_error * u.yaw_error / (u.yaw_sigma * u.yaw_sigma);
    }
    s.yaw_nees = nees / static_cast<double>(r.samples.size());
  }
  return s;
}

nlohmann::json resultJson(const ObservabilityResult& r, const Summary& s) {
  nlohmann::json windows = nlohmann::json::array();
  for (const ObservabilityWindow& w : r.windows) {
    nlohmann::json sv = nlohmann::json::array();
    for (double v : w.smallest_singular) sv.push_back(number(v));
    windows.push_back({{"t0", number(w.t0)},
                       {"rows", w.rows},
                       {"columns", w.columns},
                       {"features", w.features},
                       {"features_left_out", w.features_left_out},
                       {"rank", w.rank},
                       {"nullspace_dim", w.nullspace_dim},
                       {"smallest_singular_values", sv},
                       {"max_principal_angle_deg", number(w.max_principal_angle * kRadToDeg)},
                       {"residual_position",
                        {number(w.residual[0]), number(w.residual[1]), number(w.residual[2])}},
                       {"residual_yaw", number(w.residual[3])}});
  }
  nlohmann::json t = nlohmann::json::array(), yaw = nlohmann::json::array(),
                 yaw_err = nlohmann::json::array(), pos = nlohmann::json::array(),
                 info = nlohmann::json::array();
  for (const UnobservableSample& u : r.samples) {
    t.push_back(number(u.t));
    yaw.push_back(number(u.yaw_sigma * kRadToDeg));
    yaw_err.push_back(number(u.yaw_error * kRadToDeg));
    pos.push_back(number(u.position_sigma));
    info.push_back(number(u.yaw_information_sigma * kRadToDeg));
  }
  return {{"filter", r.filter},
          {"linearization", r.linearization},
          {"windows_analysed", s.windows},
          {"windows_skipped", r.skipped_windows},
          {"rank", {{"min", s.rank_min}, {"max", s.rank_max}}},
          {"nullspace_dim", {{"min", s.null_min}, {"median", s.null_median}, {"max", s.null_max}}},
          {"max_principal_angle_deg",
           {{"median", number(s.angle_median_deg)}, {"max", number(s.angle_max_deg)}}},
          {"residual_position_max", number(s.residual_position_max)},
          {"residual_yaw",
           {{"median", number(s.residual_yaw_median)}, {"max", number(s.residual_yaw_max)}}},
          {"yaw_sigma_start_deg", number(s.yaw_sigma_start * kRadToDeg)},
          {"yaw_sigma_end_deg", number(s.yaw_sigma_end * kRadToDeg)},
          {"yaw_sigma_end_over_start", number(s.yaw_sigma_end / s.yaw_sigma_start)},
          {"yaw_nees", number(s.yaw_nees)},
          {"position_sigma_end_m", number(s.position_sigma_end)},
          {"yaw_information_sigma_start_deg", number(s.info_sigma_start * kRadToDeg)},
          {"yaw_information_sigma_end_deg", number(s.info_sigma_end * kRadToDeg)},
          {"yaw_information_sigma_end_over_start", number(s.info_sigma_end / s.info_sigma_start)},
          {"windows", windows},
          {"series",
           {{"t", t},
            {"yaw_sigma_deg", yaw},
            {"yaw_error_deg", yaw_err},
            {"position_sigma_m", pos},
            {"yaw_information_sigma_deg", info}}}};
}

void printHeader(std::ostream& out, const Options& o) {
  out << format(
      "local observability: %.0f s flight (seed %llu), windows of %d images, rank at "
      "sigma_i / sigma_max > %.0e (columns scaled by their prior 1 sigma)\n\n",
      o.sim.duration, static_cast<unsigned long long>(o.sim.seed), o.window, o.threshold);
  const char* columns = "%-18s %-8s %4s %9s %11s %11s %9s %9s %9s %9s %9s %6s %6s %6s\n";
  out << format(columns, "filter", "lin", "win", "rank", "null dim", "angle deg", "|ON_p|",
                "|ON_yaw|", "|ON_yaw|", "yaw sd0", "yaw sd1", "ratio", "NEES", "info");
  out << format(columns, "", "", "", "min-max", "min med max", "med (max)", "max", "median", "max",
                "deg", "deg", "end/0", "yaw", "end/0");
}

void printRow(std::ostream& out, const ObservabilityResult& r, const Summary& s) {
  out << format(
      "%-18s %-8s %4d %4d-%-4d %3d %3.0f %3d %5.1f (%4.1f) %9.1e %9.1e %9.1e %9.4f "
      "%9.4f %6.3f %6.2f %6.3f\n",
      r.filter.c_str(), r.linearization.c_str(), s.windows, s.rank_min, s.rank_max, s.null_min,
      s.null_median, s.null_max, s.angle_median_deg, s.angle_max_deg, s.residual_position_max,
      s.residual_yaw_median, s.residual_yaw_max, s.yaw_sigma_start * kRadToDeg,
      s.yaw_sigma_end * kRadToDeg, s.yaw_sigma_end / s.yaw_sigma_start, s.yaw_nees,
      s.info_sigma_end / s.info_sigma_start);
}

void writeCsv(const std::string& path, const std::vector<ObservabilityResult>& results) {
  std::ofstream f = output::openForWriting(path);
  f << "filter,linearization,t,yaw_sigma_deg,yaw_error_deg,position_sigma_m,"
       "yaw_information_sigma_deg\n";
  for (const ObservabilityResult& r : results) {
    for (const UnobservableSample& u : r.samples) {
      f << r.filter << ',' << r.linearization << ',' << output::csvNumber(u.t) << ','
        << output::csvNumber(u.yaw_sigma * kRadToDeg) << ','
        << output::csvNumber(u.yaw_error * kRadToDeg) << ',' << output::csvNumber(u.position_sigma)
        << ',' << output::csvNumber(u.yaw_information_sigma * kRadToDeg) << '\n';
    }
  }
  output::finishWriting(f, path);
}

}  // namespace

std::optional<int> parse(const std::vector<std::string>& args, Options* o, std::ostream& out,
                         std::ostream& err) {
  CLI::App app{
      "quatfeat-observability: the local observability matrix of the VIO filters along a "
      "simulated flight (rank, nullspace against global position and yaw) and the yaw and "
      "position sigmas they hold over time (docs/observability.md)",
      kName};
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  app.add_option("--filters", o->filters, "filters to analyse")
      ->check(CLI::IsMember(filterNames()))
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->expected(1, 4)
      ->capture_default_str();
  addChoices(app, "--linearizations", &o->linearizations, kLinearizationNames,
             "oc (observability-constrained), standard, or both")
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->expected(1, 2);
  app.add_option("--seed", o->sim.seed, "seed of the simulated flight")->capture_default_str();
  app.add_option("--duration", o->sim.duration, "seconds of flight")
      ->check(finiteRange(1.0, 600.0))
      ->capture_default_str();
  app.add_option("--window", o->window, "images per observability window (W)")
      ->check(CLI::Range(1, 200))
      ->capture_default_str();
  app.add_option("--threshold", o->threshold,
                 "rank: singular values above this fraction of the largest count")
      ->check(finiteRange(1e-15, 0.1))
      ->capture_default_str();
  app.add_option("--max-features", o->ekf.max_features, "cap on tracked features")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  app.add_option("--json", o->json_path, "write the results JSON here")->check(outputFile());
  app.add_option("--csv", o->csv_path, "write the yaw and position sigmas per image here")
      ->check(outputFile());
  app.add_option("--plot", o->plot_path,
                 "draw yaw sigma and the smallest singular values against time to this PNG "
                 "(writes the JSON beside it if --json is not given)")
      ->check(outputFile());
  app.add_flag("--quiet", o->quiet, "no progress line on stderr");
  if (const std::optional<int> code = parseArguments(app, args, out, err)) return code;
  try {
    o->sim.validate();
    o->ekf.validate();
  } catch (const std::exception& e) {
    return reportError(kName, e, err);
  }
  return std::nullopt;
}

int run(const Options& o, std::ostream& out, nlohmann::json* report, std::ostream& err) {
  try {
    Progress progress(kName, 1 + o.filters.size() * o.linearizations.size(), !o.quiet);
    const SimRun flight = simulate(o.sim, runSeed(o.sim, 0));
    progress.advance();
    std::vector<ObservabilityResult> results;
    for (const std::string& name : o.filters) {
      for (const bool observability_constrained : o.linearizations) {
        EkfConfig config = o.ekf;
        config.observability_constrained = observability_constrained;
        results.push_back(analyseFlight(flight, name, config, runSeed(o.sim, 0) * 7919u + 17u,
                                        o.window, o.threshold));
        progress.advance();
      }
    }
    progress.finish();
    printHeader(out, o);
    nlohmann::json j;
    j["results"] = nlohmann::json::array();
    for (const ObservabilityResult& r : results) {
      const Summary s = summarize(r);
      printRow(out, r, s);
      j["results"].push_back(resultJson(r, s));
    }
    j["config"] = {{"seed", o.sim.seed},
                   {"duration", o.sim.duration},
                   {"window", o.window},
                   {"threshold", o.threshold},
                   {"max_features", o.ekf.max_features},
                   {"images", results.empty() ? 0 : results.front().samples.size()}};
    if (report != nullptr) *report = j;
    std::string json_path = o.json_path;
    if (json_path.empty() && !o.plot_path.empty()) json_path = o.plot_path + ".json";
    if (!json_path.empty()) {
      output::writeJson(j, json_path);
      out << "wrote " << json_path << "\n";
    }
    if (!o.csv_path.empty()) {
      writeCsv(o.csv_path, results);
      out << "wrote " << o.csv_path << "\n";
    }
    if (!o.plot_path.empty()) {
      out.flush();
      if (!runPlotScript("observability_plots.py",
                         {json_path, o.plot_path, format("%g", o.threshold)})) {
        return kExitFailure;
      }
      out << "wrote " << o.plot_path << "\n";
    }
  } catch (const std::exception& e) {
    return reportError(kName, e, err);
  }
  return kExitSuccess;
}

}  // namespace quatfeat::apps::observability
