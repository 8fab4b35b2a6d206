// The depth/baseline x noise sweep through its library entry point.
#include "triangulation/sweep.hpp"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

#include "triangulation/report.hpp"

namespace quatfeat::triangulation {
namespace {

const SweepBoundary& boundary(const SweepResult& r, Parameterization p) {
  for (const SweepBoundary& b : r.boundaries) {
    if (b.parameterization == p) return b;
  }
  throw std::logic_error("no such boundary");
}

TEST(TriangulationSweep, CartesianConvergesOnlyNearTenBaselines) {
  SweepConfig c;
  c.base.trials = 40;
  c.base.seed = 3;
  c.ratios = {1, 10, 100, 1e3, 1e4};
  c.noises = {1e-4};
  const SweepResult r = runSweep(c);
  ASSERT_EQ(r.cells.size(), c.ratios.size() * c.base.parameterizations.size());
  ASSERT_EQ(r.boundaries.size(), c.base.parameterizations.size());
  const SweepBoundary& cart = boundary(r, Parameterization::kCartesian);
  // With eq. 38's fixed lambda, Cartesian Gauss-Newton steps from 10 d overshoot behind the
  // cameras at d/b = 1 (z1 = 2 z0 - z0^2 / z), and at d/b >= 100 lambda swamps J^T J and it
  // stalls: it converges only near d/b = 10 ...
  const std::size_t np = c.base.parameterizations.size();
  EXPECT_EQ(cart.nonconverging.first_ratio, 1.0);
  EXPECT_EQ(cart.nonconverging.count, 3);
  EXPECT_TRUE(std::isnan(cart.nonconverging.tail_from_ratio));  // the largest ratio passes
  EXPECT_TRUE(r.cells[1 * np].converges);                       // ratio 10, cartesian
  // ... and again at d/b = 1e4, where the start is within the noise: |rho0 - rho| = 0.9e-4
  // is below sigma_rho = sqrt(2) sigma / b, so the truth test (rightly) cannot reject it.
  EXPECT_TRUE(r.cells[4 * np].converges);
  EXPECT_GT(r.cells[4 * np].median_rel_depth_error, 5.0);  // still near 10 d
  for (Parameterization p : {Parameterization::kInverseDepth, Parameterization::kQuaternion}) {
    EXPECT_TRUE(std::isnan(boundary(r, p).nonconverging.first_ratio)) << parameterizationName(p);
    EXPECT_EQ(boundary(r, p).nonconverging.count, 0);
  }
  const nlohmann::json j = toJson(r);
  EXPECT_EQ(j["cells"].size(), r.cells.size());
  EXPECT_EQ(j["boundaries"].size(), r.boundaries.size());
  EXPECT_TRUE(j["boundaries"][0]["inconsistent"].contains("tail_from_ratio"));
}

TEST(TriangulationSweep, CartesianConversionBreaksAtLargeNoiseTimesRatio) {
  // The paper's closing remark of IV-A: the linearized move to Cartesian coordinates breaks
  // when the noise is large relative to d/b (sigma_z / z = sqrt(2) sigma d / b near 1),
  // while the native estimate stays consistent.
  SweepConfig c;
  c.base.trials = 100;
  c.base.seed = 5;
  c.base.parameterizations = {Parameterization::kInverseDepth, Parameterization::kQuaternion};
  c.ratios = {10, 1e4, 1e5};
  c.noises = {1e-4};
  const SweepResult r = runSweep(c);
  for (const SweepBoundary& b : r.boundaries) {
    EXPECT_EQ(b.nonconverging.count, 0);
    EXPECT_EQ(b.cartesian_inconsistent.tail_from_ratio, 1e4)
        << parameterizationName(b.parameterization);
  }
  for (const SweepCell& cell : r.cells) {
    if (cell.ratio >= 1e4) {
      EXPECT_GT(cell.anees_cartesian, 2.0 * cell.anees_band.hi);
    }
  }
}

TEST(TriangulationSweep, RejectsBadGrids) {
  SweepConfig c;
  c.ratios = {};
  EXPECT_THROW(runSweep(c), std::invalid_argument);
  c.ratios = {1, 0};
  EXPECT_THROW(runSweep(c), std::invalid_argument);
  c.ratios = {1};
  c.noises = {-1e-4};
  EXPECT_THROW(runSweep(c), std::invalid_argument);
}

}  // namespace
}  // namespace quatfeat::triangulation
