// transform(): g = T f / |T f| (eq. 15) and its Jacobians J_g_f (eq. 22) and J_g_pose
// (eq. 23 as re-derived in docs/math.md section 3), against Cartesian geometry and central
// differences through boxplus/boxminus.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/numeric_jacobian.hpp"
#include "core/test_utils.hpp"

namespace quatfeat {
namespace {

using test::Random;

template <typename Scalar>
class CoreTransformTest : public test::TypedFixture<Scalar> {
 protected:
  using Base = test::TypedFixture<Scalar>;
  using typename Base::FQ;
  using typename Base::V3;
  using typename Base::V4;
  using typename Base::M3;
  using typename Base::V6;
  using Base::tol;

  /// Checks G's identities and both Jacobians of transform(f, R, p) against central
  /// differences; the pose error is R = so3Exp(-theta) R^, p = p^ + p~ (docs/math.md section 3).
  /// `scale` (>= 1) is the geometry's curvature scale, about |p| when the baseline is long
  /// against the point: the step shrinks by it and the tolerance grows by it (rounding).
  static void checkJacobians(const FQ& f, const M3& R, const V3& p, const std::string& what,
                             double scale = 1) {
    SCOPED_TRACE(what);
    Eigen::Matrix<Scalar, 3, 3> J_g_f;
    Eigen::Matrix<Scalar, 3, 6> J_g_pose;
    const FQ g = transform(f, R, p, &J_g_f, &J_g_pose);
    // G of eq. 16 for g: G^T G = I, G^T g = 0.
    const Eigen::Matrix<Scalar, 4, 3> G = FQ::plusJacobianOf(g.coeffs());
    EXPECT_LT((G.transpose() * G - M3::Identity()).norm(), 8 * tol());
    EXPECT_LT((G.transpose() * g.coeffs()).norm(), 8 * tol());
    // Eq. 22 literally, with T formed as a 4x4 matrix.
    Eigen::Matrix<Scalar, 4, 4> T = Eigen::Matrix<Scalar, 4, 4>::Identity();
    T.template topLeftCorner<3, 3>() = R;
    T.template topRightCorner<3, 1>() = -R * p;
    const Scalar s = (T * f.coeffs()).norm();
    const M3 eq22 = G.transpose() * T * f.plusJacobian() / s;
    EXPECT_LT((J_g_f - eq22).norm(), 16 * tol() * (1 + double(p.norm())) * std::max(1.0, double(J_g_f.norm())));
    // The paper's ratio c^/b^ is 1/s where b != 0.
    if (std::abs(double(f.w())) > 1e-3) {
      EXPECT_NEAR(double(g.w() / f.w()), 1.0 / double(s), 16 * tol() / std::abs(double(f.w())));
    }
    const double jtol = test::jacobianTolerance<Scalar>() * scale;
    const Scalar h = test::centralDifferenceStep<Scalar>() / Scalar(scale);
    const auto by_f = [&](const FQ& x) { return transform(x, R, p); };
    EXPECT_TRUE(test::jacobianNear(J_g_f, test::numericJacobian(by_f, f, h), jtol));
    const auto by_pose = [&](const V6& t) {
      const M3 Rt = so3Exp(V3(-t.template head<3>())) * R;
      return transform(f, Rt, V3(p + t.template tail<3>()));
    };
    const auto pose_num = test::numericJacobianWith<3, 6, Scalar>(
        by_pose, V6(V6::Zero()), [](const V6& a, const V6& d) { return V6(a + d); },
        [](const FQ& y, const FQ& y0) { return y.boxminus(y0); }, h);
    EXPECT_TRUE(test::jacobianNear(J_g_pose, pose_num, jtol));
  }
};
TYPED_TEST_SUITE(CoreTransformTest, test::ScalarTypes);

// The value: g is the Cartesian point R (x - p_K) at every depth, and the direction R v
// at infinity (the translation drops out).
TYPED_TEST(CoreTransformTest, MatchesCartesianTransform) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  using V3 = typename TestFixture::V3;
  Random rng(41);
  for (double depth : test::kDepths) {
    for (int i = 0; i < 5; ++i) {
      const Eigen::Matrix3d R = rng.rotation();
      const Eigen::Vector3d pK = rng.gaussian3();
      const Eigen::Vector3d x = depth * rng.unitVector();
      const FQ f = FQ::FromPoint(x.cast<Scalar>());
      const FQ g = transform(f, R.cast<Scalar>().eval(), V3(pK.cast<Scalar>()));
      const Eigen::Vector3d expected = R * (x - pK);
      // f stores x with relative error ~ulp, i.e. absolute ~ulp * depth.
      EXPECT_LT((g.point().template cast<double>() - expected).norm(),
                32 * TestFixture::tol() * (1 + depth + pK.norm()))
          << "depth " << depth;
      EXPECT_NEAR(g.coeffs().template cast<double>().norm(), 1.0, 4 * TestFixture::tol());
      EXPECT_GT(g.w(), Scalar(0));  // the scalar part keeps its sign (eq. 15: c = b / s)
    }
  }
  const Eigen::Matrix3d R = rng.rotation();
  const Eigen::Vector3d u = rng.unitVector();
  const FQ f_inf = FQ::FromBearing(u.cast<Scalar>());
  const FQ g_inf = transform(f_inf, R.cast<Scalar>().eval(), V3(Scalar(100), Scalar(-50), Scalar(7)));
  EXPECT_EQ(g_inf.w(), Scalar(0));
  EXPECT_LT((g_inf.vec().template cast<double>() - R * u).norm(), 8 * TestFixture::tol());
  // b < 0: the same point as -f, transformed.
  Eigen::Vector4d c = rng.unitQuaternion();
  if (c(3) > 0) c = -c;
  const FQ f_neg = FQ::FromCoeffs(c.cast<Scalar>());
  const Eigen::Vector3d pK(0.3, -0.2, 0.5);
  const FQ g_neg = transform(f_neg, R.cast<Scalar>().eval(), V3(pK.cast<Scalar>()));
  EXPECT_LT(g_neg.w(), Scalar(0));
  EXPECT_LT((g_neg.point().template cast<double>() - R * (c.head<3>() / c(3) - pK)).norm(),
            64 * TestFixture::tol() * (1 + std::abs(1 / c(3))));
}

// Identity, inverse and composition of transforms.
TYPED_TEST(CoreTransformTest, GroupStructure) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  using V3 = typename TestFixture::V3;
  using M3 = typename TestFixture::M3;
  Random rng(42);
  for (int i = 0; i < 30; ++i) {
    const FQ f = rng.feature<Scalar>();
    EXPECT_LT((transform(f, M3(M3::Identity()), V3(V3::Zero())).coeffs() - f.coeffs()).norm(),
              4 * TestFixture::tol());
    const M3 R1 = rng.rotation<Scalar>(), R2 = rng.rotation<Scalar>();
    const V3 p1 = rng.gaussian3().cast<Scalar>(), p2 = rng.gaussian3().cast<Scalar>();
    const FQ g = transform(f, R1, p1);
    // Back: R_JK = R1^T, p_K_J = -R1 p1.
    const FQ back = transform(g, M3(R1.transpose()), V3(-R1 * p1));
    EXPECT_LT((back.coeffs() - f.coeffs()).norm(), 64 * TestFixture::tol()) << i;
    // Composition: L <- K <- J is R2 R1 and p1 + R1^T p2.
    const FQ h = transform(g, R2, p2);
    const FQ h_direct = transform(f, M3(R2 * R1), V3(p1 + R1.transpose() * p2));
    EXPECT_LT((h.coeffs() - h_direct.coeffs()).norm(), 64 * TestFixture::tol()) << i;
  }
}

// J_g_f and J_g_pose at ordinary points, at every depth, at infinity, b < 0, and
// near-singular geometry.
TYPED_TEST(CoreTransformTest, JacobiansAgainstCentralDifferences) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  using V3 = typename TestFixture::V3;
  Random rng(43);
  for (int i = 0; i < 20; ++i) {
    TestFixture::checkJacobians(rng.feature<Scalar>(), rng.rotation<Scalar>(), V3(rng.gaussian3().cast<Scalar>()),
                                "random " + std::to_string(i));
  }
  for (double depth : test::kDepths) {
    const V3 p = (2.0 * rng.gaussian3()).cast<Scalar>();
    TestFixture::checkJacobians(FQ::FromPoint((depth * rng.unitVector()).cast<Scalar>()), rng.rotation<Scalar>(), p,
                                "depth " + std::to_string(depth));
    TestFixture::checkJacobians(FQ::FromBearingDepth(rng.unitVector<Scalar>(), Scalar(-depth)),
                                rng.rotation<Scalar>(), p, "negative depth " + std::to_string(depth));
  }
  for (int i = 0; i < 5; ++i) {
    // At infinity (b = 0): J_g_pose has no translation block and no 0/0.
    const FQ f_inf = FQ::FromBearing(rng.unitVector<Scalar>());
    const V3 p = (10.0 * rng.gaussian3()).cast<Scalar>();
    TestFixture::checkJacobians(f_inf, rng.rotation<Scalar>(), p, "infinity");
    Eigen::Matrix<Scalar, 3, 6> J_g_pose;
    transform(f_inf, rng.rotation<Scalar>(), p, nullptr, &J_g_pose);
    EXPECT_EQ(J_g_pose.template rightCols<3>(), (Eigen::Matrix<Scalar, 3, 3>::Zero()));
    EXPECT_TRUE(J_g_pose.allFinite());
  }
  // Near-singular geometry: the point almost at K's origin (g ~ [0; 1]); a long baseline
  // L, where s = |T f| can be as small as 1/sqrt(1 + L^2) and the map bends on a scale
  // of 1/L: the point at K's origin, a far camera against a near point, and a point at
  // infinity along the baseline.
  const V3 pK = rng.gaussian3().cast<Scalar>();
  TestFixture::checkJacobians(FQ::FromPoint(V3(pK + V3(Scalar(1e-4), 0, 0))), rng.rotation<Scalar>(), pK,
                              "point near K's origin");
  TestFixture::checkJacobians(FQ::FromPoint(pK), rng.rotation<Scalar>(), pK, "point exactly at K's origin");
  const double L = std::is_same<Scalar, float>::value ? 20.0 : 1e3;
  const V3 far = (L * rng.unitVector()).cast<Scalar>();
  TestFixture::checkJacobians(FQ::FromPoint(far), rng.rotation<Scalar>(), far, "point at a far K's origin", L);
  TestFixture::checkJacobians(FQ::FromPoint(V3(Scalar(0.01), 0, 0)), rng.rotation<Scalar>(), far,
                              "camera far from a near point", L);
  TestFixture::checkJacobians(FQ::FromBearing(far), rng.rotation<Scalar>(), far,
                              "point at infinity along the baseline", L);
}

// The Jacobians are only computed when asked for, either can be asked for alone, and a
// literal nullptr works in either place (the nullptr_t overloads).
TYPED_TEST(CoreTransformTest, OptionalOutputs) {
  using Scalar = TypeParam;
  using V3 = typename TestFixture::V3;
  Random rng(44);
  const auto f = rng.feature<Scalar>();
  const auto R = rng.rotation<Scalar>();
  const V3 p = rng.gaussian3().cast<Scalar>();
  Eigen::Matrix<Scalar, 3, 3> A, A2;
  Eigen::Matrix<Scalar, 3, 6> B, B2;
  const auto g0 = transform(f, R, p);
  const auto g1 = transform(f, R, p, &A, nullptr);
  const auto g2 = transform(f, R, p, nullptr, &B);
  const auto g3 = transform(f, R, p, &A2, &B2);
  const auto g4 = transform(f, R, p, nullptr, nullptr);
  const auto g5 = transform(f, R, p, nullptr);
  EXPECT_EQ(g0.coeffs(), g4.coeffs());
  EXPECT_EQ(g0.coeffs(), g5.coeffs());
  EXPECT_EQ(g0.coeffs(), g1.coeffs());
  EXPECT_EQ(g0.coeffs(), g2.coeffs());
  EXPECT_EQ(g0.coeffs(), g3.coeffs());
  EXPECT_EQ(A, A2);
  EXPECT_EQ(B, B2);
}

}  // namespace
}  // namespace quatfeat
