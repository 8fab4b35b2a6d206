// The anchored inverse-depth BAL costs: the conversions to and from homogeneous points, the
// residual against the homogeneous BAL cost (which pins the geometry), analytic against
// autodiff Jacobians on random and extreme inputs, central differences, invalid input, and
// two tiny problems (a finite point and a point at infinity) with the bound rho >= 0.
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "cost_function_checks.hpp"
#include "quatfeat/ceres.hpp"
#include "support/test_utils.hpp"

namespace quatfeat {
namespace {

using quatfeat::test::evaluate;
using quatfeat::test::Evaluation;
using quatfeat::test::expectSameEvaluation;
using quatfeat::test::expectTangentJacobiansMatchCentralDifferences;
using Camera = std::array<double, kBalCameraSize>;

Eigen::Vector3d omegaOf(const Camera& c) { return Eigen::Vector3d(c[0], c[1], c[2]); }
Eigen::Vector3d translationOf(const Camera& c) { return Eigen::Vector3d(c[3], c[4], c[5]); }

// A BAL camera with rotation R = Exp(omega) and centre c (t = -R c), random intrinsics.
Camera makeCamera(test::Random& rng, const Eigen::Vector3d& omega, const Eigen::Vector3d& c) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector3d t = -so3Exp(omega) * c;
  Camera camera{{omega(0), omega(1), omega(2), t(0), t(1), t(2), 0.0, 0.0, 0.0}};
  camera[6] = 500.0 + 50.0 * n(rng.engine());
  camera[7] = 0.05 * n(rng.engine());
  camera[8] = 0.01 * n(rng.engine());
  return camera;
}

Camera makeAnchor(test::Random& rng, double angle) {
  std::normal_distribution<double> n(0.0, 1.0);
  return makeCamera(rng, angle * rng.unitVector(),
                    Eigen::Vector3d(n(rng.engine()), n(rng.engine()), n(rng.engine())));
}

// P = R x + t w of the homogeneous point X in camera c.
Eigen::Vector3d cameraPoint(const Camera& c, const Eigen::Vector4d& X) {
  return so3Exp(omegaOf(c)) * X.head<3>() + X(3) * translationOf(c);
}

// A camera near the anchor: rotation Exp(delta) R_a (|delta| <= 0.3, or R_a itself with
// same_rotation), centre within about 0.5 of the anchor's, chosen so that X is well off
// its camera plane (|P_z| >= 0.2 |P|; in front or behind).
bool makeObservingCamera(test::Random& rng, const Camera& anchor, const Eigen::Vector4d& X,
                         bool same_rotation, Camera* camera) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> angle(0.0, 0.3);
  const Eigen::Matrix3d R_a = so3Exp(omegaOf(anchor));
  const Eigen::Vector3d c_a = -R_a.transpose() * translationOf(anchor);
  for (int attempt = 0; attempt < 1000; ++attempt) {
    Eigen::Vector3d omega = omegaOf(anchor);
    if (!same_rotation) {
      const Eigen::Matrix3d R = so3Exp(angle(rng.engine()) * rng.unitVector()) * R_a;
      ceres::RotationMatrixToAngleAxis(R.data(), omega.data());  // column-major, as Eigen
    }
    *camera = makeCamera(
        rng, omega, c_a + 0.5 * Eigen::Vector3d(n(rng.engine()), n(rng.engine()), n(rng.engine())));
    const Eigen::Vector3d P = cameraPoint(*camera, X);
    if (std::abs(P(2)) >= 0.2 * P.norm()) return true;
  }
  return false;
}

struct InverseDepthCase {
  Camera anchor;
  Camera camera;  // the observing camera (another one)
  Eigen::Vector3d q;
  Eigen::Vector2d observed;
};

bool makeCase(test::Random& rng, double anchor_angle, double rho, bool same_rotation,
              InverseDepthCase* c) {
  std::normal_distribution<double> n(0.0, 1.0);
  c->anchor = makeAnchor(rng, anchor_angle);
  c->q << 0.3 * n(rng.engine()), 0.3 * n(rng.engine()), rho;
  c->observed << 10.0 * n(rng.engine()), 10.0 * n(rng.engine());
  const Eigen::Vector4d X = homogeneousFromInverseDepth(c->anchor.data(), c->q);
  return makeObservingCamera(rng, c->anchor, X, same_rotation, &c->camera);
}

// Analytic against autodiff for both costs, and optionally against central differences.
void checkCase(InverseDepthCase c, bool central_differences) {
  const double ox = c.observed(0);
  const double oy = c.observed(1);
  {
    const BalInverseDepthAnalyticCost analytic(ox, oy);
    std::unique_ptr<ceres::CostFunction> autodiff(BalInverseDepthReprojection::Create(ox, oy));
    const std::vector<double*> blocks{c.camera.data(), c.anchor.data(), c.q.data()};
    expectSameEvaluation(analytic, *autodiff, blocks, 1e-9);
    if (central_differences) {
      expectTangentJacobiansMatchCentralDifferences(analytic, blocks, {nullptr, nullptr, nullptr},
                                                    1e-6, 1e-6);
    }
  }
  {
    const BalInverseDepthAnchorAnalyticCost analytic(ox, oy);
    std::unique_ptr<ceres::CostFunction> autodiff(
        BalInverseDepthAnchorReprojection::Create(ox, oy));
    const std::vector<double*> blocks{c.anchor.data(), c.q.data()};
    expectSameEvaluation(analytic, *autodiff, blocks, 1e-9);
    if (central_differences) {
      expectTangentJacobiansMatchCentralDifferences(analytic, blocks, {nullptr, nullptr}, 1e-6,
                                                    1e-6);
    }
  }
}

// The observing camera is the anchor itself (one array in both blocks): the 3-block cost
// is then the anchor cost. Its q Jacobian is the anchor cost's, its two camera Jacobians
// add up to the anchor cost's (zero extrinsic columns: P = m), and analytic matches
// autodiff.
void checkCameraIsAnchor(InverseDepthCase c) {
  const double ox = c.observed(0);
  const double oy = c.observed(1);
  const BalInverseDepthAnalyticCost three_block(ox, oy);
  const BalInverseDepthAnchorAnalyticCost anchor_cost(ox, oy);
  std::unique_ptr<ceres::CostFunction> autodiff(BalInverseDepthReprojection::Create(ox, oy));
  const std::vector<double*> blocks3{c.anchor.data(), c.anchor.data(), c.q.data()};
  const std::vector<double*> blocks2{c.anchor.data(), c.q.data()};
  expectSameEvaluation(three_block, *autodiff, blocks3, 1e-9);
  const Evaluation e3 = evaluate(three_block, blocks3);
  const Evaluation e2 = evaluate(anchor_cost, blocks2);
  ASSERT_TRUE(e3.ok);
  ASSERT_TRUE(e2.ok);
  // The 3-block cost forms P = R_a R_a^T (m - rho t_a) + rho t_a, whose rounding error is
  // eps (1 + |rho t_a|) relative to |m| (the anchor cost has P = m exactly): the tolerance
  // scales with that conditioning.
  const Eigen::Vector2d u = e2.residual + c.observed;
  const double conditioning = 1.0 + std::abs(c.q(2)) * translationOf(c.anchor).norm();
  EXPECT_LE((e3.residual - e2.residual).norm(), 1e-12 * conditioning * std::max(1.0, u.norm()))
      << e3.residual.transpose() << " vs " << e2.residual.transpose();
  const double scale = std::max(1.0, e3.jacobians[0].norm());
  EXPECT_LE((e3.jacobians[0] + e3.jacobians[1] - e2.jacobians[0]).norm(), 1e-9 * scale)
      << "camera:\n"
      << e3.jacobians[0] << "\nanchor:\n"
      << e3.jacobians[1] << "\nanchor cost:\n"
      << e2.jacobians[0];
  EXPECT_LE((e3.jacobians[2] - e2.jacobians[1]).norm(),
            1e-9 * std::max(1.0, e2.jacobians[1].norm()))
      << e3.jacobians[2] << "\nvs\n"
      << e2.jacobians[1];
}

// ------------------------------------------------------------ conversions ----------

// Homogeneous -> inverse depth -> homogeneous for points in front of, behind and at
// infinity from the anchor, with the expected [alpha, beta, rho]; and the inverse-depth
// residuals equal the homogeneous BAL cost's at the same point.
TEST(CeresBalInverseDepth, RoundTripAndResidualMatchHomogeneousCost) {
  test::Random rng(301);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> angle(0.0, 3.0);
  std::uniform_real_distribution<double> log_depth(-1.0, 3.0);
  const BalHomogeneousAnalyticCost homogeneous(0.0, 0.0);
  const BalInverseDepthAnalyticCost inverse_depth(0.0, 0.0);
  const BalInverseDepthAnchorAnalyticCost anchor_cost(0.0, 0.0);
  std::unique_ptr<ceres::CostFunction> inverse_depth_autodiff(
      BalInverseDepthReprojection::Create(0.0, 0.0));
  for (int trial = 0; trial < 300; ++trial) {
    SCOPED_TRACE(trial);
    Camera anchor = makeAnchor(rng, angle(rng.engine()));
    const Eigen::Matrix3d R_a = so3Exp(omegaOf(anchor));
    const Eigen::Vector3d t_a = translationOf(anchor);
    const Eigen::Vector3d m(0.3 * n(rng.engine()), 0.3 * n(rng.engine()),
                            -1.0);  // anchor frame, m_z = -1
    // Every third point at infinity, every third behind the anchor.
    const int kind = trial % 3;
    const double depth = std::pow(10.0, log_depth(rng.engine())) * (kind == 2 ? -1.0 : 1.0);
    Eigen::Vector4d X;
    if (kind == 1) {
      X << R_a.transpose() * m, 0.0;
    } else {
      X << R_a.transpose() * (depth * m - t_a), 1.0;  // Cartesian, w = 1
    }
    const double expected_rho = kind == 1 ? 0.0 : 1.0 / depth;

    Eigen::Vector3d q;
    ASSERT_TRUE(inverseDepthFromHomogeneous(anchor.data(), X, &q));
    EXPECT_NEAR(q(0), m(0), 1e-12);
    EXPECT_NEAR(q(1), m(1), 1e-12);
    EXPECT_NEAR(q(2), expected_rho, 1e-12 * std::abs(expected_rho));
    if (kind == 1) {
      EXPECT_EQ(q(2), 0.0);
    }
    // Invariant to the scale of X, sign included.
    Eigen::Vector3d q_scaled;
    ASSERT_TRUE(inverseDepthFromHomogeneous(anchor.data(), Eigen::Vector4d(-3.0 * X), &q_scaled));
    EXPECT_LE((q_scaled - q).norm(), 1e-14 * (1.0 + q.norm()));

    // Back to a unit homogeneous point: +-X / |X|, w with the sign of rho (cheirality).
    const Eigen::Vector4d X_back = homogeneousFromInverseDepth(anchor.data(), q);
    const Eigen::Vector4d X_unit = X.normalized();
    EXPECT_NEAR(X_back.norm(), 1.0, 1e-15);
    EXPECT_LE(std::min((X_back - X_unit).norm(), (X_back + X_unit).norm()), 1e-12)
        << X_back.transpose() << " vs " << X_unit.transpose();
    const double front = -cameraPoint(anchor, X_back)(2) * X_back(3);
    if (kind == 0) {
      EXPECT_GT(front, 0.0);
    }
    if (kind == 1) {
      EXPECT_EQ(X_back(3), 0.0);
    }
    if (kind == 2) {
      EXPECT_LT(front, 0.0);
    }
    // And back to q again.
    Eigen::Vector3d q_again;
    ASSERT_TRUE(inverseDepthFromHomogeneous(anchor.data(), X_back, &q_again));
    EXPECT_LE((q_again - q).norm(), 1e-12 * (1.0 + q.norm()));

    // The residuals (observed 0: the projections u) pin the geometry: the anchor cost and
    // the 3-block cost against the homogeneous BAL cost at X.
    Camera camera;
    ASSERT_TRUE(makeObservingCamera(rng, anchor, X, false, &camera));
    double u_hom[2], u_id[2], u_ad[2], u_anchor_hom[2], u_anchor[2];
    const double* b_hom[] = {camera.data(), X.data()};
    const double* b_id[] = {camera.data(), anchor.data(), q.data()};
    const double* b_anchor_hom[] = {anchor.data(), X.data()};
    const double* b_anchor[] = {anchor.data(), q.data()};
    ASSERT_TRUE(homogeneous.Evaluate(b_hom, u_hom, nullptr));
    ASSERT_TRUE(inverse_depth.Evaluate(b_id, u_id, nullptr));
    ASSERT_TRUE(inverse_depth_autodiff->Evaluate(b_id, u_ad, nullptr));
    ASSERT_TRUE(homogeneous.Evaluate(b_anchor_hom, u_anchor_hom, nullptr));
    ASSERT_TRUE(anchor_cost.Evaluate(b_anchor, u_anchor, nullptr));
    const Eigen::Map<const Eigen::Vector2d> hom(u_hom), id(u_id), ad(u_ad);
    const Eigen::Map<const Eigen::Vector2d> anchor_hom(u_anchor_hom), anchor_id(u_anchor);
    EXPECT_LE((id - hom).norm(), 1e-12 * std::max(1.0, hom.norm()))
        << id.transpose() << " vs " << hom.transpose();
    EXPECT_LE((ad - hom).norm(), 1e-12 * std::max(1.0, hom.norm()))
        << ad.transpose() << " vs " << hom.transpose();
    EXPECT_LE((anchor_id - anchor_hom).norm(), 1e-12 * std::max(1.0, anchor_hom.norm()))
        << anchor_id.transpose() << " vs " << anchor_hom.transpose();
    // The anchor sees [alpha, beta] itself: u = f (1 + k1 r2 + k2 r2^2) [alpha, beta].
    const double r2 = m.squaredNorm() - 1.0;
    const Eigen::Vector2d u_expected =
        anchor[6] * (1.0 + anchor[7] * r2 + anchor[8] * r2 * r2) * m.head<2>();
    EXPECT_LE((anchor_id - u_expected).norm(), 1e-12 * u_expected.norm());
  }
}

// ------------------------------------------------------------ Jacobians -------------

TEST(CeresBalInverseDepth, AnalyticMatchesAutodiffAtRandomInputs) {
  test::Random rng(302);
  std::uniform_real_distribution<double> angle(0.0, 3.0);
  std::uniform_real_distribution<double> log_rho(-4.0, 1.0);
  std::uniform_int_distribution<int> kind(0, 19);
  for (int trial = 0; trial < 200; ++trial) {
    SCOPED_TRACE(trial);
    const int k = kind(rng.engine());  // 1 in 20 at infinity, 2 in 20 behind the anchor
    const double rho = k == 0 ? 0.0 : std::pow(10.0, log_rho(rng.engine())) * (k <= 2 ? -1.0 : 1.0);
    InverseDepthCase c;
    ASSERT_TRUE(makeCase(rng, angle(rng.engine()), rho, false, &c));
    checkCase(c, false);
  }
}

TEST(CeresBalInverseDepth, AnalyticMatchesAutodiffAtExtremeInputs) {
  test::Random rng(303);
  const double angles[] = {0.0, 1e-10, 1e-4, M_PI - 1e-6};
  const double rhos[] = {0.0, -1e-3, -0.5, 1e-9, 1e-6, 1e-3, 1.0, 1e3};
  for (const double a : angles) {
    for (const double rho : rhos) {
      for (const bool same_rotation : {false, true}) {
        SCOPED_TRACE(::testing::Message()
                     << "angle " << a << " rho " << rho << " same rotation " << same_rotation);
        InverseDepthCase c;
        ASSERT_TRUE(makeCase(rng, a, rho, same_rotation, &c));
        checkCase(c, false);
        checkCameraIsAnchor(c);
      }
    }
  }
}

TEST(CeresBalInverseDepth, AnalyticMatchesCentralDifferences) {
  test::Random rng(304);
  std::uniform_real_distribution<double> angle(0.0, 3.0);
  const double rhos[] = {0.0, -0.2, 1e-3, 0.1, 0.5, 2.0};
  for (const double rho : rhos) {
    SCOPED_TRACE(::testing::Message() << "rho " << rho);
    InverseDepthCase c;
    ASSERT_TRUE(makeCase(rng, angle(rng.engine()), rho, false, &c));
    checkCase(c, true);
  }
}

// ------------------------------------------------------------ invalid input ---------

TEST(CeresBalInverseDepth, PointOnCameraPlaneFailsEvaluation) {
  // R_a = R_i = I, t_a = 0, t_i = [0 0 1], rho = 1: P_i = m + t_i = [0.1, 0.2, 0].
  double anchor[kBalCameraSize] = {0, 0, 0, 0, 0, 0, 500, 0.01, 0.001};
  double camera[kBalCameraSize] = {0, 0, 0, 0, 0, 1, 500, 0.01, 0.001};
  double q[3] = {0.1, 0.2, 1.0};
  const BalInverseDepthAnalyticCost analytic(0.0, 0.0);
  std::unique_ptr<ceres::CostFunction> autodiff(BalInverseDepthReprojection::Create(0.0, 0.0));
  const std::vector<double*> blocks{camera, anchor, q};
  EXPECT_FALSE(evaluate(analytic, blocks, false).ok);
  EXPECT_FALSE(evaluate(analytic, blocks, true).ok);
  EXPECT_FALSE(evaluate(*autodiff, blocks, false).ok);
  EXPECT_FALSE(evaluate(*autodiff, blocks, true).ok);
  // Jacobians of one block only take the same path.
  double residual[2];
  double J_q[2 * 3];
  double* only_q[] = {nullptr, nullptr, J_q};
  EXPECT_FALSE(analytic.Evaluate(blocks.data(), residual, only_q));
  // Moved off the plane it evaluates.
  camera[5] = 0.5;
  EXPECT_TRUE(evaluate(analytic, blocks, true).ok);
  EXPECT_TRUE(evaluate(*autodiff, blocks, true).ok);
  // The anchor's own observation has P_z = -1: it never fails, whatever q.
  q[2] = 0.0;
  const BalInverseDepthAnchorAnalyticCost anchor_cost(0.0, 0.0);
  EXPECT_TRUE(evaluate(anchor_cost, {anchor, q}, true).ok);
}

TEST(CeresBalInverseDepth, InverseDepthFromHomogeneousRejectsInvalidInput) {
  const double anchor[kBalCameraSize] = {0.1, -0.2, 0.3, 0.5, -0.4, 2.0, 500, 0, 0};
  const Eigen::Vector3d sentinel(7.0, 8.0, 9.0);
  Eigen::Vector3d q = sentinel;
  // On the anchor's camera plane: with R_a = I, t_a = [0.5, -0.4, 2], X = [1, 2, -2, 1]
  // gives P = [1.5, 1.6, 0] exactly.
  const double shifted[kBalCameraSize] = {0, 0, 0, 0.5, -0.4, 2.0, 500, 0, 0};
  EXPECT_FALSE(inverseDepthFromHomogeneous(shifted, Eigen::Vector4d(1.0, 2.0, -2.0, 1.0), &q));
  EXPECT_FALSE(inverseDepthFromHomogeneous(shifted, Eigen::Vector4d(-2.0, -4.0, 4.0, -2.0), &q));
  // At the identity (t = 0): a finite point and a point at infinity with z = 0.
  const double identity[kBalCameraSize] = {0, 0, 0, 0, 0, 0, 500, 0, 0};
  EXPECT_FALSE(inverseDepthFromHomogeneous(identity, Eigen::Vector4d(1.0, 0.0, 0.0, 1.0), &q));
  EXPECT_FALSE(inverseDepthFromHomogeneous(identity, Eigen::Vector4d(1.0, 2.0, 0.0, 0.0), &q));
  EXPECT_FALSE(inverseDepthFromHomogeneous(anchor, Eigen::Vector4d::Zero(), &q));
  EXPECT_EQ(q, sentinel);

  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(inverseDepthFromHomogeneous(anchor, Eigen::Vector4d(nan, 0.0, -1.0, 1.0), &q));
  EXPECT_FALSE(inverseDepthFromHomogeneous(anchor, Eigen::Vector4d(0.0, 0.0, -1.0, inf), &q));
  // An infinite coordinate, where the result could be thought finite (alpha = beta = 0,
  // rho = -1/inf).
  EXPECT_FALSE(inverseDepthFromHomogeneous(identity, Eigen::Vector4d(0.0, 0.0, -inf, 1.0), &q));
  double bad_anchor[kBalCameraSize] = {0, 0, 0, 0, 0, 0, 500, 0, 0};
  bad_anchor[4] = nan;
  EXPECT_FALSE(inverseDepthFromHomogeneous(bad_anchor, Eigen::Vector4d(0.0, 0.0, -1.0, 1.0), &q));
  bad_anchor[4] = 0.0;
  bad_anchor[1] = inf;
  EXPECT_FALSE(inverseDepthFromHomogeneous(bad_anchor, Eigen::Vector4d(0.0, 0.0, -1.0, 1.0), &q));
  // Overflow: P_z subnormal.
  EXPECT_FALSE(inverseDepthFromHomogeneous(identity, Eigen::Vector4d(1.0, 1.0, -1e-310, 1.0), &q));
  EXPECT_EQ(q, sentinel);
  // And a valid point still converts.
  EXPECT_TRUE(inverseDepthFromHomogeneous(identity, Eigen::Vector4d(0.2, 0.4, -2.0, 1.0), &q));
  EXPECT_LE((q - Eigen::Vector3d(0.1, 0.2, 0.5)).norm(), 1e-15);
}

// ------------------------------------------------------------ tiny problems ---------

// Three fixed cameras; camera 0 is the anchor.
std::vector<Camera> tinyProblemCameras() {
  test::Random rng(305);
  const Eigen::Vector3d omegas[] = {{0.1, -0.2, 0.05}, {0.15, -0.1, 0.0}, {0.05, -0.25, 0.1}};
  const Eigen::Vector3d centres[] = {{0.3, -0.1, 0.2}, {1.3, 0.0, 0.1}, {0.0, 0.9, -0.2}};
  std::vector<Camera> cameras;
  for (int i = 0; i < 3; ++i) cameras.push_back(makeCamera(rng, omegas[i], centres[i]));
  return cameras;
}

// Adds the three observations of q (anchored at cameras[0]) with fixed cameras and the
// bound rho >= 0.
void addTinyProblem(std::vector<Camera>* cameras, const Eigen::Vector4d& X_true, bool analytic,
                    double* q, ceres::Problem* problem) {
  for (std::size_t i = 0; i < cameras->size(); ++i) {
    double u[2];
    Camera& camera = (*cameras)[i];
    ASSERT_TRUE(balProjectHomogeneous(camera.data(), X_true.data(), X_true(3), u));
    ASSERT_LT(cameraPoint(camera, X_true)(2), 0.0);  // in front (w >= 0), or its direction
    if (i == 0) {
      ceres::CostFunction* cost =
          analytic
              ? static_cast<ceres::CostFunction*>(new BalInverseDepthAnchorAnalyticCost(u[0], u[1]))
              : BalInverseDepthAnchorReprojection::Create(u[0], u[1]);
      problem->AddResidualBlock(cost, nullptr, camera.data(), q);
    } else {
      ceres::CostFunction* cost =
          analytic ? static_cast<ceres::CostFunction*>(new BalInverseDepthAnalyticCost(u[0], u[1]))
                   : BalInverseDepthReprojection::Create(u[0], u[1]);
      problem->AddResidualBlock(cost, nullptr, camera.data(), (*cameras)[0].data(), q);
    }
    problem->SetParameterBlockConstant(camera.data());
  }
  problem->SetParameterLowerBound(q, 2, 0.0);
}

// Exact observations of a point at depth 5 in front of the anchor, started at depth 50 with
// [alpha, beta] off: the solve reaches zero cost and the true point.
TEST(CeresBalInverseDepth, TinyProblemWithFinitePointSolves) {
  for (const bool analytic : {true, false}) {
    SCOPED_TRACE(analytic ? "analytic" : "autodiff");
    std::vector<Camera> cameras = tinyProblemCameras();
    const Eigen::Vector3d q_true(0.12, -0.08, 1.0 / 5.0);
    const Eigen::Vector4d X_true = homogeneousFromInverseDepth(cameras[0].data(), q_true);
    Eigen::Vector3d q(0.12 + 0.03, -0.08 - 0.02, 1.0 / 50.0);
    ceres::Problem problem;
    addTinyProblem(&cameras, X_true, analytic, q.data(), &problem);
    const ceres::Solver::Summary summary = test::solveToConvergence(&problem);
    EXPECT_LT(summary.final_cost, 1e-16) << summary.BriefReport();
    EXPECT_LE((q - q_true).norm(), 1e-9) << q.transpose();
    const Eigen::Vector4d X = homogeneousFromInverseDepth(cameras[0].data(), q);
    EXPECT_LE((X.head<3>() / X(3) - X_true.head<3>() / X_true(3)).norm(), 1e-8);
  }
}

// Exact observations of a point at infinity, started at depth 5: rho goes to 0 and stays
// admissible (rho >= 0), the direction is recovered.
TEST(CeresBalInverseDepth, TinyProblemWithPointAtInfinitySolves) {
  for (const bool analytic : {true, false}) {
    SCOPED_TRACE(analytic ? "analytic" : "autodiff");
    std::vector<Camera> cameras = tinyProblemCameras();
    const Eigen::Vector3d q_true(-0.1, 0.05, 0.0);
    const Eigen::Vector4d X_true = homogeneousFromInverseDepth(cameras[0].data(), q_true);
    ASSERT_EQ(X_true(3), 0.0);
    Eigen::Vector3d q(-0.1 - 0.02, 0.05 + 0.03, 0.2);
    ceres::Problem problem;
    addTinyProblem(&cameras, X_true, analytic, q.data(), &problem);
    const ceres::Solver::Summary summary = test::solveToConvergence(&problem);
    EXPECT_LT(summary.final_cost, 1e-16) << summary.BriefReport();
    EXPECT_GE(q(2), 0.0);
    EXPECT_LT(q(2), 1e-6);
    EXPECT_LE((q.head<2>() - q_true.head<2>()).norm(), 1e-9) << q.transpose();
  }
}

}  // namespace
}  // namespace quatfeat
