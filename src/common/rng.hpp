// Counter-based random streams for every app's Monte Carlo experiments and generated
// problems: every trial draws from its own stream, seeded from (seed, cell index, trial
// index), so a run gives the same numbers whatever the number of threads and whichever trial
// a thread happens to take.
//
// The generator is SplitMix64 (a 64-bit Weyl sequence through a bijective mixer) and the
// normal deviates come from Box-Muller: both are fixed algorithms, so results do not depend
// on the standard library's distribution implementations either.
#pragma once

#include <cmath>
#include <cstdint>

#include <Eigen/Core>

#include "quatfeat/constants.hpp"

namespace quatfeat::random {

/// The SplitMix64 output function: a bijection of 64-bit words with good avalanche.
inline std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// One random stream.
class RandomStream {
 public:
  /// The stream of trial `trial` in cell `cell` of a run with seed `seed`. Distinct
  /// triples give unrelated streams (each index goes through the mixer before the next is
  /// added, so (1, 2) and (2, 1) differ).
  RandomStream(std::uint64_t seed, std::uint64_t cell, std::uint64_t trial)
      : state_(mix64(mix64(mix64(seed) + cell) + trial)) {}

  std::uint64_t next() {
    state_ += 0x9e3779b97f4a7c15ULL;
    return mix64(state_);
  }

  /// Uniform in (0, 1]: 53 random bits, never 0 (so log() below is finite).
  double uniform() { return (static_cast<double>(next() >> 11) + 1.0) * 0x1.0p-53; }

  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * (uniform() - 0x1.0p-53); }

  /// Standard normal (Box-Muller; the second deviate of each pair is kept for the next call).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double r = std::sqrt(-2.0 * std::log(uniform()));
    const double t = 2.0 * quatfeat::kPi<double> * uniform();
    spare_ = r * std::sin(t);
    has_spare_ = true;
    return r * std::cos(t);
  }

  /// A direction uniform on the unit sphere (a normalized isotropic Gaussian vector).
  Eigen::Vector3d unitVector() {
    for (;;) {
      const Eigen::Vector3d g(normal(), normal(), normal());
      const double n = g.norm();
      if (n > 1e-12) return g / n;
    }
  }

 private:
  std::uint64_t state_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace quatfeat::random
