// The structure-first pass: undistortion of the BAL model, linear homogeneous triangulation
// of finite, far and at-infinity points (and its choice of side), and retriangulatePoints on
// depth-perturbed synthetic problems and the Dubrovnik sample.
#include "bundle_adjustment/triangulate.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <random>
#include <vector>

#include <ceres/loss_function.h>
#include <gtest/gtest.h>

#include "bal_test_data.hpp"
#include "bundle_adjustment/bundle_adjuster.hpp"
#include "quatfeat/ceres/bal_reprojection.hpp"

namespace quatfeat::bundle_adjustment {
namespace {

// A BAL camera [omega, t, f, k1, k2] with no rotation, centre `centre` (t = -centre).
std::vector<double> balCamera(const Eigen::Vector3d& centre, double f, double k1, double k2) {
  return {0.0, 0.0, 0.0, -centre.x(), -centre.y(), -centre.z(), f, k1, k2};
}

// Replaces every observation's pixel by the exact projection of its point.
void makeObservationsExact(BalProblem* problem) {
  for (BalObservation& o : problem->observations) {
    const Eigen::Vector4d& X = problem->points[static_cast<std::size_t>(o.point)];
    double u[2];
    ASSERT_TRUE(balProjectHomogeneous(problem->camera(o.camera), X.data(), X(3), u));
    o.x = u[0];
    o.y = u[1];
  }
}

// The synthetic geometry (6 cameras on an arc, 60 points: 48 in a cloud, 6 far, 6 at
// infinity) with some radial distortion, its far points moved out to 1e6 and every
// observation exact.
BalProblem exactSyntheticProblem(std::uint32_t seed) {
  BalProblem p = makeSyntheticProblem(6, 60, 0.0, seed);
  for (int i = 0; i < p.numCameras(); ++i) {
    p.camera(i)[7] = 0.04 * (i % 3 - 1);  // k1 in {-0.04, 0, 0.04}
    p.camera(i)[8] = 0.01 * (i % 2);      // k2 in {0, 0.01}
  }
  for (Eigen::Vector4d& X : p.points) {
    if (X(3) != 0.0 && X.head<3>().norm() > 1e3) X.head<3>() *= 1e6 / X.head<3>().norm();
  }
  makeObservationsExact(&p);
  return p;
}

// The indices into problem.observations of each point's observations.
std::vector<std::vector<int>> observationsOf(const BalProblem& problem) {
  std::vector<std::vector<int>> of(problem.points.size());
  for (int k = 0; k < problem.numObservations(); ++k) {
    of[static_cast<std::size_t>(problem.observations[static_cast<std::size_t>(k)].point)].push_back(
        k);
  }
  return of;
}

int firstCamera(const BalProblem& problem, const std::vector<int>& observations) {
  return problem.observations[static_cast<std::size_t>(observations.front())].camera;
}

double totalCost(const BalProblem& problem) {
  const std::vector<double> costs = pointCosts(problem);
  return std::accumulate(costs.begin(), costs.end(), 0.0);
}

// The BAL distortion u = f (1 + k1 r^2 + k2 r^4) p of a normalized point p.
Eigen::Vector2d distort(const double* camera, const Eigen::Vector2d& p) {
  const double r2 = p.squaredNorm();
  return camera[6] * (1.0 + r2 * (camera[7] + camera[8] * r2)) * p;
}

// Whether r (1 + k1 r^2 + k2 r^4) is strictly increasing on [0, r_max] (its derivative
// 1 + 3 k1 s + 5 k2 s^2, s = r^2, stays above `margin`): the distortion is invertible there.
bool monotoneUpTo(double k1, double k2, double r_max, double margin) {
  for (int i = 0; i <= 1000; ++i) {
    const double s = r_max * r_max * i / 1000.0;
    if (1.0 + s * (3.0 * k1 + 5.0 * k2 * s) <= margin) return false;
  }
  return true;
}

TEST(BundleAdjustmentTriangulate, UndistortInvertsTheBalDistortion) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> focal(500.0, 1500.0), k1s(-0.3, 0.3), k2s(-0.1, 0.1);
  std::uniform_real_distribution<double> unit(0.0, 1.0), angle(-M_PI, M_PI);
  int checked = 0;
  for (int i = 0; i < 20000 && checked < 5000; ++i) {
    const double f = focal(rng), k1 = k1s(rng), k2 = k2s(rng);
    const double r = std::sqrt(unit(rng));  // uniform in the unit disk
    const double a = angle(rng);
    const Eigen::Vector2d p(r * std::cos(a), r * std::sin(a));
    // Only where the distortion is invertible: increasing from 0 past the point's radius.
    if (!monotoneUpTo(k1, k2, 1.05 * r, 0.05)) continue;
    const double camera[kBalCameraSize] = {0.1, -0.2, 0.3, 1.0, 2.0, 3.0, f, k1, k2};
    const Eigen::Vector2d u = distort(camera, p);
    const std::optional<Eigen::Vector2d> q = undistortBal(camera, u.x(), u.y());
    ASSERT_TRUE(q.has_value()) << "f " << f << " k1 " << k1 << " k2 " << k2 << " p "
                               << p.transpose();
    EXPECT_LE((*q - p).norm(), 1e-12)
        << "f " << f << " k1 " << k1 << " k2 " << k2 << " p " << p.transpose();
    ++checked;
  }
  EXPECT_EQ(checked, 5000);
  // The centre of the image is the centre.
  const double camera[kBalCameraSize] = {0, 0, 0, 0, 0, 0, 800.0, -0.2, 0.05};
  const std::optional<Eigen::Vector2d> centre = undistortBal(camera, 0.0, 0.0);
  ASSERT_TRUE(centre.has_value());
  EXPECT_EQ(*centre, Eigen::Vector2d::Zero());
}

TEST(BundleAdjustmentTriangulate, UndistortWithoutDistortionDividesByTheFocalLength) {
  const double camera[kBalCameraSize] = {0, 0, 0, 0, 0, 0, 1000.0, 0.0, 0.0};
  const std::optional<Eigen::Vector2d> q = undistortBal(camera, 250.0, -500.0);
  ASSERT_TRUE(q.has_value());
  EXPECT_NEAR((*q)(0), 0.25, 1e-15);
  EXPECT_NEAR((*q)(1), -0.5, 1e-15);
}

TEST(BundleAdjustmentTriangulate, UndistortRejectsABadFocalLength) {
  for (const double f :
       {0.0, -0.0, -500.0, std::numeric_limits<double>::quiet_NaN(),
        std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()}) {
    const double camera[kBalCameraSize] = {0, 0, 0, 0, 0, 0, f, 0.0, 0.0};
    EXPECT_FALSE(undistortBal(camera, 100.0, 50.0).has_value()) << "f = " << f;
    EXPECT_FALSE(undistortBal(camera, 0.0, 0.0).has_value()) << "f = " << f;
  }
}

TEST(BundleAdjustmentTriangulate, UndistortRejectsAPixelBeyondTheFold) {
  // k1 = -1: r (1 - r^2) rises to its maximum 2 / (3 sqrt 3) ~ 0.385 at r = 1/sqrt 3 and
  // folds back; no normalized point is distorted to a radius beyond it.
  const double camera[kBalCameraSize] = {0, 0, 0, 0, 0, 0, 1000.0, -1.0, 0.0};
  for (const double rd : {0.39, 0.5, 1.0, 2.0, 10.0}) {
    EXPECT_FALSE(undistortBal(camera, 0.6 * 1000.0 * rd, -0.8 * 1000.0 * rd).has_value())
        << "rd = " << rd;
  }
  // k1 = -1, k2 = 0.3: r (1 - r^2 + 0.3 r^4) rises to ~0.41 at r ~ 0.65, falls and rises again
  // past r ~ 1.26; the pixel at 0.5 is beyond the first fold (its only preimage, r ~ 1.55, is
  // on the far branch).
  const double refolding[kBalCameraSize] = {0, 0, 0, 0, 0, 0, 1000.0, -1.0, 0.3};
  EXPECT_FALSE(undistortBal(refolding, 300.0, 400.0).has_value());
  // Below the fold the first camera is inverted.
  const Eigen::Vector2d p(0.18, -0.24);  // r = 0.3
  const Eigen::Vector2d u = distort(camera, p);
  const std::optional<Eigen::Vector2d> q = undistortBal(camera, u.x(), u.y());
  ASSERT_TRUE(q.has_value());
  EXPECT_LE((*q - p).norm(), 1e-12);
}

// A problem of one camera and one observation at pixel u (for foldedPoints).
BalProblem oneObservation(const std::array<double, kBalCameraSize>& camera,
                          const Eigen::Vector2d& u) {
  BalProblem p;
  p.cameras.assign(camera.begin(), camera.end());
  p.points = {Eigen::Vector4d(0.0, 0.0, -1.0, 1.0)};
  BalObservation o;
  o.camera = 0;
  o.point = 0;
  o.x = u.x();
  o.y = u.y();
  p.observations = {o};
  return p;
}

// Every folded point is mapped to the pixel by the distortion, none is the undistorted point,
// and none is missed: the roots are counted independently by the sign changes of
// g(r) - (+-rho) on a grid of 2e5 radii up to 100 (g(r) = r d(r), rho = |u| / f).
TEST(BundleAdjustmentTriangulate, FoldedPointsAreEveryOtherPreimageOfThePixel) {
  std::mt19937 rng(29);
  std::uniform_real_distribution<double> focal(500.0, 1500.0), k1s(-0.05, 0.05), k2s(-2e-4, 2e-4),
      pixel(-700.0, 700.0);
  int with_folds = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const double f = focal(rng), k1 = k1s(rng), k2 = k2s(rng);
    const std::array<double, kBalCameraSize> camera = {0.1, -0.2, 0.3, 1.0, 2.0, 3.0, f, k1, k2};
    const Eigen::Vector2d u(pixel(rng), pixel(rng));
    const BalProblem problem = oneObservation(camera, u);
    std::vector<Eigen::Vector2d> folded;
    foldedPoints(problem, 0, &folded);
    const std::optional<Eigen::Vector2d> q = undistortBal(camera.data(), u.x(), u.y());
    for (const Eigen::Vector2d& p : folded) {
      EXPECT_LE((distort(camera.data(), p) - u).norm(), 1e-7 * u.norm())
          << "f " << f << " k1 " << k1 << " k2 " << k2 << " p " << p.transpose();
      EXPECT_LE(p.norm(), 100.0);
      if (q) {
        EXPECT_GT((p - *q).norm(), 1e-6);
      }
    }
    const double rho = u.norm() / f;
    const auto g = [&](double r) { return r * (1.0 + r * r * (k1 + k2 * r * r)); };
    int crossings = 0;
    const int n = 200000;
    for (int i = 0; i < n; ++i) {
      const double a = 100.0 * i / n, b = 100.0 * (i + 1) / n;
      for (const double target : {rho, -rho}) {
        if ((g(a) - target) * (g(b) - target) < 0.0) ++crossings;
      }
    }
    // The undistorted point is one crossing (when it exists).
    EXPECT_EQ(static_cast<int>(folded.size()), crossings - (q ? 1 : 0))
        << "f " << f << " k1 " << k1 << " k2 " << k2 << " u " << u.transpose();
    if (!folded.empty()) ++with_folds;
  }
  EXPECT_GT(with_folds, 100);  // most of these cameras fold back within r = 100
}

TEST(BundleAdjustmentTriangulate, FoldedPointsNoneWithoutAFoldWithinReach) {
  std::vector<Eigen::Vector2d> folded;
  // No radial distortion: g(r) = r.
  foldedPoints(oneObservation({0, 0, 0, 0, 0, 0, 800.0, 0.0, 0.0}, {300.0, -200.0}), 0, &folded);
  EXPECT_TRUE(folded.empty());
  // k1 = -1e-7: the first fold is at r = 1826, beyond the search.
  foldedPoints(oneObservation({0, 0, 0, 0, 0, 0, 800.0, -1e-7, 0.0}, {300.0, -200.0}), 0, &folded);
  EXPECT_TRUE(folded.empty());
  // k1 > 0, k2 >= 0: g increases everywhere.
  foldedPoints(oneObservation({0, 0, 0, 0, 0, 0, 800.0, 0.02, 1e-4}, {300.0, -200.0}), 0, &folded);
  EXPECT_TRUE(folded.empty());
  // k1 = -0.02: g = r - 0.02 r^3 rises to its maximum at r = 4.08, crosses zero at 7.07;
  // the pixel at rho = 0.5 has its undistorted point near 0.5, one folded point on the
  // falling branch (r in (4.08, 7.07), same direction) and one beyond 7.07 (d < 0: the
  // opposite direction).
  BalProblem folding = oneObservation({0, 0, 0, 0, 0, 0, 800.0, -0.02, 0.0}, {240.0, -320.0});
  foldedPoints(folding, 0, &folded);
  ASSERT_EQ(folded.size(), 2u);
  const Eigen::Vector2d direction = Eigen::Vector2d(240.0, -320.0).normalized();
  EXPECT_GT(folded[0].norm(), 4.08);
  EXPECT_LT(folded[0].norm(), 7.08);
  EXPECT_NEAR(folded[0].normalized().dot(direction), 1.0, 1e-12);
  EXPECT_GT(folded[1].norm(), 7.07);
  EXPECT_NEAR(folded[1].normalized().dot(direction), -1.0, 1e-12);
  // With tangential distortion the model is not radial: none.
  folding.tangential = {Tangential{1e-3, 0.0}};
  foldedPoints(folding, 0, &folded);
  EXPECT_TRUE(folded.empty());
}

TEST(BundleAdjustmentTriangulate, RecoversFiniteAndFarPointsFromExactObservations) {
  const BalProblem problem = exactSyntheticProblem(3);
  const std::vector<std::vector<int>> of = observationsOf(problem);
  int finite = 0, far = 0;
  for (std::size_t j = 0; j < problem.points.size(); ++j) {
    const Eigen::Vector4d& truth = problem.points[j];
    if (truth(3) == 0.0) continue;  // points at infinity: see KeepsTheSideOfTheGivenCamera
    ASSERT_EQ(of[j].size(), 6u);
    SCOPED_TRACE("point " + std::to_string(j));
    const int side_camera = firstCamera(problem, of[j]);
    const std::optional<Eigen::Vector4d> X = triangulateBal(problem, of[j], side_camera, truth);
    ASSERT_TRUE(X.has_value());
    EXPECT_NEAR(X->norm(), 1.0, 1e-12);
    EXPECT_EQ(inFront(problem.camera(side_camera), *X),
              inFront(problem.camera(side_camera), truth));
    const Eigen::Vector3d p = X->head<3>() / (*X)(3);
    const Eigen::Vector3d p_true = truth.head<3>() / truth(3);
    EXPECT_LE((p - p_true).norm(), 1e-9 * p_true.norm())
        << p.transpose() << " vs " << p_true.transpose();
    ++(p_true.norm() > 1e5 ? far : finite);
  }
  EXPECT_EQ(finite, 48);
  EXPECT_EQ(far, 6);  // at 1e6
}

TEST(BundleAdjustmentTriangulate, KeepsTheSideOfTheGivenCamera) {
  // Three cameras on the x axis looking down -z, one with distortion.
  BalProblem problem;
  for (const double x : {-1.0, 0.0, 1.0}) {
    const std::vector<double> c = balCamera({x, 0.0, 0.0}, 600.0, x * 0.05, 0.0);
    problem.cameras.insert(problem.cameras.end(), c.begin(), c.end());
  }
  const Eigen::Vector4d behind(0.5, -0.3, 12.0, 1.0);  // z > 0: behind all three
  const Eigen::Vector4d in_front(0.5, -0.3, -12.0, 1.0);
  const Eigen::Vector4d away(0.2, 0.1, 1.0, 0.0);       // at infinity, behind
  const Eigen::Vector4d toward(-0.2, -0.1, -1.0, 0.0);  // the same point, in front
  problem.points = {behind, in_front, away};
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) problem.observations.push_back({i, j, 0.0, 0.0});
  }
  makeObservationsExact(&problem);
  const std::vector<std::vector<int>> of = observationsOf(problem);
  const double* camera0 = problem.camera(0);
  ASSERT_FALSE(inFront(camera0, behind));
  ASSERT_TRUE(inFront(camera0, in_front));
  ASSERT_FALSE(inFront(camera0, away));
  ASSERT_TRUE(inFront(camera0, toward));

  // A point that starts (and truly is) behind its camera comes out behind it.
  const Eigen::Vector4d start_behind(0.6, -0.2, 30.0, 1.0);
  ASSERT_FALSE(inFront(camera0, start_behind));
  std::optional<Eigen::Vector4d> X = triangulateBal(problem, of[0], 0, start_behind);
  ASSERT_TRUE(X.has_value());
  EXPECT_FALSE(inFront(camera0, *X));
  EXPECT_LE((X->head<3>() / (*X)(3) - behind.head<3>()).norm(), 1e-9 * behind.norm());
  // The same with the side asked of another camera.
  X = triangulateBal(problem, of[0], 2, start_behind);
  ASSERT_TRUE(X.has_value());
  EXPECT_FALSE(inFront(problem.camera(2), *X));

  // A point in front, started in front.
  X = triangulateBal(problem, of[1], 0, Eigen::Vector4d(0.0, 0.0, -5.0, 1.0));
  ASSERT_TRUE(X.has_value());
  EXPECT_TRUE(inFront(camera0, *X));
  EXPECT_LE((X->head<3>() / (*X)(3) - in_front.head<3>()).norm(), 1e-9 * in_front.norm());

  // A finite point cannot change side by a sign: never returned on the other side.
  X = triangulateBal(problem, of[1], 0, start_behind);
  EXPECT_FALSE(X && inFront(camera0, *X));
  X = triangulateBal(problem, of[0], 0, Eigen::Vector4d(0.0, 0.0, -5.0, 1.0));
  EXPECT_FALSE(X && !inFront(camera0, *X));

  // A point at infinity fits its observations with either sign: the side of the start
  // decides, for a start at infinity as for a finite start. (With these cameras, unrotated
  // and translated along x only, the singular vector's w comes out exactly 0.)
  for (const Eigen::Vector4d& start : {away, Eigen::Vector4d(0.0, 0.0, 30.0, 1.0)}) {
    X = triangulateBal(problem, of[2], 0, start);
    ASSERT_TRUE(X.has_value());
    EXPECT_FALSE(inFront(camera0, *X));
    EXPECT_LE((X->head<3>().normalized() - away.head<3>().normalized()).norm(), 1e-9);
    EXPECT_LE(std::abs((*X)(3)), 1e-12);
  }
  for (const Eigen::Vector4d& start : {toward, Eigen::Vector4d(0.0, 0.0, -30.0, 1.0)}) {
    X = triangulateBal(problem, of[2], 0, start);
    ASSERT_TRUE(X.has_value());
    EXPECT_TRUE(inFront(camera0, *X));
    EXPECT_LE((X->head<3>().normalized() - toward.head<3>().normalized()).norm(), 1e-9);
    EXPECT_LE(std::abs((*X)(3)), 1e-12);
  }
}

TEST(BundleAdjustmentTriangulate, PointAtInfinitySeenByRotatedCamerasKeepsItsSide) {
  // The synthetic problem's cameras are rotated, so the singular vector's weight comes out at
  // rounding level (1e-17) rather than 0; it must be taken as 0 and the side kept from the
  // direction, whichever side the start is on.
  int checked = 0;
  for (const std::uint32_t seed : {3u, 5u, 7u}) {
    const BalProblem problem = exactSyntheticProblem(seed);
    const std::vector<std::vector<int>> obs = observationsOf(problem);
    for (int j = 0; j < problem.numPoints(); ++j) {
      const Eigen::Vector4d& truth = problem.points[static_cast<std::size_t>(j)];
      if (truth(3) != 0.0 || obs[static_cast<std::size_t>(j)].size() < 2) continue;
      const int c = firstCamera(problem, obs[static_cast<std::size_t>(j)]);
      for (const double sign : {1.0, -1.0}) {
        const Eigen::Vector4d start = sign * truth;
        const std::optional<Eigen::Vector4d> X =
            triangulateBal(problem, obs[static_cast<std::size_t>(j)], c, start);
        ASSERT_TRUE(X.has_value()) << "seed " << seed << " point " << j;
        EXPECT_EQ((*X)(3), 0.0);
        EXPECT_EQ(inFront(problem.camera(c), *X), inFront(problem.camera(c), start));
        EXPECT_LE((X->head<3>() - start.head<3>().normalized()).norm(), 1e-9);
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 10);
}

TEST(BundleAdjustmentTriangulate, NeedsTwoUsableObservations) {
  BalProblem problem;
  for (const double x : {-1.0, 1.0}) {
    const std::vector<double> c = balCamera({x, 0.0, 0.0}, 500.0, 0.0, 0.0);
    problem.cameras.insert(problem.cameras.end(), c.begin(), c.end());
  }
  problem.camera(1)[7] = -1.0;  // folds back at a normalized radius of 0.385
  problem.points = {Eigen::Vector4d(0.2, 0.1, -10.0, 1.0)};
  problem.observations = {{0, 0, 0.0, 0.0}, {1, 0, 0.0, 0.0}};
  makeObservationsExact(&problem);
  const Eigen::Vector4d start = problem.points[0];
  EXPECT_TRUE(triangulateBal(problem, {0, 1}, 0, start).has_value());
  EXPECT_FALSE(triangulateBal(problem, {}, 0, start).has_value());
  EXPECT_FALSE(triangulateBal(problem, {0}, 0, start).has_value());
  EXPECT_FALSE(triangulateBal(problem, {1}, 0, start).has_value());
  // Camera 1's pixel moved beyond the fold: only camera 0's observation undistorts.
  problem.observations[1].x = 300.0;
  problem.observations[1].y = 0.0;
  ASSERT_FALSE(undistortBal(problem.camera(1), 300.0, 0.0).has_value());
  EXPECT_FALSE(triangulateBal(problem, {0, 1}, 0, start).has_value());
  // So is a camera without a focal length.
  makeObservationsExact(&problem);
  problem.camera(1)[6] = 0.0;
  EXPECT_FALSE(triangulateBal(problem, {0, 1}, 0, start).has_value());
}

TEST(BundleAdjustmentTriangulate, DirectionAtInfinityIsTheMeanObservedRay) {
  int checked = 0;
  for (const std::uint32_t seed : {3u, 5u}) {
    const BalProblem problem = exactSyntheticProblem(seed);
    const std::vector<std::vector<int>> obs = observationsOf(problem);
    for (std::size_t j = 0; j < problem.points.size(); ++j) {
      const Eigen::Vector4d& truth = problem.points[j];
      if (truth(3) != 0.0 || obs[j].empty()) continue;
      // Exact pixels of a point at infinity: every ray is its direction.
      const std::optional<Eigen::Vector4d> X = directionAtInfinity(problem, obs[j]);
      ASSERT_TRUE(X.has_value()) << "seed " << seed << " point " << j;
      EXPECT_EQ((*X)(3), 0.0);
      EXPECT_LE((X->head<3>() - truth.head<3>().normalized()).norm(), 1e-9);
      ++checked;
    }
  }
  EXPECT_GT(checked, 5);
  // Nothing to average: no observation, or none that undistorts.
  BalProblem problem;
  const std::vector<double> c = balCamera({0.0, 0.0, 0.0}, 0.0, 0.0, 0.0);
  problem.cameras = c;
  problem.points = {Eigen::Vector4d(0.0, 0.0, -1.0, 0.0)};
  problem.observations = {{0, 0, 10.0, 0.0}};
  EXPECT_FALSE(directionAtInfinity(problem, {}).has_value());
  EXPECT_FALSE(directionAtInfinity(problem, {0}).has_value());
}

TEST(BundleAdjustmentRetriangulate, StartsAFarPointWithDivergingRaysAtInfinity) {
  // Two unrotated cameras 2 m apart looking down -z see a far point 2 px off centre, each
  // outward: the rays diverge, so the linear triangulation lies behind both cameras (refused:
  // the start is in front). The start, thrown among the cameras, fits badly; the point at
  // infinity along the mean ray, -z, fits within the 2 px.
  BalProblem problem;
  for (const double x : {-1.0, 1.0}) {
    const std::vector<double> c = balCamera({x, 0.0, 0.0}, 500.0, 0.0, 0.0);
    problem.cameras.insert(problem.cameras.end(), c.begin(), c.end());
  }
  problem.points = {Eigen::Vector4d(0.0, 0.0, -0.5, 1.0)};
  problem.observations = {{0, 0, -2.0, 0.0}, {1, 0, 2.0, 0.0}};
  const Eigen::Vector4d start = problem.points[0];
  ASSERT_TRUE(inFront(problem.camera(0), start) && inFront(problem.camera(1), start));
  EXPECT_FALSE(triangulateBal(problem, {0, 1}, 0, start).has_value());
  const double cost_before = totalCost(problem);
  EXPECT_GT(cost_before, 1e5);

  EXPECT_EQ(retriangulatePoints(&problem), 1);
  const Eigen::Vector4d& X = problem.points[0];
  EXPECT_EQ(X(3), 0.0);
  EXPECT_LE((X.head<3>() - Eigen::Vector3d(0.0, 0.0, -1.0)).norm(), 1e-15);
  EXPECT_TRUE(inFront(problem.camera(0), X) && inFront(problem.camera(1), X));
  EXPECT_NEAR(totalCost(problem), 0.5 * (4.0 + 4.0), 1e-9);
}

TEST(BundleAdjustmentPolish, MovesAPointHeldAtInfinityAlongThePlaneAtInfinity) {
  // The diverging rays above: every finite point fits worse than infinity, so the cost
  // pushes the point outward (through infinity, behind both cameras) from every direction.
  // Started at infinity 0.05 rad off -z, the refinement can only move it within the plane
  // at infinity, and there it reaches -z.
  BalProblem problem;
  for (const double x : {-1.0, 1.0}) {
    const std::vector<double> c = balCamera({x, 0.0, 0.0}, 500.0, 0.0, 0.0);
    problem.cameras.insert(problem.cameras.end(), c.begin(), c.end());
  }
  const double a = 0.05;  // rad
  problem.points = {Eigen::Vector4d(std::sin(a), 0.0, -std::cos(a), 0.0)};
  problem.observations = {{0, 0, -2.0, 0.0}, {1, 0, 2.0, 0.0}};
  const double before = totalCost(problem);
  ASSERT_GT(before, 100.0);
  int moved = 0;
  const double gain = polishPoints(&problem, nullptr, true, 1, &moved);
  EXPECT_EQ(moved, 1);
  const Eigen::Vector4d& X = problem.points[0];
  EXPECT_EQ(X(3), 0.0);
  EXPECT_LE((X.head<3>() - Eigen::Vector3d(0.0, 0.0, -1.0)).norm(), 1e-6);
  EXPECT_TRUE(inFront(problem.camera(0), X) && inFront(problem.camera(1), X));
  EXPECT_NEAR(totalCost(problem), 4.0, 1e-6);
  EXPECT_NEAR(gain, before - totalCost(problem), 1e-6);
}

TEST(BundleAdjustmentPolish, LeavesPointsAtTheirOptimumAndKeepsEverySide) {
  // Exact observations: every point is at its optimum, and none moves.
  BalProblem exact = exactSyntheticProblem(5);
  int moved = -1;
  EXPECT_EQ(polishPoints(&exact, nullptr, true, 2, &moved), 0.0);
  EXPECT_EQ(moved, 0);
  // Noisy pixels and depths off by 30x: points move, the cost falls by what it reports, and
  // no observation that had its point in front has it behind.
  BalProblem noisy = makeSyntheticProblem(6, 200, 1.0, 4);
  perturbDepth(&noisy, 30.0, 3);
  const std::vector<bool> front = observationsInFront(noisy);
  const double before = totalCost(noisy);
  const double gain = polishPoints(&noisy, nullptr, true, 2, &moved);
  EXPECT_GT(moved, 0);
  EXPECT_GT(gain, 0.0);
  EXPECT_NEAR(totalCost(noisy), before - gain, 1e-9 * before);
  const std::vector<bool> after = observationsInFront(noisy);
  for (std::size_t k = 0; k < front.size(); ++k) {
    EXPECT_TRUE(!front[k] || after[k]) << "observation " << k;
  }
}

// 0.5 sum rho(|r|^2) of point j at X over its observations (rho: Huber of scale 1 px).
double huberCost(const BalProblem& problem, int j, const Eigen::Vector4d& X) {
  const ceres::HuberLoss huber(1.0);
  double cost = 0.0;
  for (const BalObservation& o : problem.observations) {
    if (o.point != j) continue;
    const std::optional<double> e2 = squaredReprojectionError(problem, o, X);
    if (!e2) return std::numeric_limits<double>::infinity();
    double rho[3];
    huber.Evaluate(*e2, rho);
    cost += 0.5 * rho[0];
  }
  return cost;
}

TEST(BundleAdjustmentRetriangulate, KeepsTheBestDepthAlongTheFirstRayUnderAnOutlier) {
  // Three unrotated cameras 1 m apart see a point 20 m ahead; the third pixel is an outlier
  // 300 px off. The linear triangulation spreads the outlier over all three observations
  // and the mean ray at infinity misses both inliers' parallax, while the first camera's ray
  // at the right depth fits both inliers exactly: the depth sweep along that ray (depths
  // baseline 10^(i/4), i = -4..20, baseline 2 m here) holds it, at i = 4, and the
  // refinement starts from there.
  BalProblem problem;
  for (const double x : {-1.0, 0.0, 1.0}) {
    const std::vector<double> c = balCamera({x, 0.0, 0.0}, 500.0, 0.0, 0.0);
    problem.cameras.insert(problem.cameras.end(), c.begin(), c.end());
  }
  const Eigen::Vector4d truth(0.0, 0.0, -std::sqrt(399.0), 1.0);  // 20 m from camera 0
  problem.points = {truth};
  problem.observations = {{0, 0, 0.0, 0.0}, {1, 0, 0.0, 0.0}, {2, 0, 0.0, 0.0}};
  makeObservationsExact(&problem);
  problem.observations[2].y += 300.0;
  problem.points[0] = Eigen::Vector4d(0.0, 0.0, -0.2, 1.0);  // a bad start, in front of all
  const Eigen::Vector4d start = problem.points[0];

  const Eigen::Vector3d c0(-1.0, 0.0, 0.0);
  const Eigen::Vector3d ray = (truth.head<3>() - c0).normalized();
  double sweep_best = std::numeric_limits<double>::infinity();
  for (int i = -4; i <= 20; ++i) {
    const Eigen::Vector3d X = c0 + 2.0 * std::pow(10.0, 0.25 * i) * ray;
    sweep_best = std::min(sweep_best, huberCost(problem, 0, X.homogeneous()));
  }
  // The scene is what it is meant to be: the sweep beats both other candidates.
  const std::optional<Eigen::Vector4d> dlt = triangulateBal(problem, {0, 1, 2}, 0, start);
  const std::optional<Eigen::Vector4d> at_infinity = directionAtInfinity(problem, {0, 1, 2});
  ASSERT_TRUE(dlt.has_value() && at_infinity.has_value());
  EXPECT_LT(sweep_best, 0.9 * huberCost(problem, 0, *dlt));
  EXPECT_LT(sweep_best, 0.9 * huberCost(problem, 0, *at_infinity));
  EXPECT_NEAR(sweep_best, huberCost(problem, 0, truth), 1e-9);

  const ceres::HuberLoss huber(1.0);
  EXPECT_EQ(retriangulatePoints(&problem, &huber), 1);
  EXPECT_LE(huberCost(problem, 0, problem.points[0]), sweep_best + 1e-9);
  // The refinement leaves the sweep's depth for the Huber cost's own minimum, which the
  // outlier's bounded pull moves a little off the truth (2 cm here, at 20 m).
  const Eigen::Vector4d& X = problem.points[0];
  EXPECT_LE((X.head<3>() / X(3) - truth.head<3>()).norm(), 0.05);
}

TEST(BundleAdjustmentRetriangulate, KeepsAPointOffTheCentreOfItsCameras) {
  // Camera 1 stands 1 m behind camera 0 on its axis (both unrotated, looking down -z); the
  // point lies 50 m ahead on that axis, and camera 0's pixel is an outlier (100, 50) px off.
  // Along camera 0's ray through that pixel a point fits camera 0 exactly, and camera 1 sees
  // it within 500 |d| 0.2 px of its observation at depth d: the cost falls to 0 as the point
  // slides onto camera 0's centre. The pass keeps every point at least kNearestFraction = 1%
  // of the widest distance between its cameras (1 cm here) from each of them.
  BalProblem problem;
  for (const double z : {0.0, 1.0}) {
    const std::vector<double> c = balCamera({0.0, 0.0, z}, 500.0, 0.0, 0.0);
    problem.cameras.insert(problem.cameras.end(), c.begin(), c.end());
  }
  problem.points = {Eigen::Vector4d(0.0, 0.0, -50.0, 1.0)};
  problem.observations = {{0, 0, 100.0, 50.0}, {1, 0, 0.0, 0.0}};
  const Eigen::Vector3d ray = Eigen::Vector3d(100.0 / 500.0, 50.0 / 500.0, -1.0).normalized();
  const auto on_ray = [&ray](double depth) { return (depth * ray).homogeneous().eval(); };
  // The scene is what it is meant to be: nearer to camera 0 is cheaper, all the way in.
  EXPECT_LT(huberCost(problem, 0, on_ray(1e-6)), huberCost(problem, 0, on_ray(0.01)));
  EXPECT_LT(huberCost(problem, 0, on_ray(0.01)), huberCost(problem, 0, problem.points[0]));

  const ceres::HuberLoss huber(1.0);
  for (int threads : {1, 2}) {
    BalProblem p = problem;
    retriangulatePoints(&p, &huber, true, true, threads);
    const Eigen::Vector4d& X = p.points[0];
    ASSERT_NE(X(3), 0.0);
    EXPECT_GE((X.head<3>() / X(3)).norm(), 0.01);
    EXPECT_GE((X.head<3>() / X(3) - Eigen::Vector3d(0.0, 0.0, 1.0)).norm(), 0.01);
    EXPECT_TRUE(inFront(p.camera(0), X) && inFront(p.camera(1), X));
    // The repair round's refinement keeps the same distance, from a start beside the bound.
    p.points[0] = on_ray(0.02);
    polishPoints(&p, &huber, true, threads, nullptr);
    EXPECT_GE((p.points[0].head<3>() / p.points[0](3)).norm(), 0.01);
  }
}

TEST(BundleAdjustmentRetriangulate, UndoesADepthPerturbation) {
  const BalProblem truth = exactSyntheticProblem(7);
  BalProblem problem = truth;
  perturbDepth(&problem, 100.0, 21);
  const std::vector<double> cost_before = pointCosts(problem);
  const std::vector<bool> side_before = inFrontOfFirstCamera(problem);
  int perturbed = 0;
  for (std::size_t j = 0; j < problem.points.size(); ++j) {
    if (problem.points[j] != truth.points[j]) ++perturbed;
  }
  ASSERT_EQ(perturbed, 54);  // every finite point (points at infinity stay)

  const int replaced = retriangulatePoints(&problem);
  EXPECT_GE(replaced, perturbed);
  EXPECT_LE(replaced, problem.numPoints());
  const std::vector<double> cost_after = pointCosts(problem);
  EXPECT_EQ(inFrontOfFirstCamera(problem), side_before);
  for (std::size_t j = 0; j < problem.points.size(); ++j) {
    SCOPED_TRACE("point " + std::to_string(j));
    EXPECT_LE(cost_after[j], cost_before[j]);
    EXPECT_LT(cost_after[j], 1e-12);
    const Eigen::Vector4d& X = problem.points[j];
    const Eigen::Vector4d& T = truth.points[j];
    if (T(3) != 0.0) {
      const Eigen::Vector3d p_true = T.head<3>() / T(3);
      EXPECT_LE((X.head<3>() / X(3) - p_true).norm(), 1e-9 * p_true.norm());
    }
  }
  EXPECT_EQ(countBehindCamera(problem), 0);
}

TEST(BundleAdjustmentRetriangulate, NeverIncreasesAPointsCostUnderNoise) {
  // The synthetic start: cameras and points perturbed, observations with 2 px noise; the
  // linear triangulation is not the least-squares point, so some starts must be kept.
  for (const std::uint32_t seed : {1u, 2u, 3u}) {
    BalProblem problem = makeSyntheticProblem(5, 80, 2.0, seed);
    const std::vector<double> cost_before = pointCosts(problem);
    const std::vector<bool> side_before = inFrontOfFirstCamera(problem);
    const int replaced = retriangulatePoints(&problem);
    EXPECT_GT(replaced, 0);
    const std::vector<double> cost_after = pointCosts(problem);
    EXPECT_EQ(inFrontOfFirstCamera(problem), side_before);
    for (std::size_t j = 0; j < cost_before.size(); ++j) {
      EXPECT_LE(cost_after[j], cost_before[j]) << "seed " << seed << " point " << j;
    }
  }
}

TEST(BundleAdjustmentRetriangulate, LeavesPointsWithOneObservation) {
  BalProblem problem = exactSyntheticProblem(5);
  perturbDepth(&problem, 10.0, 4);
  // Point 0 keeps only its first observation.
  std::vector<BalObservation> kept;
  bool seen = false;
  for (const BalObservation& o : problem.observations) {
    if (o.point == 0) {
      if (seen) continue;
      seen = true;
    }
    kept.push_back(o);
  }
  problem.observations = kept;
  const Eigen::Vector4d before = problem.points[0];
  retriangulatePoints(&problem);
  EXPECT_EQ(problem.points[0], before);
  EXPECT_LT(pointCosts(problem)[1], 1e-12);
}

TEST(BundleAdjustmentRetriangulate, KeepsTheSideOfThePointsFirstObservingCamera) {
  // Camera 0 sees nothing; cameras 1 and 2 see the point at z = -10, in front of all three.
  // The start, pulled in along camera 1's ray to z = -3, is in front of cameras 1 and 2 but
  // behind camera 0 (at z = -5): the triangulated point keeps its side of camera 1, the first
  // observer, so it replaces the start.
  BalProblem problem;
  for (const Eigen::Vector3d& c : {Eigen::Vector3d(0.0, 0.0, -5.0), Eigen::Vector3d(0.0, 0.0, 0.0),
                                   Eigen::Vector3d(1.0, 0.0, 0.0)}) {
    const std::vector<double> camera = balCamera(c, 500.0, 0.0, 0.0);
    problem.cameras.insert(problem.cameras.end(), camera.begin(), camera.end());
  }
  const Eigen::Vector4d truth(0.2, 0.1, -10.0, 1.0);
  problem.points = {truth};
  problem.observations = {{1, 0, 0.0, 0.0}, {2, 0, 0.0, 0.0}};
  makeObservationsExact(&problem);
  problem.points[0] << 0.3 * truth.head<3>(), 1.0;
  ASSERT_FALSE(inFront(problem.camera(0), problem.points[0]));
  ASSERT_TRUE(inFront(problem.camera(1), problem.points[0]));
  ASSERT_GT(pointCosts(problem)[0], 1.0);
  EXPECT_EQ(retriangulatePoints(&problem), 1);
  const Eigen::Vector4d& X = problem.points[0];
  EXPECT_LE((X.head<3>() / X(3) - truth.head<3>()).norm(), 1e-9 * truth.norm());
  EXPECT_LT(pointCosts(problem)[0], 1e-12);
}

// A point's cost 0.5 sum |r|^2 with its position X (finite) in place of the problem's.
double costAt(BalProblem problem, const Eigen::Vector3d& X) {
  problem.points[0] = X.homogeneous();
  return pointCosts(problem)[0];
}

TEST(BundleAdjustmentRetriangulate, RefinesThePointToItsLeastSquaresPosition) {
  // Four cameras 1 m apart see a point 15 m ahead with noisy pixels (1-3 px): the linear
  // triangulation minimizes an algebraic error, not the reprojection error, and no depth of
  // the sweep lies on its minimum. The pass's refinement (Levenberg-Marquardt with the
  // cameras held) ends where no move of 1e-6 m along an axis lowers the cost.
  BalProblem problem;
  for (const double x : {-1.5, -0.5, 0.5, 1.5}) {
    const std::vector<double> c = balCamera({x, 0.0, 0.0}, 700.0, 0.0, 0.0);
    problem.cameras.insert(problem.cameras.end(), c.begin(), c.end());
  }
  problem.points = {Eigen::Vector4d(0.7, -0.4, -15.0, 1.0)};
  problem.observations = {{0, 0, 0.0, 0.0}, {1, 0, 0.0, 0.0}, {2, 0, 0.0, 0.0}, {3, 0, 0.0, 0.0}};
  makeObservationsExact(&problem);
  const double noise[4][2] = {{2.0, -1.0}, {-3.0, 1.5}, {1.0, 2.5}, {-1.5, -3.0}};
  for (int k = 0; k < 4; ++k) {
    problem.observations[static_cast<std::size_t>(k)].x += noise[k][0];
    problem.observations[static_cast<std::size_t>(k)].y += noise[k][1];
  }
  problem.points[0] = Eigen::Vector4d(0.1, 0.0, -2.0, 1.0);
  const std::optional<Eigen::Vector4d> dlt =
      triangulateBal(problem, {0, 1, 2, 3}, 0, problem.points[0]);
  ASSERT_TRUE(dlt.has_value());
  const Eigen::Vector3d p_dlt = dlt->head<3>() / (*dlt)(3);

  EXPECT_EQ(retriangulatePoints(&problem), 1);
  const Eigen::Vector3d p = problem.points[0].head<3>() / problem.points[0](3);
  const double cost = costAt(problem, p);
  EXPECT_LT(cost, costAt(problem, p_dlt) - 1e-3);  // the refinement did something
  for (int axis = 0; axis < 3; ++axis) {
    for (const double h : {-1e-6, 1e-6}) {
      EXPECT_GE(costAt(problem, p + h * Eigen::Vector3d::Unit(axis)), cost - 1e-12)
          << "axis " << axis << " step " << h;
    }
  }
}

TEST(BundleAdjustmentRetriangulate, BringsAPointBehindAnObservingCameraInFront) {
  // Cameras A (origin) and B (1 m to the right) look down -z; camera C sits 10 m ahead of A,
  // also looking down -z. The start S at z = -5 fits all three pixels exactly (C's is the
  // mirrored projection of a point behind it), but C cannot see it. bring_in_front moves it
  // where all three cameras have it in front (at a cost: A's and B's rays meet only at S);
  // without it the pass keeps S.
  BalProblem problem;
  for (const Eigen::Vector3d& c : {Eigen::Vector3d(0.0, 0.0, 0.0), Eigen::Vector3d(1.0, 0.0, 0.0),
                                   Eigen::Vector3d(0.0, 0.0, -10.0)}) {
    const std::vector<double> camera = balCamera(c, 500.0, 0.0, 0.0);
    problem.cameras.insert(problem.cameras.end(), camera.begin(), camera.end());
  }
  problem.points = {Eigen::Vector4d(0.2, 0.1, -5.0, 1.0)};
  problem.observations = {{0, 0, 0.0, 0.0}, {1, 0, 0.0, 0.0}, {2, 0, 0.0, 0.0}};
  makeObservationsExact(&problem);
  const Eigen::Vector4d S = problem.points[0];
  ASSERT_TRUE(inFront(problem.camera(0), S) && inFront(problem.camera(1), S));
  ASSERT_FALSE(inFront(problem.camera(2), S));
  ASSERT_LT(pointCosts(problem)[0], 1e-20);

  BalProblem kept = problem;
  EXPECT_EQ(retriangulatePoints(&kept, nullptr, true, false), 0);
  EXPECT_EQ(kept.points[0], S);

  EXPECT_EQ(retriangulatePoints(&problem, nullptr, true, true), 1);
  const Eigen::Vector4d& X = problem.points[0];
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(inFront(problem.camera(i), X)) << "camera " << i;
  EXPECT_EQ(countBehindCamera(problem), 0);
  EXPECT_TRUE(std::isfinite(pointCosts(problem)[0]));
}

TEST(BundleAdjustmentRetriangulate, ThreadsShareThePointsWithoutChangingTheResult) {
  BalProblem one = makeSyntheticProblem(6, 200, 1.0, 9);
  perturbDepth(&one, 30.0, 2);
  BalProblem three = one;
  const ceres::HuberLoss huber(2.0);
  const int replaced = retriangulatePoints(&one, &huber, true, true, 1);
  EXPECT_GT(replaced, 0);
  EXPECT_EQ(retriangulatePoints(&three, &huber, true, true, 3), replaced);
  for (std::size_t j = 0; j < one.points.size(); ++j) {
    EXPECT_EQ(one.points[j], three.points[j]) << "point " << j;
  }
}

TEST(BundleAdjustmentRetriangulate, DubrovnikCostDoesNotIncrease) {
  QUATFEAT_REQUIRE_BAL_SAMPLE(path, "dubrovnik-3-7-pre.txt");
  BalProblem problem = readBalFile(path);
  const double before = totalCost(problem);
  const std::vector<double> point_before = pointCosts(problem);
  const std::vector<bool> side_before = inFrontOfFirstCamera(problem);
  retriangulatePoints(&problem);
  EXPECT_LE(totalCost(problem), before);
  const std::vector<double> point_after = pointCosts(problem);
  for (std::size_t j = 0; j < point_before.size(); ++j) {
    EXPECT_LE(point_after[j], point_before[j]) << "point " << j;
  }
  EXPECT_EQ(inFrontOfFirstCamera(problem), side_before);
  for (const Eigen::Vector4d& X : problem.points) EXPECT_TRUE(X.allFinite());
}

}  // namespace
}  // namespace quatfeat::bundle_adjustment
