// transform(): g = T f / |T f| (eq. 15) and its Jacobians J_g_f (eq. 22) and J_g_pose
// (eq. 23 as re-derived in docs/math.md section 3), against Cartesian geometry and central
// differences through boxplus/boxminus.
#include <algorithm>
#include <cmath>
#include <limits>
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
class CoreTransformTest : public test::TypedFixture<Scalar> {
 protected:
  using Base = test::TypedFixture<Scalar>;
  using Base::tol;
  using typename Base::FQ;
  using typename Base::M3;
  using typename Base::V3;
  using typename Base::V4;
  using typename Base::V6;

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
    EXPECT_LT((J_g_f - eq22).norm(),
              16 * tol() * (1 + double(p.norm())) * std::max(1.0, double(J_g_f.norm())));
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
      return transform(f, Rt, p + t.template tail<3>());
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
      const FQ g = transform(f, R.cast<Scalar>(), pK.cast<Scalar>());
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
  const FQ g_inf = transform(f_inf, R.cast<Scalar>(), V3(Scalar(100), Scalar(-50), Scalar(7)));
  EXPECT_EQ(g_inf.w(), Scalar(0));
  EXPECT_LT((g_inf.vec().template cast<double>() - R * u).norm(), 8 * TestFixture::tol());
  // b < 0: the same point as -f, transformed.
  Eigen::Vector4d c = rng.unitQuaternion();
  if (c(3) > 0) c = -c;
  const FQ f_neg = FQ::FromCoeffs(c.cast<Scalar>());
  const Eigen::Vector3d pK(0.3, -0.2, 0.5);
  const FQ g_neg = transform(f_neg, R.cast<Scalar>(), pK.cast<Scalar>());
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
    EXPECT_LT((transform(f, M3::Identity(), V3::Zero()).coeffs() - f.coeffs()).norm(),
              4 * TestFixture::tol());
    const M3 R1 = rng.rotation<Scalar>(), R2 = rng.rotation<Scalar>();
    const V3 p1 = rng.gaussian3().cast<Scalar>(), p2 = rng.gaussian3().cast<Scalar>();
    const FQ g = transform(f, R1, p1);
    // Back: R_JK = R1^T, p_K_J = -R1 p1.
    const FQ back = transform(g, R1.transpose(), -R1 * p1);
    EXPECT_LT((back.coeffs() - f.coeffs()).norm(), 64 * TestFixture::tol()) << i;
    // Composition: L <- K <- J is R2 R1 and p1 + R1^T p2.
    const FQ h = transform(g, R2, p2);
    const FQ h_direct = transform(f, R2 * R1, p1 + R1.transpose() * p2);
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
    TestFixture::checkJacobians(rng.feature<Scalar>(), rng.rotation<Scalar>(),
                                V3(rng.gaussian3().cast<Scalar>()), "random " + std::to_string(i));
  }
  for (double depth : test::kDepths) {
    const V3 p = (2.0 * rng.gaussian3()).cast<Scalar>();
    TestFixture::checkJacobians(FQ::FromPoint((depth * rng.unitVector()).cast<Scalar>()),
                                rng.rotation<Scalar>(), p, "depth " + std::to_string(depth));
    TestFixture::checkJacobians(FQ::FromBearingDepth(rng.unitVector<Scalar>(), Scalar(-depth)),
                                rng.rotation<Scalar>(), p,
                                "negative depth " + std::to_string(depth));
  }
  for (int i = 0; i < 5; ++i) {
    // At infinity (b = 0): J_g_pose has no translation block and no 0/0.
    const FQ f_inf = FQ::FromBearing(rng.unitVector<Scalar>());
    const V3 p = (10.0 * rng.gaussian3()).cast<Scalar>();
    // J_g_f carries p (a step off infinity brings the point to 1/b, where p moves it), so
    // the map bends on the scale |p|, about 17 here: step and tolerance scaled by it (in
    // float the unscaled check sat at its tolerance, 0.22 % against 0.2 %, and failed with
    // Clang's rounding).
    TestFixture::checkJacobians(f_inf, rng.rotation<Scalar>(), p, "infinity",
                                std::max(1.0, double(p.norm())));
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
  TestFixture::checkJacobians(FQ::FromPoint(V3(pK + V3(Scalar(1e-4), 0, 0))),
                              rng.rotation<Scalar>(), pK, "point near K's origin");
  TestFixture::checkJacobians(FQ::FromPoint(pK), rng.rotation<Scalar>(), pK,
                              "point exactly at K's origin");
  const double L = std::is_same<Scalar, float>::value ? 20.0 : 1e3;
  const V3 far = (L * rng.unitVector()).cast<Scalar>();
  TestFixture::checkJacobians(FQ::FromPoint(far), rng.rotation<Scalar>(), far,
                              "point at a far K's origin", L);
  TestFixture::checkJacobians(FQ::FromPoint(V3(Scalar(0.01), 0, 0)), rng.rotation<Scalar>(), far,
                              "camera far from a near point", L);
  TestFixture::checkJacobians(FQ::FromBearing(far), rng.rotation<Scalar>(), far,
                              "point at infinity along the baseline", L);
}

// Translations whose |T f|^2 overflows (found by quatfeat-fuzz-core-<scalar>, both
// inputs replayed): g used to come out NaN. |T f| is now taken scaled.
TYPED_TEST(CoreTransformTest, HugeTranslationGivesAUnitFeature) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  using M3 = typename TestFixture::M3;
  using V3 = typename TestFixture::V3;
  using V4 = typename TestFixture::V4;
  FQ f;
  M3 R = M3::Identity();
  V3 p;
  if (std::is_same_v<Scalar, float>) {
    p = V3(Scalar(-1.7013924649035208e+38), 0, 0);
  } else {
    f = FQ::FromCoeffs(V4(Scalar(1.66965e-319), 0, Scalar(4.104139096562714e-207),
                          Scalar(2.4298726705906995e-308)));
    R = Eigen::Quaternion<Scalar>(V4(0, 1, 1, 1).normalized()).toRotationMatrix();
    p = V3(Scalar(2.7402747623953094e+288), 0, 0);
  }
  const Scalar big = std::numeric_limits<Scalar>::max();
  for (const V3& t : {p, V3(V3::Constant(big / 8)), V3(V3::Constant(-big / 8))}) {
    M3 J_g_f;
    Eigen::Matrix<Scalar, 3, 6> J_g_pose;
    const FQ g = transform(f, R, t, &J_g_f, &J_g_pose);
    ASSERT_TRUE(g.coeffs().allFinite()) << t.transpose();
    EXPECT_NEAR(static_cast<double>(g.coeffs().norm()), 1.0, TestFixture::tol());
    EXPECT_TRUE(J_g_f.allFinite() && J_g_pose.allFinite()) << t.transpose();
  }
}

// The Jacobians are only computed when asked for, either can be asked for alone, and a
// literal nullptr works in either place (the outputs are non-deduced pointers).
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

// Scalar is deduced from the feature alone: R_KJ, p_J_K and the Jacobian outputs are
// non-deduced, so expressions (Identity(), Zero(), products, transposes) and nullptr are
// accepted without .eval() or casts. There is exactly one transform() template (the
// nullptr_t overloads are gone), so &transform<Scalar> names a single function.
template <typename Scalar>
using TransformFn = FeatureQuaternion<Scalar> (*)(const FeatureQuaternion<Scalar>&,
                                                  const Eigen::Matrix<Scalar, 3, 3>&,
                                                  const Eigen::Matrix<Scalar, 3, 1>&,
                                                  Eigen::Matrix<Scalar, 3, 3>*,
                                                  Eigen::Matrix<Scalar, 3, 6>*);
static_assert(std::is_same<decltype(&transform<double>), TransformFn<double>>::value,
              "transform<double> is a single function with Matrix parameters");
static_assert(std::is_same<decltype(&transform<float>), TransformFn<float>>::value,
              "transform<float> is a single function with Matrix parameters");
static_assert(
    std::is_same<decltype(transform(std::declval<const FeatureQuaterniond&>(),
                                    Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero())),
                 FeatureQuaterniond>::value,
    "transform(f, Identity(), Zero()) deduces Scalar from f");
static_assert(std::is_same<decltype(transform(std::declval<const FeatureQuaternionf&>(),
                                              Eigen::Matrix3f::Identity(), Eigen::Vector3f::Zero(),
                                              nullptr, nullptr)),
                           FeatureQuaternionf>::value,
              "float features with float expressions and nullptr outputs");
static_assert(std::is_same<decltype(transformHomogeneous(std::declval<const Eigen::Vector4f&>(),
                                                         Eigen::Matrix3f::Identity(),
                                                         Eigen::Vector3f::Zero())),
                           Eigen::Vector4f>::value,
              "transformHomogeneous deduces Scalar from h");

// The call spelled exactly as users write it, for a double feature.
TEST(CoreTransformDeduction, IdentityAndZeroForADoubleFeature) {
  Random rng(45);
  for (int i = 0; i < 10; ++i) {
    const FeatureQuaterniond f = rng.feature<double>();
    const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
    const Eigen::Vector3d z = Eigen::Vector3d::Zero();
    const FeatureQuaterniond g = transform(f, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
    EXPECT_EQ(g.coeffs(), transform(f, I, z).coeffs());
    EXPECT_LT((g.coeffs() - f.coeffs()).norm(), 4 * test::valueTolerance<double>());
  }
}

TYPED_TEST(CoreTransformTest, ExpressionArgumentsMatchExplicitMatrices) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  using V3 = typename TestFixture::V3;
  using V4 = typename TestFixture::V4;
  using M3 = typename TestFixture::M3;
  using M36 = Eigen::Matrix<Scalar, 3, 6>;
  Random rng(46);
  for (int i = 0; i < 20; ++i) {
    const FQ f = i == 0 ? FQ::FromBearing(rng.unitVector<Scalar>()) : rng.feature<Scalar>();
    const M3 R1 = rng.rotation<Scalar>(), R2 = rng.rotation<Scalar>();
    const V3 p1 = rng.gaussian3().cast<Scalar>(), p2 = rng.gaussian3().cast<Scalar>();

    // Identity() and Zero(): the same bits as the explicit matrices, Jacobians included.
    const M3 I = M3::Identity();
    const V3 z = V3::Zero();
    M3 A_expr, A_mat;
    M36 B_expr, B_mat;
    const FQ g_id = transform(f, M3::Identity(), V3::Zero(), &A_expr, &B_expr);
    const FQ g_id_mat = transform(f, I, z, &A_mat, &B_mat);
    EXPECT_EQ(g_id.coeffs(), g_id_mat.coeffs());
    EXPECT_EQ(A_expr, A_mat);
    EXPECT_EQ(B_expr, B_mat);
    EXPECT_EQ(transform(f, M3::Identity(), V3::Zero()).coeffs(), g_id_mat.coeffs());

    // Transposes, products, sums, negations and blocks, each against its evaluated matrix.
    const M3 R1t = R1.transpose();
    const V3 back_p = -R1 * p1;
    const FQ back = transform(f, R1.transpose(), -R1 * p1, &A_expr, &B_expr);
    EXPECT_EQ(back.coeffs(), transform(f, R1t, back_p, &A_mat, &B_mat).coeffs());
    EXPECT_EQ(A_expr, A_mat);
    EXPECT_EQ(B_expr, B_mat);

    const M3 R21 = R2 * R1;
    const V3 p_comp = p1 + R1.transpose() * p2;
    EXPECT_EQ(transform(f, R2 * R1, p1 + R1.transpose() * p2).coeffs(),
              transform(f, R21, p_comp).coeffs());

    Eigen::Matrix<Scalar, 4, 4> T = Eigen::Matrix<Scalar, 4, 4>::Identity();
    T.template topLeftCorner<3, 3>() = R1;
    T.template topRightCorner<3, 1>() = p1;
    const Eigen::Map<const V3> p_map(p1.data());
    EXPECT_EQ(
        transform(f, T.template topLeftCorner<3, 3>(), T.template topRightCorner<3, 1>()).coeffs(),
        transform(f, R1, p1).coeffs());
    EXPECT_EQ(transform(f, R1, p_map).coeffs(), transform(f, R1, p1).coeffs());

    // The homogeneous form takes expressions too, and normalizes to transform().
    const V4 th = transformHomogeneous(f.coeffs(), R1.transpose(), -R1 * p1);
    EXPECT_EQ(th, transformHomogeneous(f.coeffs(), R1t, back_p));
    EXPECT_EQ(transformHomogeneous(f.coeffs(), M3::Identity(), V3::Zero()), f.coeffs());
    EXPECT_LT((th / th.norm() - back.coeffs()).norm(), 4 * TestFixture::tol());
  }
}

// nullptr for either or both Jacobians, with expression arguments too.
TYPED_TEST(CoreTransformTest, NullptrForEachJacobian) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  using V3 = typename TestFixture::V3;
  using M3 = typename TestFixture::M3;
  using M36 = Eigen::Matrix<Scalar, 3, 6>;
  Random rng(47);
  const FQ f = rng.feature<Scalar>();
  const M3 R = rng.rotation<Scalar>();
  const V3 p = rng.gaussian3().cast<Scalar>();
  M3 A, A_ref;
  M36 B, B_ref;
  const FQ g_ref = transform(f, R, p, &A_ref, &B_ref);
  EXPECT_EQ(transform(f, R, p, nullptr).coeffs(), g_ref.coeffs());
  EXPECT_EQ(transform(f, R, p, nullptr, nullptr).coeffs(), g_ref.coeffs());
  EXPECT_EQ(transform(f, R, p, &A, nullptr).coeffs(), g_ref.coeffs());
  EXPECT_EQ(A, A_ref);
  EXPECT_EQ(transform(f, R, p, nullptr, &B).coeffs(), g_ref.coeffs());
  EXPECT_EQ(B, B_ref);
  // The same with expression arguments that evaluate to exactly R and p: (R^T)^T and p + 0.
  A.setZero();
  B.setZero();
  EXPECT_EQ(transform(f, R.transpose().transpose(), p + V3::Zero(), nullptr, &B).coeffs(),
            g_ref.coeffs());
  EXPECT_EQ(B, B_ref);
  EXPECT_EQ(transform(f, R.transpose().transpose(), p + V3::Zero(), &A, nullptr).coeffs(),
            g_ref.coeffs());
  EXPECT_EQ(A, A_ref);
  EXPECT_EQ(transform(f, M3::Identity(), V3::Zero(), nullptr).coeffs(),
            transform(f, M3(M3::Identity()), V3(V3::Zero())).coeffs());
}

// float features with float R and p (expressions included) agree with the double call.
TEST(CoreTransformDeduction, FloatFeatureWithFloatPose) {
  Random rng(48);
  for (int i = 0; i < 10; ++i) {
    const FeatureQuaterniond fd = rng.feature<double>();
    const Eigen::Matrix3d Rd = rng.rotation();
    const Eigen::Vector3d pd = rng.gaussian3();
    const FeatureQuaternionf ff = fd.cast<float>();
    const Eigen::Matrix3f Rf = Rd.cast<float>();
    const Eigen::Vector3f pf = pd.cast<float>();
    Eigen::Matrix3f A;
    Eigen::Matrix<float, 3, 6> B;
    const FeatureQuaternionf gf = transform(ff, Rf, pf, &A, &B);
    const FeatureQuaternionf gf_expr = transform(ff, Rd.cast<float>(), pd.cast<float>(), nullptr);
    EXPECT_EQ(gf.coeffs(), gf_expr.coeffs());
    Eigen::Matrix3d Ad;
    Eigen::Matrix<double, 3, 6> Bd;
    const FeatureQuaterniond gd =
        transform(ff.cast<double>(), Rf.cast<double>(), pf.cast<double>(), &Ad, &Bd);
    EXPECT_LT((gf.coeffs().cast<double>() - gd.coeffs()).norm(), 1e-5) << i;
    EXPECT_LT((A.cast<double>() - Ad).norm(), 1e-4 * (1 + Ad.norm())) << i;
    EXPECT_LT((B.cast<double>() - Bd).norm(), 1e-4 * (1 + Bd.norm())) << i;
    EXPECT_LT(
        (transform(ff, Eigen::Matrix3f::Identity(), Eigen::Vector3f::Zero()).coeffs() - ff.coeffs())
            .norm(),
        4 * test::valueTolerance<float>());
  }
}

}  // namespace
}  // namespace quatfeat
