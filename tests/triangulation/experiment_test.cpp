// Test 1 through the library entry point: the paper's outcome at small trial counts,
// determinism across thread counts, and the pinned JSON / CSV layout.
#include "triangulation/experiment.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>

#include "triangulation/report.hpp"

namespace quatfeat::triangulation {
namespace {

Test1Config smallConfig() {
  Test1Config c;
  c.trials = 100;
  c.seed = 7;
  // A 99.9% band: with 4 cells asserted inside it, a correct estimator fails this test for
  // well under 1% of seeds (the paper's 95% band is the app's default).
  c.confidence = 0.999;
  return c;
}

const CellResult& cell(const Test1Result& r, double depth, Parameterization p) {
  for (const CellResult& c : r.cells) {
    if (c.depth == depth && c.parameterization == p) return c;
  }
  throw std::logic_error("no such cell");
}

TEST(TriangulationTest1, ReproducesThePapersOutcome) {
  const Test1Result r = runTest1(smallConfig());
  ASSERT_EQ(r.cells.size(), 3 * availableParameterizations().size());
  // d/b = 10: everything converges. d/b = 100, 1000: Cartesian stalls far out, inverse
  // depth and the quaternion converge and are consistent.
  for (Parameterization p : availableParameterizations()) {
    EXPECT_GE(cell(r, 10, p).converged_fraction, 0.95) << parameterizationName(p);
  }
  for (double d : {100.0, 1000.0}) {
    const CellResult& cart = cell(r, d, Parameterization::kCartesian);
    EXPECT_LE(cart.converged_fraction, 0.05) << d;
    EXPECT_GT(cart.median_rel_depth_error, 1.0) << d;  // stuck near the 10 d start
    for (Parameterization p : {Parameterization::kInverseDepth, Parameterization::kQuaternion}) {
      const CellResult& c = cell(r, d, p);
      EXPECT_GE(c.converged_fraction, 0.95) << parameterizationName(p) << " " << d;
      EXPECT_TRUE(c.anees_inside) << parameterizationName(p) << " " << d << ": " << c.anees
                                  << " not in [" << c.anees_band.lo << ", " << c.anees_band.hi
                                  << "]";
      EXPECT_LT(c.median_rel_depth_error, 0.5) << d;
      EXPECT_LE(c.median_iterations, 5.0);
    }
  }
  // The quaternion and inverse depth reach the same point (the MLE is invariant), so their
  // truth-based statistics agree trial by trial.
  const CellResult& q = cell(r, 1000, Parameterization::kQuaternion);
  const CellResult& id = cell(r, 1000, Parameterization::kInverseDepth);
  for (std::size_t t = 0; t < q.records.size(); ++t) {
    EXPECT_NEAR(q.records[t].truth_mahalanobis2, id.records[t].truth_mahalanobis2,
                1e-6 * (1.0 + id.records[t].truth_mahalanobis2));
  }
}

TEST(TriangulationTest1, IdenticalForAnyThreadCount) {
  Test1Config c = smallConfig();
  c.trials = 37;  // not a multiple of the thread counts
  c.depths = {10, 1000};
  const Test1Result one = runTest1(c);
  for (int threads : {2, 5}) {
    c.threads = threads;
    const Test1Result many = runTest1(c);
    ASSERT_EQ(many.cells.size(), one.cells.size());
    for (std::size_t i = 0; i < one.cells.size(); ++i) {
      const CellResult& a = one.cells[i];
      const CellResult& b = many.cells[i];
      EXPECT_EQ(a.anees, b.anees);
      EXPECT_EQ(a.converged, b.converged);
      for (std::size_t t = 0; t < a.records.size(); ++t) {
        EXPECT_EQ(a.records[t].native_error, b.records[t].native_error)
            << threads << " threads, trial " << t;
        EXPECT_EQ(a.records[t].nees, b.records[t].nees);
        EXPECT_EQ(a.records[t].iterations_to_converge, b.records[t].iterations_to_converge);
      }
    }
  }
}

TEST(TriangulationTest1, SeedChangesTheNoise) {
  Test1Config c = smallConfig();
  c.trials = 5;
  c.depths = {10};
  c.parameterizations = {Parameterization::kQuaternion};
  const Test1Result a = runTest1(c);
  c.seed = 8;
  const Test1Result b = runTest1(c);
  EXPECT_NE(a.cells[0].records[0].native_error, b.cells[0].records[0].native_error);
}

TEST(TriangulationTest1, RejectsBadConfigs) {
  const auto bad = [](auto mutate) {
    Test1Config c = smallConfig();
    mutate(c);
    return c;
  };
  EXPECT_THROW(runTest1(bad([](Test1Config& c) { c.baseline = 0; })), std::invalid_argument);
  EXPECT_THROW(runTest1(bad([](Test1Config& c) { c.noise = std::nan(""); })),
               std::invalid_argument);
  EXPECT_THROW(runTest1(bad([](Test1Config& c) { c.depths = {10, -1}; })), std::invalid_argument);
  EXPECT_THROW(runTest1(bad([](Test1Config& c) { c.trials = 0; })), std::invalid_argument);
  EXPECT_THROW(runTest1(bad([](Test1Config& c) { c.converge_probability = 1; })),
               std::invalid_argument);
  EXPECT_THROW(runTest1(bad([](Test1Config& c) { c.parameterizations.clear(); })),
               std::invalid_argument);
}

TEST(TriangulationTest1, ParameterizationNamesRoundTrip) {
  for (Parameterization p : availableParameterizations()) {
    Parameterization q = Parameterization::kCartesian;
    ASSERT_TRUE(parseParameterization(parameterizationName(p), &q));
    EXPECT_EQ(p, q);
  }
  Parameterization q;
  EXPECT_FALSE(parseParameterization("polar", &q));
  EXPECT_EQ(sphereAvailable(), availableParameterizations().size() == 4);
}

TEST(TriangulationTest1, JsonAndCsvLayout) {
  Test1Config c = smallConfig();
  c.trials = 4;
  const Test1Result r = runTest1(c);
  const nlohmann::json j = toJson(r);
  ASSERT_TRUE(j.contains("results"));
  ASSERT_EQ(j["results"].size(), r.cells.size());
  for (const auto& row : j["results"]) {
    for (const char* key :
         {"depth", "parameterization", "trials", "converged_fraction", "anees", "anees_bounds",
          "median_rel_depth_error", "rms_native_error", "seconds"}) {
      EXPECT_TRUE(row.contains(key)) << key;
    }
    EXPECT_EQ(row["anees_bounds"].size(), 2u);
    EXPECT_EQ(row["rms_native_error"].size(), 3u);
    EXPECT_EQ(row["trials"].get<long>(), 4);
  }
  EXPECT_EQ(j["results"][0]["parameterization"], "cartesian");

  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("quatfeat_tri_csv_" + std::to_string(::getpid()));
  writeCsv(dir.string(), r);
  std::ifstream in(dir / "trials.csv");
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(
      header.rfind(
          "depth,parameterization,trial,ok,converged,iterations_to_converge,e0,e1,e2,bound0", 0),
      0u);
  long rows = 0;
  for (std::string line; std::getline(in, line);) ++rows;
  EXPECT_EQ(rows, static_cast<long>(r.cells.size()) * c.trials);
  EXPECT_TRUE(std::filesystem::exists(dir / "summary.csv"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace quatfeat::triangulation
