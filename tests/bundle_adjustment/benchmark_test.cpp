// The convergence benchmark: its reference and success rules, the cells it fills, its
// summaries, JSON and tables; on the small synthetic problem with few iterations.
#include "bundle_adjustment/benchmark.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bundle_adjustment/stress_problem.hpp"

namespace quatfeat::bundle_adjustment {
namespace {

BenchmarkOptions smallOptions() {
  BenchmarkOptions o;
  o.points = {PointModel::kCartesian, PointModel::kQuaternion};
  o.perturb_depths = {1.0, 10.0};
  o.seeds = 2;
  o.seed = 7;
  o.max_iterations = 15;
  o.threads = 1;
  return o;
}

std::vector<BenchmarkProblem> syntheticProblems() {
  return {{"synthetic", makeSyntheticProblem(4, 40, 0.5, 3), {}}};
}

// The success rule spelled out again, independently of succeeded().
bool withinTolerance(const BenchmarkRun& run, const std::optional<double>& reference) {
  if (!reference) return false;
  return run.observations_turned_behind == 0 && run.final_cost >= *reference * (1.0 - 1e-3) &&
         run.final_cost <= *reference * (1.0 + 1e-3);
}

TEST(BundleAdjustmentBenchmark, SyntheticCellsReferencesAndSuccesses) {
  const BenchmarkOptions options = smallOptions();
  int solves = 0;
  const BenchmarkResults results =
      runBenchmark(syntheticProblems(), options, [&solves] { ++solves; });
  // Per mode and model: one unperturbed solve, then 2 seeds at K = 10.
  EXPECT_EQ(solves, 2 * 2 * (1 + 2));
  EXPECT_EQ(solves, benchmarkSolveCount(1, options));
  ASSERT_EQ(results.cells.size(), 2u * 2u * 2u);
  ASSERT_EQ(results.references.size(), 2u);

  for (const BenchmarkReference& reference : results.references) {
    SCOPED_TRACE(toString(reference.mode));
    EXPECT_EQ(reference.bal, "synthetic");
    // Among all runs (every model, K and seed) that turned no observation behind: the fewest
    // observations behind their camera at the end, then the lowest cost; the unperturbed
    // runs first, so that they win ties.
    std::optional<double> lowest;
    std::optional<PointModel> lowest_model;
    double lowest_K = 0.0;
    std::optional<std::uint32_t> lowest_seed;
    int fewest_behind = 0;
    for (const bool unperturbed : {true, false}) {
      for (const BenchmarkCell& cell : results.cells) {
        if (cell.mode != reference.mode || (cell.perturb_depth == 1.0) != unperturbed) continue;
        ASSERT_EQ(cell.runs.size(), unperturbed ? 1u : 2u);
        for (const BenchmarkRun& run : cell.runs) {
          if (run.observations_turned_behind != 0) continue;
          if (!lowest || run.behind_camera_final < fewest_behind ||
              (run.behind_camera_final == fewest_behind && run.final_cost < *lowest)) {
            lowest = run.final_cost;
            lowest_model = cell.points;
            lowest_K = cell.perturb_depth;
            lowest_seed = run.seed;
            fewest_behind = run.behind_camera_final;
          }
        }
      }
    }
    ASSERT_TRUE(lowest.has_value()) << "the synthetic problem should have a reference";
    ASSERT_TRUE(reference.cost.has_value());
    EXPECT_EQ(*reference.cost, *lowest);
    EXPECT_EQ(reference.points, lowest_model);
    EXPECT_EQ(reference.perturb_depth, lowest_K);
    EXPECT_EQ(reference.seed, lowest_seed);
  }

  for (const BenchmarkCell& cell : results.cells) {
    SCOPED_TRACE(std::string(toString(cell.mode)) + " " + toString(cell.points) + " K " +
                 std::to_string(cell.perturb_depth));
    const auto& ref = results.references[cell.mode == BenchmarkMode::kFull ? 0 : 1];
    EXPECT_EQ(cell.reference_cost, ref.cost);
    EXPECT_EQ(cell.runs.size(), cell.perturb_depth == 1.0 ? 1u : 2u);
    const CellSummary s = summarize(cell);
    EXPECT_GE(s.success_fraction, 0.0);
    EXPECT_LE(s.success_fraction, 1.0);
    int successes = 0;
    for (const BenchmarkRun& run : cell.runs) {
      EXPECT_TRUE(std::isfinite(run.final_cost));
      EXPECT_LE(run.iterations, options.max_iterations);
      successes += withinTolerance(run, cell.reference_cost) ? 1 : 0;
    }
    EXPECT_EQ(s.successes, successes);
    EXPECT_DOUBLE_EQ(s.success_fraction, static_cast<double>(successes) / s.runs);
    // The reference's own run is a success.
    if (cell.perturb_depth == ref.perturb_depth && cell.points == ref.points) {
      EXPECT_GE(s.successes, 1);
    }
    // Two runs: the median is their mean.
    if (cell.runs.size() == 2) {
      EXPECT_DOUBLE_EQ(s.median_final_cost,
                       0.5 * (cell.runs[0].final_cost + cell.runs[1].final_cost));
    }
  }

  // The two seeds start from different perturbations: without the structure-first pass
  // (which re-triangulates both to the same start here) they end apart.
  BenchmarkOptions unrepaired = options;
  unrepaired.structure_first = false;
  const BenchmarkCell perturbed = runBenchmark(syntheticProblems(), unrepaired).cells[1];
  ASSERT_EQ(perturbed.perturb_depth, 10.0);
  EXPECT_NE(perturbed.runs[0].final_cost, perturbed.runs[1].final_cost);
}

TEST(BundleAdjustmentBenchmark, JsonHasTheKeys) {
  const BenchmarkResults results = runBenchmark(syntheticProblems(), smallOptions());
  const nlohmann::json j = toJson(results);
  for (const char* key : {"max_iterations", "seeds", "seed", "threads", "cheirality",
                          "structure_first", "hold_at_infinity", "success_tolerance", "points",
                          "perturb_depth", "modes", "references", "results"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  // The solver's switches, as booleans, at their defaults.
  EXPECT_EQ(j["structure_first"], true);
  EXPECT_EQ(j["hold_at_infinity"], true);
  EXPECT_EQ(j["max_iterations"], 15);
  EXPECT_EQ(j["seeds"], 2);
  EXPECT_EQ(j["seed"], 7);
  EXPECT_EQ(j["cheirality"], "enforce");
  EXPECT_EQ(j["success_tolerance"], kSuccessTolerance);
  ASSERT_EQ(j["references"].size(), 2u);
  for (const auto& r : j["references"]) {
    EXPECT_EQ(r["bal"], "synthetic");
    EXPECT_TRUE(r["reference_points"] == "cartesian" || r["reference_points"] == "quaternion");
    EXPECT_TRUE(r["reference_cost"].is_number());
    EXPECT_TRUE(r["reference_perturb_depth"].is_number());
    EXPECT_TRUE(r["reference_seed"].is_null() || r["reference_seed"].is_number_unsigned());
  }
  ASSERT_EQ(j["results"].size(), results.cells.size());
  for (const auto& cell : j["results"]) {
    for (const char* key :
         {"bal", "points", "perturb_depth", "mode", "runs", "success_fraction", "median_iterations",
          "median_final_cost", "reference_cost", "median_cpu_seconds_per_iteration", "successes",
          "max_points_changed_side", "median_behind_camera_final",
          "median_points_at_infinity_final", "final_costs", "cheirality", "median_seconds"}) {
      EXPECT_TRUE(cell.contains(key)) << key;
    }
    EXPECT_EQ(cell["final_costs"].size(), cell["runs"].get<std::size_t>());
    EXPECT_EQ(cell["runs"], cell["perturb_depth"] == 1.0 ? 1 : 2);
    // The solver's switches stay top-level only.
    EXPECT_FALSE(cell.contains("structure_first"));
    EXPECT_FALSE(cell.contains("hold_at_infinity"));
  }
  // median_seconds: the median of the solves' wall-clock times, each measured (> 0).
  for (std::size_t i = 0; i < results.cells.size(); ++i) {
    const BenchmarkCell& cell = results.cells[i];
    std::vector<double> seconds;
    for (const BenchmarkRun& run : cell.runs) {
      EXPECT_GT(run.solve_seconds, 0.0);
      seconds.push_back(run.solve_seconds);
    }
    const double expected = seconds.size() == 1 ? seconds[0] : 0.5 * (seconds[0] + seconds[1]);
    ASSERT_TRUE(j["results"][i]["median_seconds"].is_number());
    EXPECT_DOUBLE_EQ(j["results"][i]["median_seconds"].get<double>(), expected);
    EXPECT_DOUBLE_EQ(summarize(cell).median_seconds, expected);
  }
}

// Every solve gets the benchmark's solver options; structure mode fixes the cameras.
TEST(BundleAdjustmentBenchmark, SolveOptionsCarryTheSwitches) {
  BenchmarkOptions options = smallOptions();
  for (const bool structure_first : {true, false}) {
    for (const bool hold_at_infinity : {true, false}) {
      options.structure_first = structure_first;
      options.hold_at_infinity = hold_at_infinity;
      options.keep_in_front = !hold_at_infinity;
      options.bring_in_front = hold_at_infinity;
      options.loss = hold_at_infinity ? "cauchy" : "none";
      options.loss_scale = hold_at_infinity ? 2.0 : 1.0;
      options.cheirality = structure_first ? Cheirality::kEnforce : Cheirality::kIgnore;
      for (const BenchmarkMode mode : {BenchmarkMode::kFull, BenchmarkMode::kStructure}) {
        const SolveOptions o = benchmarkSolveOptions(options, PointModel::kSphere, mode);
        EXPECT_EQ(o.structure_first, structure_first);
        EXPECT_EQ(o.hold_at_infinity, hold_at_infinity);
        EXPECT_EQ(o.keep_in_front, !hold_at_infinity);
        EXPECT_EQ(o.bring_in_front, hold_at_infinity);
        EXPECT_EQ(o.loss, options.loss);
        EXPECT_EQ(o.loss_scale, options.loss_scale);
        EXPECT_EQ(o.cheirality, options.cheirality);
        EXPECT_EQ(o.points, PointModel::kSphere);
        EXPECT_EQ(o.max_iterations, options.max_iterations);
        EXPECT_EQ(o.threads, options.threads);
        EXPECT_EQ(o.fix_cameras, mode == BenchmarkMode::kStructure);
        if (mode == BenchmarkMode::kStructure) {
          EXPECT_EQ(o.structure_solver, StructureSolver::kJoint);
        }
      }
    }
  }
}

// The structure-first pass re-triangulates the perturbed points before the solve: with it
// every perturbed cell of the synthetic problem ends far lower than without it, and the
// JSON says which was used.
TEST(BundleAdjustmentBenchmark, StructureFirstReachesTheSolver) {
  BenchmarkOptions options = smallOptions();
  const BenchmarkResults on = runBenchmark(syntheticProblems(), options);
  options.structure_first = false;
  const BenchmarkResults off = runBenchmark(syntheticProblems(), options);
  EXPECT_EQ(toJson(on)["structure_first"], true);
  EXPECT_EQ(toJson(off)["structure_first"], false);
  ASSERT_EQ(on.cells.size(), off.cells.size());
  int perturbed = 0;
  for (std::size_t i = 0; i < on.cells.size(); ++i) {
    const BenchmarkCell& a = on.cells[i];
    const BenchmarkCell& b = off.cells[i];
    SCOPED_TRACE(std::string(toString(a.mode)) + " " + toString(a.points) + " K " +
                 std::to_string(a.perturb_depth));
    ASSERT_EQ(a.points, b.points);
    ASSERT_EQ(a.mode, b.mode);
    ASSERT_EQ(a.perturb_depth, b.perturb_depth);
    if (a.perturb_depth == 1.0) continue;
    ++perturbed;
    // Seeds from K = 10 start orders of magnitude above the optimum; the triangulated
    // start is close to it: the pass changes where Ceres starts, seed by seed.
    ASSERT_EQ(a.runs.size(), b.runs.size());
    for (std::size_t k = 0; k < a.runs.size(); ++k) {
      EXPECT_TRUE(a.runs[k].structure_first);
      EXPECT_FALSE(b.runs[k].structure_first);
      EXPECT_LT(10.0 * a.runs[k].initial_cost, b.runs[k].initial_cost) << "seed " << k;
    }
    // And the solves from there end no higher. (Not by a fixed factor: since steps stop short
    // of principal planes, some solves without the pass reach the optimum too,
    // docs/cheirality.md section 7.)
    EXPECT_LE(summarize(a).median_final_cost, summarize(b).median_final_cost);
  }
  EXPECT_EQ(perturbed, 4);
}

// With the structure-first pass off, quaternion points pushed outward by the K = 10
// perturbations reach infinity; holding them there or not changes where the solves end.
TEST(BundleAdjustmentBenchmark, HoldAtInfinityReachesTheSolver) {
  BenchmarkOptions options = smallOptions();
  options.points = {PointModel::kQuaternion};
  options.perturb_depths = {10.0};
  options.structure_first = false;
  const BenchmarkResults held = runBenchmark(syntheticProblems(), options);
  options.hold_at_infinity = false;
  const BenchmarkResults unheld = runBenchmark(syntheticProblems(), options);
  EXPECT_EQ(toJson(held)["hold_at_infinity"], true);
  EXPECT_EQ(toJson(unheld)["hold_at_infinity"], false);
  ASSERT_EQ(held.cells.size(), unheld.cells.size());
  int differing = 0;
  for (std::size_t i = 0; i < held.cells.size(); ++i) {
    ASSERT_EQ(held.cells[i].runs.size(), unheld.cells[i].runs.size());
    for (std::size_t r = 0; r < held.cells[i].runs.size(); ++r) {
      differing += held.cells[i].runs[r].final_cost != unheld.cells[i].runs[r].final_cost;
    }
  }
  EXPECT_GT(differing, 0);
}

TEST(BundleAdjustmentBenchmark, ReferenceWithoutUnperturbedCells) {
  BenchmarkOptions options = smallOptions();
  options.perturb_depths = {10.0};
  options.seeds = 1;
  options.modes = {BenchmarkMode::kStructure};
  int solves = 0;
  const BenchmarkResults results =
      runBenchmark(syntheticProblems(), options, [&solves] { ++solves; });
  // The unperturbed solves still run, for the reference, but make no cell.
  EXPECT_EQ(solves, 2 * 2);
  ASSERT_EQ(results.references.size(), 1u);
  EXPECT_TRUE(results.references[0].cost.has_value());
  ASSERT_EQ(results.cells.size(), 2u);
  for (const BenchmarkCell& cell : results.cells) {
    EXPECT_EQ(cell.perturb_depth, 10.0);
    EXPECT_EQ(cell.reference_cost, results.references[0].cost);
  }
}

TEST(BundleAdjustmentBenchmark, SuccessRule) {
  BenchmarkRun run;
  const std::optional<double> reference = 100.0;
  run.final_cost = 100.0;
  EXPECT_TRUE(succeeded(run, reference));
  run.final_cost = 100.09;  // within 1e-3
  EXPECT_TRUE(succeeded(run, reference));
  run.final_cost = 99.91;
  EXPECT_TRUE(succeeded(run, reference));
  run.final_cost = 100.11;  // outside
  EXPECT_FALSE(succeeded(run, reference));
  run.final_cost = 99.89;  // below the reference counts as elsewhere too
  EXPECT_FALSE(succeeded(run, reference));
  run.final_cost = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(succeeded(run, reference));
  run.final_cost = 100.0;
  run.observations_turned_behind = 1;  // the right cost with a point behind a camera
  EXPECT_FALSE(succeeded(run, reference));
  run.observations_turned_behind = 0;
  run.points_changed_side = 2;  // observations that started behind and came in front
  EXPECT_TRUE(succeeded(run, reference));
  EXPECT_FALSE(succeeded(run, std::nullopt));  // no reference: no success
  // An exactly fitted problem: costs at rounding level agree whatever their ratio.
  const std::optional<double> zero = 2e-20;
  run.final_cost = 1e-16;
  EXPECT_TRUE(succeeded(run, zero));
  run.final_cost = 2e-8;
  EXPECT_FALSE(succeeded(run, zero));
}

TEST(BundleAdjustmentBenchmark, SummaryOfHandMadeRuns) {
  BenchmarkCell cell;
  cell.reference_cost = 10.0;
  const auto run = [](double cost, int iterations, int changed, int behind, int infinity) {
    BenchmarkRun r;
    r.final_cost = cost;
    r.iterations = iterations;
    r.cpu_seconds_per_iteration = 0.01 * iterations;
    r.solve_seconds = 0.1 * iterations + 0.5;
    r.points_changed_side = changed;
    r.observations_turned_behind = changed;
    r.points_turned_behind.assign(static_cast<std::size_t>(changed), 0);
    r.behind_camera_final = behind;
    r.points_at_infinity_final = infinity;
    return r;
  };
  cell.runs = {run(10.0, 4, 0, 0, 1), run(30.0, 9, 0, 2, 0), run(10.001, 5, 3, 1, 0),
               run(10.005, 20, 0, 0, 3)};
  const CellSummary s = summarize(cell);
  EXPECT_EQ(s.runs, 4);
  EXPECT_EQ(s.successes, 2);  // the first and the last
  EXPECT_DOUBLE_EQ(s.success_fraction, 0.5);
  EXPECT_DOUBLE_EQ(s.median_iterations, 7.0);
  EXPECT_DOUBLE_EQ(s.median_final_cost, 0.5 * (10.001 + 10.005));
  EXPECT_DOUBLE_EQ(s.median_cpu_seconds_per_iteration, 0.07);
  EXPECT_DOUBLE_EQ(s.median_seconds, 0.5 * (1.0 + 1.4));  // of 0.9, 1.0, 1.4, 2.5
  EXPECT_EQ(s.max_points_changed_side, 3);
  EXPECT_EQ(s.max_points_turned_behind, 3);
  EXPECT_DOUBLE_EQ(s.median_behind_camera_final, 0.5);
  EXPECT_DOUBLE_EQ(s.median_points_at_infinity_final, 0.5);

  cell.runs.pop_back();  // odd count: the middle value
  EXPECT_DOUBLE_EQ(summarize(cell).median_iterations, 5.0);
  cell.runs.clear();
  EXPECT_THROW(summarize(cell), std::invalid_argument);
}

TEST(BundleAdjustmentBenchmark, TableAndCsvHaveARowPerCell) {
  BenchmarkResults results;
  BenchmarkReference reference;
  reference.bal = "dir/a.txt";
  results.references.push_back(reference);
  BenchmarkCell cell;
  cell.bal = "dir/a.txt";
  BenchmarkRun run;
  run.cpu_seconds_per_iteration = 0.25;
  run.solve_seconds = 1.5;
  cell.runs = {run};
  results.cells = {cell, cell};
  std::ostringstream table;
  writeTable(results, table);
  const std::string text = table.str();
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 3);
  EXPECT_EQ(text.find("dir/"), std::string::npos);  // the file name only
  EXPECT_NE(text.find("a.txt  full  quaternion"), std::string::npos);
  // "median s" is the last column, after "CPU s/it.", each right-aligned.
  const std::string header = text.substr(0, text.find('\n'));
  EXPECT_NE(header.find("CPU s/it.   median s"), std::string::npos) << header;
  EXPECT_EQ(header.size() - header.rfind("median s"), std::string("median s").size());
  EXPECT_NE(text.find("  2.500e-01  1.500e+00\n"), std::string::npos) << text;
  std::ostringstream csv;
  writeCsv(results, csv);
  EXPECT_EQ(csv.str().substr(0, csv.str().find('\n')),
            "bal,mode,points,perturb_depth,runs,successes,success_fraction,median_iterations,"
            "median_final_cost,reference_cost,median_cpu_seconds_per_iteration,median_seconds");
  EXPECT_NE(csv.str().find("\ndir/a.txt,full,quaternion,1,1,0,0,"), std::string::npos);
  EXPECT_NE(csv.str().find(",,0.25,1.5\n"), std::string::npos) << csv.str();
}

// The CSV's header is the keys of the cell items that have a CSV value, each of them a key
// of the cell's JSON entry with the same value (numbers read back from the CSV), and the text
// table's header is the labels of the items that have one: the three are one table.
TEST(BundleAdjustmentBenchmark, TextCsvAndJsonCarryTheCellItemsNames) {
  BenchmarkResults results;
  BenchmarkCell cell;
  cell.bal = "dir/b,c.txt";  // quoted in the CSV
  cell.perturb_depth = 100.0;
  cell.reference_cost = 2.0;
  BenchmarkRun run;
  run.final_cost = 2.0 + 1e-12;
  run.iterations = 7;
  run.cpu_seconds_per_iteration = 0.125;
  run.solve_seconds = 0.5;
  cell.runs = {run, run};
  results.cells = {cell};
  const std::vector<CellItem> items = cellItems(cell, summarize(cell), Cheirality::kEnforce);
  const nlohmann::json entry = toJson(results).at("results").at(0);
  EXPECT_EQ(entry.size(), items.size());
  std::string csv_header, text_labels;
  std::vector<std::string> csv_values;
  for (const CellItem& item : items) {
    ASSERT_TRUE(entry.contains(item.key)) << item.key;
    EXPECT_EQ(entry.at(item.key), item.value) << item.key;
    if (item.csv) {
      csv_header += (csv_header.empty() ? "" : ",") + std::string(item.key);
      csv_values.push_back(*item.csv);
      if (item.value.is_number()) {
        EXPECT_DOUBLE_EQ(std::stod(*item.csv), item.value.get<double>()) << item.key;
      } else if (item.value.is_string()) {
        EXPECT_EQ(*item.csv, item.value.get<std::string>()) << item.key;
      }
    }
    if (item.label != nullptr) text_labels += std::string(item.label) + " ";
  }
  std::ostringstream csv;
  writeCsv(results, csv);
  EXPECT_EQ(csv.str().substr(0, csv.str().find('\n')), csv_header);
  EXPECT_NE(csv.str().find("\n\"dir/b,c.txt\",full,quaternion,100,2,2,1,7,"), std::string::npos)
      << csv.str();
  std::ostringstream table;
  writeTable(results, table);
  std::istringstream header(table.str().substr(0, table.str().find('\n')));
  std::string word, words;
  while (header >> word) words += word + " ";
  EXPECT_EQ(words, text_labels);
}

TEST(BundleAdjustmentBenchmark, RejectsBadOptions) {
  EXPECT_NO_THROW(validate(BenchmarkOptions{}));
  BenchmarkOptions o;
  o.points = {PointModel::kSphere, PointModel::kSphere};
  EXPECT_THROW(validate(o), std::invalid_argument);
  o = BenchmarkOptions{};
  o.perturb_depths = {1.0, -1.0};
  EXPECT_THROW(validate(o), std::invalid_argument);
  o.perturb_depths = {std::numeric_limits<double>::infinity()};
  EXPECT_THROW(validate(o), std::invalid_argument);
  o = BenchmarkOptions{};
  o.modes.clear();
  EXPECT_THROW(validate(o), std::invalid_argument);
  o = BenchmarkOptions{};
  o.seeds = 0;
  EXPECT_THROW(runBenchmark({}, o), std::invalid_argument);
  o = BenchmarkOptions{};
  o.loss = "bogus";
  EXPECT_THROW(validate(o), std::invalid_argument);
  o.loss = "huber";
  o.loss_scale = 0.0;
  EXPECT_THROW(validate(o), std::invalid_argument);
  o.loss_scale = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(validate(o), std::invalid_argument);
  o.loss_scale = 2.0;
  EXPECT_NO_THROW(validate(o));
  for (const std::string& name : benchmarkModeNames()) {
    EXPECT_EQ(toString(parseBenchmarkMode(name)), name);
  }
  EXPECT_THROW(parseBenchmarkMode("bogus"), std::invalid_argument);
}

TEST(BundleAdjustmentBenchmark, JsonListsEveryFailedRun) {
  BenchmarkResults results;
  results.options.points = {PointModel::kQuaternion};
  BenchmarkCell cell;
  cell.bal = "scene.txt";
  cell.points = PointModel::kQuaternion;
  cell.perturb_depth = 100.0;
  cell.reference_cost = 10.0;
  BenchmarkRun good;
  good.seed = 3;
  good.final_cost = 10.0;
  BenchmarkRun behind = good;
  behind.seed = 4;
  behind.observations_turned_behind = 2;
  behind.points_turned_behind = {17};
  behind.final_cost_turned_behind = 0.5;
  BenchmarkRun high = good;
  high.seed = 5;
  high.final_cost = 12.0;
  high.stray_points = 1;
  high.final_cost_stray = 2.5;
  high.reference_cost_stray = 0.5;
  high.strays = {{42, 2.5, 0.5}};
  cell.runs = {good, behind, high};
  results.cells = {cell};
  const nlohmann::json j = toJson(results);
  ASSERT_TRUE(j.contains("failed_runs"));
  ASSERT_EQ(j["failed_runs"].size(), 2u);
  const nlohmann::json& a = j["failed_runs"][0];
  EXPECT_EQ(a["bal"], "scene.txt");
  EXPECT_EQ(a["points"], "quaternion");
  EXPECT_EQ(a["mode"], "full");
  EXPECT_EQ(a["perturb_depth"], 100.0);
  EXPECT_EQ(a["seed"], 4);
  EXPECT_EQ(a["observations_turned_behind"], 2);
  EXPECT_EQ(a["points_turned_behind"], nlohmann::json::array({17}));
  EXPECT_EQ(a["final_cost_turned_behind"], 0.5);
  const nlohmann::json& b = j["failed_runs"][1];
  EXPECT_EQ(b["seed"], 5);
  EXPECT_EQ(b["final_cost"], 12.0);
  EXPECT_EQ(b["reference_cost"], 10.0);
  EXPECT_EQ(b["stray_points"], 1);
  EXPECT_EQ(b["final_cost_stray"], 2.5);
  ASSERT_EQ(b["strays"].size(), 1u);
  EXPECT_EQ(b["strays"][0]["point"], 42);
  EXPECT_EQ(b["strays"][0]["reference_cost"], 0.5);
}

TEST(BundleAdjustmentBenchmark, FailedRunsNameTheirStrayPoints) {
  // A budget of one iteration from depths x10 without the structure-first pass cannot reach
  // the reference: each such run is listed with the points that did not return.
  BenchmarkOptions o = smallOptions();
  o.points = {PointModel::kQuaternion};
  o.modes = {BenchmarkMode::kStructure};
  o.structure_first = false;
  o.max_iterations = 1;
  const BenchmarkResults results = runBenchmark(syntheticProblems(), o);
  const nlohmann::json j = toJson(results);
  int failed = 0;
  for (const BenchmarkCell& cell : results.cells) {
    for (const BenchmarkRun& run : cell.runs) {
      if (succeeded(run, cell.reference_cost)) continue;
      ++failed;
      EXPECT_TRUE(run.seed.has_value());
      EXPECT_GT(run.stray_points, 0);
      EXPECT_FALSE(run.strays.empty());
      EXPECT_LE(run.strays.size(), kMaxStrayPoints);
      EXPECT_GT(run.final_cost_stray, run.reference_cost_stray);
    }
  }
  EXPECT_GT(failed, 0);
  EXPECT_EQ(j["failed_runs"].size(), static_cast<std::size_t>(failed));
}

// With the true cameras, every full-BA run is scored against them (and the reference and the
// start beside it); structure-only runs keep the start's cameras and are not scored.
TEST(BundleAdjustmentBenchmark, ScoresFullRunsAgainstTheTrueCameras) {
  StressOptions stress;
  stress.cameras = 10;
  stress.points = 300;
  stress.seed = 21;
  const StressProblem generated = makeStressProblem(stress);
  BenchmarkOptions o = smallOptions();
  o.points = {PointModel::kQuaternion};
  o.loss = "huber";
  o.loss_scale = 2.0;
  const BenchmarkResults results =
      runBenchmark({{"generated", generated.start, generated.truth.cameras}}, o);
  ASSERT_EQ(results.references.size(), 2u);
  const BenchmarkReference& full = results.references[0];
  ASSERT_EQ(full.mode, BenchmarkMode::kFull);
  ASSERT_TRUE(full.accuracy && full.start_accuracy);
  const CameraAccuracy start = cameraAccuracy(generated.start.cameras, generated.truth.cameras);
  EXPECT_EQ(full.start_accuracy->rotation_error_deg, start.rotation_error_deg);
  EXPECT_GT(start.rotation_error_deg, 0.1);  // the generator's start: 0.3-0.5 deg off
  // The solve brings the cameras nearer the truth than they start.
  EXPECT_LT(full.accuracy->rotation_error_deg, 0.5 * start.rotation_error_deg);
  EXPECT_LT(full.accuracy->centre_error_rel, start.centre_error_rel);
  EXPECT_FALSE(results.references[1].accuracy || results.references[1].start_accuracy);
  const nlohmann::json j = toJson(results);
  for (const BenchmarkCell& cell : results.cells) {
    SCOPED_TRACE(toString(cell.mode));
    const CellSummary summary = summarize(cell);
    for (const BenchmarkRun& run : cell.runs) {
      EXPECT_EQ(run.accuracy.has_value(), cell.mode == BenchmarkMode::kFull);
    }
    EXPECT_EQ(summary.median_rotation_error_deg.has_value(), cell.mode == BenchmarkMode::kFull);
    EXPECT_EQ(summary.median_centre_error_rel.has_value(), cell.mode == BenchmarkMode::kFull);
  }
  for (const auto& cell : j["results"]) {
    EXPECT_EQ(cell["median_rotation_error_deg"].is_number(), cell["mode"] == "full");
    EXPECT_EQ(cell["median_centre_error_rel"].is_number(), cell["mode"] == "full");
  }
  EXPECT_EQ(j["references"][0]["reference_rotation_error_deg"], full.accuracy->rotation_error_deg);
  EXPECT_EQ(j["references"][0]["start_centre_error_rel"], start.centre_error_rel);
  EXPECT_TRUE(j["references"][1]["reference_rotation_error_deg"].is_null());
  // The text table and the CSV carry the two columns; structure rows show "-" / empty.
  std::ostringstream table, csv;
  writeTable(results, table);
  writeCsv(results, csv);
  EXPECT_NE(table.str().find("median s  rot. err. deg  centre err.\n"), std::string::npos)
      << table.str();
  EXPECT_NE(csv.str().find(",median_seconds,median_rotation_error_deg,median_centre_error_rel\n"),
            std::string::npos)
      << csv.str();
  EXPECT_NE(csv.str().find(",,\n"), std::string::npos) << csv.str();  // a structure row
  // Without the truth nothing is scored, and neither the table nor the JSON has the columns.
  const BenchmarkResults unscored = runBenchmark({{"generated", generated.start, {}}}, o);
  for (const BenchmarkCell& cell : unscored.cells) {
    EXPECT_FALSE(summarize(cell).median_rotation_error_deg.has_value());
  }
  EXPECT_FALSE(unscored.references[0].accuracy.has_value());
  std::ostringstream plain;
  writeTable(unscored, plain);
  EXPECT_EQ(plain.str().find("rot. err."), std::string::npos);
  EXPECT_FALSE(toJson(unscored)["results"][0].contains("median_rotation_error_deg"));
}

TEST(BundleAdjustmentBenchmark, RefusesTrueCamerasThatDoNotFit) {
  const BalProblem problem = makeSyntheticProblem(4, 40, 0.5, 3);
  std::vector<double> fewer(problem.cameras.begin(), problem.cameras.end() - kBalCameraSize);
  try {
    runBenchmark({{"p", problem, fewer}}, smallOptions());
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("p: the truth has 3 cameras, the problem 4"),
              std::string::npos)
        << e.what();
  }
  std::vector<double> unfocused = problem.cameras;
  unfocused[6] = 0.0;
  EXPECT_THROW(runBenchmark({{"p", problem, unfocused}}, smallOptions()), std::invalid_argument);
}

}  // namespace
}  // namespace quatfeat::bundle_adjustment
