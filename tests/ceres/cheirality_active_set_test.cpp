// CheiralityActiveSet's one call per point: addPoint and addInverseDepthPoint create, set and
// (unless the problem does) own each point's manifold; every point must be in the one
// problem built from problemOptions(); the held decision is the same whoever owns the
// manifolds.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <memory>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include <ceres/ceres.h>

#include <Eigen/Geometry>

#include "quatfeat/bal_camera.hpp"
#include "quatfeat/ceres.hpp"
#include "quatfeat/ceres/bal_inverse_depth.hpp"
#include "quatfeat/ceres/cheiral_manifold.hpp"
#include "cheiral_test_problem.hpp"
#include "support/test_utils.hpp"

namespace quatfeat {
namespace {

// The three cameras of the tiny problems observing `truth` exactly, and a quaternion point.
struct Tiny {
  std::vector<std::vector<double>> cameras = test::cheiralTestCameras();
  Eigen::Vector4d point;
  std::vector<Eigen::Vector2d> observations;

  Tiny(const Eigen::Vector4d& truth, const Eigen::Vector4d& start) : point(start) {
    for (auto& c : cameras) {
      double u[2] = {0.0, 0.0};
      EXPECT_TRUE(balProjectHomogeneous(c.data(), truth.data(), truth(3), u));
      observations.emplace_back(u[0], u[1]);
    }
  }

  void addTo(ceres::Problem* problem) {
    for (std::size_t i = 0; i < cameras.size(); ++i) {
      problem->AddResidualBlock(
          new BalHomogeneousAnalyticCost(observations[i].x(), observations[i].y()), nullptr,
          cameras[i].data(), point.data());
      problem->SetParameterBlockConstant(cameras[i].data());
    }
  }
};

// The point far in front of the cameras whose observations are of a point behind them: it
// ends held at infinity (cheiral_manifold_test.cpp).
Tiny heldAtTheEnd() { return Tiny(test::kBehind, test::kFarInFront); }

TEST(CeresCheiralityActiveSet, AddPointSetsTheManifoldOfEachPoint) {
  Tiny a = heldAtTheEnd();
  Tiny b = heldAtTheEnd();
  CheiralityActiveSet active_set;
  ceres::Problem problem(active_set.problemOptions());
  a.addTo(&problem);
  b.addTo(&problem);
  const CheiralFeatureQuaternionManifold& ma = active_set.addPoint(&problem, a.point.data());
  const CheiralFeatureQuaternionManifold& mb = active_set.addPoint(&problem, b.point.data());
  EXPECT_EQ(problem.GetManifold(a.point.data()), &ma);
  EXPECT_EQ(problem.GetManifold(b.point.data()), &mb);
  EXPECT_NE(&ma, &mb);
  EXPECT_FALSE(active_set.isHeld(a.point.data()));
  const ceres::Solver::Summary summary = test::solveTinyProblem(&problem);
  EXPECT_EQ(summary.termination_type, ceres::CONVERGENCE) << summary.message;
  EXPECT_EQ(active_set.numHeld(), 2);
  EXPECT_TRUE(active_set.isHeld(a.point.data()));
  EXPECT_TRUE(active_set.isHeld(b.point.data()));
  EXPECT_EQ(a.point(3), 0.0);
  EXPECT_EQ(a.point, b.point);
}

// Ceres deletes the manifolds it owns with the problem; the active set deletes the others.
// Either way each manifold is deleted once (the ASan build checks it), and in either order
// of destruction that Ceres allows.
TEST(CeresCheiralityActiveSet, ManifoldsAreDeletedOnceWhoeverOwnsThem) {
  for (const ceres::Ownership ownership : {ceres::DO_NOT_TAKE_OWNERSHIP, ceres::TAKE_OWNERSHIP}) {
    for (const bool problem_first : {true, false}) {
      SCOPED_TRACE(ownership == ceres::TAKE_OWNERSHIP ? "problem owns" : "active set owns");
      SCOPED_TRACE(problem_first ? "problem destroyed first" : "active set destroyed first");
      Tiny tiny = heldAtTheEnd();
      auto active_set = std::make_unique<CheiralityActiveSet>();
      ceres::Problem::Options options;
      options.manifold_ownership = ownership;
      auto problem = std::make_unique<ceres::Problem>(active_set->problemOptions(options));
      tiny.addTo(problem.get());
      const CheiralFeatureQuaternionManifold& manifold =
          active_set->addPoint(problem.get(), tiny.point.data());
      test::solveTinyProblem(problem.get());
      EXPECT_TRUE(active_set->isHeld(tiny.point.data()));
      if (problem_first) {
        problem.reset();
        if (ownership == ceres::DO_NOT_TAKE_OWNERSHIP) {
          // Still the active set's, and still held.
          double J[12];
          ASSERT_TRUE(manifold.PlusJacobian(tiny.point.data(), J));
          EXPECT_EQ(J[9], 0.0);
          EXPECT_EQ(J[10], 0.0);
          EXPECT_EQ(J[11], 0.0);
        }
        active_set.reset();
      } else {
        active_set.reset();  // a problem that is not solved again may outlive its callback
        problem.reset();
      }
    }
  }
}

TEST(CeresCheiralityActiveSet, TheHeldSolveIsTheSameWhoeverOwnsTheManifolds) {
  std::vector<Eigen::Vector4d> ends;
  std::vector<int> iterations;
  for (const ceres::Ownership ownership : {ceres::DO_NOT_TAKE_OWNERSHIP, ceres::TAKE_OWNERSHIP}) {
    Tiny tiny = heldAtTheEnd();
    CheiralityActiveSet active_set;
    ceres::Problem::Options options;
    options.manifold_ownership = ownership;
    ceres::Problem problem(active_set.problemOptions(options));
    tiny.addTo(&problem);
    active_set.addPoint(&problem, tiny.point.data());
    const ceres::Solver::Summary summary = test::solveTinyProblem(&problem);
    EXPECT_EQ(active_set.numHeld(), 1);
    ends.push_back(tiny.point);
    iterations.push_back(static_cast<int>(summary.iterations.size()));
  }
  EXPECT_EQ(ends[0], ends[1]);
  EXPECT_EQ(iterations[0], iterations[1]);
}

// Where the point blocks live in memory does not change which residual blocks the active set
// finds for each of them (its index looks a block up by address: by arithmetic when the
// points sit at equal steps, otherwise by search): six points, three ending held at infinity
// and three released from infinity to their finite optimum, solved with the blocks in one array, in
// one array between their cameras' blocks, and in separate allocations of unequal sizes.
TEST(CeresCheiralityActiveSet, FindsEveryPointsResidualsWhereverItsBlockLives) {
  constexpr int kPoints = 6;
  const Eigen::Vector4d in_front = Eigen::Vector4d(-0.3, -0.2, -20.0, 1.0).normalized();
  const std::vector<std::vector<double>> cameras = test::cheiralTestCameras();
  const auto truth = [&](int j) { return j % 2 == 0 ? test::kBehind : in_front; };
  Eigen::Vector4d at_infinity_start;
  at_infinity_start << in_front.head<3>().normalized(), 0.0;
  enum class Layout { kOneArray, kBetweenCameras, kSeparate };
  std::vector<std::vector<Eigen::Vector4d>> ends;
  for (const Layout layout : {Layout::kOneArray, Layout::kBetweenCameras, Layout::kSeparate}) {
    SCOPED_TRACE(static_cast<int>(layout));
    constexpr int kCameraSize = 9;
    const int per_point = layout == Layout::kBetweenCameras ? 4 + 3 * kCameraSize : 4;
    std::vector<double> array(static_cast<std::size_t>(kPoints * per_point));
    std::vector<std::unique_ptr<double[]>> separate;
    std::vector<double*> points;
    std::vector<std::vector<double*>> point_cameras(kPoints);
    for (int j = 0; j < kPoints; ++j) {
      double* block = array.data() + j * per_point;
      if (layout == Layout::kSeparate) {
        separate.push_back(std::make_unique<double[]>(4 + 7 * static_cast<std::size_t>(j)));
        block = separate.back().get();
      }
      // The held ones start far in front; the others at infinity along their optimum's ray,
      // where only their own residual blocks can tell the active set to release them.
      const Eigen::Vector4d start =
          j % 2 == 0 ? test::kFarInFront : Eigen::Vector4d(at_infinity_start);
      std::copy_n(start.data(), 4, block);
      points.push_back(block);
      for (int c = 0; c < 3; ++c) {
        double* camera = const_cast<double*>(cameras[static_cast<std::size_t>(c)].data());
        if (layout == Layout::kBetweenCameras) {
          camera = block + 4 + c * kCameraSize;
          std::copy_n(cameras[static_cast<std::size_t>(c)].data(), kCameraSize, camera);
        }
        point_cameras[static_cast<std::size_t>(j)].push_back(camera);
      }
    }
    CheiralityActiveSet active_set;
    ceres::Problem::Options options;
    options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(active_set.problemOptions(options));
    for (int j = 0; j < kPoints; ++j) {
      const Eigen::Vector4d X = truth(j);
      for (double* camera : point_cameras[static_cast<std::size_t>(j)]) {
        double u[2] = {0.0, 0.0};
        ASSERT_TRUE(balProjectHomogeneous(camera, X.data(), X(3), u));
        problem.AddResidualBlock(new BalHomogeneousAnalyticCost(u[0], u[1]), nullptr, camera,
                                 points[static_cast<std::size_t>(j)]);
        problem.SetParameterBlockConstant(camera);
      }
    }
    for (double* point : points) active_set.addPoint(&problem, point);
    const ceres::Solver::Summary summary = test::solveTinyProblem(&problem);
    EXPECT_EQ(summary.termination_type, ceres::CONVERGENCE) << summary.message;
    EXPECT_EQ(active_set.numHeld(), kPoints / 2);
    ends.emplace_back();
    for (int j = 0; j < kPoints; ++j) {
      SCOPED_TRACE(j);
      const Eigen::Map<const Eigen::Vector4d> end(points[static_cast<std::size_t>(j)]);
      EXPECT_EQ(active_set.isHeld(end.data()), j % 2 == 0);
      if (j % 2 == 0) {
        EXPECT_EQ(end(3), 0.0);
      } else {
        EXPECT_LT((end - in_front).norm(), 1e-3);  // at its finite optimum, w > 0
      }
      ends.back().push_back(end);
    }
  }
  EXPECT_EQ(ends[0], ends[1]);
  EXPECT_EQ(ends[0], ends[2]);
}

TEST(CeresCheiralityActiveSet, EveryPointMustBeInTheOneProblem) {
  Tiny a = heldAtTheEnd();
  Tiny b = heldAtTheEnd();
  CheiralityActiveSet active_set;
  const ceres::Problem::Options options = active_set.problemOptions();
  ceres::Problem first(options);
  ceres::Problem second(options);
  a.addTo(&first);
  b.addTo(&second);
  active_set.addPoint(&first, a.point.data());
  EXPECT_THROW(active_set.addPoint(&second, b.point.data()), std::invalid_argument);
  EXPECT_THROW(active_set.addPoint(nullptr, b.point.data()), std::invalid_argument);
  EXPECT_FALSE(second.HasManifold(b.point.data()));
  EXPECT_THROW(active_set.isHeld(b.point.data()), std::invalid_argument);
}

TEST(CeresCheiralityActiveSet, RejectsWhatItCannotHold) {
  Tiny tiny = heldAtTheEnd();
  {
    CheiralityActiveSet active_set;
    ceres::Problem problem;
    tiny.addTo(&problem);
    // Without problemOptions it cannot know who deletes the manifolds.
    EXPECT_THROW(active_set.addPoint(&problem, tiny.point.data()), std::logic_error);
  }
  CheiralityActiveSet active_set;
  ceres::Problem problem(active_set.problemOptions());
  tiny.addTo(&problem);
  Eigen::Vector4d elsewhere(0.0, 0.0, 0.0, 1.0);
  EXPECT_THROW(active_set.addPoint(&problem, elsewhere.data()), std::invalid_argument);
  // A 4-entry block is no inverse-depth point.
  EXPECT_THROW(active_set.addInverseDepthPoint(&problem, tiny.point.data(), 1.0),
               std::invalid_argument);
  active_set.addPoint(&problem, tiny.point.data());
  EXPECT_THROW(active_set.addPoint(&problem, tiny.point.data()), std::invalid_argument);
  // Another evaluation callback in the options is not silently replaced.
  CheiralityActiveSet other;
  ceres::Problem::Options options;
  options.evaluation_callback = &other;
  EXPECT_THROW(active_set.problemOptions(options), std::invalid_argument);
  EXPECT_EQ(other.problemOptions(options).evaluation_callback, &other);
}

// keepInFrontOfCameras: the planes are the cameras' at the last linearization (zero, and so
// ignored, before the first), and a step that would cross one of the point's cameras'
// principal planes stops at kFrontPlaneFraction of the arc to it.
TEST(CeresCheiralityActiveSet, KeepsEachStepShortOfThePrincipalPlanesOfItsCameras) {
  Tiny tiny(test::kFarInFront, Eigen::Vector4d(-0.3, -0.2, -4.0, 1.0).normalized());
  CheiralityActiveSet active_set;
  ceres::Problem problem(active_set.problemOptions());
  tiny.addTo(&problem);
  int refreshed = 0;
  active_set.keepInFrontOfCameras(3, -1, [&](CameraPose* poses) {
    for (int c = 0; c < 3; ++c) {
      const BalCamera camera(tiny.cameras[static_cast<std::size_t>(c)].data());
      poses[c] = {camera.rotation(), camera.translation()};
    }
    ++refreshed;
  });
  EXPECT_THROW(active_set.keepInFrontOfCameras(3, -1, [](CameraPose*) {}), std::logic_error);
  EXPECT_THROW(active_set.addPoint(&problem, tiny.point.data(), {0, 3}), std::invalid_argument);
  EXPECT_THROW(active_set.addPoint(&problem, tiny.point.data(), {-1}), std::invalid_argument);
  const CheiralFeatureQuaternionManifold& manifold =
      active_set.addPoint(&problem, tiny.point.data(), {0, 1, 2});
  const Eigen::Vector4d x = tiny.point;
  std::vector<Eigen::Vector4d> planes;
  for (auto& c : tiny.cameras) planes.push_back(BalCamera(c.data()).frontPlane());
  for (const Eigen::Vector4d& n : planes) ASSERT_GT(n.dot(x), 0.0);
  // A step to a point behind camera 0 (on the hemisphere, well short of pi).
  test::Random rng(3);
  Eigen::Vector4d y;
  Eigen::Vector3d d;
  do {
    y = cheiralRepresentative(
        Eigen::Vector4d(rng.normal(), rng.normal(), rng.normal(), rng.normal()).normalized());
    manifold.Minus(y.data(), x.data(), d.data());
  } while (!(planes[0].dot(y) < -0.1 && y(3) > 0.1 && d.norm() < 2.5));
  Eigen::Vector4d r;
  ASSERT_TRUE(manifold.Plus(x.data(), d.data(), r.data()));
  EXPECT_EQ(r, cheiralBoxplus(x, d));  // no linearization yet: no planes
  active_set.PrepareForEvaluation(/*evaluate_jacobians=*/false, true);
  EXPECT_EQ(refreshed, 0);  // a cost-only evaluation (a trial step) leaves them
  active_set.PrepareForEvaluation(/*evaluate_jacobians=*/true, true);
  EXPECT_EQ(refreshed, 1);
  ASSERT_TRUE(manifold.Plus(x.data(), d.data(), r.data()));
  EXPECT_EQ(r, cheiralBoxplus(x, d, AtInfinity::kFree, planes, kFrontPlaneFraction));
  EXPECT_NE(r, cheiralBoxplus(x, d));
  for (const Eigen::Vector4d& n : planes) EXPECT_GT(n.dot(r), 0.0);
  // A short step that leaves no plane is the hemisphere's.
  const Eigen::Vector3d small = 1e-3 * d;
  ASSERT_TRUE(manifold.Plus(x.data(), small.data(), r.data()));
  EXPECT_EQ(r, cheiralBoxplus(x, small));
  // The solve itself: the point returns to its truth, in front of every camera.
  const ceres::Solver::Summary summary = test::solveTinyProblem(&problem);
  EXPECT_EQ(summary.termination_type, ceres::CONVERGENCE) << summary.message;
  EXPECT_GT(refreshed, 1);
  for (auto& c : tiny.cameras) EXPECT_TRUE(BalCamera(c.data()).inFront(tiny.point));
}

// The points' camera lists share one table: each point's manifold cuts its steps at exactly
// its own cameras' planes, however long its list (none, one, more than eight) and however
// many lists were added after it.
TEST(CeresCheiralityActiveSet, EachPointStopsAtItsOwnCamerasPlanes) {
  test::Random rng(11);
  constexpr std::size_t kCameras = 12;
  std::vector<CameraPose> poses(kCameras);
  for (CameraPose& pose : poses) {
    pose.R =
        Eigen::Quaterniond(
            Eigen::Vector4d(rng.normal(), rng.normal(), rng.normal(), rng.normal()).normalized())
            .toRotationMatrix();
    pose.t = rng.gaussian3();
  }
  CheiralityActiveSet active_set;
  ceres::Problem problem(active_set.problemOptions());
  active_set.keepInFrontOfCameras(
      kCameras, -1, [&](CameraPose* out) { std::copy(poses.begin(), poses.end(), out); });
  constexpr std::size_t kPoints = 40;
  std::vector<Eigen::Vector4d> points(kPoints);
  std::vector<std::vector<int>> lists(kPoints);
  std::vector<const CheiralFeatureQuaternionManifold*> manifolds;
  for (std::size_t i = 0; i < kPoints; ++i) {
    points[i] = cheiralRepresentative(
        Eigen::Vector4d(rng.normal(), rng.normal(), rng.normal(), rng.normal()).normalized());
    const std::size_t size = i % (kCameras + 1);  // 0 to 12 cameras, from camera i on
    for (std::size_t k = 0; k < size; ++k) lists[i].push_back(static_cast<int>((i + k) % kCameras));
    problem.AddParameterBlock(points[i].data(), 4);
    manifolds.push_back(&active_set.addPoint(&problem, points[i].data(), lists[i]));
  }
  active_set.PrepareForEvaluation(/*evaluate_jacobians=*/true, true);
  int cut = 0;
  int lists_over_eight = 0;
  for (std::size_t i = 0; i < kPoints; ++i) {
    std::vector<Eigen::Vector4d> planes;
    for (const int c : lists[i]) {
      const CameraPose& pose = poses[static_cast<std::size_t>(c)];
      planes.push_back(frontPlane(pose.R, pose.t, -1));
    }
    lists_over_eight += planes.size() > 8 ? 1 : 0;
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::Vector3d d = rng.uniform(0.2, 2.7) * rng.unitVector();
      Eigen::Vector4d r;
      ASSERT_TRUE(manifolds[i]->Plus(points[i].data(), d.data(), r.data()));
      EXPECT_EQ(r, cheiralBoxplus(points[i], d, AtInfinity::kFree, planes, kFrontPlaneFraction))
          << "point " << i << " with " << planes.size() << " cameras";
      cut += r == cheiralBoxplus(points[i], d) ? 0 : 1;
    }
  }
  EXPECT_GT(cut, 100);
  EXPECT_GT(lists_over_eight, 3);
}

// The same for an inverse-depth point: in q a camera's front half-space is affine, so the
// cut step ends where side * frontPlane . X(q) is (1 - kFrontPlaneFraction) of its value at
// the start (X from balInverseDepthWorldPoint, independent of the manifold's algebra).
TEST(CeresCheiralityActiveSet, InverseDepthStepStopsShortOfThePrincipalPlanesOfItsCameras) {
  test::Random rng(8);
  std::normal_distribution<double> normal(0.0, 1.0);
  int cut = 0;
  for (int trial = 0; trial < 200; ++trial) {
    // Two random cameras: the anchor (0) and another (1).
    std::vector<std::vector<double>> cameras(2);
    for (auto& c : cameras) {
      const Eigen::Vector3d omega = 1.5 * rng.unitVector();
      c = {omega(0),
           omega(1),
           omega(2),
           normal(rng.engine()),
           normal(rng.engine()),
           normal(rng.engine()),
           500.0,
           0.0,
           0.0};
    }
    const double side = trial % 2 == 0 ? 1.0 : -1.0;
    Eigen::Vector3d q(0.5 * normal(rng.engine()), 0.5 * normal(rng.engine()),
                      side * std::exp(normal(rng.engine())));
    const auto value = [&](const Eigen::Vector3d& at) {  // side * n_1 . X(at)
      Eigen::Vector4d X;
      balInverseDepthWorldPoint(cameras[0].data(), at.data(), X.data());
      X(3) = at(2);
      return side * BalCamera(cameras[1].data()).frontPlane().dot(X);
    };
    if (!(value(q) > 0.0)) continue;  // the point must start in front of camera 1
    CheiralityActiveSet active_set;
    ceres::Problem problem(active_set.problemOptions());
    problem.AddParameterBlock(q.data(), 3);
    active_set.keepInFrontOfCameras(2, -1, [&](CameraPose* poses) {
      for (int c = 0; c < 2; ++c) {
        const BalCamera camera(cameras[static_cast<std::size_t>(c)].data());
        poses[c] = {camera.rotation(), camera.translation()};
      }
    });
    EXPECT_THROW(active_set.addInverseDepthPoint(&problem, q.data(), side, 2, {1}),
                 std::invalid_argument);
    const CheiralInverseDepthManifold& manifold =
        active_set.addInverseDepthPoint(&problem, q.data(), side, 0, {0, 1});
    active_set.PrepareForEvaluation(true, true);
    const Eigen::Vector3d d =
        2.0 * Eigen::Vector3d(normal(rng.engine()), normal(rng.engine()), normal(rng.engine()));
    Eigen::Vector3d plain, r;
    ASSERT_TRUE(CheiralInverseDepthManifold(side).Plus(q.data(), d.data(), plain.data()));
    ASSERT_TRUE(manifold.Plus(q.data(), d.data(), r.data()));
    if (value(plain) > 0.0) {
      EXPECT_EQ(r, plain);  // the step stays in front: not cut
      continue;
    }
    EXPECT_NEAR(value(r), (1.0 - kFrontPlaneFraction) * value(q), 1e-9 * (1.0 + value(q)));
    EXPECT_GE(side * r(2), 0.0);
    // On the segment from q to the plain (clamped) step.
    const Eigen::Vector3d along = plain - q;
    const double s = (r - q).dot(along) / along.squaredNorm();
    EXPECT_LT((q + s * along - r).norm(), 1e-12 * (1.0 + q.norm()));
    EXPECT_GT(s, 0.0);
    EXPECT_LT(s, 1.0);
    ++cut;
  }
  EXPECT_GT(cut, 20);
}

TEST(CeresCheiralityActiveSet, InverseDepthPointKeepsItsSide) {
  // A 3-entry block: the inverse-depth point's side is the one it is added with.
  std::vector<double> camera = test::cheiralTestCamera({0.0, 0.0, 0.0});
  Eigen::Vector3d q(0.01, 0.02, -0.1);
  CheiralityActiveSet active_set;
  ceres::Problem problem(active_set.problemOptions());
  problem.AddResidualBlock(new BalInverseDepthAnchorAnalyticCost(0.0, 0.0), nullptr, camera.data(),
                           q.data());
  EXPECT_THROW(active_set.addPoint(&problem, q.data()), std::invalid_argument);
  const CheiralInverseDepthManifold& manifold =
      active_set.addInverseDepthPoint(&problem, q.data(), -1.0);
  EXPECT_EQ(manifold.side(), -1.0);
  EXPECT_EQ(problem.GetManifold(q.data()), &manifold);
}

}  // namespace
}  // namespace quatfeat
