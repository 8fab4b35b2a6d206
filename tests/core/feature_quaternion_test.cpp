// FeatureQuaternion: conversions, the chart (boxplus/boxminus), F, eq. 10-12 and every
// throwing factory (paper eq. 2-13, docs/math.md sections 1-2).
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "support/numeric_jacobian.hpp"
#include "support/test_utils.hpp"

namespace quatfeat {
namespace {

using test::Random;

template <typename Scalar>
class CoreFeatureQuaternionTest : public test::TypedFixture<Scalar> {
 protected:
  using Base = test::TypedFixture<Scalar>;
  using Base::tol;
  using typename Base::FQ;
  using typename Base::M3;
  using typename Base::V3;
  using typename Base::V4;
  static Scalar inf() { return std::numeric_limits<Scalar>::infinity(); }
  static Scalar nan() { return std::numeric_limits<Scalar>::quiet_NaN(); }
  /// f = [u sin(phi); cos(phi)], the form of eq. 6.
  static FQ fromAngle(const Eigen::Vector3d& u, double phi) {
    return FQ::FromCoeffs(Eigen::Vector4d(u(0) * std::sin(phi), u(1) * std::sin(phi),
                                          u(2) * std::sin(phi), std::cos(phi))
                              .cast<Scalar>());
  }
  /// Relative distance of two points.
  static double relDiff(const V3& a, const Eigen::Vector3d& b) {
    return (a.template cast<double>() - b).norm() / std::max(1.0, b.norm());
  }
};
TYPED_TEST_SUITE(CoreFeatureQuaternionTest, test::ScalarTypes);

// The unit-norm policy: within the tolerance of 1 (either side) is accepted and normalized;
// beyond it, zero and non-finite coefficients are refused, by IsUnitCoeffs and FromUnitCoeffs
// alike; FromCoeffs still normalizes any finite non-zero vector.
TYPED_TEST(CoreFeatureQuaternionTest, UnitNormPolicyAcceptsRoundingAndRefusesTheRest) {
  using FQ = typename TestFixture::FQ;
  using V4 = typename TestFixture::V4;
  using Scalar = TypeParam;
  const Scalar tolerance = FQ::UnitNormTolerance();
  EXPECT_EQ(tolerance, (std::is_same<Scalar, float>::value ? Scalar(1e-4) : Scalar(1e-6)));
  const V4 unit = V4(1, 2, 2, 4) / Scalar(5);
  for (const Scalar scale : {Scalar(1), Scalar(1) + tolerance / 2, Scalar(1) - tolerance / 2}) {
    const V4 c = unit * scale;
    EXPECT_TRUE(FQ::IsUnitCoeffs(c)) << scale;
    const FQ f = FQ::FromUnitCoeffs(c);
    EXPECT_NEAR(f.coeffs().norm(), Scalar(1), 4 * std::numeric_limits<Scalar>::epsilon());
    EXPECT_LT((f.coeffs() - unit).norm(), tolerance);
  }
  for (const Scalar scale :
       {Scalar(1) + 3 * tolerance, Scalar(1) - 3 * tolerance, Scalar(2), Scalar(0)}) {
    const V4 c = unit * scale;
    EXPECT_FALSE(FQ::IsUnitCoeffs(c)) << scale;
    EXPECT_THROW(FQ::FromUnitCoeffs(c), std::invalid_argument) << scale;
  }
  EXPECT_NO_THROW(FQ::FromCoeffs(unit * Scalar(2)));
  for (const Scalar bad :
       {std::numeric_limits<Scalar>::quiet_NaN(), std::numeric_limits<Scalar>::infinity()}) {
    V4 c = unit;
    c(1) = bad;
    EXPECT_FALSE(FQ::IsUnitCoeffs(c));
    EXPECT_THROW(FQ::FromUnitCoeffs(c), std::invalid_argument);
  }
  try {
    FQ::FromUnitCoeffs(unit * Scalar(2));
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not unit (|c| = 2"), std::string::npos) << e.what();
  }
}

TYPED_TEST(CoreFeatureQuaternionTest, DefaultIsTheOrigin) {
  const typename TestFixture::FQ f;
  EXPECT_EQ(f.coeffs(), typename TestFixture::V4(0, 0, 0, 1));
  EXPECT_EQ(f.point(), TestFixture::V3::Zero());
  EXPECT_FALSE(f.isAtInfinity());
  EXPECT_EQ(f.bearing(), TestFixture::V3::Zero());
}

// FromPoint / point() / bearing() / inverseDepth() round trip at depths 1e-3 .. 1e9.
TYPED_TEST(CoreFeatureQuaternionTest, PointRoundTripAtAllDepths) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  using V3 = typename TestFixture::V3;
  Random rng(21);
  for (double depth : test::kDepths) {
    for (int i = 0; i < 10; ++i) {
      const Eigen::Vector3d u = rng.unitVector();
      const Eigen::Vector3d p = depth * u;
      const FQ f = FQ::FromPoint(p.cast<Scalar>());
      // [p; 1] / sqrt(1 + |p|^2), unit norm, b > 0.
      EXPECT_NEAR(f.coeffs().template cast<double>().norm(), 1.0, 4 * TestFixture::tol());
      EXPECT_NEAR(f.w(), 1.0 / std::sqrt(1.0 + depth * depth),
                  4 * TestFixture::tol() / std::sqrt(1.0 + depth * depth));
      EXPECT_LT(TestFixture::relDiff(f.point(), p), 8 * TestFixture::tol()) << "depth " << depth;
      EXPECT_LT((f.bearing().template cast<double>() - u).norm(), 8 * TestFixture::tol());
      EXPECT_NEAR(f.inverseDepth(), 1.0 / depth, 8 * TestFixture::tol() / depth);
      EXPECT_FALSE(f.isAtInfinity());
      V3 q;
      ASSERT_TRUE(f.point(&q));
      EXPECT_EQ(q, f.point());
      // The same point from its inverse depth and from bearing and depth.
      EXPECT_TRUE(FQ::FromInverseDepth(u.cast<Scalar>(), Scalar(1.0 / depth))
                      .isApprox(f, Scalar(8 * TestFixture::tol())));
      EXPECT_TRUE(FQ::FromBearingDepth((3.0 * u).cast<Scalar>(), Scalar(depth))
                      .isApprox(f, Scalar(8 * TestFixture::tol())));
    }
  }
}

// A point at infinity: b = 0 exactly, direction kept, inverse depth 0, point() flagged.
TYPED_TEST(CoreFeatureQuaternionTest, PointsAtInfinity) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  using V3 = typename TestFixture::V3;
  Random rng(22);
  const Eigen::Vector3d u = rng.unitVector();
  const FQ f = FQ::FromBearing((5.0 * u).cast<Scalar>());
  EXPECT_EQ(f.w(), Scalar(0));
  EXPECT_LT((f.vec().template cast<double>() - u).norm(), 4 * TestFixture::tol());
  EXPECT_TRUE(f.isAtInfinity());
  EXPECT_EQ(f.inverseDepth(), Scalar(0));
  EXPECT_LT((f.bearing().template cast<double>() - u).norm(), 4 * TestFixture::tol());
  V3 p = V3::Constant(Scalar(7));
  EXPECT_FALSE(f.point(&p));
  EXPECT_EQ(p, V3::Constant(Scalar(7)));  // untouched
  // The same point from every factory that can express infinity.
  EXPECT_TRUE(FQ::FromInverseDepth(u.cast<Scalar>(), Scalar(0)).isApprox(f));
  EXPECT_TRUE(FQ::FromBearingDepth(u.cast<Scalar>(), TestFixture::inf()).isApprox(f));
  EXPECT_TRUE(FQ::FromBearingDepth(u.cast<Scalar>(), -TestFixture::inf()).isApprox(f));
  EXPECT_TRUE(initializeFromBearing(V3(u.cast<Scalar>())).isApprox(f));  // eq. 29
  // Tolerance of isAtInfinity: a point at depth 1e9 is "at infinity" at tolerance 1e-6.
  const FQ far = FQ::FromBearingDepth(u.cast<Scalar>(), Scalar(1e9));
  EXPECT_FALSE(far.isAtInfinity());
  EXPECT_TRUE(far.isAtInfinity(Scalar(1e-6)));
  EXPECT_FALSE(far.point(&p, Scalar(1e-6)));
}

// b < 0: the point v / b lies along -v; f and -f are the same point.
TYPED_TEST(CoreFeatureQuaternionTest, NegativeScalarPart) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  Random rng(23);
  for (int i = 0; i < 20; ++i) {
    Eigen::Vector4d c = rng.unitQuaternion();
    if (c(3) > 0) c = -c;
    const FQ f = FQ::FromCoeffs(c.cast<Scalar>());
    const FQ g = FQ::FromCoeffs((-c).cast<Scalar>());
    const Eigen::Vector3d p = c.head<3>() / c(3);
    EXPECT_LT(TestFixture::relDiff(f.point(), p), 8 * TestFixture::tol() / std::abs(c(3)));
    EXPECT_LT(TestFixture::relDiff(g.point(), p), 8 * TestFixture::tol() / std::abs(c(3)));
    EXPECT_LT((f.bearing().template cast<double>() - p.normalized()).norm(),
              8 * TestFixture::tol());
    EXPECT_TRUE(f.isApprox(g));
    EXPECT_TRUE(g.isApprox(f));
    EXPECT_NEAR(f.inverseDepth(), 1.0 / p.norm(),
                8 * TestFixture::tol() / std::abs(c(3)) / p.norm());
  }
  // Negative depth and negative inverse depth give the point behind.
  const Eigen::Vector3d u = rng.unitVector();
  const FQ behind = FQ::FromBearingDepth(u.cast<Scalar>(), Scalar(-4));
  EXPECT_LT(TestFixture::relDiff(behind.point(), -4 * u), 8 * TestFixture::tol());
  EXPECT_TRUE(FQ::FromInverseDepth(u.cast<Scalar>(), Scalar(-0.25))
                  .isApprox(behind, Scalar(8 * TestFixture::tol())));
  EXPECT_LT((behind.bearing().template cast<double>() + u).norm(), 8 * TestFixture::tol());
}

// phi near pi/2 (eq. 6-7): p = u tan(phi), up to 1/cos(phi) ~ 1e6 (float) / 1e12 (double),
// and across pi/2 the point jumps from +inf to behind.
TYPED_TEST(CoreFeatureQuaternionTest, AngleNearHalfPi) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  Random rng(24);
  const Eigen::Vector3d u = rng.unitVector();
  const double eps_max = std::is_same<Scalar, float>::value ? 1e-6 : 1e-12;
  for (double eps : {1e-1, 1e-3, 1e-6, 1e-9, 1e-12}) {
    if (eps < eps_max) continue;
    for (double phi : {EIGEN_PI / 2 - eps, EIGEN_PI / 2 + eps}) {
      const FQ f = TestFixture::fromAngle(u, phi);
      // cos(phi) ~ eps is stored with an absolute error of one ulp of 1, so the depth
      // tan(phi) carries a relative error of about ulp / eps.
      const double rel = 8 * TestFixture::tol() / eps;
      EXPECT_LT(TestFixture::relDiff(f.point(), std::tan(phi) * u), rel)
          << "phi = pi/2 + " << phi - EIGEN_PI / 2;
      EXPECT_EQ(f.w() > Scalar(0), phi < EIGEN_PI / 2);
      EXPECT_NEAR(f.inverseDepth(), std::abs(1 / std::tan(phi)), rel / std::abs(std::tan(phi)));
    }
  }
}

// The scaled normalization: inputs near the over- and underflow limits of Scalar.
TYPED_TEST(CoreFeatureQuaternionTest, ExtremeMagnitudesNormalize) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  using V3 = typename TestFixture::V3;
  using V4 = typename TestFixture::V4;
  const Scalar big = std::numeric_limits<Scalar>::max() / Scalar(4);
  const Scalar tiny = std::numeric_limits<Scalar>::min();  // smallest normal
  const V4 expected = V4(1, 2, 2, 4) / Scalar(5);
  EXPECT_LT((FQ::FromCoeffs(V4(1, 2, 2, 4) * big / Scalar(8)).coeffs() - expected).norm(),
            4 * TestFixture::tol());
  EXPECT_LT((FQ::FromCoeffs(V4(1, 2, 2, 4) * tiny).coeffs() - expected).norm(),
            4 * TestFixture::tol());
  const FQ far = FQ::FromPoint(V3(big, Scalar(0), Scalar(0)));
  EXPECT_TRUE(far.coeffs().allFinite());
  EXPECT_NEAR(far.coeffs()(0), 1.0, TestFixture::tol());
  EXPECT_GT(far.w(), Scalar(0));
  const FQ near = FQ::FromBearingDepth(V3(0, 0, 1), std::numeric_limits<Scalar>::denorm_min());
  EXPECT_EQ(near.w(), Scalar(1));
  EXPECT_GE(near.vec()(2), Scalar(0));
  const FQ near_id = FQ::FromInverseDepth(V3(0, 1, 0), big);
  EXPECT_NEAR(near_id.w(), 1.0, TestFixture::tol());
}

TYPED_TEST(CoreFeatureQuaternionTest, CastAndIsApprox) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  Random rng(25);
  for (int i = 0; i < 20; ++i) {
    const FQ f = rng.feature<Scalar>();
    const FeatureQuaterniond fd = f.template cast<double>();
    EXPECT_EQ(fd.coeffs(), f.coeffs().template cast<double>());
    const FeatureQuaternionf ff = f.template cast<float>();
    EXPECT_LT((ff.coeffs().template cast<double>() - fd.coeffs()).norm(), 1e-7);
    EXPECT_TRUE(ff.template cast<Scalar>().isApprox(f, Scalar(1e-6)));
    EXPECT_TRUE(f.isApprox(FQ::FromCoeffs(-f.coeffs())));
    // A different point is not approximately equal; neither is a nearby one at tight prec.
    EXPECT_FALSE(f.isApprox(rng.feature<Scalar>()));
    const FQ moved = f.boxplus(typename TestFixture::V3(Scalar(1e-3), 0, 0));
    EXPECT_FALSE(f.isApprox(moved, Scalar(1e-4)));
    EXPECT_TRUE(f.isApprox(moved, Scalar(1e-2)));
  }
}

// Every throwing factory of the class, each of its documented throws.
TYPED_TEST(CoreFeatureQuaternionTest, FactoriesThrowOnBadInput) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  using V3 = typename TestFixture::V3;
  using V4 = typename TestFixture::V4;
  const Scalar nan = TestFixture::nan();
  const Scalar inf = TestFixture::inf();
  const V3 ok(1, 2, 3);
  for (int k = 0; k < 3; ++k) {
    for (Scalar bad : {nan, inf, -inf}) {
      V3 b3 = ok;
      b3(k) = bad;
      EXPECT_THROW(FQ::FromPoint(b3), std::invalid_argument);
      EXPECT_THROW(FQ::FromBearing(b3), std::invalid_argument);
      EXPECT_THROW(FQ::FromInverseDepth(b3, Scalar(1)), std::invalid_argument);
      EXPECT_THROW(FQ::FromBearingDepth(b3, Scalar(1)), std::invalid_argument);
      EXPECT_THROW(initializeFromBearing(b3), std::invalid_argument);
    }
  }
  for (int k = 0; k < 4; ++k) {
    for (Scalar bad : {nan, inf, -inf}) {
      V4 b4(1, 2, 3, 4);
      b4(k) = bad;
      EXPECT_THROW(FQ::FromCoeffs(b4), std::invalid_argument);
    }
  }
  EXPECT_THROW(FQ::FromCoeffs(V4::Zero()), std::invalid_argument);
  EXPECT_THROW(FQ::FromBearing(V3::Zero()), std::invalid_argument);
  EXPECT_THROW(initializeFromBearing(V3(V3::Zero())), std::invalid_argument);
  EXPECT_THROW(FQ::FromInverseDepth(V3::Zero(), Scalar(1)), std::invalid_argument);
  EXPECT_THROW(FQ::FromBearingDepth(V3::Zero(), Scalar(1)), std::invalid_argument);
  EXPECT_THROW(FQ::FromInverseDepth(ok, nan), std::invalid_argument);
  EXPECT_THROW(FQ::FromInverseDepth(ok, inf), std::invalid_argument);
  EXPECT_THROW(FQ::FromBearingDepth(ok, nan), std::invalid_argument);
  // Valid edge inputs do not throw.
  EXPECT_NO_THROW(FQ::FromPoint(V3::Zero()));
  EXPECT_NO_THROW(FQ::FromBearingDepth(ok, Scalar(0)));
  EXPECT_TRUE(FQ::FromBearingDepth(ok, Scalar(0)).isApprox(FQ()));
}

// boxplus(x, boxminus(y, x)) == y for every pair (docs/math.md section 2, Ceres' invariant),
// and boxminus(boxplus(x, d), x) == d for |d| < pi.
TYPED_TEST(CoreFeatureQuaternionTest, BoxplusBoxminusInverse) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  using V3 = typename TestFixture::V3;
  Random rng(26);
  for (int i = 0; i < 300; ++i) {
    const FQ x = (i % 5 == 0) ? FQ::FromBearing(rng.unitVector<Scalar>()) : rng.feature<Scalar>();
    FQ y = rng.feature<Scalar>();
    if (i % 7 == 1) y = FQ::FromCoeffs(-x.coeffs());  // y = -x: |d| = pi
    if (i % 7 == 2) y = x.boxplus((1e-9 * rng.unitVector()).template cast<Scalar>());  // tiny step
    if (i % 7 == 3) y = x;
    const V3 d = y.boxminus(x);
    EXPECT_LE(d.norm(), Scalar(EIGEN_PI) * (1 + Scalar(TestFixture::tol())));
    // Exactly y, not -y (no sign identification in the chart).
    EXPECT_LT((x.boxplus(d).coeffs() - y.coeffs()).norm(), 16 * TestFixture::tol()) << i;
    // shortestBoxminus: the short way, |d| <= pi/2, y up to sign, independent of y's sign.
    const V3 s = y.shortestBoxminus(x);
    EXPECT_LE(s.norm(), Scalar(EIGEN_PI / 2) * (1 + Scalar(TestFixture::tol())));
    EXPECT_TRUE(x.boxplus(s).isApprox(y, Scalar(16 * TestFixture::tol())));
    EXPECT_LT((FQ::FromCoeffs(-y.coeffs()).shortestBoxminus(x) - s).norm(),
              16 * TestFixture::tol());
    EXPECT_LT((nativeError(y, x) - s).norm(), 16 * TestFixture::tol());
  }
  for (double n : {0.0, 1e-12, 1e-6, 0.5, 1.5, 3.0}) {
    const FQ x = rng.feature<Scalar>();
    const V3 d = (n * rng.unitVector()).cast<Scalar>();
    EXPECT_LT((x.boxplus(d).boxminus(x) - d).norm(), 16 * TestFixture::tol() * std::max(1.0, n))
        << n;
  }
}

// A finite d whose |d|^2 overflows (found by quatfeat-fuzz-core-<scalar>, both inputs
// replayed): boxplus used to give NaN. Exp(d) now takes |d| scaled.
TYPED_TEST(CoreFeatureQuaternionTest, BoxplusOfAHugeFiniteDeltaIsUnit) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  using V3 = typename TestFixture::V3;
  using V4 = typename TestFixture::V4;
  const Scalar big = std::numeric_limits<Scalar>::max();
  std::vector<std::pair<V4, V3>> cases = {
      {V4(0, 0, 0, 1), V3(big, 0, 0)},
      {V4(1, 2, 3, 4), V3(big / 2, -big / 2, big / 2)},  // |d| = 0.87 max
      {V4(0, 1, 0, 0), V3(std::sqrt(big) * 2, 0, 0)},    // |d|^2 just overflows
  };
  if (std::is_same_v<Scalar, float>) {
    cases.push_back(
        {V4(Scalar(-1.351777405721436e+23), Scalar(3.2e-43), Scalar(9.187e-40), Scalar(3.2e-43)),
         V3(Scalar(-2.220329982646663e+38), 0, 0)});
  } else {
    cases.push_back({V4(Scalar(4.04760295092e-312), Scalar(-5.486124068793689e+303),
                        Scalar(8.767237396100272e-191), Scalar(3.5279445393926336e+276)),
                     V3(Scalar(7.357237527588824e+274), 0, 0)});
  }
  for (const auto& [coeffs, d] : cases) {
    const FQ y = FQ::FromCoeffs(coeffs).boxplus(d);
    ASSERT_TRUE(y.coeffs().allFinite()) << d.transpose();
    EXPECT_NEAR(static_cast<double>(y.coeffs().norm()), 1.0, TestFixture::tol()) << d.transpose();
  }
}

// F = [b I + [v x]; -v^T] (eq. 13, 16): F^T F = I, F^T f = 0; F and F^T against central
// differences of boxplus and boxminus.
TYPED_TEST(CoreFeatureQuaternionTest, PlusAndMinusJacobians) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  using V3 = typename TestFixture::V3;
  using V4 = typename TestFixture::V4;
  Random rng(27);
  const double jtol = test::jacobianTolerance<Scalar>();
  for (int i = 0; i < 30; ++i) {
    FQ f = rng.feature<Scalar>();
    if (i == 0) f = FQ::FromBearing(rng.unitVector<Scalar>());
    if (i == 1) f = FQ::FromPoint(V3::Zero());
    if (i == 2) f = FQ::FromCoeffs(V4(0, 0, 0, -1));
    const Eigen::Matrix<Scalar, 4, 3> F = f.plusJacobian();
    // Written out, so that a transposed skew or a sign error in the header is caught.
    Eigen::Matrix<Scalar, 4, 3> F_expected;
    const V3 v = f.vec();
    const Scalar b = f.w();
    F_expected << b, -v(2), v(1),  //
        v(2), b, -v(0),            //
        -v(1), v(0), b,            //
        -v(0), -v(1), -v(2);
    EXPECT_EQ(F, F_expected);
    EXPECT_LT((F.transpose() * F - Eigen::Matrix<Scalar, 3, 3>::Identity()).norm(),
              8 * TestFixture::tol());
    EXPECT_LT((F.transpose() * f.coeffs()).norm(), 8 * TestFixture::tol());
    EXPECT_EQ(f.minusJacobian(), F.transpose());
    EXPECT_EQ(f.homogeneousJacobian(), F);
    // d coeffs(boxplus(f, d)) / d d at d = 0, in R^4.
    const auto plus_fn = [&f](const V3& d) -> V4 { return f.boxplus(d).coeffs(); };
    EXPECT_TRUE(test::jacobianNear(F, test::numericJacobian(plus_fn, V3(V3::Zero())), jtol));
    // d boxminus(y, f) / d y at y = f, y perturbed in R^4 (FromCoeffs renormalizes; the
    // radial direction is in the null space of F^T, so it does not matter).
    const auto minus_fn = [&f](const V4& y) -> V3 { return FQ::FromCoeffs(y).boxminus(f); };
    EXPECT_TRUE(
        test::jacobianNear(f.minusJacobian(), test::numericJacobian(minus_fn, f.coeffs()), jtol));
    // On the manifold: d boxminus(boxplus(f, d), f) / d d = I.
    const auto id_fn = [&f](const FQ& y) -> V3 { return y.boxminus(f); };
    EXPECT_TRUE(test::jacobianNear(Eigen::Matrix<Scalar, 3, 3>::Identity().eval(),
                                   test::numericJacobian(id_fn, f), jtol));
  }
}

// Eq. 10: f = [u~ sin phi~; cos phi~] (x)JPL [u^ sin phi^; cos phi^], which is
// boxplus(f^, phi~ u~) exactly. Its [v; b] are eq. 10's left half; dividing them gives
//   p = (tan phi^ u^ + tan phi~ u~ + tan phi~ tan phi^ [u^ x] u~) / (1 - tan phi^ tan phi~ u^.u~).
// The paper prints "- tan phi~ tan phi^ [u^ x] u~" in p_f, which contradicts its own v
// (+ sin phi^ sin phi~ [u^ x] u~): the sign of the cross term is an erratum, shown below.
Eigen::Vector3d equation10Point(const Eigen::Vector3d& uh, double ph, const Eigen::Vector3d& ut,
                                double pt, double cross_sign) {
  const double th = std::tan(ph), tt = std::tan(pt);
  return (th * uh + tt * ut + cross_sign * tt * th * uh.cross(ut)) / (1 - th * tt * uh.dot(ut));
}

TYPED_TEST(CoreFeatureQuaternionTest, Equation10UpdatedPoint) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  Random rng(28);
  int checked = 0;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d uh = rng.unitVector();
    const Eigen::Vector3d ut = rng.unitVector();
    const double ph = rng.uniform(-1.3, 1.3);
    const double pt = rng.uniform(0.0, 1.3);
    if (std::abs(1 - std::tan(ph) * std::tan(pt) * uh.dot(ut)) < 0.2) continue;  // moderate depth
    ++checked;
    const FQ fh = TestFixture::fromAngle(uh, ph);
    const FQ f = fh.boxplus((pt * ut).cast<Scalar>());
    // The error quaternion of this update is exactly [u~ sin phi~; cos phi~].
    const Eigen::Vector4d err(ut(0) * std::sin(pt), ut(1) * std::sin(pt), ut(2) * std::sin(pt),
                              std::cos(pt));
    EXPECT_LT((expMap((pt * ut).cast<Scalar>()).template cast<double>() - err).norm(),
              4 * TestFixture::tol());
    // Eq. 10, left half: v and b.
    const Eigen::Vector3d v = std::cos(pt) * std::sin(ph) * uh + std::cos(ph) * std::sin(pt) * ut +
                              std::sin(ph) * std::sin(pt) * uh.cross(ut);
    const double b = std::cos(ph) * std::cos(pt) - std::sin(ph) * std::sin(pt) * uh.dot(ut);
    EXPECT_LT((f.coeffs().template cast<double>() - Eigen::Vector4d(v(0), v(1), v(2), b)).norm(),
              16 * TestFixture::tol());
    const Eigen::Vector3d p = equation10Point(uh, ph, ut, pt, +1);
    EXPECT_LT(TestFixture::relDiff(f.point(), p), 64 * TestFixture::tol() * (1 + p.norm())) << i;
    // The printed sign is a different point wherever [u^ x] u~ matters.
    if (std::abs(std::tan(ph) * std::tan(pt)) * uh.cross(ut).norm() > 0.05) {
      EXPECT_GT(TestFixture::relDiff(f.point(), equation10Point(uh, ph, ut, pt, -1)), 1e-2);
    }
  }
  EXPECT_GT(checked, 100);
}

// Eq. 11: u~ == u^ gives p = tan(phi^ + phi~) u^, also past pi/2 (the point jumps behind).
TYPED_TEST(CoreFeatureQuaternionTest, Equation11SameDirection) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  Random rng(29);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d u = rng.unitVector();
    const double ph = rng.uniform(-1.2, 1.2);
    double pt = rng.uniform(-1.2, 1.2);
    if (i % 10 == 0) pt = EIGEN_PI / 2 - ph + 0.1;  // phi^ + phi~ past pi/2: behind
    const FQ f = TestFixture::fromAngle(u, ph).boxplus((pt * u).cast<Scalar>());
    EXPECT_TRUE(f.isApprox(TestFixture::fromAngle(u, ph + pt), Scalar(8 * TestFixture::tol())));
    const double t = std::tan(ph + pt);
    if (std::abs(t) < 50) {
      EXPECT_LT(TestFixture::relDiff(f.point(), t * u),
                64 * TestFixture::tol() * (1 + std::abs(t)));
    }
    if (i % 10 == 0) {
      EXPECT_LT(f.point().dot(u.cast<Scalar>()), Scalar(0));
    }
  }
}

// Eq. 12: u^ . u~ = 0 makes the denominator 1, so with the sign fixed as in eq. 10,
//   p = tan(phi^) u^ + tan(phi~) u~ + tan(phi~) tan(phi^) [u^ x] u~
//     = p^ + (1/cos phi^)(cos phi^ p~ + sin phi^ [u^ x] p~),   p^ = tan(phi^) u^, p~ = tan(phi~)
//     u~:
// a Cartesian step p~ rotated by phi^ about +u^ and scaled by 1/cos phi^. The extracted
// second line (rotation by phi~ about -u^, scale 1/cos phi~) is not this point.
TYPED_TEST(CoreFeatureQuaternionTest, Equation12PerpendicularDirection) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  Random rng(30);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d uh = rng.unitVector();
    const Eigen::Vector3d ut = uh.cross(rng.unitVector()).normalized();
    const double ph = rng.uniform(-1.2, 1.2);
    const double pt = rng.uniform(-1.2, 1.2);
    const FQ f = TestFixture::fromAngle(uh, ph).boxplus((pt * ut).cast<Scalar>());
    const Eigen::Vector3d line1 = equation10Point(uh, ph, ut, pt, +1);
    const Eigen::Vector3d p_hat = std::tan(ph) * uh;
    const Eigen::Vector3d p_tilde = std::tan(pt) * ut;
    const Eigen::Vector3d line2 =
        p_hat + (std::cos(ph) * p_tilde + std::sin(ph) * uh.cross(p_tilde)) / std::cos(ph);
    const double scale = 1 + line1.norm();
    EXPECT_LT(TestFixture::relDiff(f.point(), line1), 64 * TestFixture::tol() * scale);
    EXPECT_LT((line2 - line1).norm(), 1e-12 * scale);
    // The depth along u^ is unchanged by a perpendicular error.
    EXPECT_NEAR(f.point().template cast<double>().dot(uh), std::tan(ph),
                64 * TestFixture::tol() * scale);
    const Eigen::Vector3d printed =
        p_tilde + (std::cos(pt) * p_tilde - std::sin(pt) * uh.cross(p_tilde)) / std::cos(pt);
    if (std::abs(ph) > 0.1) {
      EXPECT_GT((printed - line1).norm(), 1e-3);
    }
  }
}

TYPED_TEST(CoreFeatureQuaternionTest, NormalizeIsANoOpOnUnitQuaternions) {
  using Scalar = TypeParam;
  Random rng(31);
  typename TestFixture::FQ f = rng.feature<Scalar>();
  const auto before = f.coeffs();
  EXPECT_LT((f.normalized().coeffs() - before).norm(), 2 * TestFixture::tol());
  f.normalize();
  EXPECT_LT((f.coeffs() - before).norm(), 2 * TestFixture::tol());
  const typename TestFixture::V4 c = f.coeffs();
  EXPECT_EQ(f.inverseCoeffs(), typename TestFixture::V4(-c(0), -c(1), -c(2), c(3)));
}

// Points far closer to the origin than |v|^2 can represent: bearing() and inverseDepth()
// scale before they take |v| (in float, |v| = 1e-22 used to give a bearing of length 1.0097,
// and 1e-25 a bearing of 0 and an infinite inverse depth; in double the same from 1e-160).
TYPED_TEST(CoreFeatureQuaternionTest, BearingAndInverseDepthOfTinyPoints) {
  using Scalar = typename TestFixture::Scalar;
  using FQ = typename TestFixture::FQ;
  using V3 = typename TestFixture::V3;
  const Scalar tiny_values[] = {Scalar(1e-22), Scalar(1e-25), std::numeric_limits<Scalar>::min(),
                                Scalar(8) * std::numeric_limits<Scalar>::denorm_min()};
  for (const Scalar tiny : tiny_values) {
    const V3 p(tiny, Scalar(0.5) * tiny, Scalar(-2) * tiny);
    const FQ f = FQ::FromPoint(p);
    const V3 u = f.bearing();
    EXPECT_NEAR(static_cast<double>(u.norm()), 1.0, 4 * this->tol()) << "|p| ~ " << tiny;
    const V3 expected = V3(Scalar(1), Scalar(0.5), Scalar(-2)).normalized();
    EXPECT_GT(static_cast<double>(u.dot(expected)), 0.999) << "|p| ~ " << tiny;
    // 1/|p| is representable down to |p| = min() (not for the subnormal, where it overflows).
    if (tiny >= std::numeric_limits<Scalar>::min()) {
      const long double expected_rho =
          1.0L / (2.2912878474779199L * static_cast<long double>(tiny));
      const long double rho = static_cast<long double>(f.inverseDepth());
      EXPECT_NEAR(static_cast<double>(rho / expected_rho), 1.0, 1e-5) << "|p| ~ " << tiny;
    }
  }
}

// A subnormal b (a depth beyond the largest Scalar) makes v / b overflow: point(&p) says so
// instead of returning true with an infinite p.
TYPED_TEST(CoreFeatureQuaternionTest, PointFlagsOverflowOfSubnormalWeight) {
  using Scalar = typename TestFixture::Scalar;
  using FQ = typename TestFixture::FQ;
  using V3 = typename TestFixture::V3;
  using V4 = typename TestFixture::V4;
  const Scalar b = std::numeric_limits<Scalar>::denorm_min() * Scalar(16);
  const FQ f = FQ::FromCoeffs(V4(Scalar(1), Scalar(0), Scalar(0), b));
  V3 p(Scalar(7), Scalar(7), Scalar(7));
  EXPECT_FALSE(f.isAtInfinity());
  EXPECT_FALSE(f.point(&p));
  EXPECT_EQ(p, V3(Scalar(7), Scalar(7), Scalar(7)));  // untouched
  // A representable depth still gives the point.
  const FQ g = FQ::FromPoint(V3(Scalar(3), Scalar(-1), Scalar(2)));
  ASSERT_TRUE(g.point(&p));
  EXPECT_NEAR(static_cast<double>(p(0)), 3.0, 1e-5);
}

}  // namespace
}  // namespace quatfeat
