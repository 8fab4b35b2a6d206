#include "bundle_adjustment/benchmark.hpp"

#include "bundle_adjustment/iteration_cost.hpp"
#include "bundle_adjustment/report_table.hpp"
#include "common/names.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <ostream>
#include <stdexcept>

namespace quatfeat::bundle_adjustment {
namespace {

template <typename T>
void checkList(const std::vector<T>& list, const char* name) {
  if (list.empty()) throw std::invalid_argument(std::string(name) + ": the list is empty");
  for (auto it = list.begin(); it != list.end(); ++it) {
    if (std::find(list.begin(), it, *it) != it) {
      throw std::invalid_argument(std::string(name) + ": an entry is repeated");
    }
  }
}

template <typename F>
double medianOf(const std::vector<BenchmarkRun>& runs, F field) {
  std::vector<double> values;
  values.reserve(runs.size());
  for (const BenchmarkRun& r : runs) values.push_back(static_cast<double>(field(r)));
  return median(std::move(values));
}

nlohmann::json orNull(const std::optional<double>& value) {
  return value ? nlohmann::json(*value) : nlohmann::json();
}

std::string format(const char* fmt, double value) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, value);
  return buf;
}

// Whether some run was scored against true cameras (the accuracy columns are shown).
bool scored(const BenchmarkResults& results) {
  return std::any_of(results.cells.begin(), results.cells.end(), [](const BenchmarkCell& c) {
    return std::any_of(c.runs.begin(), c.runs.end(),
                       [](const BenchmarkRun& r) { return r.accuracy.has_value(); });
  });
}

// The rows of the text table (`csv` false) or the CSV, header first.
std::vector<std::vector<std::string>> tableRows(const BenchmarkResults& results, bool csv) {
  const Cheirality cheirality = results.options.cheirality;
  const bool accuracy = scored(results);
  BenchmarkCell blank;  // for the header of a table without cells
  blank.runs.resize(1);
  const BenchmarkCell& first = results.cells.empty() ? blank : results.cells.front();
  std::vector<std::vector<std::string>> rows(1);
  for (const CellItem& item : cellItems(first, summarize(first), cheirality, accuracy)) {
    if (csv ? item.csv.has_value() : item.label != nullptr) {
      rows[0].emplace_back(csv ? item.key : item.label);
    }
  }
  for (const BenchmarkCell& cell : results.cells) {
    const std::vector<CellItem> items = cellItems(cell, summarize(cell), cheirality, accuracy);
    std::vector<std::string> row;
    for (const CellItem& item : items) {
      if (csv && item.csv) row.push_back(*item.csv);
      if (!csv && item.label != nullptr) row.push_back(item.text);
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

std::string csvField(const std::string& field) {
  if (field.find_first_of(",\"\n") == std::string::npos) return field;
  std::string quoted = "\"";
  for (const char c : field) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

}  // namespace

SolveOptions benchmarkSolveOptions(const BenchmarkOptions& options, PointModel points,
                                   BenchmarkMode mode) {
  SolveOptions o;
  o.points = points;
  o.cheirality = options.cheirality;
  o.structure_first = options.structure_first;
  o.bring_in_front = options.bring_in_front;
  o.repair = options.repair;
  o.hold_at_infinity = options.hold_at_infinity;
  o.keep_in_front = options.keep_in_front;
  o.max_iterations = options.max_iterations;
  o.tolerances = options.tolerances;
  o.threads = options.threads;
  o.loss = options.loss;
  o.loss_scale = options.loss_scale;
  if (mode == BenchmarkMode::kStructure) {
    o.fix_cameras = true;
    o.structure_solver = StructureSolver::kJoint;
  }
  return o;
}

namespace {
constexpr std::array<EnumName<BenchmarkMode>, 2> kBenchmarkModeNames{{
    {BenchmarkMode::kFull, "full"},
    {BenchmarkMode::kStructure, "structure"},
}};
}  // namespace

const char* toString(BenchmarkMode mode) { return nameOf(kBenchmarkModeNames, mode); }
BenchmarkMode parseBenchmarkMode(const std::string& name) {
  return valueNamed(kBenchmarkModeNames, name, "benchmark mode");
}
const std::vector<std::string>& benchmarkModeNames() {
  static const std::vector<std::string> names = namesOf(kBenchmarkModeNames);
  return names;
}

void validate(const BenchmarkOptions& options) {
  checkList(options.points, "points");
  checkList(options.perturb_depths, "perturb_depths");
  checkList(options.modes, "modes");
  for (const double k : options.perturb_depths) {
    if (!(std::isfinite(k) && k > 0.0)) {
      throw std::invalid_argument("perturb_depths: " + format("%g", k) +
                                  " is not a finite factor > 0");
    }
  }
  if (options.seeds < 1 || options.seeds > 1000) {
    throw std::invalid_argument("seeds must be in 1..1000");
  }
  if (options.max_iterations < 0) throw std::invalid_argument("max_iterations must be >= 0");
  validate(options.tolerances);
  if (options.threads < 1) throw std::invalid_argument("threads must be >= 1");
  const std::vector<std::string>& losses = lossNames();
  if (std::find(losses.begin(), losses.end(), options.loss) == losses.end()) {
    throw std::invalid_argument("loss: unknown robust loss '" + options.loss + "'");
  }
  if (!(std::isfinite(options.loss_scale) && options.loss_scale > 0.0)) {
    throw std::invalid_argument("loss_scale must be finite and > 0");
  }
}

bool succeeded(const BenchmarkRun& run, const std::optional<double>& reference_cost) {
  return reference_cost && run.observations_turned_behind == 0 &&
         std::abs(run.final_cost - *reference_cost) <=
             std::max(kSuccessTolerance * *reference_cost, kSuccessFloor);
}

CellSummary summarize(const BenchmarkCell& cell) {
  if (cell.runs.empty()) throw std::invalid_argument("summarize: a cell without runs");
  CellSummary s;
  s.runs = static_cast<int>(cell.runs.size());
  for (const BenchmarkRun& r : cell.runs) {
    if (succeeded(r, cell.reference_cost)) ++s.successes;
    s.max_points_changed_side = std::max(s.max_points_changed_side, r.points_changed_side);
    s.max_points_turned_behind =
        std::max(s.max_points_turned_behind, static_cast<int>(r.points_turned_behind.size()));
  }
  s.success_fraction = static_cast<double>(s.successes) / s.runs;
  s.median_iterations = medianOf(cell.runs, [](const BenchmarkRun& r) { return r.iterations; });
  s.median_final_cost = medianOf(cell.runs, [](const BenchmarkRun& r) { return r.final_cost; });
  s.median_cpu_seconds_per_iteration =
      medianOf(cell.runs, [](const BenchmarkRun& r) { return r.cpu_seconds_per_iteration; });
  s.median_seconds = medianOf(cell.runs, [](const BenchmarkRun& r) { return r.solve_seconds; });
  s.median_behind_camera_final =
      medianOf(cell.runs, [](const BenchmarkRun& r) { return r.behind_camera_final; });
  s.median_points_at_infinity_final =
      medianOf(cell.runs, [](const BenchmarkRun& r) { return r.points_at_infinity_final; });
  const bool scored = std::all_of(cell.runs.begin(), cell.runs.end(),
                                  [](const BenchmarkRun& r) { return r.accuracy.has_value(); });
  if (scored) {
    s.median_rotation_error_deg =
        medianOf(cell.runs, [](const BenchmarkRun& r) { return r.accuracy->rotation_error_deg; });
    s.median_centre_error_rel =
        medianOf(cell.runs, [](const BenchmarkRun& r) { return r.accuracy->centre_error_rel; });
  }
  return s;
}

std::vector<CellItem> cellItems(const BenchmarkCell& cell, const CellSummary& s,
                                Cheirality cheirality, bool accuracy) {
  const std::string points = toString(cell.points);
  const std::string mode = toString(cell.mode);
  const auto full = [](double v) { return format("%.17g", v); };
  const auto seconds = [](double v) { return format("%.3e", v); };
  const auto seconds_csv = [](double v) { return format("%.6g", v); };
  nlohmann::json costs = nlohmann::json::array();
  for (const BenchmarkRun& r : cell.runs) costs.push_back(r.final_cost);
  const std::optional<double>& reference = cell.reference_cost;
  const auto optional = [](const std::optional<double>& v, const char* fmt) {
    return v ? format(fmt, *v) : std::string("-");
  };
  const auto optional_csv = [&full](const std::optional<double>& v) {
    return v ? full(*v) : std::string();
  };
  std::vector<CellItem> items = {
      {"bal", "bal", std::filesystem::path(cell.bal).filename().string(), cell.bal, cell.bal},
      {"mode", "mode", mode, mode, mode},
      {"points", "points", points, points, points},
      {"perturb_depth", "K", format("%g", cell.perturb_depth), format("%g", cell.perturb_depth),
       cell.perturb_depth},
      {"cheirality", nullptr, "", std::nullopt, toString(cheirality)},
      {"runs", "runs", std::to_string(s.runs), std::to_string(s.runs), s.runs},
      {"successes", "success", std::to_string(s.successes) + "/" + std::to_string(s.runs),
       std::to_string(s.successes), s.successes},
      {"success_fraction", nullptr, "", full(s.success_fraction), s.success_fraction},
      {"median_iterations", "median it.", format("%g", s.median_iterations),
       format("%g", s.median_iterations), s.median_iterations},
      {"median_final_cost", "median final cost", format("%.6e", s.median_final_cost),
       full(s.median_final_cost), s.median_final_cost},
      {"reference_cost", "reference", reference ? format("%.6e", *reference) : "-",
       reference ? full(*reference) : "", orNull(reference)},
      {"median_cpu_seconds_per_iteration", "CPU s/it.", seconds(s.median_cpu_seconds_per_iteration),
       seconds_csv(s.median_cpu_seconds_per_iteration), s.median_cpu_seconds_per_iteration},
      {"median_seconds", "median s", seconds(s.median_seconds), seconds_csv(s.median_seconds),
       s.median_seconds},

      {"max_points_changed_side", nullptr, "", std::nullopt, s.max_points_changed_side},
      {"max_points_turned_behind", nullptr, "", std::nullopt, s.max_points_turned_behind},
      {"median_behind_camera_final", nullptr, "", std::nullopt, s.median_behind_camera_final},
      {"median_points_at_infinity_final", nullptr, "", std::nullopt,
       s.median_points_at_infinity_final},
      {"final_costs", nullptr, "", std::nullopt, std::move(costs)},
  };
  if (accuracy) {
    // After "median s", the table's last column so far.
    const auto at = std::find_if(items.begin(), items.end(),
                                 [](const CellItem& item) {
                                   return std::string(item.key) == "median_seconds";
                                 }) +
                    1;
    items.insert(
        at, {{"median_rotation_error_deg", "rot. err. deg",
              optional(s.median_rotation_error_deg, "%.4f"),
              optional_csv(s.median_rotation_error_deg), orNull(s.median_rotation_error_deg)},
             {"median_centre_error_rel", "centre err.", optional(s.median_centre_error_rel, "%.2e"),
              optional_csv(s.median_centre_error_rel), orNull(s.median_centre_error_rel)}});
  }
  return items;
}

int benchmarkSolveCount(int num_problems, const BenchmarkOptions& options) {
  const auto perturbed = std::count_if(options.perturb_depths.begin(), options.perturb_depths.end(),
                                       [](double k) { return k != 1.0; });
  const int per_model = 1 + static_cast<int>(perturbed) * options.seeds;
  return num_problems * static_cast<int>(options.modes.size()) *
         static_cast<int>(options.points.size()) * per_model;
}

BenchmarkResults runBenchmark(const std::vector<BenchmarkProblem>& problems,
                              const BenchmarkOptions& options,
                              const std::function<void()>& on_solve) {
  validate(options);
  for (const BenchmarkProblem& p : problems) {
    if (!p.truth_cameras.empty()) checkTruth(p.problem.cameras, p.truth_cameras, p.name);
  }
  BenchmarkResults results;
  results.options = options;
  // A run and where it ended (cameras and points; the observations are the problem's).
  struct Solved {
    BenchmarkRun run;
    double K = 1.0;
    std::vector<double> cameras;
    std::vector<Eigen::Vector4d> points;
  };
  // seed unset: the problem's own start.
  const auto solve = [&](const BenchmarkProblem& problem, PointModel points, BenchmarkMode mode,
                         double K, std::optional<std::uint32_t> seed) {
    BalProblem solution = problem.problem;
    if (seed) perturbDepth(&solution, K, *seed);
    const SolveReport r =
        solveBundleAdjustment(&solution, benchmarkSolveOptions(options, points, mode));
    if (on_solve) on_solve();
    Solved s{{}, K, std::move(solution.cameras), std::move(solution.points)};
    BenchmarkRun& run = s.run;
    static_cast<SolveReport&>(run) = r;
    run.trace.clear();
    run.trace.shrink_to_fit();
    run.seed = seed;
    if (mode == BenchmarkMode::kFull && !problem.truth_cameras.empty()) {
      run.accuracy = solvedAccuracy(s.cameras, problem.truth_cameras);
    }
    return s;
  };
  const auto solutionOf = [](const Solved& s, const BalProblem& start) {
    BalProblem solution = start;
    solution.cameras = s.cameras;
    solution.points = s.points;
    return solution;
  };
  // A failed run: the points that did not return to the reference solution.
  const auto describeFailure = [](BenchmarkRun* run, const BalProblem& solution,
                                  const BalProblem& reference,
                                  const std::optional<double>& reference_cost) {
    if (succeeded(*run, reference_cost)) return;
    const std::vector<bool> at = pointsAt(solution, reference, kReturnTolerance);
    const std::vector<double> cost = pointCosts(solution);
    const std::vector<double> reference_costs = pointCosts(reference);
    for (std::size_t j = 0; j < at.size(); ++j) {
      if (at[j]) continue;
      ++run->stray_points;
      run->final_cost_stray += cost[j];
      run->reference_cost_stray += reference_costs[j];
      run->strays.push_back({static_cast<int>(j), cost[j], reference_costs[j]});
    }
    std::stable_sort(run->strays.begin(), run->strays.end(),
                     [](const StrayPoint& a, const StrayPoint& b) {
                       return a.final_cost - a.reference_cost > b.final_cost - b.reference_cost;
                     });
    if (run->strays.size() > kMaxStrayPoints) run->strays.resize(kMaxStrayPoints);
  };

  for (const BenchmarkProblem& problem : problems) {
    for (const BenchmarkMode mode : options.modes) {
      // Every run of this problem and mode: per model its unperturbed solve, then its seeds
      // at each K other than 1 (runs[i][0] and runs[i][1 + k * seeds + s]).
      std::vector<std::vector<Solved>> runs(options.points.size());
      for (std::size_t i = 0; i < options.points.size(); ++i) {
        runs[i].push_back(solve(problem, options.points[i], mode, 1.0, std::nullopt));
      }
      for (std::size_t i = 0; i < options.points.size(); ++i) {
        for (const double K : options.perturb_depths) {
          if (K == 1.0) continue;
          for (int k = 0; k < options.seeds; ++k) {
            runs[i].push_back(solve(problem, options.points[i], mode, K,
                                    options.seed + static_cast<std::uint32_t>(k)));
          }
        }
      }
      // The reference: the best of every run that turned no observation behind (the
      // unperturbed runs first, so that they win ties).
      BenchmarkReference reference;
      reference.bal = problem.name;
      reference.mode = mode;
      const Solved* best = nullptr;
      for (const bool unperturbed : {true, false}) {
        for (std::size_t i = 0; i < options.points.size(); ++i) {
          for (const Solved& s : runs[i]) {
            const BenchmarkRun& run = s.run;
            if (run.seed.has_value() == unperturbed) continue;
            const bool better = best == nullptr ||
                                run.behind_camera_final < best->run.behind_camera_final ||
                                (run.behind_camera_final == best->run.behind_camera_final &&
                                 run.final_cost < best->run.final_cost);
            if (run.observations_turned_behind == 0 && std::isfinite(run.final_cost) && better) {
              best = &s;
              reference.points = options.points[i];
              reference.cost = run.final_cost;
              reference.perturb_depth = s.K;
              reference.seed = run.seed;
              reference.accuracy = run.accuracy;
            }
          }
        }
      }
      if (mode == BenchmarkMode::kFull && !problem.truth_cameras.empty()) {
        reference.start_accuracy = cameraAccuracy(problem.problem.cameras, problem.truth_cameras);
      }
      results.references.push_back(reference);
      const BalProblem reference_solution =
          best != nullptr ? solutionOf(*best, problem.problem) : BalProblem{};
      for (std::vector<Solved>& model_runs : runs) {
        for (Solved& s : model_runs) {
          if (best != nullptr && !succeeded(s.run, reference.cost)) {
            describeFailure(&s.run, solutionOf(s, problem.problem), reference_solution,
                            reference.cost);
          }
        }
      }

      for (std::size_t i = 0; i < options.points.size(); ++i) {
        std::size_t next = 1;
        for (const double K : options.perturb_depths) {
          BenchmarkCell cell{problem.name, options.points[i], K, mode, reference.cost, {}};
          if (K == 1.0) {
            cell.runs.push_back(std::move(runs[i][0].run));
          } else {
            for (int k = 0; k < options.seeds; ++k)
              cell.runs.push_back(std::move(runs[i][next++].run));
          }
          results.cells.push_back(std::move(cell));
        }
      }
    }
  }
  return results;
}

nlohmann::json toJson(const BenchmarkResults& results) {
  const BenchmarkOptions& o = results.options;
  nlohmann::json j;
  j["points"] = nlohmann::json::array();
  for (const PointModel p : o.points) j["points"].push_back(toString(p));
  j["perturb_depth"] = o.perturb_depths;
  j["modes"] = nlohmann::json::array();
  for (const BenchmarkMode m : o.modes) j["modes"].push_back(toString(m));
  j["max_iterations"] = o.max_iterations;
  writeTolerances(o.tolerances, &j);
  j["seeds"] = o.seeds;
  j["seed"] = o.seed;
  j["threads"] = o.threads;
  j["cheirality"] = toString(o.cheirality);
  j["structure_first"] = o.structure_first;
  j["bring_in_front"] = o.bring_in_front;
  j["repair"] = o.repair;
  j["hold_at_infinity"] = o.hold_at_infinity;
  j["keep_in_front"] = o.keep_in_front;
  j["loss"] = o.loss;
  j["loss_scale"] = o.loss_scale;
  j["return_tolerance"] = kReturnTolerance;
  j["success_tolerance"] = kSuccessTolerance;
  j["success_floor"] = kSuccessFloor;
  j["references"] = nlohmann::json::array();
  for (const BenchmarkReference& r : results.references) {
    nlohmann::json entry = {
        {"bal", r.bal},
        {"mode", toString(r.mode)},
        {"reference_points", r.points ? nlohmann::json(toString(*r.points)) : nlohmann::json()},
        {"reference_cost", orNull(r.cost)},
        {"reference_perturb_depth", r.points ? nlohmann::json(r.perturb_depth) : nlohmann::json()},
        {"reference_seed", r.seed ? nlohmann::json(*r.seed) : nlohmann::json()}};
    writeAccuracy(r.accuracy, "reference_", &entry);
    writeAccuracy(r.start_accuracy, "start_", &entry);
    j["references"].push_back(std::move(entry));
  }
  j["results"] = nlohmann::json::array();
  const bool accuracy = scored(results);
  for (const BenchmarkCell& cell : results.cells) {
    nlohmann::json entry = nlohmann::json::object();
    for (CellItem& item : cellItems(cell, summarize(cell), o.cheirality, accuracy)) {
      entry[item.key] = std::move(item.value);
    }
    j["results"].push_back(std::move(entry));
  }
  j["failed_runs"] = nlohmann::json::array();
  for (const BenchmarkCell& cell : results.cells) {
    for (const BenchmarkRun& r : cell.runs) {
      if (succeeded(r, cell.reference_cost)) continue;
      nlohmann::json strays = nlohmann::json::array();
      for (const StrayPoint& p : r.strays) {
        strays.push_back({{"point", p.point},
                          {"final_cost", p.final_cost},
                          {"reference_cost", p.reference_cost}});
      }
      // The solve's own quantities under their names (report_table.hpp), then the cell's and
      // the failure's.
      nlohmann::json failed = reportJson(r);
      failed.update({{"bal", cell.bal},
                     {"points", toString(cell.points)},
                     {"perturb_depth", cell.perturb_depth},
                     {"mode", toString(cell.mode)},
                     {"seed", r.seed ? nlohmann::json(*r.seed) : nlohmann::json()},
                     {"reference_cost", orNull(cell.reference_cost)},
                     {"stray_points", r.stray_points},
                     {"final_cost_stray", r.final_cost_stray},
                     {"reference_cost_stray", r.reference_cost_stray},
                     {"strays", std::move(strays)}});
      writeAccuracy(r.accuracy, "", &failed);
      j["failed_runs"].push_back(std::move(failed));
    }
  }
  return j;
}

void writeTable(const BenchmarkResults& results, std::ostream& out) {
  const std::vector<std::vector<std::string>> rows = tableRows(results, false);
  std::vector<std::size_t> width(rows.front().size(), 0);
  for (const auto& row : rows) {
    for (std::size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
  }
  // Names left-aligned, figures right-aligned.
  constexpr std::size_t kTextColumns = 3;
  for (const auto& row : rows) {
    std::string line;
    for (std::size_t c = 0; c < row.size(); ++c) {
      const std::string pad(width[c] - row[c].size(), ' ');
      if (c > 0) line += "  ";
      line += c < kTextColumns ? row[c] + pad : pad + row[c];
    }
    line.erase(line.find_last_not_of(' ') + 1);
    out << line << '\n';
  }
}

void writeCsv(const BenchmarkResults& results, std::ostream& out) {
  for (const auto& row : tableRows(results, true)) {
    for (std::size_t c = 0; c < row.size(); ++c) out << (c > 0 ? "," : "") << csvField(row[c]);
    out << '\n';
  }
}

}  // namespace quatfeat::bundle_adjustment
