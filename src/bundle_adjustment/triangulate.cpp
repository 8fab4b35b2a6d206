#include "bundle_adjustment/triangulate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/SVD>

namespace quatfeat::bundle_adjustment {
namespace {

// The depth sweep's exponents: depth = baseline 10^(i/4), i in [kSweepFirst, kSweepLast].
constexpr int kSweepFirst = -4;
constexpr int kSweepLast = 20;

// 0.5 sum |r|^2 of one point over the given observations, with X in place of its position;
// +infinity when an observation cannot be projected.
double pointCost(const BalProblem& problem, const std::vector<int>& observations,
                 const Eigen::Vector4d& X, const ceres::LossFunction* loss) {
  double cost = 0.0;
  for (const int k : observations) {
    const std::optional<double> e2 =
        squaredReprojectionError(problem, problem.observations[static_cast<std::size_t>(k)], X);
    if (!e2) return std::numeric_limits<double>::infinity();
    double rho[3] = {*e2, 1.0, 0.0};
    if (loss != nullptr) loss->Evaluate(*e2, rho);
    cost += 0.5 * rho[0];
  }
  return cost;
}

// Whether moving a point from `from` to `to` would put it behind (or on the principal
// plane of) a camera among `observations` that has it in front now.
bool turnsAnyBehind(const BalProblem& problem, const std::vector<int>& observations,
                    const Eigen::Vector4d& from, const Eigen::Vector4d& to) {
  return std::any_of(observations.begin(), observations.end(), [&](int k) {
    const BalCamera camera(
        problem.camera(problem.observations[static_cast<std::size_t>(k)].camera));
    return camera.inFront(from) && !camera.inFront(to);
  });
}

// Candidates along the first observation's ray: depths from 0.1 to 1e5 times the widest
// baseline among the observing cameras, four per decade (a far point's DLT can land at
// any depth along its nearly parallel rays; one of these is near its basin).
void depthSweep(const BalProblem& problem, const std::vector<int>& observations,
                std::vector<std::optional<Eigen::Vector4d>>* candidates) {
  const BalObservation& first =
      problem.observations[static_cast<std::size_t>(observations.front())];
  const BalCamera anchor(problem.camera(first.camera));
  const std::optional<Eigen::Vector2d> p = anchor.undistort({first.x, first.y});
  if (!p) return;
  const Eigen::Vector3d c = anchor.centre();
  double baseline = 0.0;
  for (const int k : observations) {
    const BalCamera camera(
        problem.camera(problem.observations[static_cast<std::size_t>(k)].camera));
    baseline = std::max(baseline, (camera.centre() - c).norm());
  }
  if (!(baseline > 0.0) || !std::isfinite(baseline)) return;
  const Eigen::Vector3d ray =
      anchor.rotation().transpose() * Eigen::Vector3d(p->x(), p->y(), -1.0).normalized();
  for (int i = kSweepFirst; i <= kSweepLast; ++i) {
    const Eigen::Vector3d X = c + baseline * std::pow(10.0, 0.25 * i) * ray;
    candidates->push_back(Eigen::Vector4d(X.x(), X.y(), X.z(), 1.0));
  }
}

}  // namespace

std::optional<Eigen::Vector2d> undistortBal(const double* camera, double u_x, double u_y) {
  return BalCamera(camera).undistort(Eigen::Vector2d(u_x, u_y));
}

std::optional<Eigen::Vector4d> triangulateBal(const BalProblem& problem,
                                              const std::vector<int>& observations, int side_camera,
                                              const Eigen::Vector4d& side_of) {
  Eigen::Matrix<double, Eigen::Dynamic, 4> A(2 * observations.size(), 4);
  int rows = 0;
  for (const int k : observations) {
    const BalObservation& o = problem.observations[static_cast<std::size_t>(k)];
    const double* camera = problem.camera(o.camera);
    const std::optional<Eigen::Vector2d> p = BalCamera(camera).undistort({o.x, o.y});
    if (!p) continue;
    // [R t] as a 3x4 map of X: P = R x + t w.
    const BalCamera view(camera);
    Eigen::Matrix<double, 3, 4> M;
    M << view.rotation(), view.translation();
    // p = -P_xy / P_z  <=>  P_xy + p P_z = 0, each row scaled to unit norm.
    for (int i = 0; i < 2; ++i) {
      const Eigen::RowVector4d row = M.row(i) + (*p)(i)*M.row(2);
      const double n = row.norm();
      if (n > 0.0) A.row(rows++) = row / n;
    }
  }
  if (rows < 4) return std::nullopt;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A.topRows(rows), Eigen::ComputeFullV);
  const Eigen::Vector4d s = svd.matrixV().col(3);
  if (!s.allFinite() || s.norm() == 0.0) return std::nullopt;
  Eigen::Vector4d X = s / s.norm();
  // A weight at rounding level is a point at infinity (the SVD returns w ~ 1e-17, whose sign
  // would otherwise decide the side of a point 1e17 away).
  if (std::abs(X(3)) <= 16.0 * std::numeric_limits<double>::epsilon() * X.head<3>().norm()) {
    X(3) = 0.0;
  }
  if (inFront(problem.camera(side_camera), X) != inFront(problem.camera(side_camera), side_of)) {
    X = -X;
    // -X is the same projective point; for w != 0 inFront is sign-invariant, so the side
    // can only be changed at infinity (where -X is the opposite direction).
    if (X(3) != 0.0) return std::nullopt;
  }
  return X;
}

std::optional<Eigen::Vector4d> directionAtInfinity(const BalProblem& problem,
                                                   const std::vector<int>& observations) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const int k : observations) {
    const BalObservation& o = problem.observations[static_cast<std::size_t>(k)];
    const BalCamera camera(problem.camera(o.camera));
    const std::optional<Eigen::Vector2d> p = camera.undistort({o.x, o.y});
    if (!p) continue;
    // The ray of p = -P_xy / P_z in the camera is P ~ (p, -1); in the world, R^T P.
    sum += camera.rotation().transpose() * Eigen::Vector3d(p->x(), p->y(), -1.0).normalized();
  }
  const double n = sum.norm();
  if (!(n > 0.0) || !std::isfinite(n)) return std::nullopt;
  return Eigen::Vector4d((sum / n).x(), (sum / n).y(), (sum / n).z(), 0.0);
}

int retriangulatePoints(BalProblem* problem, const ceres::LossFunction* loss, bool at_infinity) {
  std::vector<std::vector<int>> observations_of(problem->points.size());
  for (int k = 0; k < problem->numObservations(); ++k) {
    observations_of[static_cast<std::size_t>(
                        problem->observations[static_cast<std::size_t>(k)].point)]
        .push_back(k);
  }
  int replaced = 0;
  std::vector<std::optional<Eigen::Vector4d>> candidates;
  for (std::size_t j = 0; j < problem->points.size(); ++j) {
    const std::vector<int>& obs = observations_of[j];
    if (obs.size() < 2) continue;
    const int anchor = problem->observations[static_cast<std::size_t>(obs.front())].camera;
    const Eigen::Vector4d start = problem->points[j];
    double best = pointCost(*problem, obs, start, loss);
    // The candidates: the linear triangulation; the point at infinity along the mean
    // observed ray (a far point whose triangulation the camera errors have thrown among the
    // cameras fits its rays far better there, and the solve brings it in from infinity);
    // the depth sweep along the first ray. (Not at infinity for a point model that cannot
    // hold w = 0: a Cartesian point there starts from a far stand-in it barely leaves.)
    candidates = {triangulateBal(*problem, obs, anchor, start)};
    if (at_infinity) candidates.push_back(directionAtInfinity(*problem, obs));
    depthSweep(*problem, obs, &candidates);
    for (const std::optional<Eigen::Vector4d>& X : candidates) {
      if (!X || turnsAnyBehind(*problem, obs, start, *X)) continue;
      const double cost = pointCost(*problem, obs, *X, loss);
      if (cost < best) {
        best = cost;
        problem->points[j] = *X;
      }
    }
    if (problem->points[j] != start) ++replaced;
  }
  return replaced;
}

}  // namespace quatfeat::bundle_adjustment
