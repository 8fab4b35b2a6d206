#include "triangulation/init_bound.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <ostream>
#include <stdexcept>

#include "quatfeat/feature_quaternion.hpp"
#include "quatfeat/initialization.hpp"
#include "quatfeat/jpl.hpp"
#include "common/output.hpp"
#include "common/progress.hpp"
#include "common/rng.hpp"
#include "quatfeat/constants.hpp"

namespace quatfeat::triangulation {

InitBoundResult runInitBound(const InitBoundConfig& config) {
  if (config.samples < 1)
    throw std::invalid_argument("quatfeat::triangulation::runInitBound: samples must be >= 1");
  if (config.keep_samples < 0) {
    throw std::invalid_argument("quatfeat::triangulation::runInitBound: keep_samples must be >= 0");
  }
  InitBoundResult r;
  r.config = config;
  r.analytic = kInitialVectorPartVariance;
  r.log_chart_analytic = kInitialLogChartVariance;
  r.kept.reserve(static_cast<std::size_t>(std::min(config.samples, config.keep_samples)));
  // Sums for E[v v^T], its Monte Carlo error (E[(v_i v_j)^2]) and E[d d^T].
  Eigen::Matrix3d m2 = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d m4 = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d d2 = Eigen::Matrix3d::Zero();
  Eigen::Vector3d m1 = Eigen::Vector3d::Zero();
  random::RandomStream rng(config.seed, 0, 0);
  const auto t0 = std::chrono::steady_clock::now();
  constexpr long kProgressChunk = 1 << 16;
  apps::Progress progress(
      "init bound",
      static_cast<std::size_t>((config.samples + kProgressChunk - 1) / kProgressChunk),
      config.progress);
  for (long i = 0; i < config.samples; ++i) {
    if (i % kProgressChunk == 0 && i > 0) progress.advance();
    InitBoundSample s;
    // Test 2, step 1: f = [u sin(phi); cos(phi)] (eq. 6), u uniform, phi ~ U[-2 pi, 2 pi].
    s.u = rng.unitVector();
    s.phi = rng.uniform(-2.0 * quatfeat::kPi<double>, 2.0 * quatfeat::kPi<double>);
    Eigen::Vector4d fc;
    fc << s.u * std::sin(s.phi), std::cos(s.phi);
    const FeatureQuaterniond f = FeatureQuaterniond::FromUnitCoeffsUnchecked(fc);
    // Step 2: f^0 = [u0; 0] (eq. 29) from an independent uniform bearing.
    s.u0 = rng.unitVector();
    const FeatureQuaterniond f0 = initializeFromBearing(s.u0);
    // Step 3: the vector part of the error quaternion f (x)JPL f^0^-1 (eq. 30-31).
    s.v = jplProduct(f.coeffs(), f0.inverseCoeffs()).head<3>();
    s.d = f.shortestBoxminus(f0);
    const double sin_phi = std::sin(s.phi);
    const double cos_theta = s.u.dot(s.u0);
    s.eq36_residual = s.v.squaredNorm() - (1.0 - sin_phi * sin_phi * cos_theta * cos_theta);

    const Eigen::Matrix3d vv = s.v * s.v.transpose();
    m1 += s.v;
    m2 += vv;
    m4 += vv.cwiseAbs2();
    d2 += s.d * s.d.transpose();
    r.max_norm = std::max(r.max_norm, s.v.norm());
    r.max_log_chart_norm = std::max(r.max_log_chart_norm, s.d.norm());
    r.max_eq36_residual = std::max(r.max_eq36_residual, std::abs(s.eq36_residual));
    if (i < config.keep_samples) r.kept.push_back(s);
  }
  progress.finish();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double n = static_cast<double>(config.samples);
  r.mean = m1 / n;
  r.covariance = m2 / n;
  r.log_chart_covariance = d2 / n;
  // Standard error of a sample mean of v_i v_j: sqrt((E[(v_i v_j)^2] - E[v_i v_j]^2) / n).
  r.covariance_standard_error = ((m4 / n - r.covariance.cwiseAbs2()).cwiseMax(0.0) / n).cwiseSqrt();
  return r;
}

void printTable(std::ostream& os, const InitBoundResult& r) {
  using output::format;
  os << format("Test 2 (paper IV-B): initial error of f^0 = [u0; 0], %ld samples, seed %llu\n\n",
               r.config.samples, static_cast<unsigned long long>(r.config.seed));
  os << "sample covariance E[v v^T] of the vector-part error (eq. 30-31):\n";
  for (int i = 0; i < 3; ++i) {
    os << format("  [% .6f % .6f % .6f]\n", r.covariance(i, 0), r.covariance(i, 1),
                 r.covariance(i, 2));
  }
  os << format("Monte Carlo standard error of each entry: about %.1e\n",
               r.covariance_standard_error.maxCoeff());
  os << format("analytic 5/18 = %.6f; diagonal minus 5/18: % .2e % .2e % .2e\n", r.analytic,
               r.covariance(0, 0) - r.analytic, r.covariance(1, 1) - r.analytic,
               r.covariance(2, 2) - r.analytic);
  os << format("sample mean E[v]: [% .2e % .2e % .2e]\n", r.mean(0), r.mean(1), r.mean(2));
  os << format("max |v| = %.15f (eq. 36 bound: <= 1)\n", r.max_norm);
  os << format("max | |v|^2 - (1 - sin^2(phi) cos^2(theta)) | = %.2e (eq. 36)\n\n",
               r.max_eq36_residual);
  os << "covariance E[d d^T] in quatfeat's Log chart (d = f.shortestBoxminus(f^0)):\n";
  for (int i = 0; i < 3; ++i) {
    os << format("  [% .6f % .6f % .6f]\n", r.log_chart_covariance(i, 0),
                 r.log_chart_covariance(i, 1), r.log_chart_covariance(i, 2));
  }
  os << format("quatfeat::kInitialLogChartVariance = %.6f; diagonal minus it: % .2e % .2e % .2e\n",
               r.log_chart_analytic, r.log_chart_covariance(0, 0) - r.log_chart_analytic,
               r.log_chart_covariance(1, 1) - r.log_chart_analytic,
               r.log_chart_covariance(2, 2) - r.log_chart_analytic);
  os << format("max |d| = %.6f (<= pi/2 = %.6f)\n", r.max_log_chart_norm,
               0.5 * quatfeat::kPi<double>);
  os << format("time: %.3f s\n", r.seconds);
}

nlohmann::json toJson(const InitBoundResult& r) {
  using output::matrix3;
  using output::number;
  return {{"samples", r.config.samples},
          {"seed", r.config.seed},
          {"covariance", matrix3(r.covariance)},
          {"covariance_standard_error", matrix3(r.covariance_standard_error)},
          {"mean", output::vector3(r.mean)},
          {"max_norm", number(r.max_norm)},
          {"max_eq36_residual", number(r.max_eq36_residual)},
          {"analytic", r.analytic},
          {"log_chart_covariance", matrix3(r.log_chart_covariance)},
          {"log_chart_analytic", r.log_chart_analytic},
          {"max_log_chart_norm", number(r.max_log_chart_norm)},
          {"seconds", r.seconds}};
}

void writeCsv(const std::string& path, const InitBoundResult& r) {
  using output::csvNumber;
  std::ofstream out = output::openForWriting(path);
  out << "index,u_x,u_y,u_z,phi,u0_x,u0_y,u0_z,v_x,v_y,v_z,v_norm,d_x,d_y,d_z,eq36_residual\n";
  for (std::size_t i = 0; i < r.kept.size(); ++i) {
    const InitBoundSample& s = r.kept[i];
    out << i;
    for (int k = 0; k < 3; ++k) out << ',' << csvNumber(s.u(k));
    out << ',' << csvNumber(s.phi);
    for (int k = 0; k < 3; ++k) out << ',' << csvNumber(s.u0(k));
    for (int k = 0; k < 3; ++k) out << ',' << csvNumber(s.v(k));
    out << ',' << csvNumber(s.v.norm());
    for (int k = 0; k < 3; ++k) out << ',' << csvNumber(s.d(k));
    out << ',' << csvNumber(s.eq36_residual) << '\n';
  }
  output::finishWriting(out, path);
}

}  // namespace quatfeat::triangulation
