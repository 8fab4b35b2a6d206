#include "bundle_adjustment/bundle_adjuster.hpp"

#include "bundle_adjustment/triangulate.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <ctime>
#include <thread>
#include <atomic>
#include <memory>
#include <stdexcept>
#include <utility>
#include <vector>

#include <ceres/ceres.h>

#include "common/names.hpp"
#include "quatfeat/ceres.hpp"
#include "quatfeat/ceres/bal_inverse_depth.hpp"
#include "quatfeat/ceres/cheiral_manifold.hpp"

namespace quatfeat::bundle_adjustment {
namespace {

// The Cartesian model cannot hold a point at infinity: it gets this far surrogate, along
// the direction, from the first observing camera.
constexpr double kInfinitySurrogateDistance = 1e8;
// The repair round (SolveOptions::repair): at most this many resumed solves, each when the
// point refinement lowers the cost by more than this fraction of it.
constexpr int kRepairRounds = 2;
constexpr double kRepairGain = 1e-5;

class TraceCallback final : public ceres::IterationCallback {
 public:
  /// A resumed solve (the repair round) numbers its iterations and times after those of
  /// the solves before it: `iteration_offset`, `seconds_offset`.
  TraceCallback(std::vector<IterationRecord>* trace, const std::function<void(int, double)>* hook,
                int iteration_offset = 0, double seconds_offset = 0.0)
      : trace_(trace),
        hook_(hook),
        iteration_offset_(iteration_offset),
        seconds_offset_(seconds_offset) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    trace_->push_back({s.iteration + iteration_offset_, s.cost, s.gradient_max_norm, s.step_norm,
                       s.cumulative_time_in_seconds + seconds_offset_, s.step_is_successful,
                       s.trust_region_radius});
    if (s.iteration == 0) cpu_at_start_ = std::clock();
    if (*hook_ && s.iteration > 0) (*hook_)(s.iteration + iteration_offset_, s.cost);
    return ceres::SOLVER_CONTINUE;
  }
  /// Process CPU time when iteration 0 (preprocessing, first evaluation) was done.
  std::clock_t cpuAtStart() const { return cpu_at_start_; }

 private:
  std::clock_t cpu_at_start_ = 0;
  std::vector<IterationRecord>* trace_;
  const std::function<void(int, double)>* hook_;
  int iteration_offset_;
  double seconds_offset_;
};

void setTolerances(const StopTolerances& t, ceres::Solver::Options* options) {
  options->function_tolerance = t.function;
  options->gradient_tolerance = t.gradient;
  options->parameter_tolerance = t.parameter;
}

std::unique_ptr<ceres::LossFunction> makeLoss(const std::string& name, double scale) {
  if (name == "none") return nullptr;
  if (name == "huber") return std::make_unique<ceres::HuberLoss>(scale);
  if (name == "cauchy") return std::make_unique<ceres::CauchyLoss>(scale);
  if (name == "soft_l1") return std::make_unique<ceres::SoftLOneLoss>(scale);
  throw std::invalid_argument("unknown robust loss '" + name + "'");
}

// The BAL cost of observation o (its y_scale aside). Inverse-depth points: `anchored` says
// whether o is made by the point's anchor camera (blocks anchor, q) or by another (blocks
// camera, anchor, q). `side`: BalSide::kInFront makes the cost fail where the point is not in
// front of the camera.
ceres::CostFunction* makeBalCost(PointModel model, JacobianMode mode, const BalObservation& o,
                                 bool anchored, BalSide side) {
  const bool autodiff = mode == JacobianMode::kAutodiff;
  switch (model) {
    case PointModel::kCartesian:
      if (autodiff) return BalCartesianReprojection::Create(o.x, o.y, side);
      return new BalCartesianAnalyticCost(o.x, o.y, side);
    case PointModel::kInverseDepth:
      if (anchored) {
        if (autodiff) return BalInverseDepthAnchorReprojection::Create(o.x, o.y, side);
        return new BalInverseDepthAnchorAnalyticCost(o.x, o.y, side);
      }
      if (autodiff) return BalInverseDepthReprojection::Create(o.x, o.y, side);
      return new BalInverseDepthAnalyticCost(o.x, o.y, side);
    case PointModel::kQuaternion:
    case PointModel::kSphere:
      break;
  }
  if (autodiff) return BalHomogeneousReprojection::Create(o.x, o.y, side);
  return new BalHomogeneousAnalyticCost(o.x, o.y, side);
}

// A 2-residual cost whose y residual, and that row of each Jacobian, is the inner cost's
// times `scale` (BalObservation::y_scale): the pixel error of a camera with fy = scale fx.
class ScaledYCost final : public ceres::CostFunction {
 public:
  ScaledYCost(ceres::CostFunction* inner, double scale) : inner_(inner), scale_(scale) {
    set_num_residuals(inner->num_residuals());
    *mutable_parameter_block_sizes() = inner->parameter_block_sizes();
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    if (!inner_->Evaluate(parameters, residuals, jacobians)) return false;
    residuals[1] *= scale_;
    if (jacobians == nullptr) return true;
    const std::vector<std::int32_t>& sizes = parameter_block_sizes();
    for (std::size_t b = 0; b < sizes.size(); ++b) {
      if (jacobians[b] == nullptr) continue;
      double* row_y = jacobians[b] + sizes[b];  // row-major, 2 x size
      for (std::int32_t k = 0; k < sizes[b]; ++k) row_y[k] *= scale_;
    }
    return true;
  }

 private:
  std::unique_ptr<ceres::CostFunction> inner_;
  double scale_;
};

// A BAL cost with the tangential distortion of its observing camera (tangential.hpp) on top.
// The inner cost is made for the observation (0, 0) and sees the observing camera (block 0)
// with f = 1, k1 = k2 = 0, so that it returns the normalized point p and dp/d(blocks); this
// cost forms u = f (d p + t(p)), the residual (u_x - x, y_scale (u_y - y)) and, by the chain
// rule, its Jacobians, with d u/d(f, k1, k2) = (d p + t, f r2 p, f r2^2 p) in block 0's
// intrinsics columns.
class TangentialCost final : public ceres::CostFunction {
 public:
  TangentialCost(ceres::CostFunction* unit_inner, const BalObservation& o, const Tangential& t)
      : inner_(unit_inner), observed_(o.x, o.y), y_scale_(o.y_scale), tangential_(t) {
    set_num_residuals(2);
    *mutable_parameter_block_sizes() = unit_inner->parameter_block_sizes();
    const std::vector<std::int32_t>& sizes = parameter_block_sizes();
    if (sizes.size() > 3 || sizes[0] != kBalCameraSize)
      throw std::logic_error("TangentialCost: a camera block first, at most 3 blocks");
    for (const std::int32_t n : sizes)
      if (n > kBalCameraSize) throw std::logic_error("TangentialCost: a block larger than 9");
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const std::vector<std::int32_t>& sizes = parameter_block_sizes();
    std::array<double, kBalCameraSize> unit_camera{};
    std::copy_n(parameters[0], kBalCameraSize, unit_camera.begin());
    unit_camera[6] = 1.0;
    unit_camera[7] = unit_camera[8] = 0.0;
    std::array<const double*, 3> inner_parameters{};
    inner_parameters[0] = unit_camera.data();
    for (std::size_t b = 1; b < sizes.size(); ++b) inner_parameters[b] = parameters[b];
    std::array<std::array<double, 2 * kBalCameraSize>, 3> inner_jacobians{};  // blocks <= 9
    std::array<double*, 3> inner_jacobian_pointers{};
    if (jacobians != nullptr) {
      for (std::size_t b = 0; b < sizes.size(); ++b)
        if (jacobians[b] != nullptr) inner_jacobian_pointers[b] = inner_jacobians[b].data();
    }
    Eigen::Vector2d p;
    if (!inner_->Evaluate(inner_parameters.data(), p.data(),
                          jacobians != nullptr ? inner_jacobian_pointers.data() : nullptr)) {
      return false;
    }
    const BalCamera camera(parameters[0]);
    Eigen::Matrix2d dm_dp;
    const Eigen::Vector2d m =
        tangential_.distort(camera, p, jacobians != nullptr ? &dm_dp : nullptr);
    const Eigen::Vector2d u = camera.focal() * m;
    residuals[0] = u.x() - observed_.x();
    residuals[1] = y_scale_ * (u.y() - observed_.y());
    if (jacobians == nullptr) return true;
    const Eigen::Vector2d scale(1.0, y_scale_);
    const double r2 = p.squaredNorm();
    const Eigen::Matrix2d A = camera.focal() * scale.asDiagonal() * dm_dp;
    for (std::size_t b = 0; b < sizes.size(); ++b) {
      if (jacobians[b] == nullptr) continue;
      using RowMajor = Eigen::Matrix<double, 2, Eigen::Dynamic, Eigen::RowMajor>;
      const Eigen::Map<const RowMajor> J_p(inner_jacobians[b].data(), 2, sizes[b]);
      Eigen::Map<RowMajor> J(jacobians[b], 2, sizes[b]);
      J = A * J_p;
      if (b == 0) {
        J.col(6) = scale.asDiagonal() * m;
        J.col(7) = scale.asDiagonal() * (camera.focal() * r2 * p);
        J.col(8) = scale.asDiagonal() * (camera.focal() * r2 * r2 * p);
      }
    }
    return true;
  }

 private:
  std::unique_ptr<ceres::CostFunction> inner_;
  Eigen::Vector2d observed_;
  double y_scale_;
  Tangential tangential_;
};

// The cost of observation o: makeBalCost's, its y row scaled when o.y_scale != 1, or with
// the camera's tangential distortion on top.
ceres::CostFunction* makeCost(PointModel model, JacobianMode mode, const BalObservation& o,
                              bool anchored, BalSide side, const Tangential& tangential) {
  if (!tangential.none()) {
    BalObservation unit = o;
    unit.x = unit.y = 0.0;
    return new TangentialCost(makeBalCost(model, mode, unit, anchored, side), o, tangential);
  }
  ceres::CostFunction* cost = makeBalCost(model, mode, o, anchored, side);
  if (o.y_scale == 1.0) return cost;
  return new ScaledYCost(cost, o.y_scale);
}

// Whether the points get a cheiral manifold: cheirality enforced on quaternion or
// inverse-depth points (sphere and Cartesian points are left as plain Ceres has them).
bool cheiralPoints(const SolveOptions& options) {
  return options.cheirality == Cheirality::kEnforce &&
         (options.points == PointModel::kQuaternion || options.points == PointModel::kInverseDepth);
}

// Whether the solve keeps every observation that starts in front of its camera in front
// (docs/cheirality.md section 7): for the cheiral point models, unless switched off.
bool keepsObservationsInFront(const SolveOptions& options) {
  return options.keep_in_front && cheiralPoints(options);
}

}  // namespace

namespace {

constexpr std::array<EnumName<PointModel>, 4> kPointModelNames{{
    {PointModel::kCartesian, "cartesian"},
    {PointModel::kInverseDepth, "inverse_depth"},
    {PointModel::kQuaternion, "quaternion"},
    {PointModel::kSphere, "sphere"},
}};
constexpr std::array<EnumName<Cheirality>, 2> kCheiralityNames{{
    {Cheirality::kEnforce, "enforce"},
    {Cheirality::kIgnore, "ignore"},
}};
constexpr std::array<EnumName<JacobianMode>, 2> kJacobianModeNames{{
    {JacobianMode::kAnalytic, "analytic"},
    {JacobianMode::kAutodiff, "autodiff"},
}};
constexpr std::array<EnumName<StructureSolver>, 2> kStructureSolverNames{{
    {StructureSolver::kPerPoint, "per-point"},
    {StructureSolver::kJoint, "joint"},
}};

}  // namespace

const char* toString(PointModel model) { return nameOf(kPointModelNames, model); }
PointModel parsePointModel(const std::string& name) {
  return valueNamed(kPointModelNames, name, "point model");
}
const std::vector<std::string>& pointModelNames() {
  static const std::vector<std::string> names = namesOf(kPointModelNames);
  return names;
}

const char* toString(Cheirality cheirality) { return nameOf(kCheiralityNames, cheirality); }
Cheirality parseCheirality(const std::string& name) {
  return valueNamed(kCheiralityNames, name, "cheirality mode");
}
const std::vector<std::string>& cheiralityNames() {
  static const std::vector<std::string> names = namesOf(kCheiralityNames);
  return names;
}

const char* toString(JacobianMode mode) { return nameOf(kJacobianModeNames, mode); }
JacobianMode parseJacobianMode(const std::string& name) {
  return valueNamed(kJacobianModeNames, name, "Jacobian mode");
}
const std::vector<std::string>& jacobianModeNames() {
  static const std::vector<std::string> names = namesOf(kJacobianModeNames);
  return names;
}

const char* toString(StructureSolver solver) { return nameOf(kStructureSolverNames, solver); }
StructureSolver parseStructureSolver(const std::string& name) {
  return valueNamed(kStructureSolverNames, name, "structure solver");
}
const std::vector<std::string>& structureSolverNames() {
  static const std::vector<std::string> names = namesOf(kStructureSolverNames);
  return names;
}

const std::vector<std::string>& linearSolverNames() {
  static const std::vector<std::string> names = {"sparse_schur", "dense_schur", "iterative_schur",
                                                 "sparse_normal_cholesky", "dense_qr"};
  return names;
}

const std::vector<std::string>& lossNames() {
  static const std::vector<std::string> names = {"none", "huber", "cauchy", "soft_l1"};
  return names;
}

namespace {

// The points as parameter blocks of the chosen model: 3 numbers (cartesian; inverse depth
// [alpha beta rho] in the anchor, the point's first observing camera) or a unit homogeneous
// 4-vector (quaternion, sphere).
struct PointBlocks {
  PointModel model = PointModel::kQuaternion;
  int size = 4;
  std::vector<double> data;
  std::vector<int> anchor;  // the first observing camera per point (-1: none)
  double* point(int j) { return data.data() + static_cast<std::ptrdiff_t>(size) * j; }
};

PointBlocks toPointBlocks(BalProblem* problem, PointModel model) {
  PointBlocks blocks;
  blocks.model = model;
  blocks.size = model == PointModel::kCartesian || model == PointModel::kInverseDepth ? 3 : 4;
  blocks.data.resize(static_cast<std::size_t>(blocks.size) * problem->points.size());
  blocks.anchor = firstObservingCameras(*problem);
  for (int j = 0; j < problem->numPoints(); ++j) {
    Eigen::Vector4d& X = problem->points[static_cast<std::size_t>(j)];
    const int anchor = blocks.anchor[static_cast<std::size_t>(j)];
    if (model == PointModel::kInverseDepth) {
      Eigen::Vector3d q(0.0, 0.0, 1.0);
      if (anchor >= 0 && !inverseDepthFromHomogeneous(problem->camera(anchor), X, &q)) {
        throw std::runtime_error("point " + std::to_string(j) +
                                 " lies on the camera plane of its anchor camera " +
                                 std::to_string(anchor) + ": no inverse depth");
      }
      Eigen::Map<Eigen::Vector3d>(blocks.point(j)) = q;
    } else if (model == PointModel::kCartesian) {
      if (X(3) == 0.0) {
        const Eigen::Vector3d centre =
            anchor >= 0 ? cameraCentre(problem->camera(anchor)) : Eigen::Vector3d::Zero();
        X << centre + kInfinitySurrogateDistance * X.head<3>().normalized(), 1.0;
      }
      Eigen::Map<Eigen::Vector3d> P(blocks.point(j));
      P = X.head<3>() / X(3);
    } else {
      Eigen::Map<Eigen::Vector4d> P(blocks.point(j));
      P = cheiralRepresentative(X / X.norm());
    }
  }
  return blocks;
}

void fromPointBlocks(PointBlocks& blocks, BalProblem* problem) {
  for (int j = 0; j < problem->numPoints(); ++j) {
    const double* p = blocks.point(j);
    Eigen::Vector4d& X = problem->points[static_cast<std::size_t>(j)];
    const int anchor = blocks.anchor[static_cast<std::size_t>(j)];
    if (blocks.model == PointModel::kInverseDepth) {
      if (anchor >= 0) X = homogeneousFromInverseDepth(problem->camera(anchor), Eigen::Vector3d(p));
    } else {
      X << p[0], p[1], p[2], blocks.size == 3 ? 1.0 : p[3];
    }
  }
}

// A BAL cost whose cameras are given as two blocks each, the pose [angle-axis, t] (6) and
// the intrinsics [f, k1, k2] (3), so that cameras can share intrinsics: the inner cost (its
// camera blocks first, the point last, as makeCost's costs) sees each camera as one block of
// kBalCameraSize, and its Jacobians are split column-wise between the two. Two cameras of
// one residual (an inverse-depth point and its anchor) that share their intrinsics get one
// intrinsics block, whose Jacobian is the sum of both cameras' columns (the chain rule).
class SplitCameraCost final : public ceres::CostFunction {
 public:
  static constexpr int kPoseSize = 6;
  static constexpr int kIntrinsicsSize = kBalCameraSize - kPoseSize;

  /// The outer blocks: the pose of camera 0, its intrinsics, the pose of camera 1, its
  /// intrinsics unless `shared` (camera 1's are camera 0's), the point.
  SplitCameraCost(ceres::CostFunction* inner, bool shared)
      : inner_(inner), cameras_(static_cast<int>(inner->parameter_block_sizes().size()) - 1) {
    if (cameras_ < 1 || cameras_ > 2) throw std::logic_error("SplitCameraCost: 1 or 2 cameras");
    set_num_residuals(inner->num_residuals());
    int next = 0;
    for (int c = 0; c < cameras_; ++c) {
      pose_[static_cast<std::size_t>(c)] = next++;
      mutable_parameter_block_sizes()->push_back(kPoseSize);
      if (c == 1 && shared) {
        intrinsics_[1] = intrinsics_[0];
      } else {
        intrinsics_[static_cast<std::size_t>(c)] = next++;
        mutable_parameter_block_sizes()->push_back(kIntrinsicsSize);
      }
    }
    point_ = next;
    mutable_parameter_block_sizes()->push_back(inner->parameter_block_sizes().back());
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const auto n = static_cast<std::size_t>(cameras_);
    std::array<std::array<double, kBalCameraSize>, 2> cameras{};
    std::array<const double*, 3> inner_parameters{};
    for (std::size_t c = 0; c < 2 && c < n; ++c) {
      std::copy_n(parameters[pose_[c]], kPoseSize, cameras[c].begin());
      std::copy_n(parameters[intrinsics_[c]], kIntrinsicsSize, cameras[c].begin() + kPoseSize);
      inner_parameters[c] = cameras[c].data();
    }
    inner_parameters[n] = parameters[point_];
    if (jacobians == nullptr) return inner_->Evaluate(inner_parameters.data(), residuals, nullptr);
    const int rows = num_residuals();
    std::array<std::array<double, 2 * kBalCameraSize>, 2> camera_jacobians{};
    std::array<double*, 3> inner_jacobians{};
    for (std::size_t c = 0; c < 2 && c < n; ++c) {
      if (jacobians[pose_[c]] != nullptr || jacobians[intrinsics_[c]] != nullptr)
        inner_jacobians[c] = camera_jacobians[c].data();
    }
    inner_jacobians[n] = jacobians[point_];
    if (!inner_->Evaluate(inner_parameters.data(), residuals, inner_jacobians.data())) return false;
    for (std::size_t c = 0; c < 2 && c < n; ++c) {  // a shared block's Jacobian accumulates
      double* J_k = jacobians[intrinsics_[c]];
      if (J_k != nullptr && (c == 0 || intrinsics_[1] != intrinsics_[0]))
        std::fill_n(J_k, rows * kIntrinsicsSize, 0.0);
    }
    for (std::size_t c = 0; c < 2 && c < n; ++c) {
      const double* J = camera_jacobians[c].data();
      double* J_pose = jacobians[pose_[c]];
      double* J_k = jacobians[intrinsics_[c]];
      for (int r = 0; r < rows; ++r) {
        if (J_pose != nullptr)
          std::copy_n(J + r * kBalCameraSize, kPoseSize, J_pose + r * kPoseSize);
        if (J_k != nullptr) {
          for (int k = 0; k < kIntrinsicsSize; ++k)
            J_k[r * kIntrinsicsSize + k] += J[r * kBalCameraSize + kPoseSize + k];
        }
      }
    }
    return true;
  }

 private:
  std::unique_ptr<ceres::CostFunction> inner_;
  int cameras_;
  std::array<int, 2> pose_{};
  std::array<int, 2> intrinsics_{};
  int point_ = 0;
};

// The intrinsics blocks of SolveOptions::intrinsics_group: one [f, k1, k2] per group, taken
// from the group's first camera, held or partly refined as refined_intrinsics says, and
// written back into every camera of the group after the solve. Inactive (BAL's own
// per-camera intrinsics) when intrinsics_group is empty.
class SharedIntrinsics {
 public:
  SharedIntrinsics(const BalProblem& problem, const SolveOptions& options)
      : cameras_(problem.cameras.data()),
        groups_(options.intrinsics_group),
        refined_(options.refined_intrinsics),
        values_(options.refined_intrinsics.size()) {
    for (std::size_t i = groups_.size(); i-- > 0;) {  // the first camera of each group wins
      std::copy_n(problem.camera(static_cast<int>(i)) + SplitCameraCost::kPoseSize,
                  SplitCameraCost::kIntrinsicsSize,
                  values_[static_cast<std::size_t>(groups_[i])].begin());
    }
  }
  bool active() const { return !groups_.empty(); }

  /// The intrinsics block of the camera block `camera` (a pointer into problem.cameras).
  double* of(const double* camera) {
    const auto i = static_cast<std::size_t>((camera - cameras_) / kBalCameraSize);
    return values_[static_cast<std::size_t>(groups_[i])].data();
  }

  /// Wraps a cost made for 9-parameter cameras and splits its camera blocks.
  void split(std::unique_ptr<ceres::CostFunction>* cost, std::vector<double*>* blocks) {
    std::vector<double*> split_blocks;
    const bool shared = blocks->size() == 3 && of((*blocks)[0]) == of((*blocks)[1]);
    for (std::size_t b = 0; b + 1 < blocks->size(); ++b) {
      split_blocks.push_back((*blocks)[b]);
      if (!(b == 1 && shared)) split_blocks.push_back(of((*blocks)[b]));
    }
    split_blocks.push_back(blocks->back());
    *blocks = std::move(split_blocks);
    cost->reset(new SplitCameraCost(cost->release(), shared));
  }

  /// Holds each group's block constant, or its held entries through a SubsetManifold.
  void configure(ceres::Problem* problem, bool hold_all) {
    for (std::size_t g = 0; g < values_.size(); ++g) {
      double* block = values_[g].data();
      if (!problem->HasParameterBlock(block)) continue;
      std::vector<int> held;
      for (int k = 0; k < SplitCameraCost::kIntrinsicsSize; ++k)
        if (hold_all || !refined_[g][static_cast<std::size_t>(k)]) held.push_back(k);
      if (held.size() == static_cast<std::size_t>(SplitCameraCost::kIntrinsicsSize)) {
        problem->SetParameterBlockConstant(block);
      } else if (!held.empty()) {
        problem->SetManifold(block, &subsets_.emplace_back(SplitCameraCost::kIntrinsicsSize, held));
      }
    }
  }

  std::vector<double*> blocks() {
    std::vector<double*> out;
    for (auto& v : values_) out.push_back(v.data());
    return out;
  }

  void writeBack(BalProblem* problem) const {
    for (std::size_t i = 0; i < groups_.size(); ++i) {
      std::copy_n(values_[static_cast<std::size_t>(groups_[i])].begin(),
                  SplitCameraCost::kIntrinsicsSize,
                  problem->camera(static_cast<int>(i)) + SplitCameraCost::kPoseSize);
    }
  }

 private:
  const double* cameras_;
  std::vector<int> groups_;
  std::vector<std::array<bool, 3>> refined_;
  // Deques: the blocks' and manifolds' addresses must not move.
  std::deque<std::array<double, SplitCameraCost::kIntrinsicsSize>> values_;
  std::deque<ceres::SubsetManifold> subsets_;
};

// Adds the residual of observation o to `problem`: the point block and the observing camera,
// and for an inverse-depth point observed by another camera also the anchor camera. With
// keepsObservationsInFront(options) an observation whose point is in front of its camera
// now (its cost evaluates with BalSide::kInFront at the blocks' values) gets the cost that
// fails behind the camera, so that no accepted step can carry it there; the others (behind
// at the start) keep the cost that projects from either side. Returns whether o is kept in
// front.
bool addObservation(ceres::Problem* problem, const SolveOptions& options, const BalObservation& o,
                    const Tangential& tangential, ceres::LossFunction* loss, double* camera,
                    double* anchor_camera, double* point, SharedIntrinsics* intrinsics = nullptr) {
  const bool anchored = camera == anchor_camera;
  const bool three_blocks = options.points == PointModel::kInverseDepth && !anchored;
  std::vector<double*> blocks = {camera, point};
  if (three_blocks) blocks = {camera, anchor_camera, point};
  std::unique_ptr<ceres::CostFunction> cost;
  bool in_front = false;
  if (keepsObservationsInFront(options)) {
    cost.reset(
        makeCost(options.points, options.jacobians, o, anchored, BalSide::kInFront, tangential));
    double residual[2];
    in_front = cost->Evaluate(blocks.data(), residual, nullptr);
  }
  if (!in_front)
    cost.reset(makeCost(options.points, options.jacobians, o, anchored, BalSide::kAny, tangential));
  if (intrinsics != nullptr && intrinsics->active()) intrinsics->split(&cost, &blocks);
  problem->AddResidualBlock(cost.release(), loss, blocks);
  return in_front;
}

// The points' manifolds of one Ceres problem (the problem does not own them).
// - quaternion: FeatureQuaternionManifold, or with cheirality enforced the cheiral one;
// - inverse depth: Euclidean, or with cheirality enforced CheiralInverseDepthManifold on the
//   side of its anchor the point starts on;
// - sphere: ceres::SphereManifold<4>, plain Ceres (no cheirality);
// - cartesian: Euclidean.
// With cheirality enforced and hold_at_infinity every cheiral point is added to one
// CheiralityActiveSet, which gives it its own manifold and holds it at infinity while its
// cost pushes outward (docs/cheirality.md); otherwise the manifolds are shared, stateless
// objects.
class PointManifolds {
 public:
  explicit PointManifolds(const SolveOptions& options)
      : options_(options),
        cheiral_(cheiralPoints(options)),
        hold_at_infinity_(cheiral_ && options.hold_at_infinity) {}

  /// Problem options for a problem whose points this object will manage.
  ceres::Problem::Options problemOptions() {
    ceres::Problem::Options o;
    o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    return hold_at_infinity_ ? active_set_.problemOptions(o) : o;
  }

  /// Whether set() takes the cameras a point must stay in front of: cheirality enforced
  /// with observations kept in front and points held at infinity (the active set keeps the
  /// cameras' poses).
  bool keepsPointsInFrontOfCameras() const {
    return hold_at_infinity_ && keepsObservationsInFront(options_);
  }

  /// The solve's `count` BAL camera blocks, stored one after another from `cameras`, whose
  /// principal planes every step of a point stops short of (set()'s `in_front_of` and
  /// `anchor` index them; docs/cheirality.md section 7). Call once, before set(), when
  /// keepsPointsInFrontOfCameras().
  void keepInFrontOfCameras(const double* cameras, int count) {
    active_set_.keepInFrontOfCameras(static_cast<std::size_t>(count), -1,
                                     [cameras, count](CameraPose* poses) {
                                       for (int c = 0; c < count; ++c) {
                                         const BalCamera camera(cameras + kBalCameraSize * c);
                                         poses[c] = {camera.rotation(), camera.translation()};
                                       }
                                     });
  }

  /// Sets the manifold of point block p (already in *problem). `in_front_of`: the cameras
  /// (of keepInFrontOfCameras) whose principal planes every step of the point stops short
  /// of; `anchor`: an inverse-depth point's anchor among them.
  void set(ceres::Problem* problem, double* p, const std::vector<int>& in_front_of = {},
           int anchor = -1) {
    static FeatureQuaternionManifold quaternion;
    static CheiralFeatureQuaternionManifold cheiral_quaternion;
    static CheiralInverseDepthManifold cheiral_inverse_depth[2] = {
        CheiralInverseDepthManifold(1.0), CheiralInverseDepthManifold(-1.0)};
    static ceres::SphereManifold<4> sphere;
    const bool quaternion_points = options_.points == PointModel::kQuaternion;
    const double side = !quaternion_points && p[2] < 0.0 ? -1.0 : 1.0;
    if (hold_at_infinity_) {
      if (quaternion_points) {
        active_set_.addPoint(problem, p, in_front_of);
      } else {
        active_set_.addInverseDepthPoint(problem, p, side, anchor, in_front_of);
      }
    } else if (quaternion_points) {
      problem->SetManifold(
          p, cheiral_ ? static_cast<ceres::Manifold*>(&cheiral_quaternion) : &quaternion);
    } else if (options_.points == PointModel::kSphere) {
      problem->SetManifold(p, &sphere);
    } else if (cheiral_) {
      problem->SetManifold(p, &cheiral_inverse_depth[side < 0.0 ? 1 : 0]);
    }
  }

 private:
  const SolveOptions& options_;
  bool cheiral_;
  bool hold_at_infinity_;
  CheiralityActiveSet active_set_;  // owns the held points' manifolds
};

ceres::LinearSolverType parseLinearSolver(const std::string& name) {
  std::string upper = name;
  std::transform(upper.begin(), upper.end(), upper.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  ceres::LinearSolverType type;
  const auto& names = linearSolverNames();
  if (std::find(names.begin(), names.end(), name) == names.end() ||
      !ceres::StringToLinearSolverType(upper, &type)) {
    throw std::invalid_argument("unknown linear solver '" + name + "'");
  }
  return type;
}

// The cost of what ceres::Solve leaves in the parameter blocks: on FAILURE it puts back the
// parameters it started from (IsSolutionUsable() false), whose cost is the initial one.
double returnedCost(const ceres::Solver::Summary& summary) {
  return summary.IsSolutionUsable() ? summary.final_cost : summary.initial_cost;
}

// Joint Levenberg-Marquardt over all cameras and points (one trust region). `report` gets
// the solve's figures; a resumed solve (the repair round) passes the iterations and seconds
// of the solves before it, and the trust-region radius they ended with (0: Ceres' default).
void solveJoint(BalProblem* problem, PointBlocks* points, const SolveOptions& options,
                ceres::LossFunction* loss, SolveReport* report, int iteration_offset = 0,
                double seconds_offset = 0.0, double initial_radius = 0.0) {
  const ceres::LinearSolverType linear_solver = parseLinearSolver(options.linear_solver);
  PointManifolds manifolds(options);
  SharedIntrinsics intrinsics(*problem, options);
  ceres::Problem ceres_problem(manifolds.problemOptions());
  const bool in_front_of_cameras = manifolds.keepsPointsInFrontOfCameras();
  // The observed points' blocks first, in their order (the solver's order too: the ordering
  // below sorts each group by address), so that Ceres' objects for them lie one after another
  // in memory: Ceres visits every block at every step. For the same reason the lists of
  // guarded cameras are made after the residual blocks, from which observations are kept.
  for (int j = 0; j < problem->numPoints(); ++j) {
    if (points->anchor[static_cast<std::size_t>(j)] >= 0) {
      ceres_problem.AddParameterBlock(points->point(j), points->size);
    }
  }
  std::vector<char> kept(problem->observations.size(), 0);
  for (std::size_t k = 0; k < problem->observations.size(); ++k) {
    const auto& o = problem->observations[k];
    const int anchor = points->anchor[static_cast<std::size_t>(o.point)];
    kept[k] = addObservation(&ceres_problem, options, o, problem->tangentialOf(o.camera), loss,
                             problem->camera(o.camera), problem->camera(anchor),
                             points->point(o.point), &intrinsics)
                  ? 1
                  : 0;
    report->observations_kept_in_front += kept[k];
  }
  // Every point's guarded cameras (none unless in_front_of_cameras).
  std::vector<std::vector<int>> in_front_of(static_cast<std::size_t>(problem->numPoints()));
  for (std::size_t k = 0; k < problem->observations.size() && in_front_of_cameras; ++k) {
    const auto& o = problem->observations[k];
    if (kept[k] != 0) in_front_of[static_cast<std::size_t>(o.point)].push_back(o.camera);
  }
  if (in_front_of_cameras)
    manifolds.keepInFrontOfCameras(problem->camera(0), problem->numCameras());
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (int j = 0; j < problem->numPoints(); ++j) {
    double* p = points->point(j);
    if (!ceres_problem.HasParameterBlock(p)) continue;  // a point without observations
    ordering->AddElementToGroup(p, 0);
    manifolds.set(&ceres_problem, p, in_front_of[static_cast<std::size_t>(j)],
                  points->anchor[static_cast<std::size_t>(j)]);
  }
  for (int i = 0; i < problem->numCameras(); ++i) {
    double* c = problem->camera(i);
    if (!ceres_problem.HasParameterBlock(c)) continue;
    ordering->AddElementToGroup(c, 1);
    if (options.fix_cameras) ceres_problem.SetParameterBlockConstant(c);
  }
  if (intrinsics.active()) {
    intrinsics.configure(&ceres_problem, options.fix_cameras);
    for (double* block : intrinsics.blocks())
      if (ceres_problem.HasParameterBlock(block)) ordering->AddElementToGroup(block, 1);
  }

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = linear_solver;
  // With the cameras held constant nothing is left to eliminate into: the point blocks
  // decouple and the sparse normal equations are block diagonal.
  if (options.fix_cameras && ceres::IsSchurType(linear_solver)) {
    solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  }
  if (ceres::IsSchurType(solver_options.linear_solver_type)) {
    solver_options.linear_solver_ordering = ordering;
  }
  solver_options.max_num_iterations = options.max_iterations;
  if (initial_radius > 0.0) solver_options.initial_trust_region_radius = initial_radius;
  setTolerances(options.run_all_iterations ? StopTolerances{0.0, 0.0, 0.0} : options.tolerances,
                &solver_options);
  solver_options.num_threads = options.threads;
  solver_options.minimizer_progress_to_stdout = options.verbose;
  solver_options.logging_type = options.verbose ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;
  TraceCallback callback(&report->trace, &options.on_progress, iteration_offset, seconds_offset);
  solver_options.callbacks.push_back(&callback);

  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &ceres_problem, &summary);
  const std::clock_t cpu_end = std::clock();
  report->initial_cost = summary.initial_cost;
  report->final_cost = returnedCost(summary);
  report->iterations = std::max(0, static_cast<int>(summary.iterations.size()) - 1);
  report->solve_seconds = summary.total_time_in_seconds;
  report->seconds_per_iteration =
      report->iterations > 0 ? summary.minimizer_time_in_seconds / report->iterations : 0.0;
  report->cpu_seconds_per_iteration = report->iterations > 0
                                          ? static_cast<double>(cpu_end - callback.cpuAtStart()) /
                                                CLOCKS_PER_SEC / report->iterations
                                          : 0.0;
  report->jacobian_evaluations = summary.num_jacobian_evaluations;
  report->jacobian_seconds = summary.jacobian_evaluation_time_in_seconds;
  report->linear_solves = summary.num_linear_solves;
  report->linear_solver_seconds = summary.linear_solver_time_in_seconds;
  report->termination = ceres::TerminationTypeToString(summary.termination_type);
  report->message = summary.message;
  if (intrinsics.active()) intrinsics.writeBack(problem);
}

// Structure only: with the cameras constant every point is its own 3-dof problem, so
// each gets its own Levenberg-Marquardt run and trust region (threads share the points).
void solvePerPoint(BalProblem* problem, PointBlocks* points, const SolveOptions& options,
                   ceres::LossFunction* loss, SolveReport* report) {
  std::vector<std::vector<int>> observations_of(problem->points.size());
  for (int k = 0; k < problem->numObservations(); ++k) {
    observations_of[static_cast<std::size_t>(
                        problem->observations[static_cast<std::size_t>(k)].point)]
        .push_back(k);
  }
  struct Totals {
    double initial_cost = 0.0, final_cost = 0.0;
    long iterations = 0;
    int max_iterations = 0, not_converged = 0, failed = 0, kept_in_front = 0;
  };
  std::vector<Totals> totals(static_cast<std::size_t>(options.threads));
  std::atomic<int> next{0};
  const auto worker = [&](Totals* t) {
    std::vector<double> cameras;
    for (int j = next++; j < problem->numPoints(); j = next++) {
      const std::vector<int>& obs = observations_of[static_cast<std::size_t>(j)];
      if (obs.empty()) continue;
      // Private copies of the (constant) cameras: Ceres writes blocks back after solving.
      cameras.resize(obs.size() * kBalCameraSize);
      PointManifolds manifolds(options);
      ceres::Problem local(manifolds.problemOptions());
      const int anchor = points->anchor[static_cast<std::size_t>(j)];
      double* anchor_copy = nullptr;
      int anchor_index = -1;  // of the copy
      for (std::size_t k = 0; k < obs.size(); ++k) {
        const BalObservation& o = problem->observations[static_cast<std::size_t>(obs[k])];
        double* c = cameras.data() + k * kBalCameraSize;
        std::copy_n(problem->camera(o.camera), kBalCameraSize, c);
        if (o.camera == anchor && anchor_copy == nullptr) {
          anchor_copy = c;
          anchor_index = static_cast<int>(k);
        }
      }
      std::vector<int> in_front_of;  // indices of the copies
      for (std::size_t k = 0; k < obs.size(); ++k) {
        const BalObservation& o = problem->observations[static_cast<std::size_t>(obs[k])];
        double* c = cameras.data() + k * kBalCameraSize;
        if (addObservation(&local, options, o, problem->tangentialOf(o.camera), loss,
                           o.camera == anchor ? anchor_copy : c, anchor_copy, points->point(j))) {
          ++t->kept_in_front;
          if (manifolds.keepsPointsInFrontOfCameras()) in_front_of.push_back(static_cast<int>(k));
        }
      }
      if (manifolds.keepsPointsInFrontOfCameras()) {
        manifolds.keepInFrontOfCameras(cameras.data(), static_cast<int>(obs.size()));
      }
      for (std::size_t k = 0; k < obs.size(); ++k) {
        double* c = cameras.data() + k * kBalCameraSize;
        if (local.HasParameterBlock(c)) local.SetParameterBlockConstant(c);
      }
      manifolds.set(&local, points->point(j), in_front_of, anchor_index);
      ceres::Solver::Options so;
      so.linear_solver_type = ceres::DENSE_QR;
      so.max_num_iterations = options.max_iterations;
      setTolerances(options.tolerances, &so);
      so.logging_type = ceres::SILENT;
      ceres::Solver::Summary summary;
      ceres::Solve(so, &local, &summary);
      const int iterations = std::max(0, static_cast<int>(summary.iterations.size()) - 1);
      t->initial_cost += summary.initial_cost;
      t->final_cost += returnedCost(summary);
      t->iterations += iterations;
      t->max_iterations = std::max(t->max_iterations, iterations);
      if (summary.termination_type == ceres::NO_CONVERGENCE) ++t->not_converged;
      if (summary.termination_type == ceres::FAILURE) ++t->failed;
      if (options.on_progress) options.on_progress(j, returnedCost(summary));
    }
  };
  const auto start = std::chrono::steady_clock::now();
  const std::clock_t cpu_start = std::clock();
  std::vector<std::thread> pool;
  for (int i = 1; i < options.threads; ++i)
    pool.emplace_back(worker, &totals[static_cast<std::size_t>(i)]);
  worker(&totals[0]);
  for (auto& th : pool) th.join();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double cpu_seconds = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;

  Totals all;
  for (const Totals& t : totals) {
    all.initial_cost += t.initial_cost;
    all.final_cost += t.final_cost;
    all.iterations += t.iterations;
    all.max_iterations = std::max(all.max_iterations, t.max_iterations);
    all.not_converged += t.not_converged;
    all.failed += t.failed;
    all.kept_in_front += t.kept_in_front;
  }
  report->observations_kept_in_front = all.kept_in_front;
  report->initial_cost = all.initial_cost;
  report->final_cost = all.final_cost;
  report->iterations = all.max_iterations;
  report->mean_point_iterations =
      problem->numPoints() > 0 ? static_cast<double>(all.iterations) / problem->numPoints() : 0.0;
  report->solve_seconds = seconds;
  report->seconds_per_iteration = all.max_iterations > 0 ? seconds / all.max_iterations : 0.0;
  report->cpu_seconds_per_iteration =
      all.max_iterations > 0 ? cpu_seconds / all.max_iterations : 0.0;
  report->termination = all.failed > 0          ? "FAILURE"
                        : all.not_converged > 0 ? "NO_CONVERGENCE"
                                                : "CONVERGENCE";
  report->message = "per-point structure-only solves: " + std::to_string(all.not_converged) +
                    " points hit the iteration limit, " + std::to_string(all.failed) + " failed";
}

void validateIntrinsicsGroups(const BalProblem& problem, const SolveOptions& options) {
  if (!problem.tangential.empty() &&
      problem.tangential.size() != static_cast<std::size_t>(problem.numCameras()))
    throw std::invalid_argument("BalProblem::tangential needs one entry per camera or none");
  const auto& groups = options.intrinsics_group;
  if (groups.empty()) return;
  if (groups.size() != static_cast<std::size_t>(problem.numCameras()))
    throw std::invalid_argument("intrinsics_group needs one entry per camera");
  const auto num_groups = static_cast<int>(options.refined_intrinsics.size());
  std::vector<int> first(options.refined_intrinsics.size(), -1);
  for (std::size_t i = 0; i < groups.size(); ++i) {
    const int g = groups[i];
    if (g < 0 || g >= num_groups)
      throw std::invalid_argument("intrinsics_group of camera " + std::to_string(i) +
                                  " is not a group of refined_intrinsics");
    int& f = first[static_cast<std::size_t>(g)];
    if (f < 0) f = static_cast<int>(i);
    if (!std::equal(problem.camera(f) + SplitCameraCost::kPoseSize,
                    problem.camera(f) + kBalCameraSize,
                    problem.camera(static_cast<int>(i)) + SplitCameraCost::kPoseSize))
      throw std::invalid_argument("cameras " + std::to_string(f) + " and " + std::to_string(i) +
                                  " share intrinsics but start with different ones");
  }
}

}  // namespace

namespace {

// The repair round (SolveOptions::repair) after a joint solve whose points are in *problem.
void repairRounds(BalProblem* problem, const SolveOptions& options, ceres::LossFunction* loss,
                  SolveReport* report) {
  for (int round = 0; round < kRepairRounds; ++round) {
    const int left = options.max_iterations - report->iterations;
    if (left <= 0) return;
    const std::vector<Eigen::Vector4d> solved = problem->points;
    int moved = 0;
    const auto polish_start = std::chrono::steady_clock::now();
    const double gain =
        polishPoints(problem, loss, options.bring_in_front, options.threads, &moved);
    report->repair_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - polish_start).count();
    if (!(gain > kRepairGain * report->final_cost)) {
      problem->points = solved;  // not worth a solve: the solve's own result stands
      return;
    }
    PointBlocks points;
    try {
      points = toPointBlocks(problem, options.points);
    } catch (const std::invalid_argument&) {
      problem->points = solved;  // a point the model cannot hold (on its anchor's plane)
      return;
    }
    report->points_repaired += moved;
    ++report->repair_rounds;
    SolveOptions resumed = options;
    resumed.max_iterations = left;
    SolveReport next;
    // The resumed solve starts from the trust region the last one ended with when that is
    // smaller than Ceres' initial one: from the larger radius its first steps would be the
    // ones the solve before it has already rejected, each a linear solve (seed 7301: 6 of 6
    // per resume). A larger end radius is not carried over: the refined points are a new
    // start for the trust region too.
    const double seconds = report->trace.empty() ? 0.0 : report->trace.back().cumulative_seconds;
    const double radius = report->trace.empty()
                              ? 0.0
                              : std::min(report->trace.back().trust_region_radius,
                                         ceres::Solver::Options().initial_trust_region_radius);
    solveJoint(problem, &points, resumed, loss, &next, report->iterations, seconds, radius);
    fromPointBlocks(points, problem);
    const int total = report->iterations + next.iterations;
    if (total > 0) {
      const auto weighted = [&](double a, double b) {
        return (a * report->iterations + b * next.iterations) / total;
      };
      report->seconds_per_iteration =
          weighted(report->seconds_per_iteration, next.seconds_per_iteration);
      report->cpu_seconds_per_iteration =
          weighted(report->cpu_seconds_per_iteration, next.cpu_seconds_per_iteration);
    }
    report->iterations = total;
    report->final_cost = next.final_cost;
    report->solve_seconds += next.solve_seconds;
    report->jacobian_evaluations += next.jacobian_evaluations;
    report->jacobian_seconds += next.jacobian_seconds;
    report->linear_solves += next.linear_solves;
    report->linear_solver_seconds += next.linear_solver_seconds;
    report->termination = next.termination;
    report->message = next.message;
    report->trace.insert(report->trace.end(), next.trace.begin(), next.trace.end());
  }
}

}  // namespace

int progressUnits(const BalProblem& problem, const SolveOptions& options) {
  return options.fix_cameras && options.structure_solver == StructureSolver::kPerPoint
             ? problem.numPoints()
             : options.max_iterations;
}

void validate(const StopTolerances& tolerances) {
  const std::pair<const char*, double> named[] = {{"function_tolerance", tolerances.function},
                                                  {"gradient_tolerance", tolerances.gradient},
                                                  {"parameter_tolerance", tolerances.parameter}};
  for (const auto& [name, value] : named) {
    if (!(std::isfinite(value) && value >= 0.0)) {
      throw std::invalid_argument(std::string(name) + " must be finite and >= 0");
    }
  }
}

SolveReport solveBundleAdjustment(BalProblem* problem, const SolveOptions& options) {
  if (options.threads < 1) throw std::invalid_argument("threads must be >= 1");
  validate(options.tolerances);
  if (options.max_iterations < 0) throw std::invalid_argument("max_iterations must be >= 0");
  if (!(options.loss_scale > 0.0 && std::isfinite(options.loss_scale))) {
    throw std::invalid_argument("loss_scale must be finite and > 0");
  }
  parseLinearSolver(options.linear_solver);  // validates before any work
  validateIntrinsicsGroups(*problem, options);
  std::unique_ptr<ceres::LossFunction> loss = makeLoss(options.loss, options.loss_scale);

  SolveReport report;
  report.num_cameras = problem->numCameras();
  report.num_points = problem->numPoints();
  report.num_observations = problem->numObservations();
  const std::vector<bool> front_before = observationsInFront(*problem);
  report.initial_rms_reprojection_error = rmsReprojectionError(*problem);
  report.behind_camera_initial = countBehindCamera(*problem);
  report.structure_first = options.structure_first;
  if (options.structure_first) {
    const auto pass_start = std::chrono::steady_clock::now();
    report.points_retriangulated =
        retriangulatePoints(problem, loss.get(), options.points != PointModel::kCartesian,
                            options.bring_in_front, options.threads);
    report.structure_first_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - pass_start).count();
  }
  PointBlocks points = toPointBlocks(problem, options.points);

  if (options.fix_cameras && options.structure_solver == StructureSolver::kPerPoint) {
    solvePerPoint(problem, &points, options, loss.get(), &report);
    fromPointBlocks(points, problem);
  } else {
    solveJoint(problem, &points, options, loss.get(), &report);
    fromPointBlocks(points, problem);
    if (options.repair && options.points != PointModel::kCartesian &&
        options.points != PointModel::kSphere) {
      repairRounds(problem, options, loss.get(), &report);
    }
  }
  report.rms_reprojection_error = rmsReprojectionError(*problem, &report.failed_projections_final);
  report.behind_camera_final = countBehindCamera(*problem);
  report.points_at_infinity_final =
      static_cast<int>(std::count_if(problem->points.begin(), problem->points.end(),
                                     [](const Eigen::Vector4d& X) { return X(3) == 0.0; }));
  const std::vector<bool> front_after = observationsInFront(*problem);
  std::vector<bool> changed(problem->points.size(), false);
  std::vector<bool> turned(problem->points.size(), false);
  for (std::size_t k = 0; k < front_after.size(); ++k) {
    if (front_before[k] == front_after[k]) continue;
    const auto j = static_cast<std::size_t>(problem->observations[k].point);
    changed[j] = true;
    if (front_before[k]) {
      turned[j] = true;
      ++report.observations_turned_behind;
    }
  }
  const std::vector<double> costs = pointCosts(*problem);
  for (std::size_t j = 0; j < costs.size(); ++j) {
    if (changed[j]) {
      ++report.points_changed_side;
      report.final_cost_changed_side += costs[j];
    }
    if (turned[j]) {
      report.points_turned_behind.push_back(static_cast<int>(j));
      report.final_cost_turned_behind += costs[j];
    }
  }
  return report;
}

std::vector<bool> observationsInFront(const BalProblem& problem) {
  std::vector<bool> in_front(problem.observations.size(), false);
  for (std::size_t k = 0; k < in_front.size(); ++k) {
    const BalObservation& o = problem.observations[k];
    in_front[k] =
        inFront(problem.camera(o.camera), problem.points[static_cast<std::size_t>(o.point)]);
  }
  return in_front;
}

std::vector<bool> inFrontOfFirstCamera(const BalProblem& problem) {
  const std::vector<int> first = firstObservingCameras(problem);
  std::vector<bool> in_front(problem.points.size(), false);
  for (std::size_t j = 0; j < first.size(); ++j) {
    if (first[j] >= 0) in_front[j] = inFront(problem.camera(first[j]), problem.points[j]);
  }
  return in_front;
}

std::vector<double> pointCosts(const BalProblem& problem) {
  std::vector<double> costs(problem.points.size(), 0.0);
  for (const auto& o : problem.observations) {
    const auto j = static_cast<std::size_t>(o.point);
    if (const std::optional<double> e2 = squaredReprojectionError(problem, o, problem.points[j])) {
      costs[j] += 0.5 * *e2;
    }
  }
  return costs;
}

std::vector<bool> pointsAt(const BalProblem& solution, const BalProblem& reference,
                           double tolerance) {
  const std::vector<int> first_camera = firstObservingCameras(reference);
  std::vector<bool> at(reference.points.size(), true);
  for (std::size_t j = 0; j < reference.points.size(); ++j) {
    if (first_camera[j] < 0) continue;
    const Eigen::Vector4d& R = reference.points[j];
    const Eigen::Vector4d& S = solution.points[j];
    if (R(3) == 0.0 || S(3) == 0.0) {
      // Directions (sign fixed by the homogeneous weight, docs/math.md section 1).
      const Eigen::Vector3d dr = (R(3) < 0.0 ? -1.0 : 1.0) * R.head<3>().normalized();
      const Eigen::Vector3d ds = (S(3) < 0.0 ? -1.0 : 1.0) * S.head<3>().normalized();
      at[j] = R(3) == 0.0 && std::acos(std::clamp(dr.dot(ds), -1.0, 1.0)) <= tolerance;
      continue;
    }
    const Eigen::Vector3d c = cameraCentre(reference.camera(first_camera[j]));
    const Eigen::Vector3d pr = R.head<3>() / R(3);
    const Eigen::Vector3d ps = S.head<3>() / S(3);
    at[j] = (ps - pr).norm() <= tolerance * (pr - c).norm();
  }
  return at;
}

double fractionOfPointsAt(const BalProblem& solution, const BalProblem& reference,
                          double tolerance) {
  const std::vector<int> first_camera = firstObservingCameras(reference);
  const std::vector<bool> at = pointsAt(solution, reference, tolerance);
  int reached = 0;
  int counted = 0;
  for (std::size_t j = 0; j < at.size(); ++j) {
    if (first_camera[j] < 0) continue;
    ++counted;
    reached += at[j] ? 1 : 0;
  }
  return counted > 0 ? static_cast<double>(reached) / counted : 1.0;
}

}  // namespace quatfeat::bundle_adjustment
