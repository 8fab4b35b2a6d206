// Undelayed initialization (eq. 29-36, docs/math.md section 5): the error of f0 = [u0; 0],
// the eq. 36 bound, and Monte Carlo checks of Test 2's covariances (5/18 I for the
// vector part, kInitialLogChartVariance I for the library's chart).
#include <cmath>
#include <iostream>
#include <random>

#include <gtest/gtest.h>

#include "support/test_utils.hpp"

namespace quatfeat {
namespace {

using test::Random;

template <typename Scalar>
class CoreInitializationTest : public test::TypedFixture<Scalar> {
 protected:
  /// One draw of Test 2 (docs/math.md section 6.2): u, u0 uniform on the sphere, phi uniform
  /// in [-2 pi, 2 pi]; f = [u sin phi; cos phi], f0 = initializeFromBearing(u0).
  struct Draw {
    Eigen::Vector3d u, u0;
    double phi;
    FeatureQuaternion<Scalar> f, f0;
  };
  static Draw draw(Random& rng) {
    Draw d;
    d.u = rng.unitVector();
    d.u0 = rng.unitVector();
    d.phi = rng.uniform(-2 * EIGEN_PI, 2 * EIGEN_PI);
    const Eigen::Vector4d c(d.u(0) * std::sin(d.phi), d.u(1) * std::sin(d.phi),
                            d.u(2) * std::sin(d.phi), std::cos(d.phi));
    d.f = FeatureQuaternion<Scalar>::FromCoeffs(c.cast<Scalar>());
    d.f0 = initializeFromBearing(Eigen::Matrix<Scalar, 3, 1>(d.u0.template cast<Scalar>()));
    return d;
  }
  /// The vector part v~0 of f (x)JPL f0^-1 (eq. 30-31).
  static Eigen::Vector3d vectorError(const Draw& d) {
    return jplProduct(d.f.coeffs(), d.f0.inverseCoeffs())
        .template head<3>()
        .template cast<double>();
  }
};
TYPED_TEST_SUITE(CoreInitializationTest, test::ScalarTypes);

// Eq. 31 and eq. 36: v~0 = -cos(phi) u0 + sin(phi) [u x] u0, |v~0|^2 = 1 - sin^2 phi cos^2 theta
// <= 1; in the Log chart |d0| = arccos(|sin phi cos theta|) <= pi/2.
TYPED_TEST(CoreInitializationTest, Equation36Bound) {
  Random rng(71);
  const double tol = 8 * TestFixture::tol();
  for (int i = 0; i < 2000; ++i) {
    const auto d = TestFixture::draw(rng);
    const Eigen::Vector3d v = TestFixture::vectorError(d);
    const Eigen::Vector3d eq31 = -std::cos(d.phi) * d.u0 + std::sin(d.phi) * d.u.cross(d.u0);
    EXPECT_LT((v - eq31).norm(), tol);
    const double cos_theta = d.u.dot(d.u0);
    const double eq36 = 1 - std::pow(std::sin(d.phi), 2) * cos_theta * cos_theta;
    EXPECT_NEAR(v.squaredNorm(), eq36, tol);
    EXPECT_LE(v.squaredNorm(), 1 + tol);
    const Eigen::Vector3d d0 = d.f.shortestBoxminus(d.f0).template cast<double>();
    EXPECT_NEAR(d0.norm(), std::acos(std::abs(std::sin(d.phi) * cos_theta)),
                16 * TestFixture::tol() / std::max(1e-3, std::sqrt(eq36)));
    EXPECT_LE(d0.norm(), EIGEN_PI / 2 + tol);
  }
  // The bound is reached at the frame origin (sin phi = 0) and for perpendicular u, u0.
  const auto f_origin = FeatureQuaternion<TypeParam>();
  const auto f0 = initializeFromBearing(Eigen::Matrix<TypeParam, 3, 1>(0, 0, 1));
  EXPECT_NEAR(jplProduct(f_origin.coeffs(), f0.inverseCoeffs()).template head<3>().norm(), 1.0,
              tol);
  const auto f_perp =
      FeatureQuaternion<TypeParam>::FromPoint(Eigen::Matrix<TypeParam, 3, 1>(3, 0, 0));
  EXPECT_NEAR(jplProduct(f_perp.coeffs(), f0.inverseCoeffs()).template head<3>().norm(), 1.0, tol);
  // And is 0 for the exact bearing at infinity.
  EXPECT_LT(
      initializeFromBearing(Eigen::Matrix<TypeParam, 3, 1>(0, 0, 2)).shortestBoxminus(f0).norm(),
      tol);
}

/// Sample covariance of zero-mean 3-vectors with the standard error of each entry,
/// estimated from the same samples: se(C_ij) = sd(x_i x_j) / sqrt(N).
struct CovarianceEstimate {
  Eigen::Matrix3d mean_outer = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d mean_outer_sq = Eigen::Matrix3d::Zero();
  int n = 0;
  void add(const Eigen::Vector3d& x) {
    const Eigen::Matrix3d o = x * x.transpose();
    mean_outer += o;
    mean_outer_sq += o.cwiseProduct(o);
    ++n;
  }
  Eigen::Matrix3d covariance() const { return mean_outer / n; }
  Eigen::Matrix3d standardError() const {
    const Eigen::Matrix3d m = covariance();
    return ((mean_outer_sq / n - m.cwiseProduct(m)) / n).cwiseSqrt();
  }
};

/// Every entry within 4 standard errors of `expected` I (a false failure rate of about
/// 6e-5 per entry), and the standard error itself small enough that a wrong constant
/// (e.g. 0.25 instead of 5/18) could not pass.
void expectIsotropic(const CovarianceEstimate& est, double expected, const char* what) {
  const Eigen::Matrix3d C = est.covariance();
  const Eigen::Matrix3d se = est.standardError();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double target = i == j ? expected : 0.0;
      EXPECT_NEAR(C(i, j), target, 4 * se(i, j))
          << what << " C(" << i << "," << j << "), se " << se(i, j);
      EXPECT_LT(se(i, j), 2e-3) << what;
    }
  }
}

// Test 2 (docs/math.md section 6.2) with 2e5 draws: E[v~0 v~0^T] = 5/18 I (the paper's 0.277 I)
// and E[d0 d0^T] = kInitialLogChartVariance I for d0 = shortestBoxminus(f, f0).
TYPED_TEST(CoreInitializationTest, MonteCarloCovariances) {
  Random rng(72);
  CovarianceEstimate vec_part, log_chart;
  constexpr int kSamples = 200000;
  for (int i = 0; i < kSamples; ++i) {
    const auto d = TestFixture::draw(rng);
    vec_part.add(TestFixture::vectorError(d));
    log_chart.add(d.f.shortestBoxminus(d.f0).template cast<double>());
  }
  // Printed so that the measured figures can be quoted (docs/core.md).
  std::cout << "Test 2, N = " << kSamples << ": vector-part diag "
            << vec_part.covariance().diagonal().transpose()
            << " (5/18 = " << kInitialVectorPartVariance << ", se "
            << vec_part.standardError()(0, 0) << "); log-chart diag "
            << log_chart.covariance().diagonal().transpose() << " (constant "
            << kInitialLogChartVariance << ", se " << log_chart.standardError()(0, 0) << ")\n";
  expectIsotropic(vec_part, kInitialVectorPartVariance, "vector part");
  expectIsotropic(log_chart, kInitialLogChartVariance, "log chart");
  // The two constants are far apart at this sample size: a filter using the wrong one is
  // detectably inconsistent.
  EXPECT_GT(std::abs(log_chart.covariance().trace() / 3 - kInitialVectorPartVariance),
            50 * log_chart.standardError().diagonal().maxCoeff());
  EXPECT_NEAR(kInitialVectorPartVariance, 0.2777777777777778, 1e-15);
}

TYPED_TEST(CoreInitializationTest, InitialCovariance) {
  using M3 = typename TestFixture::M3;
  EXPECT_EQ(initialCovariance<TypeParam>(InitialErrorChart::kVectorPart),
            M3(TypeParam(kInitialVectorPartVariance) * M3::Identity()));
  EXPECT_EQ(initialCovariance<TypeParam>(InitialErrorChart::kLogChart),
            M3(TypeParam(kInitialLogChartVariance) * M3::Identity()));
  EXPECT_EQ(initialCovariance<TypeParam>(),
            initialCovariance<TypeParam>(InitialErrorChart::kLogChart));
}

}  // namespace
}  // namespace quatfeat
