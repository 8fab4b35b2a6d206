// The convergence benchmark of quatfeat-ba-benchmark: every BAL problem solved with every
// point parameterization, from its own start and from seeded depth perturbations, in full
// bundle adjustment and structure only, each run judged against the best unperturbed
// solution that keeps every point on its side of the camera.
#pragma once

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bundle_adjustment/bal_problem.hpp"
#include "bundle_adjustment/bundle_adjuster.hpp"
#include "bundle_adjustment/camera_accuracy.hpp"

namespace quatfeat::bundle_adjustment {

/// full: cameras and points free; structure: cameras fixed, one joint solve over the points
/// (StructureSolver::kJoint, so the shared trust region is what is measured).
enum class BenchmarkMode { kFull, kStructure };

/// "full", "structure"; parseBenchmarkMode throws std::invalid_argument.
const char* toString(BenchmarkMode mode);
BenchmarkMode parseBenchmarkMode(const std::string& name);
/// The names of every BenchmarkMode, in enum order.
const std::vector<std::string>& benchmarkModeNames();

/// A run succeeds when its final cost is within this fraction of the reference cost...
inline constexpr double kSuccessTolerance = 1e-3;
/// ...or within this absolute cost (px^2, 0.5 sum |r|^2) of it: below it a problem is
/// fitted exactly (an under-determined one such as dubrovnik-3-7 in full BA ends anywhere
/// from 1e-20 to 1e-16, rounding), and a relative test of two zeros means nothing.
inline constexpr double kSuccessFloor = 1e-8;

/// A problem to benchmark; `name` labels it in the results (the path it was read from).
/// `truth_cameras`, when not empty, are the problem's true cameras (BAL blocks, as many as
/// the problem's: a generated problem's --truth file); every full-BA run is then scored
/// against them (cameraAccuracy).
struct BenchmarkProblem {
  std::string name;
  BalProblem problem;
  std::vector<double> truth_cameras;
};

struct BenchmarkOptions {
  std::vector<PointModel> points = {PointModel::kCartesian, PointModel::kInverseDepth,
                                    PointModel::kQuaternion, PointModel::kSphere};
  /// Depth factors K > 0 (perturbDepth); K == 1 is the unperturbed start, one run.
  std::vector<double> perturb_depths = {1.0, 10.0, 100.0, 1000.0};
  std::vector<BenchmarkMode> modes = {BenchmarkMode::kFull, BenchmarkMode::kStructure};
  int seeds = 10;  // perturbations per cell, seeded seed, seed + 1, ...
  std::uint32_t seed = 1;
  int max_iterations = 100;
  /// SolveOptions::tolerances of every solve.
  StopTolerances tolerances;
  int threads = 2;
  Cheirality cheirality = Cheirality::kEnforce;
  /// SolveOptions::structure_first of every solve: each point re-triangulated linearly
  /// before the solve where that lowers its cost and keeps its side. A perturbed point is
  /// mostly replaced so, and the perturbed starts end up close to one another.
  bool structure_first = true;
  /// SolveOptions::bring_in_front of every solve.
  bool bring_in_front = true;
  /// SolveOptions::repair of every solve.
  bool repair = true;
  /// SolveOptions::hold_at_infinity of every solve (quaternion and inverse-depth points with
  /// cheirality enforced: the active set at infinity).
  bool hold_at_infinity = true;
  /// SolveOptions::keep_in_front of every solve (quaternion and inverse-depth points with
  /// cheirality enforced: no observation in front at the start ends behind its camera).
  bool keep_in_front = true;
  /// SolveOptions::loss and loss_scale of every solve (problems with outliers).
  std::string loss = "none";
  double loss_scale = 1.0;
};

/// The SolveOptions of every solve of `points` in `mode`: the options' cheirality,
/// structure_first, hold_at_infinity, loss, max_iterations and threads; structure: cameras
/// fixed, StructureSolver::kJoint.
SolveOptions benchmarkSolveOptions(const BenchmarkOptions& options, PointModel points,
                                   BenchmarkMode mode);

/// Throws std::invalid_argument naming the option: an empty or repeated list entry, a
/// depth factor that is not finite and > 0, seeds outside 1..1000, max_iterations < 0,
/// threads < 1, an unknown loss or a loss scale that is not finite and > 0.
void validate(const BenchmarkOptions& options);

/// A point of a failed run that did not come back to the reference solution
/// (fractionOfPointsAt's test at kReturnTolerance), with its cost there and in the
/// reference (0.5 sum |r|^2, no robust loss).
struct StrayPoint {
  int point = 0;
  double final_cost = 0.0;
  double reference_cost = 0.0;
};

/// A point counts as returned when it is within this fraction of its distance from its
/// first camera of the reference solution's point (directions: this angle in radians).
inline constexpr double kReturnTolerance = 1e-3;
/// A failed run lists at most this many stray points, the costliest first.
inline constexpr std::size_t kMaxStrayPoints = 20;

/// What a benchmark keeps of one solve: its SolveReport (without the trace; its quantities
/// keep their names, report_table.hpp) and, for failed runs, where it went wrong.
struct BenchmarkRun : SolveReport {
  std::optional<std::uint32_t> seed;  // of the perturbation; empty: the problem's own start
  /// Filled for failed runs only (when there is a reference solution): the points that did
  /// not return to it (at most kMaxStrayPoints, the costliest first), how many there were
  /// and their share of the final cost and of the reference's.
  int stray_points = 0;
  double final_cost_stray = 0.0;
  double reference_cost_stray = 0.0;
  std::vector<StrayPoint> strays;
  /// The run's cameras against the problem's true cameras: full BA with truth_cameras only.
  std::optional<CameraAccuracy> accuracy;
};

/// The reference of one problem and mode: among all its runs (every parameterization, the
/// unperturbed start and every K and seed) that turned no observation behind its camera, the
/// one that ends with the fewest observations behind their camera (a camera cannot see a
/// point behind it: a lower cost bought so is not a solution), then the lowest final cost;
/// on a tie an unperturbed run. `points` and `cost` are empty when no run qualifies.
struct BenchmarkReference {
  std::string bal;
  BenchmarkMode mode = BenchmarkMode::kFull;
  std::optional<PointModel> points;
  std::optional<double> cost;
  double perturb_depth = 1.0;         // of the run that set it (1: the problem's start)
  std::optional<std::uint32_t> seed;  // of its perturbation; empty: the problem's start
  /// With the problem's truth_cameras, in full BA: the reference run's cameras and the
  /// problem's start cameras against them.
  std::optional<CameraAccuracy> accuracy;
  std::optional<CameraAccuracy> start_accuracy;
};

/// One problem x parameterization x perturbation x mode.
struct BenchmarkCell {
  std::string bal;
  PointModel points = PointModel::kQuaternion;
  double perturb_depth = 1.0;
  BenchmarkMode mode = BenchmarkMode::kFull;
  std::optional<double> reference_cost;  // that of the cell's problem and mode
  std::vector<BenchmarkRun> runs;        // one per seed; one for K == 1
};

/// |final - reference| <= max(kSuccessTolerance * reference, kSuccessFloor) and no
/// observation that started in front of its camera ended behind it; false without a
/// reference.
bool succeeded(const BenchmarkRun& run, const std::optional<double>& reference_cost);

/// The figures of a cell over its runs (medians of an even count average the middle two).
struct CellSummary {
  int runs = 0;
  int successes = 0;
  double success_fraction = 0.0;
  double median_iterations = 0.0;
  double median_final_cost = 0.0;
  double median_cpu_seconds_per_iteration = 0.0;
  double median_seconds = 0.0;  // of BenchmarkRun::solve_seconds
  int max_points_changed_side = 0;
  int max_points_turned_behind = 0;
  double median_behind_camera_final = 0.0;
  double median_points_at_infinity_final = 0.0;
  /// Medians of the runs' CameraAccuracy (empty when the runs have none).
  std::optional<double> median_rotation_error_deg;
  std::optional<double> median_centre_error_rel;
};

/// Throws std::invalid_argument for a cell without runs.
CellSummary summarize(const BenchmarkCell& cell);

/// One quantity of a cell's results: its name in the JSON (`results[]`) and the CSV header,
/// its label and value in the text table, its CSV value and its JSON value.
struct CellItem {
  const char* key;
  const char* label;               // nullptr: not in the text table
  std::string text;                // the text table's value
  std::optional<std::string> csv;  // std::nullopt: not in the CSV (the CSV's value otherwise)
  nlohmann::json value;            // the JSON value
};

/// The one table of a cell (summary `s` of summarize(cell), `cheirality` the benchmark's
/// mode), in the order of the text table and the CSV. toJson's results[], writeTable and
/// writeCsv are written from it, so that each quantity is named and formatted once.
/// With `accuracy` (some run of the results was scored against true cameras) the items
/// median_rotation_error_deg and median_centre_error_rel follow median_seconds ("-", empty
/// and null in cells without them: structure only).
std::vector<CellItem> cellItems(const BenchmarkCell& cell, const CellSummary& s,
                                Cheirality cheirality, bool accuracy = false);

struct BenchmarkResults {
  BenchmarkOptions options;
  std::vector<BenchmarkReference> references;  // per problem, then mode
  std::vector<BenchmarkCell> cells;            // per problem, mode, points, then K
};

/// The number of solves runBenchmark makes for `num_problems` problems.
int benchmarkSolveCount(int num_problems, const BenchmarkOptions& options);

/// Runs the benchmark: per problem and mode first the unperturbed solve of every
/// parameterization (the reference, and the K == 1 cells when 1 is asked for), then
/// `seeds` perturbed solves per parameterization and K != 1. Calls on_solve (may be empty)
/// after every solve. Throws std::invalid_argument for bad options (validate) or a problem
/// whose truth_cameras are not empty and not as many numbers as its cameras (before any
/// solve), and passes on what solveBundleAdjustment throws.
BenchmarkResults runBenchmark(const std::vector<BenchmarkProblem>& problems,
                              const BenchmarkOptions& options,
                              const std::function<void()>& on_solve = {});

/// The options (structure_first and hold_at_infinity as booleans), the references, one
/// entry per cell and `failed_runs`, one entry per run that did not succeed (problem,
/// points, perturb_depth, mode, seed, its cost against the reference, the points that
/// turned behind a camera and those that did not return, with their shares of the cost;
/// keys as in the app's --json).
nlohmann::json toJson(const BenchmarkResults& results);

/// One row per cell, columns aligned: bal (file name only), mode, points, K, runs,
/// successes/runs, median iterations, median final cost, reference ("-" when none), CPU
/// s/iteration, median wall-clock seconds of the solves.
void writeTable(const BenchmarkResults& results, std::ostream& out);
/// The same table as CSV, numbers at full precision, the bal as named.
void writeCsv(const BenchmarkResults& results, std::ostream& out);

}  // namespace quatfeat::bundle_adjustment
