// The convergence benchmark: its reference and success rules, the cells it fills, its
// summaries, JSON and tables; on the small synthetic problem with few iterations.
#include "bundle_adjustment/benchmark.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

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
  return {{"synthetic", makeSyntheticProblem(4, 40, 0.5, 3)}};
}

// The success rule spelled out again, independently of succeeded().
bool withinTolerance(const BenchmarkRun& run, const std::optional<double>& reference) {
  if (!reference) return false;
  return run.points_changed_side == 0 && run.final_cost >= *reference * (1.0 - 1e-3) &&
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
    // The lowest unperturbed cost among the models that kept every point on its side.
    std::optional<double> lowest;
    std::optional<PointModel> lowest_model;
    for (const BenchmarkCell& cell : results.cells) {
      if (cell.mode != reference.mode || cell.perturb_depth != 1.0) continue;
      ASSERT_EQ(cell.runs.size(), 1u);
      const BenchmarkRun& run = cell.runs.front();
      if (run.points_changed_side == 0 && (!lowest || run.final_cost < *lowest)) {
        lowest = run.final_cost;
        lowest_model = cell.points;
      }
    }
    ASSERT_TRUE(lowest.has_value()) << "the synthetic problem should have a reference";
    ASSERT_TRUE(reference.cost.has_value());
    EXPECT_EQ(*reference.cost, *lowest);
    EXPECT_EQ(reference.points, lowest_model);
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
    if (cell.perturb_depth == 1.0 && cell.points == ref.points) {
      EXPECT_EQ(s.successes, 1);
    }
    // Two runs: the median is their mean.
    if (cell.runs.size() == 2) {
      EXPECT_DOUBLE_EQ(s.median_final_cost,
                       0.5 * (cell.runs[0].final_cost + cell.runs[1].final_cost));
    }
  }

  // The two seeds start from different perturbations.
  const BenchmarkCell& perturbed = results.cells[1];
  ASSERT_EQ(perturbed.perturb_depth, 10.0);
  EXPECT_NE(perturbed.runs[0].final_cost, perturbed.runs[1].final_cost);
}

TEST(BundleAdjustmentBenchmark, JsonHasTheKeys) {
  const BenchmarkResults results = runBenchmark(syntheticProblems(), smallOptions());
  const nlohmann::json j = toJson(results);
  for (const char* key : {"max_iterations", "seeds", "seed", "threads", "cheirality",
                          "success_tolerance", "points", "perturb_depth", "modes", "references",
                          "results"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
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
  }
  ASSERT_EQ(j["results"].size(), results.cells.size());
  for (const auto& cell : j["results"]) {
    for (const char* key :
         {"bal", "points", "perturb_depth", "mode", "runs", "success_fraction",
          "median_iterations", "median_final_cost", "reference_cost",
          "median_cpu_seconds_per_iteration", "successes", "max_points_changed_side",
          "median_behind_camera_final", "median_points_at_infinity_final", "final_costs",
          "cheirality"}) {
      EXPECT_TRUE(cell.contains(key)) << key;
    }
    EXPECT_EQ(cell["final_costs"].size(), cell["runs"].get<std::size_t>());
    EXPECT_EQ(cell["runs"], cell["perturb_depth"] == 1.0 ? 1 : 2);
  }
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
  run.points_changed_side = 1;  // the right cost with a point on the wrong side
  EXPECT_FALSE(succeeded(run, reference));
  run.points_changed_side = 0;
  EXPECT_FALSE(succeeded(run, std::nullopt));  // no reference: no success
}

TEST(BundleAdjustmentBenchmark, SummaryOfHandMadeRuns) {
  BenchmarkCell cell;
  cell.reference_cost = 10.0;
  const auto run = [](double cost, int iterations, int changed, int behind, int infinity) {
    BenchmarkRun r;
    r.final_cost = cost;
    r.iterations = iterations;
    r.cpu_seconds_per_iteration = 0.01 * iterations;
    r.points_changed_side = changed;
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
  EXPECT_EQ(s.max_points_changed_side, 3);
  EXPECT_DOUBLE_EQ(s.median_behind_camera_final, 0.5);
  EXPECT_DOUBLE_EQ(s.median_points_at_infinity_final, 0.5);

  cell.runs.pop_back();  // odd count: the middle value
  EXPECT_DOUBLE_EQ(summarize(cell).median_iterations, 5.0);
  cell.runs.clear();
  EXPECT_THROW(summarize(cell), std::invalid_argument);
}

TEST(BundleAdjustmentBenchmark, TableAndCsvHaveARowPerCell) {
  BenchmarkResults results;
  results.references.push_back({"dir/a.txt", BenchmarkMode::kFull, std::nullopt, std::nullopt});
  BenchmarkCell cell;
  cell.bal = "dir/a.txt";
  cell.runs = {BenchmarkRun{}};
  results.cells = {cell, cell};
  std::ostringstream table;
  writeTable(results, table);
  const std::string text = table.str();
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 3);
  EXPECT_EQ(text.find("dir/"), std::string::npos);  // the file name only
  EXPECT_NE(text.find("a.txt  full  quaternion"), std::string::npos);
  std::ostringstream csv;
  writeCsv(results, csv);
  EXPECT_EQ(csv.str().substr(0, csv.str().find('\n')),
            "bal,mode,points,perturb_depth,runs,successes,success_fraction,median_iterations,"
            "median_final_cost,reference_cost,median_cpu_seconds_per_iteration");
  EXPECT_NE(csv.str().find("\ndir/a.txt,full,quaternion,1,1,0,0,"), std::string::npos);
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
  for (const std::string& name : benchmarkModeNames()) {
    EXPECT_EQ(toString(parseBenchmarkMode(name)), name);
  }
  EXPECT_THROW(parseBenchmarkMode("bogus"), std::invalid_argument);
}

}  // namespace
}  // namespace quatfeat::bundle_adjustment
