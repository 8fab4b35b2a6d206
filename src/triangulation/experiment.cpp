#include "triangulation/experiment.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <ctime>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <thread>

#include "common/progress.hpp"
#include "quatfeat/feature_quaternion.hpp"
#include "quatfeat/parameterizations.hpp"
#include "triangulation/lm.hpp"
#include "common/rng.hpp"
#include "triangulation/sphere_point.hpp"

namespace quatfeat::triangulation {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// What a trial needs that does not depend on the parameterization.
struct TrialSetup {
  Eigen::Vector3d p_true;            // the feature in W = camera 1
  std::array<View, 2> views;         // cameras with this trial's noisy measurements (eq. 37)
  Eigen::Vector3d p_init;            // init_factor * d along camera 1's measured ray
  InverseDepthPoint<double> q_true;  // reference coordinates of the convergence test
  Eigen::Matrix3d info_true;         // Fisher information of q at the truth
  double threshold;                  // chi2inv(converge_probability, 3)
};

template <typename P>
P fromPoint(const Eigen::Vector3d& p) {
  return P::FromPoint(p);
}

// The convergence statistic of TrialRecord::truth_mahalanobis2 for a homogeneous point.
double truthMahalanobis2(const Eigen::Vector4d& X, const TrialSetup& s) {
  InverseDepthPoint<double> q;
  if (!InverseDepthPoint<double>::FromHomogeneous(X, &q)) return kInf;
  const Eigen::Vector3d e = q.coeffs() - s.q_true.coeffs();
  const double m2 = e.dot(s.info_true * e);
  return std::isfinite(m2) ? m2 : kInf;
}

template <typename P>
Eigen::Vector3d nativeErrorOf(const P& truth, const P& estimate) {
  using quatfeat::nativeError;
  return nativeError(truth, estimate).template cast<double>();
}

// NEES of the Cartesian point error under the linearly transformed covariance (see
// TrialRecord::nees_cartesian). Domain: X_w != 0.
template <typename P>
double cartesianNees(const P& estimate, const Eigen::Matrix3d& P_native, const TrialSetup& s) {
  const Eigen::Vector4d X = estimate.homogeneous().template cast<double>();
  Eigen::Matrix<double, 3, 4> J_p_X;
  J_p_X.leftCols<3>() = Eigen::Matrix3d::Identity() / X(3);
  J_p_X.col(3) = -X.head<3>() / (X(3) * X(3));
  const Eigen::Matrix3d J = J_p_X * estimate.homogeneousJacobian().template cast<double>();
  const Eigen::Matrix3d P_cart = J * P_native * J.transpose();
  const Eigen::Vector3d e = X.head<3>() / X(3) - s.p_true;
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(P_cart);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0.0)) return kNaN;
  const double nees = e.dot(ldlt.solve(e));
  return std::isfinite(nees) ? nees : kNaN;
}

template <typename P>
TrialRecord runTrial(long trial, const TrialSetup& s, const LmOptions& options, double sigma) {
  TrialRecord rec;
  rec.trial = trial;
  const P x0 = fromPoint<P>(s.p_init);
  // The last iteration (0 = the initial guess) at which the estimate was NOT converged.
  int last_unconverged = truthMahalanobis2(x0.homogeneous(), s) > s.threshold ? 0 : -1;
  const LmResult<P> lm = solveLevenbergMarquardt(x0, s.views, options, [&](int k, const P& x) {
    if (truthMahalanobis2(x.homogeneous(), s) > s.threshold) last_unconverged = k;
  });
  rec.ok = lm.ok;
  const Eigen::Vector4d X = lm.estimate.homogeneous().template cast<double>();
  rec.truth_mahalanobis2 = truthMahalanobis2(X, s);
  rec.converged = lm.ok && rec.truth_mahalanobis2 <= s.threshold;
  rec.iterations_to_converge = rec.converged ? last_unconverged + 1 : -1;
  rec.rel_depth_error = X(3) != 0.0 ? std::abs(X(2) / X(3) - s.p_true.z()) / s.p_true.z() : kInf;
  rec.native_error = nativeErrorOf(fromPoint<P>(s.p_true), lm.estimate);
  if (lm.ok) {
    rec.nees = rec.native_error.dot(lm.final.JtJ * rec.native_error) / (sigma * sigma);
    rec.covariance_valid = covarianceFromInformation(lm.final.JtJ, sigma, &rec.covariance);
    if (rec.covariance_valid && X(3) != 0.0)
      rec.nees_cartesian = cartesianNees(lm.estimate, rec.covariance, s);
  }
  return rec;
}

TrialRecord runTrialFor(Parameterization p, long trial, const TrialSetup& s, const LmOptions& o,
                        double sigma) {
  switch (p) {
    case Parameterization::kCartesian:
      return runTrial<CartesianPoint<double>>(trial, s, o, sigma);
    case Parameterization::kInverseDepth:
      return runTrial<InverseDepthPoint<double>>(trial, s, o, sigma);
    case Parameterization::kQuaternion:
      return runTrial<FeatureQuaternion<double>>(trial, s, o, sigma);
    case Parameterization::kSphere:
#ifdef QUATFEAT_TRIANGULATION_HAVE_SPHERE
      return runTrial<SpherePoint>(trial, s, o, sigma);
#else
      break;
#endif
  }
  throw std::invalid_argument(
      "quatfeat::triangulation: parameterization not available in this build");
}

TrialSetup makeSetup(const Test1Config& c, std::size_t depth_index, long trial, double threshold) {
  const double d = c.depths[depth_index];
  TrialSetup s;
  s.p_true = Eigen::Vector3d(c.feature_x * c.baseline, c.feature_y * c.baseline, d);
  s.views[0].p_W_C.setZero();
  s.views[1].p_W_C = Eigen::Vector3d(c.baseline, 0.0, 0.0);
  random::RandomStream rng(c.seed, depth_index, static_cast<std::uint64_t>(trial));
  for (View& v : s.views) {
    // eq. 37: cameras aligned with W, y = (p_f,xy - p_C,xy) / (p_f,z - p_C,z) + eta.
    const Eigen::Vector3d r = s.p_true - v.p_W_C;
    const double n0 = rng.normal();
    const double n1 = rng.normal();
    v.y = Eigen::Vector2d(r.x() / r.z() + c.noise * n0, r.y() / r.z() + c.noise * n1);
  }
  const double d0 = c.init_factor * d;
  s.p_init = Eigen::Vector3d(s.views[0].y.x() * d0, s.views[0].y.y() * d0, d0);
  s.q_true = InverseDepthPoint<double>::FromPoint(s.p_true);
  s.info_true = linearize(s.q_true, s.views).JtJ / (c.noise * c.noise);
  s.threshold = threshold;
  return s;
}

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m), v.end());
  const double hi = v[m];
  if (v.size() % 2 == 1) return hi;
  const double lo = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m));
  return 0.5 * (lo + hi);
}

void summarize(CellResult* cell, double confidence) {
  const auto& recs = cell->records;
  cell->trials = static_cast<long>(recs.size());
  Eigen::Vector3d sq = Eigen::Vector3d::Zero();
  double nees_sum = 0.0;
  double nees_conv_sum = 0.0;
  double nees_cart_sum = 0.0;
  std::vector<double> rel, iters;
  rel.reserve(recs.size());
  for (const TrialRecord& r : recs) {
    if (!r.ok) ++cell->failed;
    if (r.converged) {
      ++cell->converged;
      iters.push_back(r.iterations_to_converge);
      nees_conv_sum += r.nees;
    }
    if (std::isfinite(r.nees)) {
      nees_sum += r.nees;
      ++cell->anees_trials;
    }
    if (std::isfinite(r.nees_cartesian)) {
      nees_cart_sum += r.nees_cartesian;
      ++cell->anees_cartesian_trials;
    }
    sq += r.native_error.cwiseAbs2();
    rel.push_back(r.rel_depth_error);
  }
  const double n = static_cast<double>(cell->trials);
  cell->converged_fraction = cell->converged / n;
  cell->rms_native_error = (sq / n).cwiseSqrt();
  cell->median_rel_depth_error = median(rel);
  cell->median_iterations = median(iters);
  if (cell->converged > 0) cell->anees_converged = nees_conv_sum / cell->converged;
  cell->anees_band = cell->anees_cartesian_band = AneesBand{kNaN, kNaN};  // no trials: no band
  if (cell->anees_trials > 0) {
    cell->anees = nees_sum / cell->anees_trials;
    cell->anees_band = aneesBand(3.0, cell->anees_trials, confidence);
    cell->anees_inside = cell->anees_band.contains(cell->anees);
  }
  if (cell->anees_cartesian_trials > 0) {
    cell->anees_cartesian = nees_cart_sum / cell->anees_cartesian_trials;
    cell->anees_cartesian_band = aneesBand(3.0, cell->anees_cartesian_trials, confidence);
    cell->anees_cartesian_inside = cell->anees_cartesian_band.contains(cell->anees_cartesian);
  }
}

}  // namespace

const char* parameterizationName(Parameterization p) {
  switch (p) {
    case Parameterization::kCartesian:
      return CartesianPoint<double>::name();
    case Parameterization::kInverseDepth:
      return InverseDepthPoint<double>::name();
    case Parameterization::kQuaternion:
      return FeatureQuaternion<double>::name();
    case Parameterization::kSphere:
      return "sphere";
  }
  return "unknown";
}

bool sphereAvailable() {
#ifdef QUATFEAT_TRIANGULATION_HAVE_SPHERE
  return true;
#else
  return false;
#endif
}

std::vector<Parameterization> availableParameterizations() {
  std::vector<Parameterization> all{Parameterization::kCartesian, Parameterization::kInverseDepth,
                                    Parameterization::kQuaternion};
  if (sphereAvailable()) all.push_back(Parameterization::kSphere);
  return all;
}

bool parseParameterization(const std::string& name, Parameterization* p) {
  for (Parameterization q : availableParameterizations()) {
    if (name == parameterizationName(q)) {
      *p = q;
      return true;
    }
  }
  return false;
}

void validate(const Test1Config& c) {
  auto require = [](bool ok, const char* what) {
    if (!ok)
      throw std::invalid_argument(std::string("quatfeat::triangulation::Test1Config: ") + what);
  };
  require(std::isfinite(c.baseline) && c.baseline > 0, "baseline must be finite and > 0");
  require(!c.depths.empty(), "need at least one depth");
  for (double d : c.depths) require(std::isfinite(d) && d > 0, "depths must be finite and > 0");
  require(std::isfinite(c.noise) && c.noise > 0, "noise must be finite and > 0");
  require(c.trials >= 1, "trials must be >= 1");
  require(std::isfinite(c.lambda) && c.lambda >= 0, "lambda must be finite and >= 0");
  require(c.iterations >= 1, "iterations must be >= 1");
  require(std::isfinite(c.init_factor) && c.init_factor > 0, "init_factor must be finite and > 0");
  require(c.threads >= 1, "threads must be >= 1");
  require(std::isfinite(c.feature_x) && std::isfinite(c.feature_y),
          "feature position must be finite");
  require(c.converge_probability > 0 && c.converge_probability < 1,
          "converge_probability must be in (0, 1)");
  require(c.confidence > 0 && c.confidence < 1, "confidence must be in (0, 1)");
  require(!c.parameterizations.empty(), "need at least one parameterization");
  for (Parameterization p : c.parameterizations) {
    require(p != Parameterization::kSphere || sphereAvailable(), "sphere needs a build with Ceres");
  }
}

Test1Result runTest1(const Test1Config& config) {
  validate(config);
  Test1Result result;
  result.config = config;
  result.converge_threshold = chiSquareQuantile(config.converge_probability, 3.0);
  const LmOptions options{config.lambda, config.iterations};
  const std::size_t n_trials = static_cast<std::size_t>(config.trials);
  const int threads = static_cast<int>(std::min<long>(config.threads, config.trials));
  apps::Progress progress("triangulation",
                          config.depths.size() * config.parameterizations.size() * n_trials,
                          config.progress);

  const auto t_all = std::chrono::steady_clock::now();
  const std::clock_t cpu_all = std::clock();
  for (std::size_t di = 0; di < config.depths.size(); ++di) {
    for (Parameterization p : config.parameterizations) {
      CellResult cell;
      cell.depth = config.depths[di];
      cell.parameterization = p;
      cell.records.resize(n_trials);
      // Contiguous blocks of trials per thread; each trial writes only its own record.
      auto work = [&](std::size_t begin, std::size_t end) {
        for (std::size_t t = begin; t < end; ++t) {
          const TrialSetup s =
              makeSetup(config, di, static_cast<long>(t), result.converge_threshold);
          cell.records[t] = runTrialFor(p, static_cast<long>(t), s, options, config.noise);
        }
        progress.advance(end - begin);
      };
      const auto t0 = std::chrono::steady_clock::now();
      if (threads == 1) {
        work(0, n_trials);
      } else {
        std::vector<std::thread> pool;
        pool.reserve(static_cast<std::size_t>(threads));
        for (int k = 0; k < threads; ++k) {
          pool.emplace_back(
              work, n_trials * static_cast<std::size_t>(k) / static_cast<std::size_t>(threads),
              n_trials * static_cast<std::size_t>(k + 1) / static_cast<std::size_t>(threads));
        }
        for (auto& th : pool) th.join();
      }
      cell.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      summarize(&cell, config.confidence);
      result.cells.push_back(std::move(cell));
    }
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_all).count();
  result.cpu_seconds = static_cast<double>(std::clock() - cpu_all) / CLOCKS_PER_SEC;
  progress.finish();
  return result;
}

}  // namespace quatfeat::triangulation
