// Measurement models (eq. 5, 24-28; docs/math.md section 4): pinhole projection with its
// validity flag and Jacobian, the printed eq. 24, PinholeCamera, the unit-vector residual
// (eq. 25-27) and its rank-2 reduction (eq. 28).
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/SVD>
#include <gtest/gtest.h>

#include "support/numeric_jacobian.hpp"
#include "support/test_utils.hpp"

namespace quatfeat {
namespace {

using test::Random;

template <typename Scalar>
class CoreMeasurementTest : public test::TypedFixture<Scalar> {
 protected:
  using Base = test::TypedFixture<Scalar>;
  using Base::tol;
  using typename Base::FQ;
  using typename Base::M3;
  using typename Base::V3;
  using typename Base::V4;

  /// Features in front of the camera: random directions with z > 0.3 |w| at the given
  /// depth (infinity included), with either sign of the stored quaternion.
  static FQ frontFeature(Random& rng, double depth, bool flip) {
    Eigen::Vector3d u = rng.unitVector();
    while (u(2) < 0.3) u = rng.unitVector();
    const FQ f = std::isinf(depth) ? FQ::FromBearing(u.cast<Scalar>())
                                   : FQ::FromBearingDepth(u.cast<Scalar>(), Scalar(depth));
    return flip ? FQ::FromCoeffs(-f.coeffs()) : f;
  }
};
TYPED_TEST_SUITE(CoreMeasurementTest, test::ScalarTypes);

// y = [w_x/w_z, w_y/w_z] is the pinhole projection of the Cartesian point (eq. 5), valid
// in front, and the Jacobian matches central differences through boxplus (eq. 24).
TYPED_TEST(CoreMeasurementTest, ProjectNormalizedValueAndJacobian) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  using V2 = typename TestFixture::V2;
  using M23 = typename TestFixture::M23;
  Random rng(51);
  const double inf = std::numeric_limits<double>::infinity();
  for (double depth : {1e-3, 1e-1, 1.0, 10.0, 1e3, 1e6, 1e9, inf}) {
    for (int i = 0; i < 6; ++i) {
      // b < 0 half the time (not at infinity, where -f with w_z < 0 is behind by convention).
      const FQ g = TestFixture::frontFeature(rng, depth, i % 2 == 1 && !std::isinf(depth));
      M23 J;
      const Projection<Scalar> y = projectNormalized(g, &J);
      ASSERT_EQ(y.status, ProjectionStatus::kValid) << depth;
      EXPECT_TRUE(y.valid());
      const Eigen::Vector3d u = g.bearing().template cast<double>();
      EXPECT_LT((y.y.template cast<double>() - Eigen::Vector2d(u(0) / u(2), u(1) / u(2))).norm(),
                16 * TestFixture::tol());
      // Near the camera centre (|w| ~ depth) the projection bends on the scale |w_z|.
      const Scalar h = test::centralDifferenceStep<Scalar>() * std::min(Scalar(1), g.vec()(2));
      const auto fn = [](const FQ& x) -> V2 { return projectNormalized(x).y; };
      EXPECT_TRUE(test::jacobianNear(J, test::numericJacobian(fn, g, h), TestFixture::jtol()))
          << depth;
    }
  }
}

// Cheirality and the principal plane (docs/math.md section 4): for c != 0 in front iff w_z/c > 0;
// at c = 0 the convention is w_z > 0; |w_z| <= tolerance is kOnPrincipalPlane with y = 0 and
// the Jacobian left untouched. y is always finite.
TYPED_TEST(CoreMeasurementTest, ProjectionValidityFlags) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  using V3 = typename TestFixture::V3;
  using V4 = typename TestFixture::V4;
  using M23 = typename TestFixture::M23;
  const V3 fwd(Scalar(0.1), Scalar(-0.2), Scalar(1));
  // Finite point in front / behind, with both stored signs.
  EXPECT_EQ(projectNormalized(FQ::FromPoint(V3(2 * fwd))).status, ProjectionStatus::kValid);
  EXPECT_EQ(projectNormalized(FQ::FromCoeffs(-FQ::FromPoint(V3(2 * fwd)).coeffs())).status,
            ProjectionStatus::kValid);
  EXPECT_EQ(projectNormalized(FQ::FromPoint(V3(-2 * fwd))).status, ProjectionStatus::kBehindCamera);
  EXPECT_EQ(projectNormalized(FQ::FromCoeffs(-FQ::FromPoint(V3(-2 * fwd)).coeffs())).status,
            ProjectionStatus::kBehindCamera);
  // A point behind still projects (the flag says why it is not usable).
  const Projection<Scalar> behind = projectNormalized(FQ::FromPoint(V3(-2 * fwd)));
  EXPECT_NEAR(behind.y(0), 0.1, 4 * TestFixture::tol());
  EXPECT_FALSE(behind.valid());
  // At infinity: w_z > 0 in front, w_z < 0 behind.
  EXPECT_EQ(projectNormalized(FQ::FromBearing(fwd)).status, ProjectionStatus::kValid);
  EXPECT_EQ(projectNormalized(FQ::FromBearing(V3(-fwd))).status, ProjectionStatus::kBehindCamera);
  // On the principal plane (w_z = 0, or within the tolerance), finite and at infinity.
  M23 J = M23::Constant(Scalar(42));
  for (const V4& c : {V4(1, 2, 0, 1), V4(1, 0, 0, 0), V4(1, 0, Scalar(1e-13), 1), V4(0, 0, 0, 1)}) {
    const Projection<Scalar> p = projectNormalized(FQ::FromCoeffs(c), &J);
    EXPECT_EQ(p.status, ProjectionStatus::kOnPrincipalPlane) << c.transpose();
    EXPECT_EQ(p.y, TestFixture::V2::Zero());
    EXPECT_EQ(J, M23::Constant(Scalar(42)));
  }
  // The tolerance is a parameter (a double literal works for float too).
  const FQ grazing = FQ::FromCoeffs(V4(1, 0, Scalar(1e-4), 0));
  EXPECT_EQ(projectNormalized(grazing).status, ProjectionStatus::kValid);
  EXPECT_EQ(projectNormalized(grazing, nullptr, 1e-3).status, ProjectionStatus::kOnPrincipalPlane);
  EXPECT_TRUE(projectNormalized(grazing).y.allFinite());
  // A default Projection is not valid.
  EXPECT_FALSE(Projection<Scalar>().valid());
}

// Eq. 24 as printed, f [[(c wz + wx wy)/wz^2, -wx^2/wz^2 - 1, -(c wx - wy wz)/wz^2],
// [wy^2/wz^2 + 1, (c wz - wx wy)/wz^2, -(c wy + wx wz)/wz^2]], equals the library's
// pixel Jacobian (docs/math.md section 4: correct as printed).
TYPED_TEST(CoreMeasurementTest, Equation24AsPrinted) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  using M23 = typename TestFixture::M23;
  Random rng(52);
  const Scalar f = Scalar(450), cx = Scalar(320), cy = Scalar(240);
  const PinholeCamera<Scalar> cam(f, f, cx, cy);
  for (int i = 0; i < 20; ++i) {
    const FQ g = TestFixture::frontFeature(
        rng, i == 0 ? std::numeric_limits<double>::infinity() : rng.uniform(0.5, 50), i % 3 == 1);
    M23 J;
    ASSERT_TRUE(cam.project(g, &J).valid());
    const Scalar wx = g.vec()(0), wy = g.vec()(1), wz = g.vec()(2), c = g.w();
    const Scalar z2 = wz * wz;
    M23 eq24;
    eq24 << (c * wz + wx * wy) / z2, -wx * wx / z2 - 1, -(c * wx - wy * wz) / z2,  //
        wy * wy / z2 + 1, (c * wz - wx * wy) / z2, -(c * wy + wx * wz) / z2;
    eq24 *= f;
    EXPECT_LT((J - eq24).cwiseAbs().maxCoeff(),
              64 * TestFixture::tol() * eq24.cwiseAbs().maxCoeff());
  }
}

// PinholeCamera: pixels = f y + c with fx != fy, the Jacobian against central differences,
// toPixels/toNormalized inverse of each other, every throwing constructor.
TYPED_TEST(CoreMeasurementTest, PinholeCamera) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  using V2 = typename TestFixture::V2;
  using M23 = typename TestFixture::M23;
  Random rng(53);
  const PinholeCamera<Scalar> cam(Scalar(500), Scalar(400), Scalar(320.5), Scalar(239.5));
  EXPECT_EQ(cam.fx(), Scalar(500));
  EXPECT_EQ(cam.fy(), Scalar(400));
  EXPECT_EQ(cam.cx(), Scalar(320.5));
  EXPECT_EQ(cam.cy(), Scalar(239.5));
  for (int i = 0; i < 10; ++i) {
    const FQ g = TestFixture::frontFeature(rng, rng.uniform(0.5, 100), i % 2 == 0);
    M23 J;
    const Projection<Scalar> px = cam.project(g, &J);
    const Projection<Scalar> n = projectNormalized(g);
    ASSERT_TRUE(px.valid());
    EXPECT_NEAR(px.y(0), 500 * n.y(0) + 320.5, 1e3 * TestFixture::tol());
    EXPECT_NEAR(px.y(1), 400 * n.y(1) + 239.5, 1e3 * TestFixture::tol());
    EXPECT_LT((cam.toNormalized(px.y) - n.y).norm(), 8 * TestFixture::tol());
    EXPECT_LT((cam.toPixels(n.y) - px.y).norm(), 1e3 * TestFixture::tol());
    const auto fn = [&cam](const FQ& x) -> V2 { return cam.project(x).y; };
    EXPECT_TRUE(test::jacobianNear(J, test::numericJacobian(fn, g), TestFixture::jtol()));
  }
  // Invalid projections pass through the camera unchanged.
  EXPECT_EQ(cam.project(FQ::FromBearing(typename TestFixture::V3(1, 0, 0))).status,
            ProjectionStatus::kOnPrincipalPlane);
  EXPECT_EQ(cam.project(FQ::FromBearing(typename TestFixture::V3(0, 0, -1))).status,
            ProjectionStatus::kBehindCamera);
  const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  for (Scalar bad : {Scalar(0), Scalar(-1), nan, inf, -inf}) {
    EXPECT_THROW(PinholeCamera<Scalar>(bad, 1, 0, 0), std::invalid_argument);
    EXPECT_THROW(PinholeCamera<Scalar>(1, bad, 0, 0), std::invalid_argument);
  }
  for (Scalar bad : {nan, inf, -inf}) {
    EXPECT_THROW(PinholeCamera<Scalar>(1, 1, bad, 0), std::invalid_argument);
    EXPECT_THROW(PinholeCamera<Scalar>(1, 1, 0, bad), std::invalid_argument);
  }
  EXPECT_NO_THROW(PinholeCamera<Scalar>(1, 1, -5, 0));  // any finite principal point
}

// Unit-vector residual y = u^ x w (eq. 25): zero for an exact bearing (either sign, any
// depth, at infinity), J_y_g = [u^ x](c I + [w x]) (eq. 26) and J_y_alpha = -[w x][u^ x]
// against central differences, u = so3Exp(-alpha) u^ = (I - [alpha x]) u^ + O(alpha^2).
TYPED_TEST(CoreMeasurementTest, UnitVectorResidual) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  using V3 = typename TestFixture::V3;
  using M3 = typename TestFixture::M3;
  Random rng(54);
  for (double depth : test::kDepths) {
    const V3 u = rng.unitVector<Scalar>();
    EXPECT_LT(unitVectorResidual(FQ::FromBearingDepth(u, Scalar(depth)), u).norm(),
              8 * TestFixture::tol());
    EXPECT_LT(unitVectorResidual(FQ::FromBearingDepth(u, Scalar(-depth)), u).norm(),
              8 * TestFixture::tol());
  }
  EXPECT_LT(unitVectorResidual(FQ::FromBearing(V3(0, 0, 1)), V3(0, 0, 1)).norm(), 1e-30);
  for (int i = 0; i < 30; ++i) {
    const FQ g = (i % 5 == 0) ? FQ::FromBearing(rng.unitVector<Scalar>()) : rng.feature<Scalar>();
    // Measured bearings near and far from the feature's.
    const V3 u = (i % 2 == 0) ? rng.unitVector<Scalar>()
                              : V3((g.bearing().template cast<double>() + 0.05 * rng.unitVector())
                                       .normalized()
                                       .template cast<Scalar>());
    M3 J_y_g, J_y_alpha;
    const V3 y = unitVectorResidual(g, u, &J_y_g, &J_y_alpha);
    EXPECT_LT((y - u.cross(g.vec())).norm(), 4 * TestFixture::tol());
    EXPECT_LT((J_y_g - skew(u) * g.plusJacobian().template topRows<3>()).norm(),
              8 * TestFixture::tol());
    const auto by_g = [&u](const FQ& x) -> V3 { return unitVectorResidual(x, u); };
    EXPECT_TRUE(test::jacobianNear(J_y_g, test::numericJacobian(by_g, g), TestFixture::jtol()));
    const auto by_alpha = [&g, &u](const V3& alpha) -> V3 {
      return unitVectorResidual(g, V3(so3Exp(V3(-alpha)) * u));
    };
    EXPECT_TRUE(test::jacobianNear(J_y_alpha, test::numericJacobian(by_alpha, V3(V3::Zero())),
                                   TestFixture::jtol()));
    // The optional outputs change nothing.
    EXPECT_EQ(unitVectorResidual(g, u), y);
  }
}

// Eq. 27 prints -[u^ x][w x]; the derivative is -[w x][u^ x]. They differ by -[(u^ x w) x],
// i.e. unless w is parallel to u^ (a zero residual).
TYPED_TEST(CoreMeasurementTest, Equation27AsPrintedHoldsOnlyForParallelBearing) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  using V3 = typename TestFixture::V3;
  using M3 = typename TestFixture::M3;
  Random rng(55);
  for (int i = 0; i < 20; ++i) {
    const FQ g = rng.feature<Scalar>();
    const V3 w = g.vec();
    M3 J_y_alpha;
    // Not parallel: the printed form is wrong by [(u x w) x], far above the tolerance.
    const V3 u = rng.unitVector<Scalar>();
    unitVectorResidual(g, u, nullptr, &J_y_alpha);
    const M3 printed = -skew(u) * skew(w);
    EXPECT_LT((printed - J_y_alpha + skew(V3(u.cross(w)))).norm(), 8 * TestFixture::tol());
    if (u.cross(w).norm() > Scalar(0.1)) {
      const auto by_alpha = [&g, &u](const V3& alpha) -> V3 {
        return unitVectorResidual(g, V3(so3Exp(V3(-alpha)) * u));
      };
      EXPECT_FALSE(
          test::jacobianNear(printed, test::numericJacobian(by_alpha, V3(V3::Zero())), 0.05));
    }
    // Parallel (the measured bearing of this very feature): both forms agree.
    const V3 u_par = g.bearing();
    unitVectorResidual(g, u_par, nullptr, &J_y_alpha);
    EXPECT_LT((-skew(u_par) * skew(w) - J_y_alpha).norm(), 8 * TestFixture::tol());
  }
}

// Eq. 28: the reduced residual has two rows of an orthonormal basis B of the plane
// perpendicular to u^, rank 2, the residual's norm, and the same information about g.
TYPED_TEST(CoreMeasurementTest, ReducedUnitVectorResidual) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  using V2 = typename TestFixture::V2;
  using V3 = typename TestFixture::V3;
  using M3 = typename TestFixture::M3;
  using M23 = typename TestFixture::M23;
  Random rng(56);
  for (int i = 0; i < 40; ++i) {
    V3 u = rng.unitVector<Scalar>();
    if (i < 6)
      u = (i % 2 == 0 ? Scalar(1) : Scalar(-1)) * M3::Identity().col(i / 2);  // coordinate axes
    const M23 B = tangentBasis(u);
    EXPECT_LT((B * B.transpose() - Eigen::Matrix<Scalar, 2, 2>::Identity()).norm(),
              8 * TestFixture::tol());
    EXPECT_LT((B * u).norm(), 8 * TestFixture::tol());
    // Also for a non-unit u (the documented domain is u != 0).
    const M23 B5 = tangentBasis(V3(Scalar(5) * u));
    EXPECT_LT((B5 * B5.transpose() - Eigen::Matrix<Scalar, 2, 2>::Identity()).norm(),
              8 * TestFixture::tol());

    const FQ g = (i % 4 == 0) ? FQ::FromBearing(rng.unitVector<Scalar>()) : rng.feature<Scalar>();
    M3 Jg3, Ja3;
    M23 Jg2, Ja2;
    const V3 y3 = unitVectorResidual(g, u, &Jg3, &Ja3);
    const V2 y2 = unitVectorResidualReduced(g, u, &Jg2, &Ja2);
    EXPECT_NEAR(y2.norm(), y3.norm(), 8 * TestFixture::tol());
    EXPECT_LT((B.transpose() * y2 - y3).norm(), 8 * TestFixture::tol());
    // Rank 2: two singular values of order 1 (|w| > 0 here), the third of the 3-row one 0.
    const Eigen::JacobiSVD<Eigen::Matrix<double, 3, 3>> svd3(Jg3.template cast<double>());
    const Eigen::JacobiSVD<Eigen::Matrix<double, 2, 3>> svd2(Jg2.template cast<double>());
    EXPECT_LT(svd3.singularValues()(2), 16 * TestFixture::tol());
    EXPECT_GT(svd2.singularValues()(1), 1e-3);
    EXPECT_LT((svd2.singularValues() - svd3.singularValues().head<2>()).norm(),
              16 * TestFixture::tol());
    // Same information about g: J'^T J' == J^T J.
    EXPECT_LT((Jg2.transpose() * Jg2 - Jg3.transpose() * Jg3).norm(), 16 * TestFixture::tol());
    // The reduced Jacobians against central differences (B held fixed for alpha).
    const auto by_g = [&u](const FQ& x) -> V2 { return unitVectorResidualReduced(x, u); };
    EXPECT_TRUE(test::jacobianNear(Jg2, test::numericJacobian(by_g, g), TestFixture::jtol()));
    const auto by_alpha = [&g, &u, &B](const V3& alpha) -> V2 {
      return B * unitVectorResidual(g, V3(so3Exp(V3(-alpha)) * u));
    };
    EXPECT_TRUE(test::jacobianNear(Ja2, test::numericJacobian(by_alpha, V3(V3::Zero())),
                                   TestFixture::jtol()));
    // J_y_alpha keeps its information only where w is parallel to u (documented):
    // there J'^T J' == J^T J holds for alpha too, B rebuilt from the perturbed u included.
    const V3 u_par = g.bearing().norm() > 0 ? g.bearing() : u;
    M3 Ja3p;
    M23 Ja2p;
    unitVectorResidual(g, u_par, nullptr, &Ja3p);
    unitVectorResidualReduced(g, u_par, nullptr, &Ja2p);
    EXPECT_LT((Ja2p.transpose() * Ja2p - Ja3p.transpose() * Ja3p).norm(), 16 * TestFixture::tol());
    const auto by_alpha_full = [&g, &u_par](const V3& alpha) -> V2 {
      return unitVectorResidualReduced(g, V3(so3Exp(V3(-alpha)) * u_par));
    };
    // tangentBasis picks the axis least aligned with u, so B jumps where two components
    // of u have equal magnitude (no continuous global basis exists); differentiate only
    // where the steps stay on one side.
    bool basis_stable = true;
    const Scalar h = test::centralDifferenceStep<Scalar>();
    for (int k = 0; k < 3; ++k) {
      for (Scalar sgn : {Scalar(-1), Scalar(1)}) {
        const V3 step = sgn * h * M3::Identity().col(k);
        basis_stable =
            basis_stable &&
            (tangentBasis(V3(so3Exp(step) * u_par)) - tangentBasis(u_par)).norm() < Scalar(0.1);
      }
    }
    if (basis_stable) {
      EXPECT_TRUE(test::jacobianNear(Ja2p, test::numericJacobian(by_alpha_full, V3(V3::Zero())),
                                     TestFixture::jtol()));
    }
  }
}

}  // namespace
}  // namespace quatfeat
