// quatfeat: the feature quaternion on the closed hemisphere b >= 0, a ceres::Manifold whose
// Plus never carries a point through infinity, and the active set that keeps Ceres' trust
// region healthy while points rest at infinity and keeps each step short of the principal
// planes of the cameras a point must stay in front of (docs/cheirality.md).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <ceres/cost_function.h>
#include <ceres/evaluation_callback.h>
#include <ceres/loss_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/types.h>

#include <Eigen/Core>

#include "quatfeat/ceres/feature_quaternion_manifold.hpp"
#include "quatfeat/cheirality.hpp"
#include "quatfeat/jpl.hpp"

namespace quatfeat {

/// Where a step that would cross a camera's principal plane stops: this fraction of the way
/// (the arc, for quaternion points) to the plane (docs/cheirality.md section 7).
inline constexpr double kFrontPlaneFraction = 0.5;

/// A camera's pose as CheiralityActiveSet::keepInFrontOfCameras keeps it: the camera point of
/// the homogeneous world point [x; w] is R x + t w.
struct CameraPose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

namespace internal {

/// The cameras an active set keeps its points in front of, as the points' manifolds read
/// them: every camera's pose and front plane (frontPlane) at the last linearization, and
/// every point's camera list, the lists one after another in one array. Ceres calls Plus for
/// every point in turn; each manifold holds only where its list lies in this table, so the
/// pass reads small objects and one array in order instead of a list inside every object.
struct FrontTable {
  std::vector<CameraPose> poses;
  std::vector<Eigen::Vector4d> planes;
  std::vector<int> cameras;
};

/// One point's cameras in a FrontTable: a range of their front planes, as cheiralBoxplus
/// reads it. Empty by default.
class PointCameras {
 public:
  PointCameras() = default;
  /// The cameras table->cameras[begin, begin + count).
  PointCameras(const FrontTable* table, std::uint32_t begin, std::uint32_t count)
      : table_(table), begin_(begin), count_(count) {}

  std::size_t size() const { return count_; }
  bool empty() const { return count_ == 0; }
  /// The j-th camera's index.
  std::size_t camera(std::size_t j) const {
    return static_cast<std::size_t>(table_->cameras[begin_ + j]);
  }
  /// The j-th camera's front plane.
  const Eigen::Vector4d& operator[](std::size_t j) const { return table_->planes[camera(j)]; }
  const FrontTable& table() const { return *table_; }

 private:
  const FrontTable* table_ = nullptr;
  std::uint32_t begin_ = 0;
  std::uint32_t count_ = 0;
};

}  // namespace internal

/// FeatureQuaternionManifold restricted to the closed hemisphere b >= 0.
///
/// A homogeneous point changes side of every camera at once when its weight b passes
/// through zero (the plane at infinity), and the reprojection error is smooth there, so an
/// unconstrained solver sends far points through infinity to the mirror image behind their
/// cameras. Store each point with b >= 0 (cheiralRepresentative) in front of its cameras;
/// then this manifold keeps it on that side:
///
///   Plus(x, d) = cheiralBoxplus(x, d): Exp(d) (x)JPL x, except that a step which would
///                carry b through zero stops where its geodesic reaches infinity, on the
///                side it came from (and a point at infinity stepping outward moves along
///                the plane at infinity instead).
///
/// Plus never fails (a false from Plus makes Ceres reject the whole step). An x with b < 0
/// (outside the domain) is treated as -x, the same point.
///
/// Minus, PlusJacobian and MinusJacobian are FeatureQuaternionManifold's: the tangent space
/// at a point at infinity is the whole tangent space of S^3, so such a point can come back
/// to finite depth in any step. But a point at infinity whose cost still pushes it outward
/// keeps asking for an outward step that Plus cannot take: Ceres' model then predicts
/// decreases that never happen, the step quality ratio drops, and the trust region shrinks
/// for every parameter. CheiralityActiveSet::addPoint gives such a point a manifold that can
/// be *held at infinity*: while held and at b = 0 the outward/inward direction +-v is taken
/// out of the model: PlusJacobian's last row (d b) is zero, F = [[v x]; 0], and Plus is
/// cheiralBoxplus(x, d, AtInfinity::kHeld), which drops the step's component along v, so
/// the point moves only along the plane at infinity (its direction) and Ceres' model is
/// exact for it again. The active set releases the point as soon as its cost would
/// decrease inward (toward finite depth): an active-set method for the one inequality
/// b >= 0.
///
/// Invariants inside the domain (not held): Plus(x, 0) = x; Plus(x, Minus(y, x)) = y for
/// every unit y with b_y >= 0 other than y = -x (|Minus| = pi: the geodesic may leave the
/// hemisphere); Minus(Plus(x, d), x) = d whenever Exp(d) (x)JPL x has
/// b >= 0. For a stopped step Minus(Plus(x, d), x) is the step to the boundary point.
class CheiralFeatureQuaternionManifold final : public ceres::Manifold {
 public:
  /// Never held: may be shared by any number of parameter blocks.
  CheiralFeatureQuaternionManifold() = default;
  /// Held at infinity while *held is true and b = 0. *held belongs to one point and must
  /// outlive this manifold's use; CheiralityActiveSet::addPoint makes such manifolds.
  explicit CheiralFeatureQuaternionManifold(const bool* held) : held_(held) {}
  /// Held as above, and kept in front of the cameras `cameras`: Plus stops a step at
  /// kFrontPlaneFraction of the arc to the first of their principal planes that it would
  /// cross (cheiralBoxplus with planes). CheiralityActiveSet::addPoint makes such manifolds;
  /// the table they read is its own, kept at the cameras' values of the last linearization.
  CheiralFeatureQuaternionManifold(const bool* held, internal::PointCameras cameras)
      : held_(held), planes_(cameras) {}
  CheiralFeatureQuaternionManifold(const CheiralFeatureQuaternionManifold&) = delete;
  CheiralFeatureQuaternionManifold& operator=(const CheiralFeatureQuaternionManifold&) = delete;

  int AmbientSize() const override { return 4; }
  int TangentSize() const override { return 3; }

  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    const Eigen::Map<const Eigen::Vector3d> d(delta);
    Eigen::Map<Eigen::Vector4d> out(x_plus_delta);  // may alias x: the result is a temporary
    // From cheiralRepresentative(x): x itself unless b < 0 (a branch, not a select, so that
    // the common case reads x in place). A point with b < 0 is not at infinity: not held.
    if (x[3] < 0.0) {
      const Eigen::Vector4d flipped = -Eigen::Map<const Eigen::Vector4d>(x);
      out = planes_.size() == 0
                ? cheiralBoxplus(flipped, d)
                : cheiralBoxplus(flipped, d, AtInfinity::kFree, planes_, kFrontPlaneFraction);
    } else {
      const AtInfinity at_infinity = held(x) ? AtInfinity::kHeld : AtInfinity::kFree;
      const Eigen::Map<const Eigen::Vector4d> point(x);
      out = planes_.size() == 0
                ? cheiralBoxplus(point, d, at_infinity)
                : cheiralBoxplus(point, d, at_infinity, planes_, kFrontPlaneFraction);
    }
    return true;
  }

  bool PlusJacobian(const double* x, double* jacobian) const override {
    FeatureQuaternionManifold().PlusJacobian(x, jacobian);
    if (held(x)) {
      jacobian[9] = jacobian[10] = jacobian[11] = 0.0;
    }
    return true;
  }

  bool RightMultiplyByPlusJacobian(const double* x, const int num_rows,
                                   const double* ambient_matrix,
                                   double* tangent_matrix) const override {
    if (!held(x)) {
      return FeatureQuaternionManifold().RightMultiplyByPlusJacobian(x, num_rows, ambient_matrix,
                                                                     tangent_matrix);
    }
    // A F with F's last row zero: row i is a_xyz [v x] = (a_xyz x v)^T... written out.
    const double vx = x[0], vy = x[1], vz = x[2];
    for (int i = 0; i < num_rows; ++i) {
      const double* a = ambient_matrix + 4 * i;
      double* t = tangent_matrix + 3 * i;
      t[0] = vz * a[1] - vy * a[2];
      t[1] = -vz * a[0] + vx * a[2];
      t[2] = vy * a[0] - vx * a[1];
    }
    return true;
  }

  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    return FeatureQuaternionManifold().Minus(y, x, y_minus_x);
  }
  bool MinusJacobian(const double* x, double* jacobian) const override {
    return FeatureQuaternionManifold().MinusJacobian(x, jacobian);
  }

 private:
  bool held(const double* x) const { return held_ != nullptr && x[3] == 0.0 && *held_; }

  // Small on purpose (see internal::FrontTable): a pointer, a range and the vtable.
  const bool* held_ = nullptr;
  internal::PointCameras planes_;
};

/// Anchored inverse depth q = [alpha, beta, rho] (bal_inverse_depth.hpp) restricted to the
/// side of its anchor camera it starts on: side * rho >= 0 (side = +1 in front, -1 behind;
/// rho = 0 is the point at infinity along the anchor's ray [alpha, beta, -1]). The block is
/// Euclidean; Plus(x, d) = x + d with rho clamped to 0 when the step would carry it past,
/// so alpha and beta (the ray) take the whole step and the point stops at infinity on its
/// ray. This is the projection Ceres' own bounds perform; made by
/// CheiralityActiveSet::addInverseDepthPoint it can also be held at infinity (PlusJacobian's
/// rho column zero, the step's rho dropped) while the cost pushes the point outward, which
/// Ceres' bounds cannot do, and kept in front of cameras: in q the front half-space of a
/// camera is affine (docs/cheirality.md section 7), so a step that would leave one stops at
/// kFrontPlaneFraction of the way to it.
class CheiralInverseDepthManifold final : public ceres::Manifold {
 public:
  /// Never held, for points with side * rho >= 0 (side +1 or -1): may be shared.
  explicit CheiralInverseDepthManifold(double side = 1.0) : side_(side < 0.0 ? -1.0 : 1.0) {}
  /// Held at infinity while *held is true and rho = 0. *held belongs to one point and must
  /// outlive this manifold's use; CheiralityActiveSet::addInverseDepthPoint makes such
  /// manifolds.
  CheiralInverseDepthManifold(double side, const bool* held)
      : side_(side < 0.0 ? -1.0 : 1.0), held_(held) {}
  /// Held as above, and kept in front of the cameras `cameras`, with the anchor's pose
  /// cameras.table().poses[anchor]: CheiralityActiveSet::addInverseDepthPoint makes such
  /// manifolds; the table they read is its own, kept at the last linearization.
  CheiralInverseDepthManifold(double side, const bool* held, int anchor,
                              internal::PointCameras cameras)
      : side_(side < 0.0 ? -1.0 : 1.0), held_(held), anchor_(anchor), cameras_(cameras) {}
  CheiralInverseDepthManifold(const CheiralInverseDepthManifold&) = delete;
  CheiralInverseDepthManifold& operator=(const CheiralInverseDepthManifold&) = delete;

  /// The side of the anchor the point is kept on: +1 or -1.
  double side() const { return side_; }

  int AmbientSize() const override { return 3; }
  int TangentSize() const override { return 3; }

  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    const bool hold = held(x);
    const double rho = hold ? 0.0 : x[2] + delta[2];
    Eigen::Vector3d p(x[0] + delta[0], x[1] + delta[1], side_ * rho < 0.0 ? 0.0 : rho);
    if (!cameras_.empty()) p = stopShortOfPlanes(Eigen::Map<const Eigen::Vector3d>(x), p);
    for (int i = 0; i < 3; ++i) x_plus_delta[i] = p(i);  // may alias x: p is a copy
    return true;
  }
  bool PlusJacobian(const double* x, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> J(jacobian);
    J.setIdentity();
    if (held(x)) J(2, 2) = 0.0;
    return true;
  }
  bool RightMultiplyByPlusJacobian(const double* x, const int num_rows,
                                   const double* ambient_matrix,
                                   double* tangent_matrix) const override {
    const bool hold = held(x);
    for (int i = 0; i < 3 * num_rows; ++i) {
      tangent_matrix[i] = hold && i % 3 == 2 ? 0.0 : ambient_matrix[i];
    }
    return true;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    for (int i = 0; i < 3; ++i) y_minus_x[i] = y[i] - x[i];
    return true;
  }
  bool MinusJacobian(const double*, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(jacobian).setIdentity();
    return true;
  }

 private:
  bool held(const double* x) const { return held_ != nullptr && x[2] == 0.0 && *held_; }

  // The segment from x to p (the step after the clamp of rho) cut at kFrontPlaneFraction of
  // the way to the first front plane it would leave. With the anchor's pose (R_a, t_a) the
  // world point is X(q) = [R_a^T (m - rho t_a); rho], m = [alpha, beta, -1], so for the plane
  // n = [n_v; n_w] side * n . X(q) = G . q + h with w = R_a n_v, G = side [w_0, w_1,
  // n_w - w . t_a], h = -side w_2: affine in q, and on the segment linear in its parameter.
  Eigen::Vector3d stopShortOfPlanes(const Eigen::Vector3d& x, const Eigen::Vector3d& p) const {
    const CameraPose& anchor = cameras_.table().poses[static_cast<std::size_t>(anchor_)];
    double cut = 1.0;
    for (std::size_t j = 0; j < cameras_.size(); ++j) {
      const Eigen::Vector4d& n = cameras_[j];
      const Eigen::Vector3d w = anchor.R * n.head<3>();
      const Eigen::Vector3d G = side_ * Eigen::Vector3d(w(0), w(1), n(3) - w.dot(anchor.t));
      const double h = -side_ * w(2);
      const double at_x = G.dot(x) + h;
      if (!(at_x > 0.0)) continue;  // not in front at x (or a zero plane): nothing to keep
      const double at_p = G.dot(p) + h;
      if (at_p > 0.0) continue;
      cut = std::min(cut, kFrontPlaneFraction * at_x / (at_x - at_p));
    }
    return cut < 1.0 ? Eigen::Vector3d(x + cut * (p - x)) : p;
  }

  double side_;
  const bool* held_ = nullptr;
  int anchor_ = -1;
  internal::PointCameras cameras_;
};

/// Holds points at infinity while their cost pushes them outward, and gives each of its
/// points the manifold that obeys (docs/cheirality.md, sections 5 and 8). Before every
/// Jacobian evaluation (a ceres::EvaluationCallback, so the decision is made at the point
/// being linearized) a point on its boundary (b = 0, rho = 0) is held there while its cost
/// would not decrease toward finite depth, and released as soon as it would.
///
/// Use, one active set per problem:
///
///   quatfeat::CheiralityActiveSet active_set;
///   ceres::Problem problem(active_set.problemOptions(options));  // options: your own, or {}
///   ... problem.AddResidualBlock(...) for every observation ...
///   for (double* f : points) active_set.addPoint(&problem, f);
///   for (double* q : inverse_depth_points) active_set.addInverseDepthPoint(&problem, q, side);
///
/// addPoint creates the point's manifold and sets it (Problem::SetManifold). Who deletes it
/// follows the options' manifold_ownership, which Ceres cannot report back from a problem
/// (hence problemOptions): with DO_NOT_TAKE_OWNERSHIP the active set owns and deletes its
/// manifolds; with TAKE_OWNERSHIP (Ceres' default) the problem does, with its other
/// manifolds. Either way the active set must outlive every solve of the problem.
///
/// The decision: for each point on its boundary it computes the ambient gradient g of the
/// point's cost (robust losses included) along the constrained coordinate k and holds the
/// point when side * g[k] >= 0, i.e. when moving inward would not lower the cost. For the
/// quaternion (k = b, side +1) this is the tangent-space test g_t . v <= 0, the inward step
/// being d = -v: F v = [0; -1] at b = 0, so g_t . v = -g[3]. The work is proportional to the
/// observations of the points at infinity only. The residual blocks of the points are
/// indexed when a point first reaches its boundary (never, in a solve where none does), and
/// again when points are added or the problem's number of residual blocks changes.
///
/// Threads: the held flags are plain bools written only here, in PrepareForEvaluation, which
/// Ceres calls on the solving thread before it evaluates a point; the Plus and PlusJacobian
/// calls (possibly from Ceres' worker threads) that read them never run at the same time, and
/// the hand-off to the workers orders the write before the reads. Not compatible with
/// Solver::Options::use_inner_iterations (Ceres forbids an evaluation callback there).
class CheiralityActiveSet final : public ceres::EvaluationCallback {
 public:
  CheiralityActiveSet() = default;
  CheiralityActiveSet(const CheiralityActiveSet&) = delete;
  CheiralityActiveSet& operator=(const CheiralityActiveSet&) = delete;

  /// `options` with this active set as the evaluation callback; build the problem from the
  /// result before the first addPoint. Notes options.manifold_ownership (who deletes the
  /// manifolds addPoint makes). Throws std::invalid_argument when `options` already has
  /// another evaluation callback.
  ceres::Problem::Options problemOptions(ceres::Problem::Options options = {}) {
    if (options.evaluation_callback != nullptr && options.evaluation_callback != this) {
      throw std::invalid_argument(
          "CheiralityActiveSet::problemOptions: the options already have an evaluation "
          "callback");
    }
    options.evaluation_callback = this;
    problem_owns_manifolds_ = options.manifold_ownership == ceres::TAKE_OWNERSHIP;
    options_given_ = true;
    return options;
  }

  /// Gives the feature quaternion block `point` (unit [x y z w] with w >= 0, already in
  /// *problem) a CheiralFeatureQuaternionManifold that this active set holds at infinity
  /// while its cost pushes outward, and returns it. Throws std::logic_error before
  /// problemOptions(), std::invalid_argument when `problem` is not the problem of the first
  /// call, the block is not in it or has not 4 entries, or it was added before.
  ///
  /// `in_front_of` (cameras of keepInFrontOfCameras) lists the cameras the point must stay in
  /// front of: each step stops short of their principal planes. Throws std::invalid_argument
  /// for an index outside keepInFrontOfCameras' count.
  const CheiralFeatureQuaternionManifold& addPoint(ceres::Problem* problem, double* point,
                                                   const std::vector<int>& in_front_of = {}) {
    checkCameras(in_front_of, "addPoint");
    Point& p = newPoint(problem, point, 4, 3, 1.0, "addPoint");
    return makeManifold<CheiralFeatureQuaternionManifold>(point, &p.held, listCameras(in_front_of));
  }

  /// The same for the anchored inverse-depth block `point` = [alpha beta rho] (3 entries)
  /// kept on side `side` of its anchor (side * rho >= 0; +1 in front, -1 behind), in front of
  /// the cameras `in_front_of` (with `anchor`, the anchor's index, both of
  /// keepInFrontOfCameras; none by default).
  const CheiralInverseDepthManifold& addInverseDepthPoint(
      ceres::Problem* problem, double* point, double side, int anchor = -1,
      const std::vector<int>& in_front_of = {}) {
    checkCameras(in_front_of, "addInverseDepthPoint");
    if (!in_front_of.empty()) checkCameras({anchor}, "addInverseDepthPoint");
    const double sign = side < 0.0 ? -1.0 : 1.0;
    Point& p = newPoint(problem, point, 3, 2, sign, "addInverseDepthPoint");
    return makeManifold<CheiralInverseDepthManifold>(point, sign, &p.held, anchor,
                                                     listCameras(in_front_of));
  }

  /// Keeps points in front of `cameras` cameras that look along viewing_sign * z (-1 for BAL,
  /// whose inverse-depth points this manifold's convention follows): at every
  /// linearization, before the holds are decided and with the blocks at the point being
  /// linearized, `refresh` writes poses[c] for every c < cameras, and each step of a point
  /// stops short of the principal planes of the cameras its addPoint / addInverseDepthPoint
  /// named (docs/cheirality.md section 7). Until the first linearization no step is cut. Call
  /// once, before adding the points.
  void keepInFrontOfCameras(std::size_t cameras, int viewing_sign,
                            std::function<void(CameraPose* poses)> refresh) {
    if (!front_.poses.empty()) {
      throw std::logic_error("CheiralityActiveSet::keepInFrontOfCameras: called twice");
    }
    front_.poses.assign(cameras, CameraPose());
    front_.planes.assign(cameras, Eigen::Vector4d::Zero());
    viewing_sign_ = viewing_sign < 0 ? -1 : 1;
    refresh_poses_ = std::move(refresh);
  }

  void PrepareForEvaluation(bool evaluate_jacobians, bool /*new_evaluation_point*/) override {
    if (!evaluate_jacobians) return;
    if (refresh_poses_) {
      refresh_poses_(front_.poses.data());
      for (std::size_t c = 0; c < front_.poses.size(); ++c) {
        front_.planes[c] = frontPlane(front_.poses[c].R, front_.poses[c].t, viewing_sign_);
      }
    }
    if (problem_ == nullptr) return;
    held_count_ = 0;
    bool checked = false;  // whether the index is known to be current in this evaluation
    for (std::size_t i = 0; i < points_.size(); ++i) {
      Point& p = points_[i];
      if (p.block[p.coordinate] != 0.0) continue;  // inside: nothing to decide
      if (!checked) {
        if (!indexed_ || problem_->NumResidualBlocks() != indexed_residual_blocks_) index();
        checked = true;
      }
      p.held = !inwardLowersCost(p, i);
      held_count_ += p.held ? 1 : 0;
    }
  }

  /// Points held at infinity at the last linearization.
  int numHeld() const { return held_count_; }
  /// Whether the point block `point` (added here) was held at the last linearization.
  /// Throws std::invalid_argument for a block that was not added.
  bool isHeld(const double* point) const {
    const auto it = index_of_.find(point);
    if (it == index_of_.end()) {
      throw std::invalid_argument("CheiralityActiveSet::isHeld: the block was not added");
    }
    return points_[it->second].held;
  }

 private:
  struct Point {
    double* block;
    int size;        // ambient size of the block
    int coordinate;  // the constrained coordinate k
    double side;     // the domain is side * block[k] >= 0
    bool held;       // read by the point's manifold
  };

  void checkCameras(const std::vector<int>& cameras, const char* caller) const {
    for (const int c : cameras) {
      if (c < 0 || static_cast<std::size_t>(c) >= front_.poses.size()) {
        throw std::invalid_argument(std::string("CheiralityActiveSet::") + caller + ": camera " +
                                    std::to_string(c) + " is not one of the " +
                                    std::to_string(front_.poses.size()) +
                                    " cameras of keepInFrontOfCameras");
      }
    }
  }

  Point& newPoint(ceres::Problem* problem, double* point, int size, int coordinate, double side,
                  const char* caller) {
    const std::string where = std::string("CheiralityActiveSet::") + caller + ": ";
    if (!options_given_) {
      throw std::logic_error(where + "build the problem from problemOptions() first");
    }
    if (problem == nullptr || (problem_ != nullptr && problem != problem_)) {
      throw std::invalid_argument(where + "every point must be in the same problem");
    }
    if (!problem->HasParameterBlock(point)) {
      throw std::invalid_argument(where + "the block is not in the problem");
    }
    if (problem->ParameterBlockSize(point) != size) {
      throw std::invalid_argument(where + "the block must have " + std::to_string(size) +
                                  " entries");
    }
    if (index_of_.count(point) != 0) {
      throw std::invalid_argument(where + "the block was added before");
    }
    problem_ = problem;
    index_of_.emplace(point, points_.size());
    indexed_ = false;
    // A deque: a point stays where its manifold reads its flag.
    points_.push_back({point, size, coordinate, side, false});
    return points_.back();
  }

  // Appends a point's cameras (checked) to the table its manifold reads them from.
  internal::PointCameras listCameras(const std::vector<int>& cameras) {
    const std::size_t begin = front_.cameras.size();
    if (begin + cameras.size() > std::numeric_limits<std::uint32_t>::max()) {
      throw std::length_error("CheiralityActiveSet: more than 2^32 cameras over all points");
    }
    front_.cameras.insert(front_.cameras.end(), cameras.begin(), cameras.end());
    return {&front_, static_cast<std::uint32_t>(begin), static_cast<std::uint32_t>(cameras.size())};
  }

  // Makes the point's manifold and sets it, each on the heap on its own: next to the
  // PlusJacobian that Ceres then makes for it, which it reads in the same pass over the
  // points (kept together in one deque instead, the manifolds measured slower on problem-49).
  template <typename Manifold, typename... Args>
  const Manifold& makeManifold(double* point, Args&&... args) {
    auto manifold = std::make_unique<Manifold>(std::forward<Args>(args)...);
    const Manifold& result = *manifold;
    if (problem_owns_manifolds_) {
      problem_->SetManifold(point, manifold.release());  // the problem deletes it
    } else {
      owned_.push_back(std::move(manifold));
      problem_->SetManifold(point, owned_.back().get());
    }
    return result;
  }

  // The residual blocks of every point, in the problem's order, as one flat list:
  // points_[i]'s are residual_ids_[residual_begin_[i], residual_begin_[i + 1]). One pass over
  // the residual blocks; a block is looked up by binary search among the points' addresses,
  // and not at all when it lies outside the range they span (as cameras stored apart do).
  void index() {
    constexpr std::size_t kNone = static_cast<std::size_t>(-1);
    const std::less<const double*> before;
    std::vector<std::pair<const double*, std::size_t>> sorted;
    sorted.reserve(points_.size());
    for (std::size_t i = 0; i < points_.size(); ++i) sorted.emplace_back(points_[i].block, i);
    std::sort(sorted.begin(), sorted.end(),
              [&before](const auto& a, const auto& b) { return before(a.first, b.first); });
    // Points stored at equal steps in one array (as most callers keep them) are found by
    // arithmetic on the address instead.
    const auto address = [](const double* b) { return reinterpret_cast<std::uintptr_t>(b); };
    std::uintptr_t stride = 0;
    if (sorted.size() >= 2) {
      stride = address(sorted[1].first) - address(sorted[0].first);
      for (std::size_t i = 1; i < sorted.size() && stride != 0; ++i) {
        if (address(sorted[i].first) - address(sorted[i - 1].first) != stride) stride = 0;
      }
    }
    const auto pointOf = [&](const double* b) {
      if (sorted.empty() || before(b, sorted.front().first) || before(sorted.back().first, b)) {
        return kNone;
      }
      if (stride != 0) {
        const std::uintptr_t offset = address(b) - address(sorted.front().first);
        return offset % stride == 0 ? sorted[offset / stride].second : kNone;
      }
      const auto it = std::lower_bound(
          sorted.begin(), sorted.end(), b,
          [&before](const auto& e, const double* x) { return before(e.first, x); });
      return it != sorted.end() && it->first == b ? it->second : kNone;
    };
    std::vector<ceres::ResidualBlockId> ids;
    problem_->GetResidualBlocks(&ids);
    std::vector<std::pair<std::size_t, ceres::ResidualBlockId>> found;  // (point, block)
    std::vector<double*> blocks;
    for (ceres::ResidualBlockId id : ids) {
      problem_->GetParameterBlocksForResidualBlock(id, &blocks);
      for (double* b : blocks) {
        const std::size_t i = pointOf(b);
        if (i != kNone) found.emplace_back(i, id);
      }
    }
    // Counting sort by point, stable: each point's blocks keep the problem's order.
    residual_begin_.assign(points_.size() + 1, 0);
    for (const auto& [i, id] : found) ++residual_begin_[i + 1];
    for (std::size_t i = 0; i < points_.size(); ++i) residual_begin_[i + 1] += residual_begin_[i];
    residual_ids_.resize(found.size());
    std::vector<std::size_t> next(residual_begin_.begin(), residual_begin_.end() - 1);
    for (const auto& [i, id] : found) residual_ids_[next[i]++] = id;
    indexed_residual_blocks_ = problem_->NumResidualBlocks();
    indexed_ = true;
  }

  // side * dC/dx[k] < 0: the derivative of the point's cost along its constrained
  // coordinate, from each residual block's ambient Jacobian column k.
  bool inwardLowersCost(const Point& p, std::size_t index) const {
    const int k = p.coordinate;
    double derivative = 0.0;
    std::vector<double*> blocks;
    std::vector<double*> jacobians;
    std::vector<double> residual, jacobian;
    for (std::size_t r = residual_begin_[index]; r < residual_begin_[index + 1]; ++r) {
      const ceres::ResidualBlockId id = residual_ids_[r];
      const ceres::CostFunction* cost = problem_->GetCostFunctionForResidualBlock(id);
      problem_->GetParameterBlocksForResidualBlock(id, &blocks);
      const int m = cost->num_residuals();
      residual.resize(static_cast<std::size_t>(m));
      jacobian.resize(static_cast<std::size_t>(p.size) * static_cast<std::size_t>(m));
      jacobians.assign(blocks.size(), nullptr);
      for (std::size_t i = 0; i < blocks.size(); ++i) {
        if (blocks[i] == p.block) jacobians[i] = jacobian.data();
      }
      if (!cost->Evaluate(blocks.data(), residual.data(), jacobians.data())) continue;
      double weight = 1.0;
      if (const ceres::LossFunction* loss = problem_->GetLossFunctionForResidualBlock(id)) {
        double squared = 0.0;
        for (const double r : residual) squared += r * r;
        double rho[3];
        loss->Evaluate(squared, rho);
        weight = rho[1];
      }
      double column_dot_r = 0.0;  // row-major m x size Jacobian, column k
      for (int i = 0; i < m; ++i) {
        column_dot_r += jacobian[static_cast<std::size_t>(i) * static_cast<std::size_t>(p.size) +
                                 static_cast<std::size_t>(k)] *
                        residual[static_cast<std::size_t>(i)];
      }
      derivative += weight * column_dot_r;
    }
    return p.side * derivative < 0.0;
  }

  ceres::Problem* problem_ = nullptr;
  bool options_given_ = false;
  bool problem_owns_manifolds_ = false;
  std::deque<Point> points_;
  std::unordered_map<const double*, std::size_t> index_of_;
  std::vector<std::unique_ptr<ceres::Manifold>> owned_;  // unless the problem owns them
  std::vector<ceres::ResidualBlockId> residual_ids_;     // index(): every point's residual blocks
  std::vector<std::size_t> residual_begin_;
  bool indexed_ = false;
  int indexed_residual_blocks_ = 0;
  // keepInFrontOfCameras: every camera's pose and front plane and every point's cameras,
  // read by the points' manifolds.
  internal::FrontTable front_;
  int viewing_sign_ = 1;
  std::function<void(CameraPose* poses)> refresh_poses_;
  int held_count_ = 0;
};

}  // namespace quatfeat
