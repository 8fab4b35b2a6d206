// quatfeat: the feature quaternion on the closed hemisphere b >= 0, a ceres::Manifold whose
// Plus never carries a point through infinity, and the active set that keeps Ceres' trust
// region healthy while points rest at infinity (docs/cheirality.md).
#pragma once

#include <atomic>
#include <cstddef>
#include <memory>
#include <unordered_map>
#include <vector>

#include <ceres/cost_function.h>
#include <ceres/evaluation_callback.h>
#include <ceres/loss_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>

#include <Eigen/Core>

#include "quatfeat/ceres/feature_quaternion_manifold.hpp"
#include "quatfeat/cheirality.hpp"
#include "quatfeat/jpl.hpp"

namespace quatfeat {

/// What the cheiral manifolds share: the inequality sign * x[k] >= 0 on one ambient
/// coordinate k (the quaternion's b, the inverse depth's rho), and, in tracking mode, the
/// flag with which CheiralityActiveSet holds a point on the boundary x[k] = 0.
class CheiralBoundary {
 public:
  struct TrackBoundary {};

  /// The constrained coordinate k and its sign: the domain is sign * x[k] >= 0.
  int boundaryCoordinate() const { return coordinate_; }
  double boundarySign() const { return sign_; }
  /// Tracking mode only (one object per parameter block): whether the point is held while it
  /// is on the boundary. A stateless (shared) object ignores setPinned.
  bool tracking() const { return tracking_; }
  bool pinned() const { return pinned_.load(std::memory_order_relaxed); }
  void setPinned(bool pinned) const {
    if (tracking_) pinned_.store(pinned, std::memory_order_relaxed);
  }

 protected:
  CheiralBoundary(int coordinate, double sign, bool tracking)
      : coordinate_(coordinate), sign_(sign), tracking_(tracking) {}
  ~CheiralBoundary() = default;
  /// Held: tracking, pinned and exactly on the boundary.
  bool held(const double* x) const {
    return tracking_ && x[coordinate_] == 0.0 && pinned_.load(std::memory_order_relaxed);
  }

 private:
  int coordinate_;
  double sign_;
  bool tracking_;
  mutable std::atomic<bool> pinned_{false};
};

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
/// Two modes:
/// - Default (shareable, stateless): Minus, PlusJacobian and MinusJacobian are
///   FeatureQuaternionManifold's. The tangent space at a point at infinity is the whole
///   tangent space of S^3, so such a point can come back to finite depth in any step. But a
///   point held at infinity whose cost still pushes it outward keeps asking for an outward
///   step that Plus cannot take: Ceres' model then predicts decreases that never happen,
///   the step quality ratio drops, and the trust region shrinks for every parameter.
/// - Tracking (TrackBoundary{}; one object per point, used with CheiralityActiveSet): the
///   active set marks a point at infinity whose cost pushes outward as held ("pinned").
///   While pinned and at b = 0 the outward/inward direction +-v is taken out of the model:
///   PlusJacobian's last row (d b) is zero, F = [[v x]; 0], and Plus drops the step's component
///   along v, so the point moves only along the plane at infinity (its direction) and Ceres' model
///   is exact for it again. CheiralityActiveSet releases the point as soon as its cost
///   would decrease inward (toward finite depth). This is an active-set method for the
///   one inequality b >= 0.
///
/// Invariants inside the domain (not pinned): Plus(x, 0) = x; Plus(x, Minus(y, x)) = y for
/// every unit y with b_y >= 0 other than y = -x (|Minus| = pi: the geodesic may leave the
/// hemisphere); Minus(Plus(x, d), x) = d whenever Exp(d) (x)JPL x has
/// b >= 0. For a stopped step Minus(Plus(x, d), x) is the step to the boundary point.
class CheiralFeatureQuaternionManifold final : public ceres::Manifold, public CheiralBoundary {
 public:
  /// Stateless: may be shared by any number of parameter blocks.
  CheiralFeatureQuaternionManifold() : CheiralBoundary(3, 1.0, false) {}
  /// Can be held at infinity by CheiralityActiveSet: one object per parameter block.
  explicit CheiralFeatureQuaternionManifold(TrackBoundary) : CheiralBoundary(3, 1.0, true) {}

  int AmbientSize() const override { return 4; }
  int TangentSize() const override { return 3; }

  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    // From cheiralRepresentative(x): x itself unless b < 0 (a branch, not a select, so that
    // the common case reads x in place).
    if (x[3] < 0.0) {
      const Eigen::Vector4d flipped = -Eigen::Map<const Eigen::Vector4d>(x);
      plusFrom(flipped.data(), delta, x_plus_delta);
    } else {
      plusFrom(x, delta, x_plus_delta);
    }
    return true;
  }

  bool PlusJacobian(const double* x, double* jacobian) const override {
    base_.PlusJacobian(x, jacobian);
    if (held(x)) {
      jacobian[9] = jacobian[10] = jacobian[11] = 0.0;
    }
    return true;
  }

  bool RightMultiplyByPlusJacobian(const double* x, const int num_rows,
                                   const double* ambient_matrix,
                                   double* tangent_matrix) const override {
    if (!held(x)) {
      return base_.RightMultiplyByPlusJacobian(x, num_rows, ambient_matrix, tangent_matrix);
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
    return base_.Minus(y, x, y_minus_x);
  }
  bool MinusJacobian(const double* x, double* jacobian) const override {
    return base_.MinusJacobian(x, jacobian);
  }

 private:
  // Plus from a start with b >= 0; x_plus_delta may alias start.
  void plusFrom(const double* start, const double* delta, double* x_plus_delta) const {
    const Eigen::Map<const Eigen::Vector4d> x(start);
    const Eigen::Map<const Eigen::Vector3d> d(delta);
    Eigen::Map<Eigen::Vector4d> out(x_plus_delta);
    if (held(start)) {
      // Held: only the direction moves (the component along v, which changes b, is dropped
      // as in Ceres' model, whose PlusJacobian has no b row here).
      const Eigen::Vector3d along = d - d.dot(x.head<3>()) * x.head<3>();
      Eigen::Vector4d r = boxplusCoeffs(x, along);
      r(3) = 0.0;  // exactly: the point stays held
      out << r.head<3>().normalized(), 0.0;
    } else {
      const Eigen::Vector4d r = cheiralBoxplus(x, d);
      out = r;
    }
  }

  FeatureQuaternionManifold base_;
};

/// Anchored inverse depth q = [alpha, beta, rho] (bal_inverse_depth.hpp) restricted to the
/// side of its anchor camera it starts on: side * rho >= 0 (side = +1 in front, -1 behind;
/// rho = 0 is the point at infinity along the anchor's ray [alpha, beta, -1]). The block is
/// Euclidean; Plus(x, d) = x + d with rho clamped to 0 when the step would carry it past,
/// so alpha and beta (the ray) take the whole step and the point stops at infinity on its
/// ray. This is the projection Ceres' own bounds perform; in tracking mode the active set
/// additionally holds rho = 0 (PlusJacobian's rho column zero, the step's rho dropped)
/// while the cost pushes the point outward, which Ceres' bounds cannot do.
class CheiralInverseDepthManifold final : public ceres::Manifold, public CheiralBoundary {
 public:
  /// Stateless, for points with side * rho >= 0 (side +1 or -1).
  explicit CheiralInverseDepthManifold(double side = 1.0)
      : CheiralBoundary(2, side < 0.0 ? -1.0 : 1.0, false) {}
  CheiralInverseDepthManifold(double side, TrackBoundary)
      : CheiralBoundary(2, side < 0.0 ? -1.0 : 1.0, true) {}

  int AmbientSize() const override { return 3; }
  int TangentSize() const override { return 3; }

  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    const bool hold = held(x);
    x_plus_delta[0] = x[0] + delta[0];
    x_plus_delta[1] = x[1] + delta[1];
    const double rho = hold ? 0.0 : x[2] + delta[2];
    x_plus_delta[2] = boundarySign() * rho < 0.0 ? 0.0 : rho;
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
};

/// Decides, before every Jacobian evaluation, which points at infinity are held there: a
/// point with b = 0 is held while its cost would not decrease toward finite depth, and
/// released as soon as it would (a ceres::EvaluationCallback, so the decision is made at
/// the point being linearized and Ceres' model and Plus agree at every step).
///
/// Use: give every point block its own tracking manifold (CheiralFeatureQuaternionManifold
/// or CheiralInverseDepthManifold constructed with TrackBoundary{}), set
/// Problem::Options::evaluation_callback to this object before constructing the problem,
/// then watch(&problem) and add(block, manifold) for each point. For each point on its
/// boundary (x[k] = 0) it computes the ambient gradient g of the point's cost (robust losses
/// included) and holds the point when sign * g[k] >= 0, i.e. when moving inward would not
/// lower the cost. For the quaternion (k = b) this is the tangent-space test g_t . v <= 0,
/// the inward step being d = -v: F v = [0; -1] at b = 0, so g_t . v = -g[3]. The work is
/// proportional to the observations of the points at infinity only. Not compatible with
/// Solver::Options::use_inner_iterations (Ceres forbids an evaluation callback there).
class CheiralityActiveSet final : public ceres::EvaluationCallback {
 public:
  /// The problem whose residual blocks are read; it must outlive the solve.
  void watch(const ceres::Problem* problem) {
    problem_ = problem;
    indexed_ = false;
  }

  /// Registers a point block and its (tracking) manifold; both must outlive the solve.
  void add(double* point, const CheiralBoundary* manifold) {
    points_.push_back({point, manifold, 0, {}});
    indexed_ = false;
  }

  void PrepareForEvaluation(bool evaluate_jacobians, bool /*new_evaluation_point*/) override {
    if (!evaluate_jacobians || problem_ == nullptr) return;
    if (!indexed_) index();
    held_ = 0;
    for (Point& p : points_) {
      if (p.block[p.manifold->boundaryCoordinate()] != 0.0) continue;  // inside: nothing to decide
      const bool hold = !inwardLowersCost(p);
      p.manifold->setPinned(hold);
      held_ += hold ? 1 : 0;
    }
  }

  /// Points held at infinity at the last linearization.
  int held() const { return held_; }

 private:
  struct Point {
    double* block;
    const CheiralBoundary* manifold;
    int size;  // ambient size of the block
    std::vector<ceres::ResidualBlockId> residuals;
  };

  void index() {
    std::unordered_map<const double*, std::size_t> of;
    for (std::size_t k = 0; k < points_.size(); ++k) {
      of[points_[k].block] = k;
      points_[k].size = problem_->ParameterBlockSize(points_[k].block);
      points_[k].residuals.clear();
    }
    std::vector<ceres::ResidualBlockId> ids;
    problem_->GetResidualBlocks(&ids);
    std::vector<double*> blocks;
    for (ceres::ResidualBlockId id : ids) {
      problem_->GetParameterBlocksForResidualBlock(id, &blocks);
      for (double* b : blocks) {
        const auto it = of.find(b);
        if (it != of.end()) points_[it->second].residuals.push_back(id);
      }
    }
    indexed_ = true;
  }

  // sign * dC/dx[k] < 0: the derivative of the point's cost along its constrained
  // coordinate, from each residual block's ambient Jacobian column k.
  bool inwardLowersCost(const Point& p) const {
    const int k = p.manifold->boundaryCoordinate();
    double derivative = 0.0;
    std::vector<double*> blocks;
    std::vector<double*> jacobians;
    std::vector<double> residual, jacobian;
    for (ceres::ResidualBlockId id : p.residuals) {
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
    return p.manifold->boundarySign() * derivative < 0.0;
  }

  const ceres::Problem* problem_ = nullptr;
  std::vector<Point> points_;
  bool indexed_ = false;
  int held_ = 0;
};

}  // namespace quatfeat
