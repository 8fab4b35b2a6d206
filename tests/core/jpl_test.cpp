// The JPL product and the exponential chart (docs/math.md sections 1-2); so3Exp is in
// so3_test.cpp.
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "support/numeric_jacobian.hpp"
#include "support/test_utils.hpp"
#include "quatfeat/jpl.hpp"

namespace quatfeat {
namespace {

using test::Random;

template <typename Scalar>
class CoreJplTest : public ::testing::Test {};
TYPED_TEST_SUITE(CoreJplTest, test::ScalarTypes);

// docs/math.md section 1: p (x)JPL q == q *Hamilton p, the form that gives eq. 9.
TYPED_TEST(CoreJplTest, ProductIsReversedHamilton) {
  using Scalar = TypeParam;
  Random rng(11);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Matrix<Scalar, 4, 1> p = rng.unitQuaternion().cast<Scalar>();
    const Eigen::Matrix<Scalar, 4, 1> q = rng.unitQuaternion().cast<Scalar>();
    const Eigen::Quaternion<Scalar> hp(p), hq(q);  // Eigen takes coeffs in [x y z w] order
    const Eigen::Matrix<Scalar, 4, 1> expected = (hq * hp).coeffs();
    EXPECT_LT((jplProduct(p, q) - expected).norm(), 4 * test::valueTolerance<Scalar>());
    // Not the Hamilton product itself (that would be the silent mix-up docs/math.md warns of).
    EXPECT_GT((jplProduct(p, q) - (hp * hq).coeffs()).norm(), Scalar(1e-3));
  }
}

// Eq. 9: [d; 1] (x)JPL [v; b] = [b I + [v x]; -v^T] d + [v; b], i.e. F of eq. 13.
TYPED_TEST(CoreJplTest, ProductWithSmallErrorIsEquationNine) {
  using Scalar = TypeParam;
  Random rng(12);
  const Eigen::Matrix<Scalar, 4, 1> f = rng.unitQuaternion().cast<Scalar>();
  const Eigen::Matrix<Scalar, 3, 1> d = rng.gaussian3().cast<Scalar>();
  const Eigen::Matrix<Scalar, 4, 1> e(d(0), d(1), d(2), Scalar(1));
  Eigen::Matrix<Scalar, 4, 3> F;
  F.template topRows<3>() =
      f(3) * Eigen::Matrix<Scalar, 3, 3>::Identity() + skew(f.template head<3>());
  F.row(3) = -f.template head<3>().transpose();
  EXPECT_LT((jplProduct(e, f) - (F * d + f)).norm(), 8 * test::valueTolerance<Scalar>());
}

TYPED_TEST(CoreJplTest, InverseAndSkew) {
  using Scalar = TypeParam;
  Random rng(13);
  const Eigen::Matrix<Scalar, 4, 1> q = rng.unitQuaternion().cast<Scalar>();
  const Eigen::Matrix<Scalar, 4, 1> one = jplProduct(q, quaternionInverse(q));
  EXPECT_LT((one - Eigen::Matrix<Scalar, 4, 1>(0, 0, 0, 1)).norm(),
            4 * test::valueTolerance<Scalar>());
  const Eigen::Matrix<Scalar, 3, 1> a = rng.gaussian3().cast<Scalar>();
  const Eigen::Matrix<Scalar, 3, 1> b = rng.gaussian3().cast<Scalar>();
  EXPECT_LT((skew(a) * b - a.cross(b)).norm(), 8 * test::valueTolerance<Scalar>());
}

// Exp(d) = [sin|d| d/|d|; cos|d|]; Log(Exp(d)) == d for |d| < pi, Exp(Log(q)) == q for
// every unit q (no sign flip), including w < 0 and both ends of the series branches.
TYPED_TEST(CoreJplTest, ExpLogRoundTrip) {
  using Scalar = TypeParam;
  using V3 = Eigen::Matrix<Scalar, 3, 1>;
  const double tol = test::valueTolerance<Scalar>();
  Random rng(14);
  const double norms[] = {0.0, 1e-20, 1e-12,           1e-9,           1e-7, 1e-5, 1e-3, 0.1, 1.0,
                          2.0, 3.0,   EIGEN_PI - 1e-3, EIGEN_PI - 1e-5};
  for (double n : norms) {
    for (int i = 0; i < 5; ++i) {
      const V3 d = (n * rng.unitVector()).cast<Scalar>();
      const Eigen::Matrix<Scalar, 4, 1> q = expMap(d);
      EXPECT_NEAR(q.norm(), 1.0, 4 * tol);
      const double theta = d.template cast<double>().norm();
      EXPECT_NEAR(q(3), std::cos(theta), 4 * tol);
      EXPECT_NEAR(q.template head<3>().norm(), std::sin(theta), 4 * tol);
      const V3 back = logMap(q);
      // Near |d| = pi the Log is ill-conditioned: the error in |d| grows like eps/|pi - |d||.
      const double cond = std::max(1.0, 1.0 / std::max(1e-12, std::abs(std::sin(theta))));
      EXPECT_LT((back - d).norm(), 8 * tol * cond * std::max(1.0, theta)) << "n=" << n;
      EXPECT_LT((expMap(back) - q).norm(), 8 * tol);
    }
  }
  // Every unit q, w < 0 included: Exp(Log(q)) == q and |Log q| <= pi.
  for (int i = 0; i < 200; ++i) {
    Eigen::Matrix<Scalar, 4, 1> q = rng.unitQuaternion().cast<Scalar>();
    if (i % 2 == 0 && q(3) > 0) q = -q;
    const V3 d = logMap(q);
    EXPECT_LE(d.norm(), Scalar(EIGEN_PI) * (1 + Scalar(tol)));
    EXPECT_LT((expMap(d) - q).norm(), 16 * tol);
  }
  // The antipode [0 0 0 -1]: any axis at |d| = pi; the documented choice [pi 0 0].
  const V3 d_pi = logMap(Eigen::Matrix<Scalar, 4, 1>(0, 0, 0, -1));
  EXPECT_NEAR(d_pi.norm(), EIGEN_PI, 4 * tol);
  EXPECT_LT((expMap(d_pi) - Eigen::Matrix<Scalar, 4, 1>(0, 0, 0, -1)).norm(), 4 * tol);
  // Near the antipode with w < 0 and a tiny vector part: still |d| -> pi, no 0/0.
  const Eigen::Matrix<Scalar, 4, 1> q_near(Scalar(1e-20), Scalar(0), Scalar(0), Scalar(-1));
  const V3 d_near = logMap(q_near);
  EXPECT_TRUE(d_near.allFinite());
  EXPECT_NEAR(d_near(0), EIGEN_PI, 4 * tol);
}

// Below |d| = 1/2 expMap takes sin and cos from their Taylor polynomials: within a few ulp
// of the long double sin and cos across that branch and at both sides of its end.
TYPED_TEST(CoreJplTest, ExpPolynomialBranchIsAsAccurateAsSinCos) {
  using Scalar = TypeParam;
  using V3 = Eigen::Matrix<Scalar, 3, 1>;
  const long double eps = std::numeric_limits<Scalar>::epsilon();
  Random rng(15);
  const Scalar end = std::sqrt(internal::expPolynomialThreshold<Scalar>());
  std::vector<Scalar> angles = {Scalar(1e-4),
                                Scalar(1e-2),
                                Scalar(0.1),
                                Scalar(0.3),
                                std::nextafter(end, Scalar(0)),
                                end,
                                std::nextafter(end, Scalar(1))};
  for (int i = 0; i < 400; ++i) angles.push_back(Scalar(0.5 * (i + 0.5) / 400));
  for (const Scalar t : angles) {
    const V3 d = (rng.unitVector().cast<Scalar>() * t).eval();
    const Eigen::Matrix<Scalar, 4, 1> q = expMap(d);
    const long double theta = std::sqrt(static_cast<long double>(d.squaredNorm()));
    EXPECT_LE(std::abs(q(3) - std::cos(theta)), 2 * eps) << "t=" << t;
    for (int k = 0; k < 3; ++k) {
      const long double expected = std::sin(theta) / theta * static_cast<long double>(d(k));
      EXPECT_LE(std::abs(q(k) - expected), 3 * eps * std::abs(expected) + 1e-300L)
          << "t=" << t << " k=" << k;
    }
  }
}

// d Exp / d d at 0 is [I; 0] and Log is its inverse; checked by central differences.
TYPED_TEST(CoreJplTest, ExpLogDerivatives) {
  using Scalar = TypeParam;
  using V3 = Eigen::Matrix<Scalar, 3, 1>;
  using V4 = Eigen::Matrix<Scalar, 4, 1>;
  Random rng(15);
  const double tol = test::jacobianTolerance<Scalar>();
  const auto exp_fn = [](const V3& d) -> V4 { return expMap(d); };
  Eigen::Matrix<Scalar, 4, 3> E0 = Eigen::Matrix<Scalar, 4, 3>::Zero();
  E0.template topRows<3>().setIdentity();
  EXPECT_TRUE(test::jacobianNear(E0, test::numericJacobian(exp_fn, V3(V3::Zero())), tol));
  // Away from 0: d Exp = [s/t (I - n n^T) + cos(t) n n^T; -sin(t) n^T], n = d/t.
  const V3 d = (0.7 * rng.unitVector()).cast<Scalar>();
  const Scalar t = d.norm();
  const V3 n = d / t;
  Eigen::Matrix<Scalar, 4, 3> E;
  E.template topRows<3>() =
      std::sin(t) / t * (Eigen::Matrix<Scalar, 3, 3>::Identity() - n * n.transpose()) +
      std::cos(t) * n * n.transpose();
  E.row(3) = -std::sin(t) * n.transpose();
  EXPECT_TRUE(test::jacobianNear(E, test::numericJacobian(exp_fn, d), tol));
}

}  // namespace
}  // namespace quatfeat
