// SO(3) (quatfeat/so3.hpp): so3Exp against Eigen's AngleAxis, so3Log as its inverse (small
// angles, near and at pi), the left and right Jacobians against central differences, their
// identities, and the accuracy of the shared coefficients, in float and double.
#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "support/numeric_jacobian.hpp"
#include "support/test_utils.hpp"
#include "quatfeat/so3.hpp"

namespace quatfeat {
namespace {

using test::Random;

template <typename Scalar>
class CoreSo3Test : public ::testing::Test {
 public:
  using V3 = Eigen::Matrix<Scalar, 3, 1>;
  using M3 = Eigen::Matrix<Scalar, 3, 3>;
  static constexpr double kEps = std::numeric_limits<Scalar>::epsilon();

  /// The angles every test runs at: zero, both sides of the series thresholds, ordinary
  /// angles, and close to pi (as close as the type resolves).
  static std::vector<double> angles() {
    std::vector<double> a = {0.0, 1e-12, 1e-9, 1e-6, 1e-4, 1e-2, 0.3, 0.7, 0.71, 1.0, 2.0, 3.0};
    a.push_back(kPi<double> - 1e-3);
    if (std::is_same<Scalar, double>::value) a.push_back(kPi<double> - 1e-6);
    return a;
  }
  /// A rotation vector of the given angle about a random axis.
  static V3 rotationVector(Random& rng, double angle) {
    return (angle * rng.unitVector()).cast<Scalar>();
  }
  /// Tolerance of values computed in a few dozen operations.
  static double tol() { return 8 * test::valueTolerance<Scalar>(); }
};
TYPED_TEST_SUITE(CoreSo3Test, test::ScalarTypes);

// so3Exp(theta) equals Eigen's AngleAxis and is (I + [theta x]) to first order.
TYPED_TEST(CoreSo3Test, ExpMatchesAngleAxis) {
  using Scalar = TypeParam;
  Random rng(16);
  const double norms[] = {0.0, 1e-12, 1e-8, 1e-5, 3e-4, 1e-3, 0.5, 2.0, 3.1};
  for (double n : norms) {
    const Eigen::Vector3d axis = rng.unitVector();
    const Eigen::Matrix<Scalar, 3, 1> theta = (n * axis).cast<Scalar>();
    const Eigen::Matrix3d expected = Eigen::AngleAxisd(n, axis).toRotationMatrix();
    const Eigen::Matrix<Scalar, 3, 3> R = so3Exp(theta);
    // Across the series threshold and the range where 1 - cos(t) cancels.
    EXPECT_LT((R.template cast<double>() - expected).cwiseAbs().maxCoeff(),
              4 * test::valueTolerance<Scalar>())
        << "|theta| = " << n;
  }
}

// so3Log(so3Exp(theta)) == theta for |theta| < pi, and so3Exp(so3Log(R)) == R for random
// rotations; both to rounding (the error of Log near pi is absolute, a few eps).
TYPED_TEST(CoreSo3Test, ExpLogRoundTrip) {
  using Scalar = TypeParam;
  using V3 = typename TestFixture::V3;
  using M3 = typename TestFixture::M3;
  Random rng(17);
  const double tol = TestFixture::tol();
  for (const double angle : TestFixture::angles()) {
    for (int i = 0; i < 20; ++i) {
      const V3 theta = TestFixture::rotationVector(rng, angle);
      const V3 back = so3Log(so3Exp(theta));
      EXPECT_LE((back - theta).template cast<double>().norm(), tol * std::max(1.0, angle))
          << "|theta| = " << angle << ": " << theta.transpose() << " -> " << back.transpose();
    }
  }
  EXPECT_EQ(so3Log(M3::Identity().eval()), V3::Zero());
  for (int i = 0; i < 200; ++i) {
    const M3 R = rng.rotation<Scalar>();
    const V3 theta = so3Log(R);
    EXPECT_LE(theta.template cast<double>().norm(), kPi<double> * (1 + tol));
    EXPECT_LE((so3Exp(theta) - R).template cast<double>().cwiseAbs().maxCoeff(), tol);
  }
}

// At |theta| = pi, theta and -theta are the same rotation: Log returns one of them.
TYPED_TEST(CoreSo3Test, LogAtPi) {
  using Scalar = TypeParam;
  using V3 = typename TestFixture::V3;
  using M3 = typename TestFixture::M3;
  Random rng(18);
  const double tol = TestFixture::tol();
  M3 half_turn_x = M3::Zero();
  half_turn_x.diagonal() << Scalar(1), Scalar(-1), Scalar(-1);
  const V3 t_x = so3Log(half_turn_x);
  EXPECT_NEAR(std::abs(double(t_x(0))), kPi<double>, tol);
  EXPECT_EQ(t_x(1), Scalar(0));
  EXPECT_EQ(t_x(2), Scalar(0));
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d axis = rng.unitVector();
    const M3 R = Eigen::AngleAxisd(kPi<double>, axis).toRotationMatrix().cast<Scalar>();
    const V3 theta = so3Log(R);
    EXPECT_NEAR(theta.template cast<double>().norm(), kPi<double>, tol);
    EXPECT_NEAR(std::abs(theta.template cast<double>().normalized().dot(axis)), 1.0, tol);
    EXPECT_LE((so3Exp(theta) - R).template cast<double>().cwiseAbs().maxCoeff(), tol);
  }
}

// so3Log has the bits of Eigen::AngleAxis(R).angle() * axis() above the series threshold
// (the former Log of the VIO app).
TYPED_TEST(CoreSo3Test, LogIsEigenAngleAxis) {
  using Scalar = TypeParam;
  using V3 = typename TestFixture::V3;
  using M3 = typename TestFixture::M3;
  Random rng(19);
  for (const double angle : TestFixture::angles()) {
    if (angle < 1e-4) continue;  // Eigen's float formula meets our series threshold at ~1e-4
    for (int i = 0; i < 20; ++i) {
      const M3 R = so3Exp(V3(TestFixture::rotationVector(rng, angle)));
      const Eigen::AngleAxis<Scalar> aa(R);
      const V3 expected = aa.angle() * aa.axis();
      EXPECT_EQ(so3Log(R), expected) << "|theta| = " << angle;
    }
  }
}

// J_l = d Log(Exp(theta + d) Exp(theta)^T) / d d and J_r = d Log(Exp(theta)^T Exp(theta + d)) / d d
// at d = 0, by central differences.
TYPED_TEST(CoreSo3Test, JacobiansMatchCentralDifferences) {
  using Scalar = TypeParam;
  using V3 = typename TestFixture::V3;
  using M3 = typename TestFixture::M3;
  Random rng(20);
  for (const double angle : TestFixture::angles()) {
    for (int i = 0; i < 5; ++i) {
      const V3 theta = TestFixture::rotationVector(rng, angle);
      const M3 R_t = so3Exp(theta).transpose();
      const auto left = [&](const V3& x) { return V3(so3Log(M3(so3Exp(x) * R_t))); };
      const auto right = [&](const V3& x) { return V3(so3Log(M3(R_t * so3Exp(x)))); };
      EXPECT_TRUE(test::jacobianNear(so3LeftJacobian(theta), test::numericJacobian(left, theta),
                                     test::jacobianTolerance<Scalar>()))
          << "|theta| = " << angle;
      EXPECT_TRUE(test::jacobianNear(so3RightJacobian(theta), test::numericJacobian(right, theta),
                                     test::jacobianTolerance<Scalar>()))
          << "|theta| = " << angle;
    }
  }
}

// J_r(theta) = J_l(-theta) (bit for bit) = J_l(theta)^T and Exp(theta) J_r(theta) = J_l(theta);
// J_l = I + [theta x] / 2 to first order.
TYPED_TEST(CoreSo3Test, JacobianIdentities) {
  using Scalar = TypeParam;
  using V3 = typename TestFixture::V3;
  using M3 = typename TestFixture::M3;
  Random rng(21);
  const double tol = TestFixture::tol();
  for (const double angle : TestFixture::angles()) {
    const V3 theta = TestFixture::rotationVector(rng, angle);
    const M3 J_l = so3LeftJacobian(theta);
    const M3 J_r = so3RightJacobian(theta);
    EXPECT_EQ(J_r, so3LeftJacobian(V3(-theta)));
    EXPECT_LE((J_l.transpose() - J_r).template cast<double>().cwiseAbs().maxCoeff(), tol);
    EXPECT_LE((so3Exp(theta) * J_r - J_l).template cast<double>().cwiseAbs().maxCoeff(), tol);
  }
  const V3 small = TestFixture::rotationVector(rng, 1e-5);
  const M3 first_order = M3::Identity() + skew(small) / Scalar(2);
  EXPECT_LE((so3LeftJacobian(small) - first_order).template cast<double>().cwiseAbs().maxCoeff(),
            1e-10 + 2 * TestFixture::kEps);
}

// a = sin t / t, b = (1 - cos t) / t^2, c = (t - sin t) / t^3 to a few ulps against long
// double references (series where they cancel), across every branch.
TYPED_TEST(CoreSo3Test, CoefficientsAreAccurate) {
  using Scalar = TypeParam;
  using LD = long double;
  const double eps = TestFixture::kEps;
  for (double lt = -10.0; lt <= std::log10(3.1); lt += 0.001) {
    const Scalar t2 = Scalar(std::pow(10.0, 2 * lt));
    const internal::So3Coefficients<Scalar> k = internal::so3Coefficients(t2);
    const LD x = LD(t2);
    const LD t = std::sqrt(x);
    LD a = std::sin(t) / t, b = (1 - std::cos(t)) / x, c = (t - std::sin(t)) / (x * t);
    if (t < 0.5L) {  // the Taylor series: no cancellation
      a = b = c = 0;
      LD term_a = 1, term_b = LD(0.5), term_c = LD(1) / 6;
      for (int n = 0; n < 20; ++n) {
        a += term_a;
        b += term_b;
        c += term_c;
        term_a *= -x / LD((2 * n + 2) * (2 * n + 3));
        term_b *= -x / LD((2 * n + 3) * (2 * n + 4));
        term_c *= -x / LD((2 * n + 4) * (2 * n + 5));
      }
    }
    const auto ulps = [&](Scalar got, LD ref) {
      return double(std::abs(LD(got) - ref) / ref) / eps;
    };
    if (t < 2.5L) {  // sin is ill-conditioned near pi
      EXPECT_LE(ulps(k.a, a), 8.0) << "t = " << double(t);
    }
    EXPECT_LE(ulps(k.b, b), 8.0) << "t = " << double(t);
    EXPECT_LE(ulps(k.c, c), 8.0) << "t = " << double(t);
  }
}

}  // namespace
}  // namespace quatfeat
