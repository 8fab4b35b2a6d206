// Chi-square quantiles for consistency bands (ANEES), without Boost: the regularized
// incomplete gamma function by series / continued fraction, inverted by safeguarded Newton
// steps started from the Wilson-Hilferty approximation.
#pragma once

namespace quatfeat::stats {

/// Standard normal CDF Phi(x).
double normalCdf(double x);

/// Standard normal quantile Phi^-1(p), 0 < p < 1 (Newton on erfc, to ~1e-15).
/// Throws std::invalid_argument outside (0, 1).
double normalQuantile(double p);

/// Regularized lower incomplete gamma P(a, x) = gamma(a, x) / Gamma(a), a > 0, x >= 0.
/// Throws std::invalid_argument for a <= 0, x < 0 or non-finite input.
double regularizedGammaP(double a, double x);

/// Chi-square CDF with k degrees of freedom: P(k/2, x/2).
double chiSquareCdf(double x, double dof);

/// Wilson-Hilferty approximation of the chi-square quantile:
/// k (1 - 2/(9k) + z sqrt(2/(9k)))^3 with z = Phi^-1(p). Relative error below 1e-3 for
/// k >= 3 in the central range; used as the starting point of chiSquareQuantile.
double chiSquareQuantileWilsonHilferty(double p, double dof);

/// The chi-square quantile x with chiSquareCdf(x, dof) == p, to relative 1e-12.
/// Throws std::invalid_argument unless 0 < p < 1 and dof > 0.
double chiSquareQuantile(double p, double dof);

/// The two-sided band of the ANEES (the mean over n trials of a NEES with `dof` degrees
/// of freedom): n * ANEES ~ chi2(n dof), so the band is
/// [chi2inv((1-c)/2, n dof) / n, chi2inv((1+c)/2, n dof) / n] for confidence c.
struct AneesBand {
  double lo = 0;
  double hi = 0;
  bool contains(double anees) const { return anees >= lo && anees <= hi; }
};
AneesBand aneesBand(double dof, long trials, double confidence = 0.95);

}  // namespace quatfeat::stats
