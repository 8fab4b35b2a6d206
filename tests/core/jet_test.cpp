// ceres::Jet through the core: FeatureQuaternion<Jet>, boxplus, boxminus, transform,
// projectNormalized, the unit-vector residual and so3.hpp compile, and their autodiff
// derivatives equal the analytic Jacobians, at delta = 0 (the series branches of Exp, Log,
// so3Exp and so3Log) and at ordinary points. Only this test links Ceres.
#include <cmath>
#include <limits>
#include <stdexcept>

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "support/test_utils.hpp"

namespace quatfeat {
namespace {

using test::Random;
constexpr double kTol = 1e-12;  // autodiff is exact up to rounding

template <int N>
using Jet = ceres::Jet<double, N>;

/// Jets for a vector of N variables at value x, derivative seeds at `offset`.
template <int N, int Rows>
Eigen::Matrix<Jet<N>, Rows, 1> variables(const Eigen::Matrix<double, Rows, 1>& x, int offset) {
  Eigen::Matrix<Jet<N>, Rows, 1> j;
  for (int i = 0; i < Rows; ++i) j(i) = Jet<N>(x(i), offset + i);
  return j;
}

/// The derivative part of a vector of Jets as a Rows x N matrix, and its value.
template <int N, int Rows>
Eigen::Matrix<double, Rows, N> derivatives(const Eigen::Matrix<Jet<N>, Rows, 1>& y) {
  Eigen::Matrix<double, Rows, N> J;
  for (int i = 0; i < Rows; ++i) J.row(i) = y(i).v.transpose();
  return J;
}
template <int N, int Rows>
Eigen::Matrix<double, Rows, 1> values(const Eigen::Matrix<Jet<N>, Rows, 1>& y) {
  Eigen::Matrix<double, Rows, 1> v;
  for (int i = 0; i < Rows; ++i) v(i) = y(i).a;
  return v;
}

using J3 = Jet<3>;
using FQJ = FeatureQuaternion<J3>;
using V3J = Eigen::Matrix<J3, 3, 1>;

// boxplus and boxminus: d coeffs(boxplus(f, delta)) / d delta = F at delta = 0 (series
// branch) and d boxminus(boxplus(f, delta), f) / d delta = I there.
TEST(CoreJetTest, BoxplusBoxminusAtZero) {
  Random rng(81);
  for (int i = 0; i < 20; ++i) {
    const FeatureQuaterniond f =
        i == 0 ? FeatureQuaterniond::FromBearing(rng.unitVector()) : rng.feature<double>();
    const FQJ fj = f.cast<J3>();
    const V3J delta = variables<3>(Eigen::Vector3d::Zero().eval(), 0);
    const FQJ y = fj.boxplus(delta);
    EXPECT_LT((derivatives(Eigen::Matrix<J3, 4, 1>(y.coeffs())) - f.plusJacobian()).norm(), kTol);
    EXPECT_LT((values(Eigen::Matrix<J3, 4, 1>(y.coeffs())) - f.coeffs()).norm(), kTol);
    const V3J d = y.boxminus(fj);
    EXPECT_LT((derivatives(d) - Eigen::Matrix3d::Identity()).norm(), kTol);
    EXPECT_TRUE(derivatives(d).allFinite());
    const V3J ds = y.shortestBoxminus(fj);
    EXPECT_LT((derivatives(ds) - Eigen::Matrix3d::Identity()).norm(), kTol);
  }
}

// At an ordinary delta the autodiff derivative of boxplus equals d (Exp(d) (x) f) =
// R(f) dExp(d), with the closed form of dExp and the JPL product's right matrix.
TEST(CoreJetTest, BoxplusAtOrdinaryDelta) {
  Random rng(82);
  for (int i = 0; i < 20; ++i) {
    const FeatureQuaterniond f = rng.feature<double>();
    const Eigen::Vector3d d0 = rng.uniform(0.1, 2.5) * rng.unitVector();
    const FQJ y = f.cast<J3>().boxplus(variables<3>(d0, 0));
    const double t = d0.norm();
    const Eigen::Vector3d n = d0 / t;
    Eigen::Matrix<double, 4, 3> dExp;
    dExp.topRows<3>() = std::sin(t) / t * (Eigen::Matrix3d::Identity() - n * n.transpose()) +
                        std::cos(t) * n * n.transpose();
    dExp.row(3) = -std::sin(t) * n.transpose();
    // p (x)JPL f is linear in p: its matrix has columns jplProduct(e_k, f).
    Eigen::Matrix4d right;
    for (int k = 0; k < 4; ++k) right.col(k) = jplProduct(Eigen::Vector4d::Unit(k), f.coeffs());
    EXPECT_LT((derivatives(Eigen::Matrix<J3, 4, 1>(y.coeffs())) - right * dExp).norm(), 1e-12);
    // And Log undoes it: d boxminus(boxplus(f, d), f) / d d = I for |d| < pi.
    EXPECT_LT((derivatives(V3J(y.boxminus(f.cast<J3>()))) - Eigen::Matrix3d::Identity()).norm(),
              1e-9);
  }
}

// transform: d g~ / d [f~; theta~; p~] by autodiff through boxplus, so3Exp(-theta) R^,
// p^ + p~ and boxminus equals [J_g_f, J_g_pose] (eq. 22-23, docs/math.md section 3), at
// ordinary points, at infinity and b < 0.
TEST(CoreJetTest, TransformJacobians) {
  using J9 = Jet<9>;
  Random rng(83);
  for (int i = 0; i < 20; ++i) {
    FeatureQuaterniond f = rng.feature<double>();
    if (i == 0) f = FeatureQuaterniond::FromBearing(rng.unitVector());
    if (i == 1 && f.w() > 0) f = FeatureQuaterniond::FromCoeffs(-f.coeffs());
    const Eigen::Matrix3d R = rng.rotation();
    const Eigen::Vector3d p = rng.gaussian3();
    Eigen::Matrix3d J_g_f;
    Eigen::Matrix<double, 3, 6> J_g_pose;
    const FeatureQuaterniond g = transform(f, R, p, &J_g_f, &J_g_pose);

    const Eigen::Matrix<J9, 3, 1> df = variables<9>(Eigen::Vector3d::Zero().eval(), 0);
    const Eigen::Matrix<J9, 3, 1> dtheta = variables<9>(Eigen::Vector3d::Zero().eval(), 3);
    const Eigen::Matrix<J9, 3, 1> dp = variables<9>(Eigen::Vector3d::Zero().eval(), 6);
    const Eigen::Matrix<J9, 3, 3> Rj = so3Exp(Eigen::Matrix<J9, 3, 1>(-dtheta)) * R.cast<J9>();
    const Eigen::Matrix<J9, 3, 1> pj = p.cast<J9>() + dp;
    const FeatureQuaternion<J9> gj = transform(f.cast<J9>().boxplus(df), Rj, pj);
    const Eigen::Matrix<J9, 3, 1> err = gj.boxminus(g.cast<J9>());
    const Eigen::Matrix<double, 3, 9> J = derivatives(err);
    EXPECT_LT((J.leftCols<3>() - J_g_f).norm(), kTol) << i;
    EXPECT_LT((J.rightCols<6>() - J_g_pose).norm(), kTol) << i;
    EXPECT_LT(values(err).norm(), kTol);
  }
}

// so3.hpp: autodiff through so3Exp and so3Log (their series branches at theta = 0 and R = I,
// and the ordinary ones) gives the analytic Jacobians, d Log(Exp(theta + d) Exp(theta)^T) / d d
// = J_l(theta) and d Log(Exp(theta)^T Exp(theta + d)) / d d = J_r(theta); the Jacobians
// themselves take Jets.
TEST(CoreJetTest, So3Jacobians) {
  using M3J = Eigen::Matrix<J3, 3, 3>;
  Random rng(85);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d theta = i == 0
                                      ? Eigen::Vector3d::Zero().eval()
                                      : Eigen::Vector3d(rng.uniform(0.0, 3.1) * rng.unitVector());
    const V3J x = variables<3>(theta, 0);
    const M3J R_t = so3Exp(theta).transpose().cast<J3>();
    const V3J left = so3Log(M3J(so3Exp(x) * R_t));
    const V3J right = so3Log(M3J(R_t * so3Exp(x)));
    EXPECT_LT((derivatives(left) - so3LeftJacobian(theta)).norm(), 1e-12) << i;
    EXPECT_LT((derivatives(right) - so3RightJacobian(theta)).norm(), 1e-12) << i;
    EXPECT_LT(values(left).norm(), 1e-12) << i;
    const M3J J_l = so3LeftJacobian(x);
    const M3J J_r = so3RightJacobian(x);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        // Not bit for bit: Eigen sums the products of doubles in another order than of Jets.
        EXPECT_NEAR(J_l(r, c).a, so3LeftJacobian(theta)(r, c), 1e-15);
        EXPECT_NEAR(J_r(r, c).a, so3RightJacobian(theta)(r, c), 1e-15);
      }
    }
  }
}

// projectNormalized and PinholeCamera::project: autodiff through boxplus equals J_y_g
// (eq. 24); the unit-vector residual likewise (eq. 26-27), J_y_alpha through so3Exp.
TEST(CoreJetTest, MeasurementJacobians) {
  using J6 = Jet<6>;
  Random rng(84);
  const PinholeCamera<J3> cam_j(J3(450), J3(420), J3(320), J3(240));
  const PinholeCamera<double> cam(450, 420, 320, 240);
  for (int i = 0; i < 20; ++i) {
    Eigen::Vector3d u = rng.unitVector();
    while (u(2) < 0.3) u = rng.unitVector();
    const FeatureQuaterniond g =
        i == 0 ? FeatureQuaterniond::FromBearing(u)
               : FeatureQuaterniond::FromBearingDepth(u, rng.uniform(0.5, 100));
    Eigen::Matrix<double, 2, 3> J_y_g, J_px;
    ASSERT_TRUE(projectNormalized(g, &J_y_g).valid());
    ASSERT_TRUE(cam.project(g, &J_px).valid());
    const FQJ gj = g.cast<J3>().boxplus(variables<3>(Eigen::Vector3d::Zero().eval(), 0));
    const Projection<J3> yj = projectNormalized(gj);
    ASSERT_TRUE(yj.valid());
    EXPECT_LT((derivatives(Eigen::Matrix<J3, 2, 1>(yj.y)) - J_y_g).norm(), 1e-10);
    EXPECT_LT((derivatives(Eigen::Matrix<J3, 2, 1>(cam_j.project(gj).y)) - J_px).norm(), 1e-7);

    const Eigen::Vector3d u_meas = (u + 0.05 * rng.unitVector()).normalized();
    Eigen::Matrix3d J_r_g, J_r_alpha;
    unitVectorResidual(g, u_meas, &J_r_g, &J_r_alpha);
    const Eigen::Matrix<J6, 3, 1> dg = variables<6>(Eigen::Vector3d::Zero().eval(), 0);
    const Eigen::Matrix<J6, 3, 1> alpha = variables<6>(Eigen::Vector3d::Zero().eval(), 3);
    const Eigen::Matrix<J6, 3, 1> uj = so3Exp(Eigen::Matrix<J6, 3, 1>(-alpha)) * u_meas.cast<J6>();
    const Eigen::Matrix<J6, 3, 1> r = unitVectorResidual(g.cast<J6>().boxplus(dg), uj);
    const Eigen::Matrix<double, 3, 6> Jr = derivatives(r);
    EXPECT_LT((Jr.leftCols<3>() - J_r_g).norm(), kTol);
    EXPECT_LT((Jr.rightCols<3>() - J_r_alpha).norm(), kTol);
  }
}

// The factories and the guards compile and behave for Jets (isfinite/isnan by ADL).
TEST(CoreJetTest, FactoriesAndGuards) {
  const V3J p(J3(1.0, 0), J3(2.0, 1), J3(3.0, 2));
  const FQJ f = FQJ::FromPoint(p);
  // d point() / d p = I through FromPoint.
  EXPECT_LT((derivatives(V3J(f.point())) - Eigen::Matrix3d::Identity()).norm(), kTol);
  EXPECT_NO_THROW(FQJ::FromBearing(p));
  EXPECT_NO_THROW(FQJ::FromInverseDepth(p, J3(0.5)));
  EXPECT_NO_THROW(FQJ::FromBearingDepth(p, J3(4.0)));
  EXPECT_NO_THROW(initializeFromBearing(p));
  EXPECT_FALSE(f.isAtInfinity());
  EXPECT_TRUE(f.isApprox(FQJ::FromCoeffs(-f.coeffs())));
  const J3 nan(std::numeric_limits<double>::quiet_NaN());
  EXPECT_THROW(FQJ::FromPoint(V3J(nan, J3(0), J3(0))), std::invalid_argument);
  EXPECT_THROW(FQJ::FromCoeffs(Eigen::Matrix<J3, 4, 1>::Zero()), std::invalid_argument);
  EXPECT_THROW(FQJ::FromBearingDepth(p, nan), std::invalid_argument);
  EXPECT_THROW(PinholeCamera<J3>(J3(0), J3(1), J3(0), J3(0)), std::invalid_argument);
  // Parameterizations and the covariance too.
  EXPECT_NO_THROW(CartesianPoint<J3>::FromPoint(p));
  EXPECT_NO_THROW(InverseDepthPoint<J3>::FromPoint(p));
  EXPECT_EQ(initialCovariance<J3>()(0, 0).a, kInitialLogChartVariance);
}

}  // namespace
}  // namespace quatfeat
