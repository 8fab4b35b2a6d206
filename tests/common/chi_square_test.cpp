// Chi-square and normal quantiles against table values (scipy.stats 1.17, 16 digits).
#include "common/chi_square.hpp"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

namespace quatfeat::stats {
namespace {

struct QuantileCase {
  double p;
  double dof;
  double expected;
};

TEST(CommonChiSquare, QuantileMatchesTables) {
  const QuantileCase cases[] = {
      {0.95, 3, 7.814727903251179},      {0.975, 3, 9.348403604496148},
      {0.025, 3, 0.21579528262389785},   {0.9999, 3, 21.107513466160444},
      {0.999999, 3, 30.66484970615427},  {0.5, 1, 0.454936423119572},
      {0.99, 10, 23.209251158954356},    {0.001, 2, 0.002001000667167068},
      {0.025, 300, 253.91232260248975},  {0.975, 300, 349.87446882991526},
      {0.025, 1500, 1394.5550305348847}, {0.975, 1500, 1609.23321785498},
  };
  for (const QuantileCase& c : cases) {
    EXPECT_NEAR(chiSquareQuantile(c.p, c.dof), c.expected, 1e-10 * c.expected)
        << "p " << c.p << " dof " << c.dof;
    EXPECT_NEAR(chiSquareCdf(c.expected, c.dof), c.p, 1e-12) << "p " << c.p << " dof " << c.dof;
  }
}

TEST(CommonChiSquare, WilsonHilfertyIsCloseToExact) {
  // The approximation improves with the degrees of freedom: at 3 dof it is within 1% at
  // the median and at 0.975 (but 3.5% off at 0.9999 and 16% off at p = 0.025, which is why
  // chiSquareQuantile only starts from it), at 1500 dof within 1e-5 relative on both tails.
  for (double p : {0.5, 0.975}) {
    EXPECT_NEAR(chiSquareQuantileWilsonHilferty(p, 3), chiSquareQuantile(p, 3),
                1e-2 * chiSquareQuantile(p, 3));
  }
  EXPECT_GT(std::abs(chiSquareQuantileWilsonHilferty(0.025, 3) - 0.21579528262389785), 0.01);
  for (double p : {0.025, 0.5, 0.975}) {
    EXPECT_NEAR(chiSquareQuantileWilsonHilferty(p, 1500), chiSquareQuantile(p, 1500), 1e-5 * 1500);
  }
}

TEST(CommonChiSquare, NormalQuantileMatchesTables) {
  EXPECT_NEAR(normalQuantile(0.975), 1.959963984540054, 1e-13);
  EXPECT_NEAR(normalQuantile(0.025), -1.959963984540054, 1e-13);
  EXPECT_NEAR(normalQuantile(0.5), 0.0, 1e-15);
  EXPECT_NEAR(normalQuantile(1e-10), -6.361340902404056, 1e-11);
  EXPECT_NEAR(normalQuantile(0.8413447460685429), 1.0, 1e-13);
}

TEST(CommonChiSquare, GammaPKnownValues) {
  EXPECT_NEAR(regularizedGammaP(2.25, 1.25), 0.284304245137762, 1e-14);  // chi2.cdf(2.5, 4.5)
  EXPECT_NEAR(regularizedGammaP(3.0, 10.0), 0.9972306042844884,
              1e-14);  // continued-fraction branch
  EXPECT_NEAR(regularizedGammaP(1.0, 2.0), 1.0 - std::exp(-2.0), 1e-15);  // exponential CDF
  EXPECT_EQ(regularizedGammaP(2.0, 0.0), 0.0);
}

TEST(CommonChiSquare, AneesBandOfPaperRun) {
  // n ANEES ~ chi2(3 n): for the paper's 500 trials [1394.555, 1609.233] / 500.
  const AneesBand band = aneesBand(3.0, 500, 0.95);
  EXPECT_NEAR(band.lo, 1394.5550305348847 / 500, 1e-10);
  EXPECT_NEAR(band.hi, 1609.23321785498 / 500, 1e-10);
  EXPECT_TRUE(band.contains(3.0));
  EXPECT_FALSE(band.contains(3.3));
}

TEST(CommonChiSquare, RejectsBadArguments) {
  EXPECT_THROW(chiSquareQuantile(0.0, 3), std::invalid_argument);
  EXPECT_THROW(chiSquareQuantile(1.0, 3), std::invalid_argument);
  EXPECT_THROW(chiSquareQuantile(0.5, 0), std::invalid_argument);
  EXPECT_THROW(chiSquareQuantile(std::nan(""), 3), std::invalid_argument);
  EXPECT_THROW(normalQuantile(1.5), std::invalid_argument);
  EXPECT_THROW(regularizedGammaP(-1, 1), std::invalid_argument);
  EXPECT_THROW(aneesBand(3, 0), std::invalid_argument);
}

}  // namespace
}  // namespace quatfeat::stats
