// Numeric edges of quatfeat: how accurate boxplus/boxminus, point(), the transform
// Jacobians, the projection and the Ceres manifold are, in float and in double, at extreme
// depths, at infinity, near the camera's principal plane, for steps near pi and for tiny
// steps. The library behind quatfeat-numeric-edges (docs/numeric_edges.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace quatfeat::numeric_edges {

/// The kinds of edge a cell sits on; each family is ordered from mild to extreme.
enum class EdgeFamily {
  kDepth,           ///< a finite point at depth `value` (1e-30, 1e-6 ... 1e12, 1e39)
  kInfinity,        ///< a point at infinity, b = 0
  kPrincipalPlane,  ///< a point at angle `value` (rad) from the camera's image plane
  kNearPi,          ///< a step of length pi - `value`
  kSmallStep,       ///< a step of length `value`
};

struct Edge {
  EdgeFamily family = EdgeFamily::kDepth;
  double value = 1;
  std::string label;  ///< e.g. "depth 1e+03", "plane 1e-04 rad", "|d| = pi - 1e-06"
};

/// The cells of the default run: depths 1e-30 (where float's |v|^2 underflows), 1e-6, 1e-3,
/// 1, 1e3, 1e6, 1e9, 1e12, 1e39 (beyond float's range: built by FromInverseDepth, b
/// subnormal in float), infinity, the principal plane at 1e-2 ... 1e-8 rad, steps
/// pi - 1e-1 ... pi - 1e-6 and 1e-2 ... 1e-8.
std::vector<Edge> defaultEdges();

/// What is measured (docs/numeric_edges.md states each measure).
enum class Operation {
  kRoundTrip,             ///< |boxminus(boxplus(x, d), x) - d| / |d|
  kUnitNorm,              ///< | |boxplus(x, d)| - 1 |
  kPoint,                 ///< |FromPoint(p).point() - p| / |p|; at infinity the flag
  kBearing,               ///< bearing() and inverseDepth() of FromPoint(p) vs p/|p| and 1/|p|
  kTransformJgf,          ///< J_g_f of transform() vs central differences, relative Frobenius
  kTransformJgPose,       ///< J_g_pose of transform() vs central differences, relative Frobenius
  kProjection,            ///< projectNormalized(transform(f)) vs long double, relative
  kManifoldPlusZero,      ///< |Plus(x, 0) - x|
  kManifoldMinusPlus,     ///< |Minus(Plus(x, d), x) - d| / |d|
  kManifoldMinusSelf,     ///< |Minus(x, x)|
  kManifoldPlusJacobian,  ///< PlusJacobian vs central differences of Plus, relative Frobenius
  kManifoldMinusPlusJacobian,  ///< |MinusJacobian PlusJacobian - I|_F
  kCheiralPlusSide,  ///< CheiralFeatureQuaternionManifold: max(0, -b) of Plus(x, d), b_x >= 0
};

/// All operations, in table order.
std::vector<Operation> allOperations();
/// Short key for JSON ("round_trip", ...).
const char* operationKey(Operation op);
/// Its row label in the tables.
const char* operationShortName(Operation op);
/// Human-readable name with its measure ("boxplus/boxminus round trip |...|/|d|").
const char* operationName(Operation op);
/// True for the Ceres manifold's invariants: the manifold is double only.
bool isDoubleOnly(Operation op);
/// Whether op is measured on edges of this family.
bool appliesTo(Operation op, EdgeFamily family);

/// The result of one scalar type in one cell.
struct ScalarResult {
  bool measured = false;  ///< false: not applicable (e.g. the manifold in float)
  double worst = 0;       ///< the worst error over the samples (0 when every one was flagged)
  long samples = 0;
  /// Samples the library flagged instead of answering: point(&p) returning false, a
  /// projection status other than kValid. Counted, not included in `worst`.
  long flagged = 0;
};

/// What a cell's measurement in one scalar type says.
enum class Verdict {
  kUsable,      ///< "usable": worst < threshold and nothing flagged
  kNotUsable,   ///< "not usable": worst >= threshold (or not finite), or some samples flagged
  kFlagged,     ///< "flagged": the library refuses every sample by a flag (point() at infinity)
  kNotMeasured  ///< "n/a": not measured in that scalar type
};

/// The verdict's name as the reports write it (the quoted names above).
const char* toString(Verdict v);

/// The verdict on `r` for the threshold.
Verdict verdict(const ScalarResult& r, double threshold);

struct CellResult {
  Operation op = Operation::kRoundTrip;
  Edge edge;
  ScalarResult float_result;
  ScalarResult double_result;
};

struct EdgesConfig {
  long samples = 20000;  ///< random samples per cell
  std::uint64_t seed = 1;
  double threshold = 1e-3;  ///< "usable" below this worst error
  bool progress = true;
};

struct EdgesReport {
  EdgesConfig config;
  std::vector<CellResult> cells;  ///< operation-major, edges in defaultEdges() order
  double seconds = 0;
};

/// Measures one operation on one edge in float and double, N samples drawn from streams
/// seeded by (seed, the cell's index, the sample). Throws std::invalid_argument for
/// samples < 1.
CellResult measureCell(Operation op, const Edge& edge, long samples, std::uint64_t seed,
                       std::uint64_t cell_index);

/// Every applicable (operation, edge) cell of defaultEdges(). Throws std::invalid_argument
/// for samples < 1 or a threshold that is not positive and finite.
EdgesReport runEdges(const EdgesConfig& config);

}  // namespace quatfeat::numeric_edges
