// The LM solver of eq. 38-39 and the sphere baseline: Jacobians against central differences
// through boxplus, exact recovery from noise-free data, and the covariance's domain.
#include "triangulation/lm.hpp"

#include <array>
#include <cmath>

#include <gtest/gtest.h>

#include "support/numeric_jacobian.hpp"
#include "quatfeat/feature_quaternion.hpp"
#include "quatfeat/parameterizations.hpp"
#include "triangulation/sphere_point.hpp"

namespace quatfeat::triangulation {
namespace {

// Two cameras aligned with W, baseline 1, observing p without noise (eq. 37, eta = 0).
std::array<View, 2> noiseFreeViews(const Eigen::Vector3d& p) {
  std::array<View, 2> views;
  views[1].p_W_C = Eigen::Vector3d(1.0, 0.0, 0.0);
  for (View& v : views) {
    const Eigen::Vector3d r = p - v.p_W_C;
    v.y = r.head<2>() / r.z();
  }
  return views;
}

template <typename P>
class TriangulationLmTyped : public ::testing::Test {};

#ifdef QUATFEAT_TRIANGULATION_HAVE_SPHERE
using Parameterizations = ::testing::Types<CartesianPoint<double>, InverseDepthPoint<double>,
                                           FeatureQuaternion<double>, SpherePoint>;
#else
using Parameterizations =
    ::testing::Types<CartesianPoint<double>, InverseDepthPoint<double>, FeatureQuaternion<double>>;
#endif
TYPED_TEST_SUITE(TriangulationLmTyped, Parameterizations);

TYPED_TEST(TriangulationLmTyped, JacobianMatchesCentralDifferences) {
  using P = TypeParam;
  // Near, far, lateral and behind-the-first-camera points, all projectable in both views.
  const Eigen::Vector3d points[] = {
      {0.5, 0.0, 10.0}, {0.3, -0.2, 1000.0}, {-3.0, 2.0, 5.0}, {0.5, 0.1, -20.0}};
  for (const Eigen::Vector3d& p : points) {
    const std::array<View, 2> views = noiseFreeViews(Eigen::Vector3d(0.4, 0.1, 30.0));
    const P x = P::FromPoint(p);
    Eigen::Vector4d r;
    Eigen::Matrix<double, 4, 3> J;
    ASSERT_TRUE(stackedResiduals(x, views, &r, &J));
    // d y^ / d delta = -d r / d delta, differenced through the parameterization's boxplus.
    const auto predicted = [&](const P& xi) {
      Eigen::Vector4d ri;
      Eigen::Matrix<double, 4, 3> Ji;
      EXPECT_TRUE(stackedResiduals(xi, views, &ri, &Ji));
      return Eigen::Vector4d(-ri);
    };
    const Eigen::Matrix<double, 4, 3> numeric = test::numericJacobian(predicted, x);
    // Scale-aware: entries span many orders of magnitude at depth 1000.
    const double scale = numeric.cwiseAbs().maxCoeff();
    EXPECT_LE((J - numeric).cwiseAbs().maxCoeff(), 1e-6 * scale)
        << P::name() << " at " << p.transpose() << "\nanalytic\n"
        << J << "\nnumeric\n"
        << numeric;
  }
}

TYPED_TEST(TriangulationLmTyped, NoiseFreeDataGiveTheTruth) {
  using P = TypeParam;
  const Eigen::Vector3d p(0.5, 0.2, 10.0);
  const std::array<View, 2> views = noiseFreeViews(p);
  // Start on the exact ray at twice the depth; a Cartesian start that far out converges
  // within 100 fixed-lambda iterations only at this short range (the paper's point).
  const P x0 = P::FromPoint(2.0 * p);
  int calls = 0;
  const LmResult<P> lm = solveLevenbergMarquardt(x0, views, LmOptions{1e-5, 100},
                                                 [&](int k, const P&) { EXPECT_EQ(k, ++calls); });
  ASSERT_TRUE(lm.ok);
  EXPECT_EQ(lm.iterations_done, 100);
  EXPECT_EQ(calls, 100);
  const Eigen::Vector4d X = lm.estimate.homogeneous();
  const Eigen::Vector3d p_hat = X.head<3>() / X(3);
  EXPECT_LT((p_hat - p).norm(), 1e-8 * p.norm()) << P::name() << " " << p_hat.transpose();
  EXPECT_LT(lm.final.cost, 1e-20);
  Eigen::Matrix3d cov;
  EXPECT_TRUE(covarianceFromInformation(lm.final.JtJ, 1e-4, &cov));
  EXPECT_TRUE(cov.allFinite());
  EXPECT_GT(cov.determinant(), 0.0);
}

TEST(TriangulationLm, StopsOnThePrincipalPlane) {
  // A point with z = 0 in camera 1 cannot be projected: the solver must stop, not NaN.
  const std::array<View, 2> views = noiseFreeViews(Eigen::Vector3d(0.5, 0.0, 10.0));
  const CartesianPoint<double> x0 =
      CartesianPoint<double>::FromPoint(Eigen::Vector3d(1.0, 1.0, 0.0));
  const LmResult<CartesianPoint<double>> lm =
      solveLevenbergMarquardt(x0, views, LmOptions{}, [](int, const CartesianPoint<double>&) {});
  EXPECT_FALSE(lm.ok);
  EXPECT_EQ(lm.iterations_done, 0);
}

TEST(TriangulationLm, CovarianceNeedsPositiveDefiniteInformation) {
  Eigen::Matrix3d P = Eigen::Matrix3d::Constant(7.0);
  Eigen::Matrix3d singular = Eigen::Matrix3d::Zero();
  singular(0, 0) = 1.0;
  singular(1, 1) = 1.0;
  EXPECT_FALSE(covarianceFromInformation(singular, 1.0, &P));
  EXPECT_EQ(P(0, 0), 7.0);  // untouched
  const Eigen::Matrix3d info = Eigen::Vector3d(4.0, 1.0, 0.25).asDiagonal();
  ASSERT_TRUE(covarianceFromInformation(info, 2.0, &P));
  EXPECT_TRUE(P.isApprox(Eigen::Matrix3d(Eigen::Vector3d(1.0, 4.0, 16.0).asDiagonal()), 1e-14));
}

#ifdef QUATFEAT_TRIANGULATION_HAVE_SPHERE
TEST(TriangulationSphere, WrapsSphereManifold) {
  const SpherePoint x = SpherePoint::FromPoint(Eigen::Vector3d(0.3, -0.4, 12.0));
  EXPECT_NEAR(x.homogeneous().norm(), 1.0, 1e-15);
  EXPECT_TRUE(x.point().isApprox(Eigen::Vector3d(0.3, -0.4, 12.0), 1e-14));
  const Eigen::Vector3d d(0.01, -0.02, 0.03);
  const SpherePoint y = x.boxplus(d);
  EXPECT_TRUE(y.boxminus(x).isApprox(d, 1e-12));
  // The plus Jacobian is the derivative of homogeneous() through boxplus.
  const auto hom = [](const SpherePoint& s) { return s.homogeneous(); };
  EXPECT_TRUE(test::jacobianNear(x.homogeneousJacobian(), test::numericJacobian(hom, x), 1e-8));
  EXPECT_THROW(SpherePoint::FromHomogeneous(Eigen::Vector4d::Zero()), std::invalid_argument);
}

TEST(TriangulationSphere, NativeErrorIgnoresTheSign) {
  const SpherePoint truth = SpherePoint::FromPoint(Eigen::Vector3d(1.0, 2.0, 30.0));
  const SpherePoint est = truth.boxplus(Eigen::Vector3d(1e-3, -2e-3, 5e-4));
  const SpherePoint flipped = SpherePoint::FromHomogeneous(-truth.homogeneous());
  const Eigen::Vector3d e = nativeError(truth, est);
  EXPECT_TRUE(nativeError(flipped, est).isApprox(e, 1e-12));
  EXPECT_TRUE(est.boxplus(e).homogeneous().isApprox(truth.homogeneous(), 1e-12));
}
#endif

}  // namespace
}  // namespace quatfeat::triangulation
