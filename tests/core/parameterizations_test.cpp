// The point parameterizations behind one interface (parameterizations.hpp) and the posed
// pinhole projection of a homogeneous point (projection.hpp, eq. 4-5): updates, points,
// homogeneous points and their Jacobians against central differences; nativeError.
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "support/numeric_jacobian.hpp"
#include "support/test_utils.hpp"

namespace quatfeat {
namespace {

using test::Random;

/// Builds each parameterization from a Cartesian point in its (anchor) frame.
template <typename P>
struct Make;
template <typename S>
struct Make<FeatureQuaternion<S>> {
  static FeatureQuaternion<S> fromPoint(const Eigen::Matrix<S, 3, 1>& p) {
    return FeatureQuaternion<S>::FromPoint(p);
  }
  static constexpr const char* kName = "quaternion";
  static constexpr bool kAdditivePoint = false;
};
template <typename S>
struct Make<CartesianPoint<S>> {
  static CartesianPoint<S> fromPoint(const Eigen::Matrix<S, 3, 1>& p) {
    return CartesianPoint<S>::FromPoint(p);
  }
  static constexpr const char* kName = "cartesian";
  static constexpr bool kAdditivePoint = true;
};
template <typename S>
struct Make<InverseDepthPoint<S>> {
  static InverseDepthPoint<S> fromPoint(const Eigen::Matrix<S, 3, 1>& p) {
    return InverseDepthPoint<S>::FromPoint(p);
  }
  static constexpr const char* kName = "inverse_depth";
  static constexpr bool kAdditivePoint = false;
};

template <typename P>
class CoreParameterizationTest : public test::TypedFixture<typename P::Scalar> {};
using Parameterizations =
    ::testing::Types<FeatureQuaternion<float>, FeatureQuaternion<double>, CartesianPoint<float>,
                     CartesianPoint<double>, InverseDepthPoint<float>, InverseDepthPoint<double>>;
TYPED_TEST_SUITE(CoreParameterizationTest, Parameterizations);

// Points in front of the anchor (z > 0, so every parameterization can hold them) at
// moderate depths, where float central differences resolve the Jacobians.
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 1> pointInFront(Random& rng, double depth) {
  Eigen::Vector3d u = rng.unitVector();
  while (u(2) < 0.4) u = rng.unitVector();
  return (depth * u).cast<Scalar>();
}

TYPED_TEST(CoreParameterizationTest, InterfaceAndUpdate) {
  using P = TypeParam;
  using Scalar = typename P::Scalar;
  using V3 = Eigen::Matrix<Scalar, 3, 1>;
  static_assert(P::kTangentSize == 3, "3-dof error state");
  EXPECT_EQ(std::string(P::name()), Make<P>::kName);
  Random rng(61);
  for (double depth : {0.5, 2.0, 10.0, 100.0}) {
    const V3 p = pointInFront<Scalar>(rng, depth);
    const P x = Make<P>::fromPoint(p);
    // point() and homogeneous() agree with the point it was made from.
    EXPECT_LT((x.point() - p).norm(), 16 * this->tol() * depth);
    const Eigen::Matrix<Scalar, 4, 1> h = x.homogeneous();
    EXPECT_LT((V3(h.template head<3>() / h(3)) - p).norm(), 16 * this->tol() * depth);
    // boxplus(x, boxminus(y, x)) == y and boxminus(boxplus(x, d), x) == d.
    const P y = Make<P>::fromPoint(pointInFront<Scalar>(rng, depth));
    const V3 d = y.boxminus(x);
    EXPECT_LT((x.boxplus(d).homogeneous() - y.homogeneous()).norm(),
              32 * this->tol() * (1 + h.norm()));
    const V3 small = (0.01 * rng.gaussian3()).cast<Scalar>();
    EXPECT_LT((x.boxplus(small).boxminus(x) - small).norm(), 32 * this->tol() * (1 + h.norm()));
    // nativeError(truth, estimate) is the error that takes the estimate to the truth.
    EXPECT_LT((x.boxplus(nativeError(y, x)).point() - y.point()).norm(),
              64 * this->tol() * depth * depth);
  }
}

// homogeneousJacobian() and pointJacobian() against central differences of
// homogeneous() and point() through the parameterization's own boxplus.
TYPED_TEST(CoreParameterizationTest, JacobiansAgainstCentralDifferences) {
  using P = TypeParam;
  using Scalar = typename P::Scalar;
  using V3 = Eigen::Matrix<Scalar, 3, 1>;
  using V4 = Eigen::Matrix<Scalar, 4, 1>;
  Random rng(62);
  for (double depth : {0.5, 2.0, 10.0, 100.0}) {
    for (int i = 0; i < 4; ++i) {
      const P x = Make<P>::fromPoint(pointInFront<Scalar>(rng, depth));
      const auto hom = [](const P& a) -> V4 { return a.homogeneous(); };
      EXPECT_TRUE(
          test::jacobianNear(x.homogeneousJacobian(), test::numericJacobian(hom, x), this->jtol()));
      // point() of the quaternion and of inverse depth bends on the scale of the inverse
      // depth: shrink the step with it. The Cartesian point is linear in coordinates of
      // size depth: grow the step with them, against rounding.
      const Scalar h = Make<P>::kAdditivePoint
                           ? test::centralDifferenceStep<Scalar>() * Scalar(depth)
                           : test::centralDifferenceStep<Scalar>() / Scalar(depth);
      const auto pt = [](const P& a) -> V3 { return a.point(); };
      EXPECT_TRUE(
          test::jacobianNear(x.pointJacobian(), test::numericJacobian(pt, x, h), this->jtol()))
          << "depth " << depth;
    }
  }
}

// The measurement every estimator shares: projectHomogeneous(X(x), R_CW, p_W_C) chained
// with homogeneousJacobian() is the Jacobian of the projection w.r.t. the error state.
TYPED_TEST(CoreParameterizationTest, ProjectionChain) {
  using P = TypeParam;
  using Scalar = typename P::Scalar;
  using V2 = Eigen::Matrix<Scalar, 2, 1>;
  using V3 = Eigen::Matrix<Scalar, 3, 1>;
  Random rng(63);
  for (int i = 0; i < 20; ++i) {
    const P x = Make<P>::fromPoint(pointInFront<Scalar>(rng, rng.uniform(2, 30)));
    // A camera near the anchor, looking roughly the same way.
    const Eigen::Matrix<Scalar, 3, 3> R_CW = so3Exp(V3((0.1 * rng.gaussian3()).cast<Scalar>()));
    const V3 p_W_C = (0.3 * rng.gaussian3()).cast<Scalar>();
    Eigen::Matrix<Scalar, 2, 4> J_y_X;
    const Projection<Scalar> y = projectHomogeneous(x.homogeneous(), R_CW, p_W_C, &J_y_X);
    ASSERT_TRUE(y.valid());
    const Eigen::Matrix<Scalar, 2, 3> J = J_y_X * x.homogeneousJacobian();
    const auto fn = [&](const P& a) -> V2 {
      return projectHomogeneous(a.homogeneous(), R_CW, p_W_C).y;
    };
    EXPECT_TRUE(test::jacobianNear(J, test::numericJacobian(fn, x), this->jtol()));
  }
}

template <typename Scalar>
class CoreProjectHomogeneousTest : public test::TypedFixture<Scalar> {};
TYPED_TEST_SUITE(CoreProjectHomogeneousTest, test::ScalarTypes);

// Values against the Cartesian projection of R_CW (p - p_W_C) (eq. 4-5), validity flags,
// scale invariance of X, and J_y_X against central differences in R^4.
TYPED_TEST(CoreProjectHomogeneousTest, ValuesFlagsAndJacobian) {
  using Scalar = TypeParam;
  using V3 = typename TestFixture::V3;
  using V4 = typename TestFixture::V4;
  using V2 = typename TestFixture::V2;
  Random rng(64);
  for (int i = 0; i < 30; ++i) {
    const Eigen::Matrix3d R = rng.rotation();
    const Eigen::Vector3d c = 5 * rng.gaussian3();
    // A point in front of this camera: c + R^T (depth * u), u_z > 0.
    Eigen::Vector3d u = rng.unitVector();
    while (u(2) < 0.3) u = rng.unitVector();
    const Eigen::Vector3d p = c + R.transpose() * (rng.uniform(0.5, 100) * u);
    const V4 X = V4(Scalar(p(0)), Scalar(p(1)), Scalar(p(2)), Scalar(1));
    Eigen::Matrix<Scalar, 2, 4> J;
    const Projection<Scalar> y = projectHomogeneous(X, R.cast<Scalar>(), V3(c.cast<Scalar>()), &J);
    ASSERT_TRUE(y.valid());
    const Eigen::Vector3d P = R * (p - c);
    EXPECT_LT((y.y.template cast<double>() - Eigen::Vector2d(P(0) / P(2), P(1) / P(2))).norm(),
              64 * TestFixture::tol() * (1 + p.norm() + c.norm()));
    // X and -3 X are the same point: same projection, same status.
    const Projection<Scalar> y_neg =
        projectHomogeneous(V4(Scalar(-3) * X), R.cast<Scalar>(), V3(c.cast<Scalar>()));
    EXPECT_TRUE(y_neg.valid());
    EXPECT_LT((y_neg.y - y.y).norm(), 64 * TestFixture::tol() * (1 + y.y.norm()));
    const auto fn = [&](const V4& a) -> V2 {
      return projectHomogeneous(a, R.cast<Scalar>(), V3(c.cast<Scalar>())).y;
    };
    EXPECT_TRUE(test::jacobianNear(J, test::numericJacobian(fn, X), TestFixture::jtol()));
    // The mirrored point is behind; at infinity the direction decides.
    const Eigen::Vector3d p_behind = c - R.transpose() * (2.0 * u);
    EXPECT_EQ(projectHomogeneous(
                  V4(Scalar(p_behind(0)), Scalar(p_behind(1)), Scalar(p_behind(2)), Scalar(1)),
                  R.cast<Scalar>(), V3(c.cast<Scalar>()))
                  .status,
              ProjectionStatus::kBehindCamera);
    const Eigen::Vector3d dir = R.transpose() * u;
    const V4 X_inf(Scalar(dir(0)), Scalar(dir(1)), Scalar(dir(2)), Scalar(0));
    EXPECT_EQ(projectHomogeneous(X_inf, R.cast<Scalar>(), V3(c.cast<Scalar>())).status,
              ProjectionStatus::kValid);
    EXPECT_EQ(projectHomogeneous(V4(-X_inf), R.cast<Scalar>(), V3(c.cast<Scalar>())).status,
              ProjectionStatus::kBehindCamera);
  }
  // On the principal plane of the camera: flagged, y = 0, Jacobian untouched; a double
  // literal tolerance works for float.
  Eigen::Matrix<Scalar, 2, 4> J = Eigen::Matrix<Scalar, 2, 4>::Constant(Scalar(7));
  const Projection<Scalar> on = projectHomogeneous(
      V4(1, 1, 0, 1), Eigen::Matrix<Scalar, 3, 3>::Identity().eval(), V3(V3::Zero()), &J, 1e-9);
  EXPECT_EQ(on.status, ProjectionStatus::kOnPrincipalPlane);
  EXPECT_EQ(on.y, V2::Zero());
  EXPECT_EQ(J, (Eigen::Matrix<Scalar, 2, 4>::Constant(Scalar(7))));
  // The tolerance is relative to |X|.
  EXPECT_EQ(projectHomogeneous(V4(Scalar(1e6), 0, Scalar(1e-3), 1),
                               Eigen::Matrix<Scalar, 3, 3>::Identity().eval(), V3(V3::Zero()),
                               nullptr, 1e-6)
                .status,
            ProjectionStatus::kOnPrincipalPlane);
}

template <typename Scalar>
class CoreInverseDepthTest : public test::TypedFixture<Scalar> {};
TYPED_TEST_SUITE(CoreInverseDepthTest, test::ScalarTypes);

// Inverse depth specifics: [alpha beta 1] / rho, FromHomogeneous, rho <= 0, every throw.
TYPED_TEST(CoreInverseDepthTest, ConversionsAndThrows) {
  using Scalar = TypeParam;
  using V3 = typename TestFixture::V3;
  using V4 = typename TestFixture::V4;
  using ID = InverseDepthPoint<Scalar>;
  const ID x = ID::FromCoeffs(V3(Scalar(0.2), Scalar(-0.1), Scalar(0.05)));
  EXPECT_LT((x.point() - V3(4, -2, 20)).norm(), 64 * TestFixture::tol());
  EXPECT_EQ(x.homogeneous(), V4(Scalar(0.2), Scalar(-0.1), 1, Scalar(0.05)));
  ID y;
  ASSERT_TRUE(ID::FromHomogeneous(V4(Scalar(-8), Scalar(4), Scalar(-40), Scalar(-2)),
                                  &y));  // -2 [4 -2 20 1]
  EXPECT_LT((y.coeffs() - x.coeffs()).norm(), 8 * TestFixture::tol());
  // At infinity (rho = 0) and behind (rho < 0) it still has a homogeneous point.
  ASSERT_TRUE(ID::FromHomogeneous(V4(1, 2, 4, 0), &y));
  EXPECT_EQ(y.coeffs()(2), Scalar(0));
  EXPECT_EQ(y.homogeneous()(3), Scalar(0));
  EXPECT_LT((ID::FromPoint(V3(1, 1, -2)).point() - V3(1, 1, -2)).norm(), 8 * TestFixture::tol());
  // Not representable: on the anchor's principal plane, or non-finite. *out untouched.
  const ID before = y;
  EXPECT_FALSE(ID::FromHomogeneous(V4(1, 2, 0, 1), &y));
  EXPECT_FALSE(ID::FromHomogeneous(V4(1, std::numeric_limits<Scalar>::quiet_NaN(), 1, 1), &y));
  EXPECT_FALSE(ID::FromHomogeneous(
      V4(1, 1, std::numeric_limits<Scalar>::min(), std::numeric_limits<Scalar>::max()), &y));
  EXPECT_EQ(y.coeffs(), before.coeffs());
  const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  for (int k = 0; k < 3; ++k) {
    for (Scalar bad : {nan, inf, -inf}) {
      V3 v(1, 2, 3);
      v(k) = bad;
      EXPECT_THROW(ID::FromCoeffs(v), std::invalid_argument);
      EXPECT_THROW(ID::FromPoint(v), std::invalid_argument);
      EXPECT_THROW(CartesianPoint<Scalar>::FromPoint(v), std::invalid_argument);
    }
  }
  EXPECT_THROW(ID::FromPoint(V3(1, 2, 0)), std::invalid_argument);
}

// nativeError of the feature quaternion is the shortest error: f and -f are one point.
TYPED_TEST(CoreInverseDepthTest, QuaternionNativeErrorIsSignFree) {
  using Scalar = TypeParam;
  using FQ = typename TestFixture::FQ;
  Random rng(65);
  for (int i = 0; i < 20; ++i) {
    const FQ truth = rng.feature<Scalar>();
    const FQ est = truth.boxplus((0.2 * rng.gaussian3()).cast<Scalar>());
    const FQ est_neg = FQ::FromCoeffs(-est.coeffs());
    EXPECT_LT((nativeError(truth, est) - nativeError(truth, est_neg)).norm(),
              16 * TestFixture::tol());
    EXPECT_LE(nativeError(truth, est_neg).norm(), Scalar(EIGEN_PI / 2) + Scalar(1e-6));
    EXPECT_TRUE(est_neg.boxplus(nativeError(truth, est_neg))
                    .isApprox(truth, Scalar(16 * TestFixture::tol())));
  }
}

}  // namespace
}  // namespace quatfeat

// The contract check of parameterizations.hpp accepts the three parameterizations in both
// scalars and rejects types that miss a member or give it the wrong type.
namespace contract_check {
struct MissingPointJacobian {
  using Scalar = double;
  static constexpr int kAmbientSize = 3;
  static constexpr int kTangentSize = 3;
  static const char* name() { return "incomplete"; }
  MissingPointJacobian boxplus(const Eigen::Vector3d&) const { return *this; }
  Eigen::Vector3d boxminus(const MissingPointJacobian&) const { return {}; }
  Eigen::Vector4d homogeneous() const { return {}; }
  Eigen::Matrix<double, 4, 3> homogeneousJacobian() const { return {}; }
  Eigen::Vector3d point() const { return {}; }
};
struct WrongTangentSize : MissingPointJacobian {
  static constexpr int kTangentSize = 2;
  WrongTangentSize boxplus(const Eigen::Vector3d&) const { return *this; }
  Eigen::Matrix3d pointJacobian() const { return {}; }
};
}  // namespace contract_check

TEST(CoreParameterizationContract, HoldsForEveryParameterizationAndRejectsOthers) {
  EXPECT_TRUE(quatfeat::isPointParameterization<quatfeat::FeatureQuaternion<float>>);
  EXPECT_TRUE(quatfeat::isPointParameterization<quatfeat::CartesianPoint<float>>);
  EXPECT_TRUE(quatfeat::isPointParameterization<quatfeat::InverseDepthPoint<float>>);
  EXPECT_TRUE(quatfeat::isPointParameterization<quatfeat::FeatureQuaternion<double>>);
  EXPECT_FALSE(quatfeat::isPointParameterization<contract_check::MissingPointJacobian>);
  EXPECT_FALSE(quatfeat::isPointParameterization<contract_check::WrongTangentSize>);
  EXPECT_FALSE(quatfeat::isPointParameterization<Eigen::Vector3d>);
  EXPECT_EQ(quatfeat::FeatureQuaternion<double>::kAmbientSize, 4);
  EXPECT_EQ(quatfeat::CartesianPoint<double>::kAmbientSize, 3);
  EXPECT_EQ(quatfeat::InverseDepthPoint<double>::kAmbientSize, 3);
}
