// Test 2 through its library entry point: eq. 36's bound and the 5/18 covariance.
#include "triangulation/init_bound.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>

#include "quatfeat/initialization.hpp"
#include "common/rng.hpp"
#include "quatfeat/constants.hpp"

namespace quatfeat::triangulation {
namespace {

InitBoundResult run(long samples, std::uint64_t seed = 11) {
  InitBoundConfig c;
  c.samples = samples;
  c.seed = seed;
  return runInitBound(c);
}

TEST(InitBound, ErrorsLieInTheUnitSphere) {
  const InitBoundResult r = run(200000);
  EXPECT_LE(r.max_norm, 1.0 + 1e-12);     // eq. 36
  EXPECT_GT(r.max_norm, 0.999);           // and the bound is reached
  EXPECT_LT(r.max_eq36_residual, 1e-12);  // |v|^2 = 1 - sin^2(phi) cos^2(theta)
  EXPECT_LE(r.max_log_chart_norm, 0.5 * quatfeat::kPi<double> + 1e-12);
}

TEST(InitBound, CovarianceIsFiveEighteenths) {
  const InitBoundResult r = run(200000);
  EXPECT_EQ(r.analytic, 5.0 / 18.0);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double expected = i == j ? 5.0 / 18.0 : 0.0;
      // 5 Monte Carlo standard errors (about 5e-4 here): a wrong factor fails by far.
      EXPECT_NEAR(r.covariance(i, j), expected, 5.0 * r.covariance_standard_error(i, j) + 1e-12)
          << i << j;
    }
  }
  // quatfeat's Log chart: about 0.5317 I (initialization.hpp), not 5/18.
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(r.log_chart_covariance(i, i), kInitialLogChartVariance, 6e-3);
}

TEST(InitBound, DeterministicAndKeepsTheFirstSamples) {
  const InitBoundResult a = run(500, 5);
  const InitBoundResult b = run(500, 5);
  const InitBoundResult c = run(500, 6);
  EXPECT_EQ(a.covariance, b.covariance);
  EXPECT_NE(a.covariance, c.covariance);
  ASSERT_EQ(a.kept.size(), 100u);
  EXPECT_EQ(run(40).kept.size(), 40u);
  for (const InitBoundSample& s : a.kept) {
    EXPECT_NEAR(s.u.norm(), 1.0, 1e-14);
    EXPECT_NEAR(s.u0.norm(), 1.0, 1e-14);
    EXPECT_GE(s.phi, -2.0 * quatfeat::kPi<double>);
    EXPECT_LT(s.phi, 2.0 * quatfeat::kPi<double>);
  }
}

TEST(InitBound, JsonAndCsv) {
  const InitBoundResult r = run(1000);
  const nlohmann::json j = toJson(r);
  EXPECT_EQ(j["samples"].get<long>(), 1000);
  ASSERT_EQ(j["covariance"].size(), 3u);
  for (const auto& row : j["covariance"]) EXPECT_EQ(row.size(), 3u);
  EXPECT_DOUBLE_EQ(j["max_norm"].get<double>(), r.max_norm);
  EXPECT_DOUBLE_EQ(j["analytic"].get<double>(), 5.0 / 18.0);

  const std::filesystem::path path = std::filesystem::temp_directory_path() /
                                     ("quatfeat_init_bound_" + std::to_string(::getpid()) + ".csv");
  writeCsv(path.string(), r);
  std::ifstream in(path);
  long lines = 0;
  for (std::string line; std::getline(in, line);) ++lines;
  EXPECT_EQ(lines, 101);
  std::filesystem::remove(path);
}

TEST(InitBound, RejectsBadConfigs) {
  InitBoundConfig c;
  c.samples = 0;
  EXPECT_THROW(runInitBound(c), std::invalid_argument);
  c.samples = 10;
  c.keep_samples = -1;
  EXPECT_THROW(runInitBound(c), std::invalid_argument);
}

}  // namespace
}  // namespace quatfeat::triangulation
