#include "triangulation/report.hpp"

#include <cmath>
#include <fstream>
#include <utility>

#include "common/output.hpp"

namespace quatfeat::triangulation {
namespace {

using output::csvNumber;
using output::finishWriting;
using output::format;
using output::number;
using output::openForWriting;
using output::vector3;

nlohmann::json configJson(const Test1Config& c) {
  nlohmann::json params = nlohmann::json::array();
  for (Parameterization p : c.parameterizations) params.push_back(parameterizationName(p));
  return {{"baseline", c.baseline},
          {"depths", c.depths},
          {"noise", c.noise},
          {"trials", c.trials},
          {"lambda", c.lambda},
          {"iterations", c.iterations},
          {"init_factor", c.init_factor},
          {"seed", c.seed},
          {"threads", c.threads},
          {"feature_x", c.feature_x},
          {"feature_y", c.feature_y},
          {"converge_probability", c.converge_probability},
          {"confidence", c.confidence},
          {"parameterizations", params}};
}

nlohmann::json failuresJson(const SweepFailures& f) {
  return {{"first_ratio", number(f.first_ratio)},
          {"tail_from_ratio", number(f.tail_from_ratio)},
          {"count", f.count}};
}

}  // namespace

void printTable(std::ostream& os, const Test1Result& r) {
  const Test1Config& c = r.config;
  os << format(
      "Test 1 (paper IV-A): two-view triangulation, baseline %g, sigma %g, %ld trials, "
      "LM lambda %g x %d iterations, init at %g x depth, seed %llu\n",
      c.baseline, c.noise, c.trials, c.lambda, c.iterations, c.init_factor,
      static_cast<unsigned long long>(c.seed));
  os << format(
      "converged: squared Mahalanobis distance to the truth (inverse-depth coordinates, "
      "Fisher information at the truth) <= %.2f = chi2inv(%g, 3)\n",
      r.converge_threshold, c.converge_probability);
  os << format("ANEES: mean NEES of the native error (3 dof), two-sided %g%% chi2 band\n",
               100.0 * c.confidence);
  os << format(
      "ANEES xyz: the same for the estimate and covariance moved to Cartesian coordinates "
      "(linearized)\n\n");
  os << format("%8s %-14s %6s %10s %17s %4s %10s %11s %11s %11s %10s %6s %8s\n", "depth", "param",
               "conv", "ANEES", "band", "in", "ANEES xyz", "rms e0", "rms e1", "rms e2",
               "med|dz|/z", "iters", "ms");
  for (const CellResult& cell : r.cells) {
    const std::string band = format("[%.3f, %.3f]", cell.anees_band.lo, cell.anees_band.hi);
    const std::string iters =
        std::isfinite(cell.median_iterations) ? format("%.1f", cell.median_iterations) : "-";
    os << format("%8g %-14s %5.1f%% %10.4g %17s %4s %10.4g %11.3e %11.3e %11.3e %10.3e %6s %8.2f\n",
                 cell.depth, parameterizationName(cell.parameterization),
                 100.0 * cell.converged_fraction, cell.anees, band.c_str(),
                 cell.anees_inside ? "yes" : "NO", cell.anees_cartesian, cell.rms_native_error(0),
                 cell.rms_native_error(1), cell.rms_native_error(2), cell.median_rel_depth_error,
                 iters.c_str(), 1e3 * cell.seconds);
  }
  for (const CellResult& cell : r.cells) {
    if (cell.failed > 0) {
      os << format(
          "note: d=%g %s: %ld trial(s) stopped early (estimate on a camera's principal plane or a "
          "singular step); they have no NEES\n",
          cell.depth, parameterizationName(cell.parameterization), cell.failed);
    }
  }
  os << format("\nLM time, all %zu cells: %.3f s wall on %d thread(s), %.3f s CPU\n",
               r.cells.size(), r.seconds, c.threads, r.cpu_seconds);
}

nlohmann::json toJson(const Test1Result& r) {
  nlohmann::json results = nlohmann::json::array();
  for (const CellResult& cell : r.cells) {
    results.push_back(
        {{"depth", cell.depth},
         {"parameterization", parameterizationName(cell.parameterization)},
         {"trials", cell.trials},
         {"converged_fraction", cell.converged_fraction},
         {"anees", number(cell.anees)},
         {"anees_bounds", {number(cell.anees_band.lo), number(cell.anees_band.hi)}},
         {"anees_inside", cell.anees_inside},
         {"anees_trials", cell.anees_trials},
         {"anees_converged", number(cell.anees_converged)},
         {"anees_cartesian", number(cell.anees_cartesian)},
         {"anees_cartesian_bounds",
          {number(cell.anees_cartesian_band.lo), number(cell.anees_cartesian_band.hi)}},
         {"anees_cartesian_inside", cell.anees_cartesian_inside},
         {"median_rel_depth_error", number(cell.median_rel_depth_error)},
         {"rms_native_error", vector3(cell.rms_native_error)},
         {"median_iterations", number(cell.median_iterations)},
         {"converged", cell.converged},
         {"failed", cell.failed},
         {"seconds", cell.seconds}});
  }
  return {{"config", configJson(r.config)},
          {"converge_threshold", r.converge_threshold},
          {"seconds", r.seconds},
          {"cpu_seconds", r.cpu_seconds},
          {"results", results}};
}

void writeCsv(const std::string& dir, const Test1Result& r) {
  output::makeDirectories(dir);
  const std::string trials_path = dir + "/trials.csv";
  std::ofstream t = openForWriting(trials_path);
  t << "depth,parameterization,trial,ok,converged,iterations_to_converge,e0,e1,e2,bound0,bound1,"
       "bound2,"
       "P00,P01,P02,P11,P12,P22,nees,truth_mahalanobis2,rel_depth_error\n";
  for (const CellResult& cell : r.cells) {
    for (const TrialRecord& rec : cell.records) {
      const Eigen::Matrix3d& P = rec.covariance;
      t << csvNumber(cell.depth) << ',' << parameterizationName(cell.parameterization) << ','
        << rec.trial << ',' << rec.ok << ',' << rec.converged << ',' << rec.iterations_to_converge;
      for (int k = 0; k < 3; ++k) t << ',' << csvNumber(rec.native_error(k));
      for (int k = 0; k < 3; ++k) t << ',' << csvNumber(3.0 * std::sqrt(P(k, k)));
      t << ',' << csvNumber(P(0, 0)) << ',' << csvNumber(P(0, 1)) << ',' << csvNumber(P(0, 2))
        << ',' << csvNumber(P(1, 1)) << ',' << csvNumber(P(1, 2)) << ',' << csvNumber(P(2, 2))
        << ',' << csvNumber(rec.nees) << ',' << csvNumber(rec.truth_mahalanobis2) << ','
        << csvNumber(rec.rel_depth_error) << '\n';
    }
  }
  finishWriting(t, trials_path);

  const std::string summary_path = dir + "/summary.csv";
  std::ofstream s = openForWriting(summary_path);
  s << "depth,parameterization,trials,converged_fraction,anees,anees_lo,anees_hi,anees_inside,"
       "anees_converged,anees_cartesian,anees_cartesian_inside,rms_e0,rms_e1,rms_e2,median_rel_"
       "depth_error,"
       "median_iterations,failed,seconds\n";
  for (const CellResult& cell : r.cells) {
    s << csvNumber(cell.depth) << ',' << parameterizationName(cell.parameterization) << ','
      << cell.trials << ',' << csvNumber(cell.converged_fraction) << ',' << csvNumber(cell.anees)
      << ',' << csvNumber(cell.anees_band.lo) << ',' << csvNumber(cell.anees_band.hi) << ','
      << cell.anees_inside << ',' << csvNumber(cell.anees_converged) << ','
      << csvNumber(cell.anees_cartesian) << ',' << cell.anees_cartesian_inside;
    for (int k = 0; k < 3; ++k) s << ',' << csvNumber(cell.rms_native_error(k));
    s << ',' << csvNumber(cell.median_rel_depth_error) << ',' << csvNumber(cell.median_iterations)
      << ',' << cell.failed << ',' << csvNumber(cell.seconds) << '\n';
  }
  finishWriting(s, summary_path);
}

void printTable(std::ostream& os, const SweepResult& r) {
  os << format(
      "\nSweep: %zu ratios d/b in [%g, %g] x %zu noise levels, %ld trials a cell; a cell "
      "converges when >= %g%% of its trials do, is consistent when its ANEES is in the band\n"
      "(native: in the parameterization's own error state; cartesian: the estimate and its "
      "covariance moved to Cartesian coordinates linearly, as at the end of the paper's IV-A)\n",
      r.config.ratios.size(), r.config.ratios.front(), r.config.ratios.back(),
      r.config.noises.size(), r.config.base.trials, 100.0 * r.config.min_converged_fraction);
  os << "Each test: the first failing d/b, the d/b from which every larger one fails (the "
        "boundary), "
        "and the number of failing ratios\n";
  os << format("%-14s %8s | %-26s | %-26s | %-26s\n", "", "", "stops converging",
               "native ANEES outside band", "Cartesian ANEES outside");
  os << format("%-14s %8s | %8s %11s %5s | %8s %11s %5s | %8s %11s %5s\n", "param", "sigma",
               "first", "all from", "#", "first", "all from", "#", "first", "all from", "#");
  const auto ratio = [](double r) { return std::isfinite(r) ? format("%g", r) : std::string("-"); };
  for (const SweepBoundary& b : r.boundaries) {
    std::string row = format("%-14s %8g", parameterizationName(b.parameterization), b.noise);
    for (const SweepFailures* f : {&b.nonconverging, &b.inconsistent, &b.cartesian_inconsistent}) {
      row += format(" | %8s %11s %5d", ratio(f->first_ratio).c_str(),
                    ratio(f->tail_from_ratio).c_str(), f->count);
    }
    os << row << "\n";
  }
  os << format("sweep LM time: %.3f s on %d thread(s)\n", r.seconds, r.config.base.threads);
}

nlohmann::json toJson(const SweepResult& r) {
  nlohmann::json cells = nlohmann::json::array();
  for (const SweepCell& c : r.cells) {
    cells.push_back({{"noise", c.noise},
                     {"ratio", c.ratio},
                     {"parameterization", parameterizationName(c.parameterization)},
                     {"trials", c.trials},
                     {"converged_fraction", c.converged_fraction},
                     {"anees", number(c.anees)},
                     {"anees_bounds", {number(c.anees_band.lo), number(c.anees_band.hi)}},
                     {"converges", c.converges},
                     {"consistent", c.consistent},
                     {"anees_cartesian", number(c.anees_cartesian)},
                     {"consistent_cartesian", c.consistent_cartesian},
                     {"median_rel_depth_error", number(c.median_rel_depth_error)}});
  }
  nlohmann::json bounds = nlohmann::json::array();
  for (const SweepBoundary& b : r.boundaries) {
    bounds.push_back({{"parameterization", parameterizationName(b.parameterization)},
                      {"noise", b.noise},
                      {"nonconverging", failuresJson(b.nonconverging)},
                      {"inconsistent", failuresJson(b.inconsistent)},
                      {"cartesian_inconsistent", failuresJson(b.cartesian_inconsistent)}});
  }
  nlohmann::json config = configJson(r.config.base);
  config.erase("depths");
  config.erase("noise");
  config["ratios"] = r.config.ratios;
  config["noises"] = r.config.noises;
  config["min_converged_fraction"] = r.config.min_converged_fraction;
  return {{"config", config}, {"seconds", r.seconds}, {"boundaries", bounds}, {"cells", cells}};
}

void writeCsv(const std::string& dir, const SweepResult& r) {
  output::makeDirectories(dir);
  const std::string cells_path = dir + "/sweep_cells.csv";
  std::ofstream c = openForWriting(cells_path);
  c << "noise,ratio,parameterization,trials,converged_fraction,anees,anees_lo,anees_hi,converges,"
       "consistent,"
       "anees_cartesian,consistent_cartesian,median_rel_depth_error\n";
  for (const SweepCell& s : r.cells) {
    c << csvNumber(s.noise) << ',' << csvNumber(s.ratio) << ','
      << parameterizationName(s.parameterization) << ',' << s.trials << ','
      << csvNumber(s.converged_fraction) << ',' << csvNumber(s.anees) << ','
      << csvNumber(s.anees_band.lo) << ',' << csvNumber(s.anees_band.hi) << ',' << s.converges
      << ',' << s.consistent << ',' << csvNumber(s.anees_cartesian) << ',' << s.consistent_cartesian
      << ',' << csvNumber(s.median_rel_depth_error) << '\n';
  }
  finishWriting(c, cells_path);
  const std::string bounds_path = dir + "/sweep_boundaries.csv";
  std::ofstream b = openForWriting(bounds_path);
  b << "parameterization,noise,test,first_ratio,tail_from_ratio,count\n";
  for (const SweepBoundary& s : r.boundaries) {
    const std::pair<const char*, const SweepFailures*> tests[] = {
        {"converges", &s.nonconverging},
        {"native_consistent", &s.inconsistent},
        {"cartesian_consistent", &s.cartesian_inconsistent}};
    for (const auto& [name, f] : tests) {
      b << parameterizationName(s.parameterization) << ',' << csvNumber(s.noise) << ',' << name
        << ',' << csvNumber(f->first_ratio) << ',' << csvNumber(f->tail_from_ratio) << ','
        << f->count << '\n';
    }
  }
  finishWriting(b, bounds_path);
}

}  // namespace quatfeat::triangulation
