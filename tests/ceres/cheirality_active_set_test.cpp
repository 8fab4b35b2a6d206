// CheiralityActiveSet's one call per point: addPoint and addInverseDepthPoint create, set and
// (unless the problem does) own each point's manifold; every point must be in the one
// problem built from problemOptions(); the held decision is the same whoever owns the
// manifolds.
#include <algorithm>
#include <memory>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include <ceres/ceres.h>

#include "quatfeat/ceres.hpp"
#include "quatfeat/ceres/bal_inverse_depth.hpp"
#include "quatfeat/ceres/cheiral_manifold.hpp"
#include "cheiral_test_problem.hpp"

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
