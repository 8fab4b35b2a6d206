// The measurements of quatfeat-numeric-edges on cases with a known answer: double is exact to
// rounding where nothing is ill-conditioned, float fails where its 24 bits cannot hold the
// answer (a step pi - 1e-6 long, a point 1e-8 rad from the principal plane), point() at
// infinity is refused by its flag, and the verdicts follow the threshold.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "numeric_edges/edges_report.hpp"

namespace quatfeat::numeric_edges {
namespace {

constexpr long kSamples = 300;
constexpr std::uint64_t kSeed = 7;

Edge edgeOf(EdgeFamily family, double value) {
  for (const Edge& e : defaultEdges()) {
    if (e.family == family && (family == EdgeFamily::kInfinity || e.value == value)) return e;
  }
  ADD_FAILURE() << "no such edge";
  return {};
}

CellResult cell(Operation op, EdgeFamily family, double value) {
  return measureCell(op, edgeOf(family, value), kSamples, kSeed, 0);
}

TEST(NumericEdges, RoundTripAtDepthOneIsExactToRoundingInDouble) {
  const CellResult c = cell(Operation::kRoundTrip, EdgeFamily::kDepth, 1.0);
  ASSERT_TRUE(c.double_result.measured);
  EXPECT_EQ(c.double_result.samples, kSamples);
  EXPECT_LT(c.double_result.worst, 1e-12);
  EXPECT_GT(c.double_result.worst, 0.0);  // a measurement, not a constant
  // Float holds a step of at least 1e-3 to about eps / 1e-3 < 1e-3.
  EXPECT_EQ(verdict(c.float_result, 1e-3), Verdict::kUsable);
  EXPECT_LT(c.float_result.worst, 1e-3);
  EXPECT_GT(c.float_result.worst, c.double_result.worst);
}

TEST(NumericEdges, FloatFailsWhereItObviouslyMust) {
  // A step pi - 1e-6 long: float's pi has a spacing of 2.4e-7, boxminus recovers the
  // direction of d to eps / sin|d| ~ 0.1.
  const CellResult near_pi = cell(Operation::kRoundTrip, EdgeFamily::kNearPi, 1e-6);
  EXPECT_EQ(verdict(near_pi.float_result, 1e-3), Verdict::kNotUsable);
  EXPECT_EQ(verdict(near_pi.double_result, 1e-3), Verdict::kUsable);
  // A step of 1e-8 is below float's resolution of a unit quaternion (eps = 1.2e-7).
  const CellResult tiny = cell(Operation::kRoundTrip, EdgeFamily::kSmallStep, 1e-8);
  EXPECT_EQ(verdict(tiny.float_result, 1e-3), Verdict::kNotUsable);
  EXPECT_GT(tiny.float_result.worst, 0.1);
  // A point 1e-8 rad from the principal plane after a rotation: w_z is below float's
  // rounding of the rotated vector, so the projection (and often its sign) is lost.
  const CellResult plane = cell(Operation::kProjection, EdgeFamily::kPrincipalPlane, 1e-8);
  EXPECT_EQ(verdict(plane.float_result, 1e-3), Verdict::kNotUsable);
  EXPECT_GT(plane.float_result.worst, 1.0);
  EXPECT_EQ(verdict(plane.double_result, 1e-3), Verdict::kUsable);
  EXPECT_LT(plane.double_result.worst, 1e-6);
}

TEST(NumericEdges, PointAtInfinityIsFlaggedAndFinitePointsExact) {
  const CellResult inf = cell(Operation::kPoint, EdgeFamily::kInfinity, 0);
  EXPECT_EQ(inf.float_result.flagged, kSamples);
  EXPECT_EQ(inf.double_result.flagged, kSamples);
  EXPECT_EQ(verdict(inf.float_result, 1e-3), Verdict::kFlagged);
  for (double depth : {1e-6, 1e12}) {
    const CellResult c = cell(Operation::kPoint, EdgeFamily::kDepth, depth);
    EXPECT_EQ(c.float_result.flagged, 0);
    EXPECT_LT(c.float_result.worst, 1e-6) << depth;
    EXPECT_LT(c.double_result.worst, 1e-15) << depth;
  }
  // Depth 1e39 does not fit in a float: whether point() answers inf or refuses, it is not
  // usable there; double holds it to rounding.
  const CellResult beyond = cell(Operation::kPoint, EdgeFamily::kDepth, 1e39);
  EXPECT_NE(verdict(beyond.float_result, 1e-3), Verdict::kUsable);
  EXPECT_LT(beyond.double_result.worst, 1e-15);
}

TEST(NumericEdges, TransformJacobiansMatchCentralDifferences) {
  for (Operation op : {Operation::kTransformJgf, Operation::kTransformJgPose}) {
    const CellResult c = cell(op, EdgeFamily::kDepth, 1e9);
    // Central differences with h = cbrt(eps) are good to about eps^(2/3).
    EXPECT_LT(c.double_result.worst, 1e-8) << operationKey(op);
    EXPECT_LT(c.float_result.worst, 1e-3) << operationKey(op);
  }
}

TEST(NumericEdges, ManifoldIsDoubleOnly) {
  const CellResult c = cell(Operation::kManifoldMinusPlusJacobian, EdgeFamily::kDepth, 1.0);
  EXPECT_FALSE(c.float_result.measured);
  EXPECT_EQ(verdict(c.float_result, 1e-3), Verdict::kNotMeasured);
  if (c.double_result.measured) {  // built with Ceres
    EXPECT_LT(c.double_result.worst, 1e-14);
  }
}

// The cheiral manifold's Plus from the hemisphere b >= 0 ends on it at every edge: near
// points, far ones whose steps reach infinity, points at infinity and steps of near pi.
TEST(NumericEdges, CheiralPlusNeverPassesThroughInfinity) {
  const std::pair<EdgeFamily, double> edges[] = {{EdgeFamily::kDepth, 1e-3},
                                                 {EdgeFamily::kDepth, 1e9},
                                                 {EdgeFamily::kInfinity, 0},
                                                 {EdgeFamily::kNearPi, 1e-6}};
  for (const auto& [family, value] : edges) {
    const CellResult c = cell(Operation::kCheiralPlusSide, family, value);
    EXPECT_FALSE(c.float_result.measured);
    if (!c.double_result.measured) continue;  // built without Ceres
    EXPECT_EQ(c.double_result.samples, kSamples) << value;
    EXPECT_EQ(c.double_result.worst, 0.0) << value;
    EXPECT_EQ(verdict(c.double_result, 1e-3), Verdict::kUsable) << value;
  }
}

TEST(NumericEdges, VerdictFollowsTheThreshold) {
  ScalarResult r;
  EXPECT_EQ(verdict(r, 1e-3), Verdict::kNotMeasured);
  r.measured = true;
  r.samples = 10;
  r.worst = 9e-4;
  EXPECT_EQ(verdict(r, 1e-3), Verdict::kUsable);
  r.worst = 1e-3;
  EXPECT_EQ(verdict(r, 1e-3), Verdict::kNotUsable);
  r.worst = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(verdict(r, 1e-3), Verdict::kNotUsable);
  r.worst = 0;
  r.flagged = 1;
  EXPECT_EQ(verdict(r, 1e-3), Verdict::kNotUsable);  // some, not all, refused
  r.flagged = 10;
  EXPECT_EQ(verdict(r, 1e-3), Verdict::kFlagged);
  EXPECT_THROW(measureCell(Operation::kRoundTrip, defaultEdges().front(), 0, 1, 0),
               std::invalid_argument);
}

TEST(NumericEdges, VerdictNamesAreTheReportsWords) {
  EXPECT_STREQ(toString(Verdict::kUsable), "usable");
  EXPECT_STREQ(toString(Verdict::kNotUsable), "not usable");
  EXPECT_STREQ(toString(Verdict::kFlagged), "flagged");
  EXPECT_STREQ(toString(Verdict::kNotMeasured), "n/a");
}

TEST(NumericEdges, RunIsReproducibleAndSummarized) {
  EdgesConfig config;
  config.samples = 20;
  config.progress = false;
  const EdgesReport a = runEdges(config);
  const EdgesReport b = runEdges(config);
  ASSERT_EQ(a.cells.size(), b.cells.size());
  for (std::size_t i = 0; i < a.cells.size(); ++i) {
    EXPECT_EQ(a.cells[i].double_result.worst, b.cells[i].double_result.worst) << i;
    EXPECT_EQ(a.cells[i].float_result.worst, b.cells[i].float_result.worst) << i;
  }
  EXPECT_NE(floatSummary(a, Operation::kProjection).find("principal plane"), std::string::npos);
  EXPECT_EQ(floatSummary(a, Operation::kUnitNorm), "usable on every edge measured");
  const nlohmann::json j = toJson(a);
  EXPECT_EQ(j["cells"].size(), a.cells.size());
  EXPECT_EQ(j["samples"], 20);
}

TEST(NumericEdges, MarkdownKeepsTheTextAroundTheMarkers) {
  EdgesConfig config;
  config.samples = 5;
  config.progress = false;
  const EdgesReport report = runEdges(config);
  const std::string path =
      (std::filesystem::temp_directory_path() / "quatfeat_numeric_edges_test.md").string();
  {
    std::ofstream out(path);
    out << "# Title\n\nIntro.\n\n"
        << kMarkdownBegin << "\nold table\n"
        << kMarkdownEnd << "\n\nAfter.\n";
  }
  writeMarkdown(report, path);
  std::ifstream in(path);
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  EXPECT_EQ(text.rfind("# Title\n\nIntro.\n\n", 0), 0u);
  EXPECT_EQ(text.find("old table"), std::string::npos);
  EXPECT_NE(text.find("| round trip | float |"), std::string::npos);
  EXPECT_NE(text.find("\n\nAfter.\n"), std::string::npos);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace quatfeat::numeric_edges
