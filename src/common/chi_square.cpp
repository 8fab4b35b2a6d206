#include "common/chi_square.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "quatfeat/constants.hpp"

namespace quatfeat::stats {
namespace {

// P(a, x) by its power series, good for x < a + 1:
// P = x^a e^-x / Gamma(a + 1) * sum_n x^n / ((a + 1) ... (a + n)).
double gammaPSeries(double a, double x) {
  double term = 1.0 / a;
  double sum = term;
  for (int n = 1; n < 100000; ++n) {
    term *= x / (a + n);
    sum += term;
    if (std::abs(term) < std::abs(sum) * 1e-17) break;
  }
  return sum * std::exp(-x + a * std::log(x) - std::lgamma(a));
}

// Q(a, x) = 1 - P(a, x) by its continued fraction (modified Lentz), good for x >= a + 1.
double gammaQContinuedFraction(double a, double x) {
  constexpr double kTiny = 1e-300;
  double b = x + 1.0 - a;
  double c = 1.0 / kTiny;
  double d = 1.0 / b;
  double h = d;
  for (int i = 1; i < 100000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < 1e-16) break;
  }
  return std::exp(-x + a * std::log(x) - std::lgamma(a)) * h;
}

void requireProbability(double p, const char* where) {
  if (!(p > 0.0 && p < 1.0)) {
    throw std::invalid_argument(std::string("quatfeat::stats::") + where +
                                ": probability must be in (0, 1)");
  }
}

}  // namespace

double normalCdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

double normalQuantile(double p) {
  requireProbability(p, "normalQuantile");
  // Newton on the tail that is small (no cancellation): solve Phi(x) = p for p <= 1/2 and
  // use the symmetry Phi^-1(1 - p) = -Phi^-1(p).
  const bool upper = p > 0.5;
  const double q = upper ? 1.0 - p : p;
  // Start from the logistic-like tail approximation x ~ -sqrt(-2 ln q), close enough for
  // Newton to converge monotonically on this convex branch.
  double x = q > 0.3 ? (q - 0.5) * std::sqrt(2.0 * kPi<double>) : -std::sqrt(-2.0 * std::log(q));
  for (int i = 0; i < 100; ++i) {
    const double f = normalCdf(x) - q;
    const double pdf = std::exp(-0.5 * x * x) / std::sqrt(2.0 * kPi<double>);
    const double step = f / pdf;
    x -= step;
    if (std::abs(step) < 1e-15 * std::max(1.0, std::abs(x))) break;
  }
  return upper ? -x : x;
}

double regularizedGammaP(double a, double x) {
  if (!(a > 0.0) || !(x >= 0.0) || !std::isfinite(a) || std::isnan(x)) {
    throw std::invalid_argument("quatfeat::stats::regularizedGammaP: need a > 0, x >= 0");
  }
  if (x == 0.0) return 0.0;
  if (std::isinf(x)) return 1.0;
  if (x < a + 1.0) return gammaPSeries(a, x);
  return 1.0 - gammaQContinuedFraction(a, x);
}

double chiSquareCdf(double x, double dof) {
  if (x <= 0.0) return 0.0;
  return regularizedGammaP(0.5 * dof, 0.5 * x);
}

double chiSquareQuantileWilsonHilferty(double p, double dof) {
  requireProbability(p, "chiSquareQuantileWilsonHilferty");
  const double z = normalQuantile(p);
  const double c = 2.0 / (9.0 * dof);
  const double t = 1.0 - c + z * std::sqrt(c);
  return dof * std::max(t, 0.0) * t * t;
}

double chiSquareQuantile(double p, double dof) {
  requireProbability(p, "chiSquareQuantile");
  if (!(dof > 0.0) || !std::isfinite(dof)) {
    throw std::invalid_argument("quatfeat::stats::chiSquareQuantile: dof must be > 0");
  }
  // Bracket [lo, hi] with cdf(lo) < p < cdf(hi), then Newton steps that fall back to
  // bisection whenever they would leave the bracket.
  double lo = 0.0;
  double hi = std::max(1.0, 2.0 * dof);
  while (chiSquareCdf(hi, dof) < p) {
    lo = hi;
    hi *= 2.0;
  }
  double x = chiSquareQuantileWilsonHilferty(p, dof);
  if (!(x > lo && x < hi)) x = 0.5 * (lo + hi);
  const double a = 0.5 * dof;
  for (int i = 0; i < 200; ++i) {
    const double f = chiSquareCdf(x, dof) - p;
    if (f < 0.0) {
      lo = x;
    } else {
      hi = x;
    }
    // chi-square density at x: x^(a-1) e^(-x/2) / (2^a Gamma(a)), in logs for large dof.
    const double log_pdf = (a - 1.0) * std::log(x) - 0.5 * x - a * std::log(2.0) - std::lgamma(a);
    const double pdf = std::exp(log_pdf);
    double next = (pdf > 0.0 && std::isfinite(pdf)) ? x - f / pdf : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    const bool done = std::abs(next - x) <= 1e-13 * x || (hi - lo) <= 1e-14 * hi;
    x = next;
    if (done) break;
  }
  return x;
}

AneesBand aneesBand(double dof, long trials, double confidence) {
  if (trials < 1) throw std::invalid_argument("quatfeat::stats::aneesBand: need trials >= 1");
  requireProbability(confidence, "aneesBand");
  const double n = static_cast<double>(trials);
  AneesBand band;
  band.lo = chiSquareQuantile(0.5 * (1.0 - confidence), n * dof) / n;
  band.hi = chiSquareQuantile(0.5 * (1.0 + confidence), n * dof) / n;
  return band;
}

}  // namespace quatfeat::stats
