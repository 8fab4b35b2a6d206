// CheiralityActiveSet's one call per point: addPoint and addInverseDepthPoint create, set and
// (unless the problem does) own each point's manifold; every point must be in the one
// problem built from problemOptions(); the held decision is the same whoever owns the
// manifolds.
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
