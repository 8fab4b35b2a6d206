#include "bundle_adjustment/triangulate.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/SVD>

#include "quatfeat/bal_camera.hpp"
#include "quatfeat/ceres/bal_reprojection.hpp"
#include "quatfeat/cheirality.hpp"
#include "quatfeat/ceres/feature_quaternion_manifold.hpp"

namespace quatfeat::bundle_adjustment {
namespace {

// The depth sweep's exponents: depth = baseline 10^(i/4), i in [kSweepFirst, kSweepLast].
constexpr int kSweepFirst = -8;
constexpr int kSweepLast = 20;
// foldedPoints looks for the radial model's other preimages of a pixel up to this normalized
// radius (89.4 degrees off the optical axis): the generated scenes' folds lie at 3-30, the
// BAL samples' at about 1000.
constexpr double kFoldedRadius = 100.0;
// The pass puts no point nearer to the centre of one of its cameras than this fraction of
// the widest distance from its first camera to another (a tenth of the sweep's nearest
// depth; see outOfBounds).
constexpr double kNearestFraction = 0.01;

// The cameras of a problem with their rotations computed once: the pass evaluates every
// observation at some eighty positions of its point, and BalCamera computes R = Exp(omega)
// on every call.
class PosedCameras {
 public:
  explicit PosedCameras(const BalProblem& problem) : problem_(problem) {
    R_.reserve(static_cast<std::size_t>(problem.numCameras()));
    centres_.reserve(static_cast<std::size_t>(problem.numCameras()));
    for (int i = 0; i < problem.numCameras(); ++i) {
      R_.push_back(BalCamera(problem.camera(i)).rotation());
      centres_.push_back(BalCamera(problem.camera(i)).centre());
    }
  }
  const BalProblem& problem() const { return problem_; }
  const BalObservation& observation(int k) const {
    return problem_.observations[static_cast<std::size_t>(k)];
  }
  // P = R x + t w of camera i.
  Eigen::Vector3d cameraPoint(int i, const Eigen::Vector4d& X) const {
    return R_[static_cast<std::size_t>(i)] * X.head<3>() +
           X(3) * BalCamera(problem_.camera(i)).translation();
  }
  const Eigen::Matrix3d& rotation(int i) const { return R_[static_cast<std::size_t>(i)]; }
  const Eigen::Vector3d& centre(int i) const { return centres_[static_cast<std::size_t>(i)]; }
  // BalCamera::inFront of camera i, from its camera point P of X (weight w).
  static bool inFront(const Eigen::Vector3d& P, double w) {
    Eigen::Vector4d X_C;
    X_C << P, w;
    return sideOf(X_C, -1) == Side::kInFront;
  }
  bool inFront(int i, const Eigen::Vector4d& X) const { return inFront(cameraPoint(i, X), X(3)); }

 private:
  const BalProblem& problem_;
  std::vector<Eigen::Matrix3d> R_;
  std::vector<Eigen::Vector3d> centres_;
};

// Which of a point's observations (the same order) have X in front of their camera, into
// *front (a buffer the caller keeps).
void sidesOf(const PosedCameras& cameras, const std::vector<int>& observations,
             const Eigen::Vector4d& X, std::vector<char>* front) {
  front->resize(observations.size());
  for (std::size_t n = 0; n < observations.size(); ++n) {
    (*front)[n] = cameras.inFront(cameras.observation(observations[n]).camera, X) ? 1 : 0;
  }
}

// The distance below which the pass keeps one point (its `observations`) from the centre of
// each of its cameras: kNearestFraction times the widest distance from the first camera's
// centre to another's (0 when they coincide).
double nearestAllowed(const PosedCameras& cameras, const std::vector<int>& observations) {
  const Eigen::Vector3d& c = cameras.centre(cameras.observation(observations.front()).camera);
  double widest = 0.0;
  for (const int k : observations) {
    widest = std::max(widest, (cameras.centre(cameras.observation(k).camera) - c).norm());
  }
  return std::isfinite(widest) ? kNearestFraction * widest : 0.0;
}

// Where the pass may not put a point: behind (or on the principal plane of) a camera among
// `observations` that had it in front (`front`, from sidesOf at the position it would move
// from), or nearer than `nearest` to the centre of one of those cameras (a finite X). A point
// on a camera's centre, along its ray, fits that camera's observation exactly whatever it is,
// an outlier's too; the refinement can slide a point there (on a generated problem of 1.0e6
// observations it put 59 within 1e-4 m of a camera, the nearest 3.8e-8 m), and the solve's
// Jacobian of that observation, about f |P| / P_z^2, is then large enough (1e9-1e10 against
// 1e4 typically) that Ceres' Jacobi scaling freezes the camera's pose.
bool outOfBounds(const PosedCameras& cameras, const std::vector<int>& observations,
                 const std::vector<char>& front, double nearest, const Eigen::Vector4d& X) {
  const bool finite = X(3) != 0.0;
  const Eigen::Vector3d p = finite ? Eigen::Vector3d(X.head<3>() / X(3)) : Eigen::Vector3d::Zero();
  for (std::size_t n = 0; n < observations.size(); ++n) {
    const int camera = cameras.observation(observations[n]).camera;
    if (front[n] != 0 && !cameras.inFront(camera, X)) return true;
    if (finite && (p - cameras.centre(camera)).norm() < nearest) return true;
  }
  return false;
}

// How a position of one point ranks in the structure-first pass: first by the number of its
// observations that have it behind their camera (fewer is better: a camera cannot see a
// point behind it; always 0 when the pass does not bring points in front), then by cost.
struct Score {
  int behind = 0;
  double cost = std::numeric_limits<double>::infinity();
  bool operator<(const Score& o) const {
    return behind != o.behind ? behind < o.behind : cost < o.cost;
  }
  bool operator<=(const Score& o) const { return !(o < *this); }
};

// a ranks above b by more than rounding (the pass and its callers evaluate the cost with
// differently rounded projections: a point at its exact optimum stays where it is).
bool clearlyBetter(const Score& a, const Score& b) {
  if (a.behind != b.behind) return a.behind < b.behind;
  return a.cost < b.cost - (1e-12 * b.cost + 1e-20);
}

// The score of X for one point: cost 0.5 sum rho(|r|^2) over its observations (+infinity
// when one cannot be projected) and, when `count_behind`, how many have it behind.
Score scoreOf(const PosedCameras& cameras, const std::vector<int>& observations,
              const Eigen::Vector4d& X, const ceres::LossFunction* loss, bool count_behind) {
  Score s;
  s.cost = 0.0;
  for (const int k : observations) {
    const BalObservation& o = cameras.observation(k);
    const Eigen::Vector3d P = cameras.cameraPoint(o.camera, X);
    if (count_behind && !PosedCameras::inFront(P, X(3))) ++s.behind;
    Eigen::Vector2d u;
    if (!cameras.problem().tangentialOf(o.camera).project(
            BalCamera(cameras.problem().camera(o.camera)), P, &u)) {
      s.cost = std::numeric_limits<double>::infinity();
      continue;
    }
    const double e2 = o.residual(u).squaredNorm();
    double rho[3] = {e2, 1.0, 0.0};
    if (loss != nullptr) loss->Evaluate(e2, rho);
    s.cost += 0.5 * rho[0];
  }
  return s;
}

// 0.5 sum rho(|r|^2) of one point over the given observations, with X in place of its
// position; +infinity when an observation cannot be projected.
double pointCost(const PosedCameras& cameras, const std::vector<int>& observations,
                 const Eigen::Vector4d& X, const ceres::LossFunction* loss) {
  return scoreOf(cameras, observations, X, loss, false).cost;
}

// The unit world rays the camera of observation k (rotation R) maps to its pixel (normalized
// image point p: P ~ (p, -1) in the camera, R^T P in the world), into *rays: first that of
// the undistorted point (none when it does not undistort), then those of foldedPoints
// (`folded`, a buffer; null: the undistorted ray only).
void observedRays(const BalProblem& problem, const Eigen::Matrix3d& R, int k,
                  std::vector<Eigen::Vector3d>* rays, std::vector<Eigen::Vector2d>* folded) {
  rays->clear();
  const BalObservation& o = problem.observations[static_cast<std::size_t>(k)];
  const std::optional<Eigen::Vector2d> p =
      problem.tangentialOf(o.camera).undistort(BalCamera(problem.camera(o.camera)), {o.x, o.y});
  if (!p) return;
  const Eigen::Matrix3d Rt = R.transpose();
  rays->push_back(Rt * Eigen::Vector3d(p->x(), p->y(), -1.0).normalized());
  if (folded == nullptr) return;
  foldedPoints(problem, k, folded);
  for (const Eigen::Vector2d& q : *folded) {
    rays->push_back(Rt * Eigen::Vector3d(q.x(), q.y(), -1.0).normalized());
  }
}

// Candidates along `ray` (a unit world ray of observation `along`, an index into
// `observations`) from its camera's centre: depths from 0.01 to 1e5 times the widest
// baseline from that camera to the other observing cameras, four per decade (a far point's
// DLT can land at any depth along its nearly parallel rays; a point seen near the principal
// plane of another camera can have a basin a few centimetres in front of this one; one of
// these is near its basin).
void depthSweep(const PosedCameras& cameras, const std::vector<int>& observations,
                std::size_t along, const Eigen::Vector3d& ray,
                std::vector<std::optional<Eigen::Vector4d>>* candidates) {
  const Eigen::Vector3d& c = cameras.centre(cameras.observation(observations[along]).camera);
  double baseline = 0.0;
  for (const int k : observations) {
    baseline = std::max(baseline, (cameras.centre(cameras.observation(k).camera) - c).norm());
  }
  if (!(baseline > 0.0) || !std::isfinite(baseline)) return;
  for (int i = kSweepFirst; i <= kSweepLast; ++i) {
    const Eigen::Vector3d X = c + baseline * std::pow(10.0, 0.25 * i) * ray;
    candidates->push_back(Eigen::Vector4d(X.x(), X.y(), X.z(), 1.0));
  }
}

// Refinement of one candidate: at most this many Levenberg-Marquardt steps, stopped earlier
// when a step lowers the cost by less than kRefineTolerance (relative).
constexpr int kRefineIterations = 20;
constexpr double kRefineTolerance = 1e-10;
// How many basins of one point (its cheapest) are refined.
constexpr std::size_t kRefinedBasins = 3;
// How many observations of one point have their ray swept.
constexpr std::size_t kSweptRays = 3;

// Levenberg-Marquardt on one point with its cameras held, in the feature-quaternion chart
// (X <- Exp(delta) (x) X, the project's boxplus; X taken to unit norm first): the Gauss-Newton
// system of the residuals weighted by the loss's rho'(|r|^2) (iteratively reweighted),
// damped by lambda diag. A step is taken only when it lowers pointCost (with the loss) and
// turns no camera behind that has the point in front at `from` (the pass's rule); otherwise
// lambda grows. Returns the cost at *X, which is never above `cost` (the cost at *X on entry).
// `front` is a buffer for the sides at `from`.
double refinePoint(const PosedCameras& cameras, const std::vector<int>& observations,
                   const Eigen::Vector4d& from, const ceres::LossFunction* loss, double nearest,
                   Eigen::Vector4d* X, double cost, std::vector<char>* front_buffer) {
  const FeatureQuaternionManifold chart;
  sidesOf(cameras, observations, from, front_buffer);
  const std::vector<char>& front = *front_buffer;
  Eigen::Vector4d x = X->normalized();
  double lambda = 1e-4;
  for (int it = 0; it < kRefineIterations; ++it) {
    Eigen::Matrix<double, 4, 3, Eigen::RowMajor> F;
    chart.PlusJacobian(x.data(), F.data());
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (const int k : observations) {
      const BalObservation& o = cameras.observation(k);
      const BalCamera camera(cameras.problem().camera(o.camera));
      Eigen::Vector2d u;
      Eigen::Matrix<double, 2, 3> du_dP;
      if (!cameras.problem().tangentialOf(o.camera).project(
              camera, cameras.cameraPoint(o.camera, x), &u, &du_dP)) {
        *X = x;  // where the last accepted step left it (its cost is `cost`)
        return cost;
      }
      const Eigen::Vector2d r = o.residual(u);
      // d r / d X = diag(1, y_scale) (du/dP) [R t], then through the chart:
      // d r / d delta = (d r / d X) F.
      du_dP.row(1) *= o.y_scale;
      Eigen::Matrix<double, 2, 4> J_X;
      J_X << du_dP * cameras.rotation(o.camera), du_dP * camera.translation();
      double rho[3] = {r.squaredNorm(), 1.0, 0.0};
      if (loss != nullptr) loss->Evaluate(rho[0], rho);
      const Eigen::Matrix<double, 2, 3> J = J_X * F;
      H.noalias() += rho[1] * J.transpose() * J;
      g.noalias() += rho[1] * J.transpose() * r;
    }
    bool stepped = false;
    while (!stepped && lambda < 1e12) {
      // Damping lambda D, D the diagonal of H bounded below (a direction the observations
      // barely see, as the depth of a far point, is damped too).
      Eigen::Matrix3d A = H;
      A.diagonal() += lambda * H.diagonal().cwiseMax(1e-9 * H.trace());
      Eigen::Vector3d delta = A.ldlt().solve(-g);
      Eigen::Vector4d trial;
      bool feasible = delta.allFinite() && chart.Plus(x.data(), delta.data(), trial.data()) &&
                      !outOfBounds(cameras, observations, front, nearest, trial);
      if (!feasible && x(3) == 0.0) {
        // A point at infinity whose step would pass through it (to the far side of its
        // cameras) is held there, as the solve's active set holds it: the step solves the
        // same damped system within the plane at infinity. Exp(d) (x) [v; 0] has weight
        // -sin|d| (d/|d|) . v (docs/math.md section 2), so the steps d orthogonal to v are
        // exactly those that keep w = 0.
        const Eigen::Vector3d n = x.head<3>().normalized();
        const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - n * n.transpose();
        delta = (P * A * P + n * n.transpose()).ldlt().solve(-(P * g));
        feasible = delta.allFinite() && chart.Plus(x.data(), delta.data(), trial.data());
        if (feasible) {
          trial(3) = 0.0;
          trial.normalize();
          feasible = !outOfBounds(cameras, observations, front, nearest, trial);
        }
      }
      if (!feasible) {
        lambda *= 10.0;
        continue;
      }
      const double trial_cost = pointCost(cameras, observations, trial, loss);
      if (!(trial_cost < cost)) {
        lambda *= 10.0;
        continue;
      }
      const bool converged = cost - trial_cost <= kRefineTolerance * cost;
      x = trial;
      cost = trial_cost;
      lambda = std::max(lambda / 10.0, 1e-8);
      stepped = true;
      if (converged) {
        *X = x;
        return cost;
      }
    }
    if (!stepped) break;
  }
  *X = x;
  return cost;
}

// Refines the basin at *X (score *score) by refinePoint and, when the cost drove it outward
// to a finite but huge depth (w of 1e-10 and less), puts it at infinity in its direction if
// that ranks as well (the solve's boundary handling sees w = 0, not w = 1e-10). No position
// it takes is behind a camera that has the point in front at the start (`start_front`).
// `front` is refinePoint's buffer.
void refineBasin(const PosedCameras& cameras, const std::vector<int>& observations,
                 const std::vector<char>& start_front, const ceres::LossFunction* loss,
                 bool bring_in_front, double nearest, Eigen::Vector4d* X, Score* score,
                 std::vector<char>* front) {
  const Eigen::Vector4d from = *X;
  refinePoint(cameras, observations, from, loss, nearest, X, score->cost, front);
  *score = scoreOf(cameras, observations, *X, loss, bring_in_front);
  if ((*X)(3) == 0.0) return;
  const Eigen::Vector3d d = ((*X)(3) < 0.0 ? -1.0 : 1.0) * X->head<3>().normalized();
  const Eigen::Vector4d far(d.x(), d.y(), d.z(), 0.0);
  if (!d.allFinite() || outOfBounds(cameras, observations, start_front, nearest, far)) return;
  const Score far_score = scoreOf(cameras, observations, far, loss, bring_in_front);
  if (far_score <= *score) {
    *X = far;
    *score = far_score;
  }
}

// Runs body(j, observations of j, scratch) for every point j with two or more observations,
// `threads` workers taking the next point until none is left (every point is its own
// problem: it reads the cameras and writes only its own position), each with its own
// Scratch. Returns the number of calls that returned true.
template <typename Scratch, typename Body>
int forEachTrack(const BalProblem& problem, int threads, Body body) {
  std::vector<std::vector<int>> observations_of(problem.points.size());
  for (int k = 0; k < problem.numObservations(); ++k) {
    observations_of[static_cast<std::size_t>(
                        problem.observations[static_cast<std::size_t>(k)].point)]
        .push_back(k);
  }
  std::atomic<std::size_t> next{0};
  std::atomic<int> count{0};
  const auto worker = [&] {
    Scratch scratch;
    int here = 0;
    for (std::size_t j = next++; j < problem.points.size(); j = next++) {
      if (observations_of[j].size() >= 2 && body(j, observations_of[j], scratch)) ++here;
    }
    count += here;
  };
  std::vector<std::thread> pool;
  for (int i = 1; i < threads; ++i) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  return count;
}

// A position worth refining, with its score; `own` for the point's start and its linear
// triangulation, which are always refined.
struct Basin {
  Score score;
  Eigen::Vector4d X;
  bool own = false;
};

// The sides of one point's observations: at its start, and refinePoint's buffer.
struct Sides {
  std::vector<char> start;
  std::vector<char> front;
};

// The structure-first pass's per-worker buffers.
struct PassScratch {
  std::vector<std::optional<Eigen::Vector4d>> candidates;
  std::vector<Score> scores;
  std::vector<std::size_t> sweep_ends;
  std::vector<Basin> basins;
  Sides sides;
  std::vector<std::vector<Eigen::Vector3d>> rays;  // observedRays of each observation
  std::vector<Eigen::Vector2d> folded;
};

}  // namespace

std::optional<Eigen::Vector2d> undistortBal(const double* camera, double u_x, double u_y) {
  return BalCamera(camera).undistort(Eigen::Vector2d(u_x, u_y));
}

void foldedPoints(const BalProblem& problem, int k, std::vector<Eigen::Vector2d>* out) {
  out->clear();
  const BalObservation& o = problem.observations[static_cast<std::size_t>(k)];
  if (!problem.tangentialOf(o.camera).none()) return;
  const BalCamera camera(problem.camera(o.camera));
  const double f = camera.focal();
  const double a = camera.k1();
  const double b = camera.k2();
  const Eigen::Vector2d pd = Eigen::Vector2d(o.x, o.y) / f;
  const double rd = pd.norm();
  if (!(f > 0.0) || !(rd > 0.0) || !std::isfinite(rd) || (a == 0.0 && b == 0.0)) return;
  const auto g = [&](double r) { return r * (1.0 + r * r * (a + b * r * r)); };
  // The ends of the monotone pieces within [0, kFoldedRadius]: 0, the positive roots of
  // 5 b s^2 + 3 a s + 1 (s = r^2) below it, kFoldedRadius.
  std::array<double, 2> s_roots{};
  int s_count = 0;
  if (b == 0.0) {
    if (a < 0.0) s_roots[s_count++] = -1.0 / (3.0 * a);
  } else {
    const double disc = 9.0 * a * a - 20.0 * b;
    if (disc >= 0.0) {
      for (const double sign : {-1.0, 1.0}) {
        const double root = (-3.0 * a + sign * std::sqrt(disc)) / (10.0 * b);
        if (root > 0.0) s_roots[static_cast<std::size_t>(s_count++)] = root;
      }
    }
  }
  if (s_count == 2 && s_roots[1] < s_roots[0]) std::swap(s_roots[0], s_roots[1]);
  std::array<double, 4> ends{};
  std::size_t count = 1;  // ends[0] = 0
  for (int i = 0; i < s_count; ++i) {
    const double r = std::sqrt(s_roots[static_cast<std::size_t>(i)]);
    if (r < kFoldedRadius) ends[count++] = r;
  }
  ends[count++] = kFoldedRadius;
  for (std::size_t piece = 0; piece + 1 < count; ++piece) {
    for (const double target : {rd, -rd}) {
      if (piece == 0 && target > 0.0) continue;  // the undistorted point's root
      double lo = ends[piece];
      double hi = ends[piece + 1];
      double g_lo = g(lo) - target;
      if (!(g_lo * (g(hi) - target) < 0.0)) continue;
      for (int it = 0; it < 100 && hi - lo > 1e-14 * hi; ++it) {
        const double mid = 0.5 * (lo + hi);
        const double g_mid = g(mid) - target;
        if ((g_mid < 0.0) == (g_lo < 0.0)) {
          lo = mid;
          g_lo = g_mid;
        } else {
          hi = mid;
        }
      }
      // |p| = r, along u where d(r) > 0 (target +rd) and against it where d(r) < 0.
      const double r = 0.5 * (lo + hi);
      out->push_back(pd * ((target > 0.0 ? r : -r) / rd));
    }
  }
}

std::optional<Eigen::Vector4d> triangulateBal(const BalProblem& problem,
                                              const std::vector<int>& observations, int side_camera,
                                              const Eigen::Vector4d& side_of) {
  Eigen::Matrix<double, Eigen::Dynamic, 4> A(2 * observations.size(), 4);
  int rows = 0;
  for (const int k : observations) {
    const BalObservation& o = problem.observations[static_cast<std::size_t>(k)];
    const double* camera = problem.camera(o.camera);
    const std::optional<Eigen::Vector2d> p =
        problem.tangentialOf(o.camera).undistort(BalCamera(camera), {o.x, o.y});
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
  std::vector<Eigen::Vector3d> rays;
  for (const int k : observations) {
    const int camera = problem.observations[static_cast<std::size_t>(k)].camera;
    observedRays(problem, BalCamera(problem.camera(camera)).rotation(), k, &rays, nullptr);
    if (!rays.empty()) sum += rays.front();
  }
  const double n = sum.norm();
  if (!(n > 0.0) || !std::isfinite(n)) return std::nullopt;
  return Eigen::Vector4d((sum / n).x(), (sum / n).y(), (sum / n).z(), 0.0);
}

int retriangulatePoints(BalProblem* problem, const ceres::LossFunction* loss, bool at_infinity,
                        bool bring_in_front, int threads) {
  const PosedCameras cameras(*problem);
  return forEachTrack<PassScratch>(
      *problem, threads, [&](std::size_t j, const std::vector<int>& obs, PassScratch& scratch) {
        auto& [candidates, scores, sweep_ends, basins, sides, rays, folded] = scratch;
        const int anchor = problem->observations[static_cast<std::size_t>(obs.front())].camera;
        const Eigen::Vector4d start = problem->points[j];
        const Score start_score = scoreOf(cameras, obs, start, loss, bring_in_front);
        sidesOf(cameras, obs, start, &sides.start);
        const std::vector<char>& start_front = sides.start;
        const double nearest = nearestAllowed(cameras, obs);
        // The candidates: the linear triangulation; the point at infinity along the mean
        // observed ray (a far point whose triangulation the camera errors have thrown among the
        // cameras fits its rays far better there, and the solve brings it in from infinity);
        // the point at infinity along each observed ray (with an outlier among the rays, the
        // robust cost on the plane at infinity has a sharp minimum near each direction that
        // fits one ray exactly, and the mean ray may lie in the basin of the worse one: scene
        // 671, point 232, two minima 1.1 deg apart) and along each folded ray (foldedPoints:
        // 675, point 387, best near camera 17's); the depth sweeps below. (Not at infinity for
        // a point model that cannot hold w = 0: a Cartesian point there starts from a far
        // stand-in it barely leaves.)
        rays.resize(obs.size());
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        for (std::size_t n = 0; n < obs.size(); ++n) {
          observedRays(*problem, cameras.rotation(cameras.observation(obs[n]).camera), obs[n],
                       &rays[n], &folded);
          if (!rays[n].empty()) mean += rays[n].front();
        }
        candidates = {triangulateBal(*problem, obs, anchor, start)};
        if (at_infinity) {
          // directionAtInfinity, from the rays at hand.
          const double norm = mean.norm();
          if (norm > 0.0 && std::isfinite(norm)) {
            mean /= norm;
            candidates.push_back(Eigen::Vector4d(mean.x(), mean.y(), mean.z(), 0.0));
          }
          for (const std::vector<Eigen::Vector3d>& of_one : rays) {
            for (const Eigen::Vector3d& d : of_one) {
              candidates.push_back(Eigen::Vector4d(d.x(), d.y(), d.z(), 0.0));
            }
          }
        }
        // Sweeps along the (undistorted) rays of up to kSweptRays observations spread over
        // the track (a point near the principal plane of one camera may have its basin off
        // the first ray), and along every folded ray of every observation.
        sweep_ends.clear();
        const std::size_t sweep_begin = candidates.size();
        const std::size_t swept = std::min(obs.size(), kSweptRays);
        for (std::size_t r = 0; r < swept; ++r) {
          const std::size_t n = swept > 1 ? r * (obs.size() - 1) / (swept - 1) : 0;
          if (rays[n].empty()) continue;
          depthSweep(cameras, obs, n, rays[n].front(), &candidates);
          sweep_ends.push_back(candidates.size());
        }
        for (std::size_t n = 0; n < obs.size(); ++n) {
          for (std::size_t f = 1; f < rays[n].size(); ++f) {
            depthSweep(cameras, obs, n, rays[n][f], &candidates);
            sweep_ends.push_back(candidates.size());
          }
        }
        scores.assign(candidates.size(), Score{});
        for (std::size_t i = 0; i < candidates.size(); ++i) {
          const std::optional<Eigen::Vector4d>& X = candidates[i];
          if (X && !outOfBounds(cameras, obs, start_front, nearest, *X)) {
            scores[i] = scoreOf(cameras, obs, *X, loss, bring_in_front);
          }
        }
        // The basins worth refining: the start, the triangulation, infinity, and each depth of
        // the sweep that ranks above its neighbours (one per valley along the ray).
        basins.clear();
        if (std::isfinite(start_score.cost)) basins.push_back({start_score, start, true});
        for (std::size_t i = 0; i < candidates.size(); ++i) {
          if (!std::isfinite(scores[i].cost)) continue;
          const bool first = i == sweep_begin ||
                             std::find(sweep_ends.begin(), sweep_ends.end(), i) != sweep_ends.end();
          const bool last =
              std::find(sweep_ends.begin(), sweep_ends.end(), i + 1) != sweep_ends.end();
          const bool valley = i < sweep_begin || ((first || scores[i] <= scores[i - 1]) &&
                                                  (last || scores[i] <= scores[i + 1]));
          // A candidate at the start or at the triangulation (as the generator's starts are)
          // is that basin again.
          const Eigen::Vector4d& X = *candidates[i];
          const bool again = X == start || (i > 0 && candidates[0] && X == *candidates[0]);
          if (valley && !again) basins.push_back({scores[i], X, i == 0});
        }
        const auto by_score = [](const Basin& a, const Basin& b) { return a.score < b.score; };
        std::sort(basins.begin(), basins.end(), by_score);
        // Points that may not reach infinity (Cartesian) keep the best candidate as it is; the
        // others refine the kRefinedBasins best basins (no step turning a camera behind that
        // has the basin's point in front) and keep the best result.
        Score best = start_score;
        Eigen::Vector4d chosen = start;
        std::size_t refined_others = 0;
        for (const Basin& basin : basins) {
          Eigen::Vector4d X = basin.X;
          Score score = basin.score;
          if (at_infinity && (basin.own || refined_others++ < kRefinedBasins)) {
            refineBasin(cameras, obs, start_front, loss, bring_in_front, nearest, &X, &score,
                        &sides.front);
          }
          if (clearlyBetter(score, best)) {
            best = score;
            chosen = X;
          }
        }
        problem->points[j] = chosen;
        return chosen != start;
      });
}

double polishPoints(BalProblem* problem, const ceres::LossFunction* loss, bool bring_in_front,
                    int threads, int* moved) {
  const PosedCameras cameras(*problem);
  std::vector<double> gain(problem->points.size(), 0.0);
  const int n = forEachTrack<Sides>(
      *problem, threads, [&](std::size_t j, const std::vector<int>& obs, Sides& sides) {
        const Eigen::Vector4d start = problem->points[j];
        const Score start_score = scoreOf(cameras, obs, start, loss, bring_in_front);
        if (!std::isfinite(start_score.cost)) return false;
        Eigen::Vector4d X = start;
        Score score = start_score;
        sidesOf(cameras, obs, start, &sides.start);
        refineBasin(cameras, obs, sides.start, loss, bring_in_front, nearestAllowed(cameras, obs),
                    &X, &score, &sides.front);
        if (!clearlyBetter(score, start_score)) return false;
        problem->points[j] = X;
        gain[j] = start_score.cost - score.cost;
        return true;
      });
  if (moved != nullptr) *moved = n;
  double total = 0.0;
  for (const double g : gain) total += g;
  return total;
}

}  // namespace quatfeat::bundle_adjustment
