// Central-difference Jacobians of maps between manifolds and their comparison with an
// analytic Jacobian, without any test framework: shared by the tests (through
// tests/support/numeric_jacobian.hpp, which adds the gtest predicates) and by the apps that
// measure Jacobians (quatfeat-numeric-edges). Header-only.
//
// The numeric Jacobian of y = fn(x) at x is, column by column,
//   J(:, k) = (minus(fn(plus(x, +h e_k)), y0) - minus(fn(plus(x, -h e_k)), y0)) / (2 h),
// with plus the input's boxplus and minus the output's boxminus (docs/math.md section 2), so it
// is the derivative the library's Jacobians claim to be: d y~ / d x~ of the error states.
// Manifold<T> says how to take those steps for Eigen vectors (additive) and for every type
// with boxplus()/boxminus()/kTangentSize (FeatureQuaternion, CartesianPoint,
// InverseDepthPoint); other pairs of callables can be passed to numericJacobianWith().
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

#include <Eigen/Core>

namespace quatfeat::numeric {

/// The step that balances truncation (h^2) and rounding (eps / h) error of a central
/// difference: cbrt(eps), about 6e-6 for double and 5e-3 for float.
template <typename Scalar>
Scalar centralDifferenceStep() {
  return static_cast<Scalar>(
      std::cbrt(static_cast<double>(std::numeric_limits<Scalar>::epsilon())));
}

/// How to step on a manifold T: kDim, Scalar, Tangent, plus(x, d) and minus(y, x).
/// The primary template covers every type with boxplus(), boxminus() and kTangentSize.
template <typename T, typename Enable = void>
struct Manifold {
  static constexpr int kDim = T::kTangentSize;
  using Scalar = typename T::Scalar;
  using Tangent = Eigen::Matrix<Scalar, kDim, 1>;
  static T plus(const T& x, const Tangent& d) { return x.boxplus(d); }
  static Tangent minus(const T& y, const T& x) { return y.boxminus(x); }
};

/// Eigen column vectors of fixed size: additive.
template <typename S, int N>
struct Manifold<Eigen::Matrix<S, N, 1>> {
  static_assert(N > 0, "numeric Jacobians need fixed-size vectors");
  static constexpr int kDim = N;
  using Scalar = S;
  using Tangent = Eigen::Matrix<S, N, 1>;
  static Tangent plus(const Tangent& x, const Tangent& d) { return x + d; }
  static Tangent minus(const Tangent& y, const Tangent& x) { return y - x; }
};

/// The one central-difference kernel: column k is (g(h e_k) - g(-h e_k)) / (2 h) for g
/// taking a tangent step (an InDim vector) to an OutDim vector. Sizes may be dynamic
/// (Eigen::Dynamic), then in_dim gives the step's size and g's result sets the rows.
template <typename Scalar, int OutDim, int InDim, typename G>
Eigen::Matrix<Scalar, OutDim, InDim> centralDifferences(const G& g, int in_dim, Scalar h) {
  using Step = Eigen::Matrix<Scalar, InDim, 1>;
  Eigen::Matrix<Scalar, OutDim, InDim> J;
  for (int k = 0; k < in_dim; ++k) {
    Step d = Step::Zero(in_dim);
    d(k) = h;
    const Eigen::Matrix<Scalar, OutDim, 1> yp = g(d);
    const Eigen::Matrix<Scalar, OutDim, 1> ym = g(Step(-d));
    if (k == 0) J.resize(yp.size(), in_dim);
    J.col(k) = (yp - ym) / (Scalar(2) * h);
  }
  return J;
}

/// Central-difference Jacobian (OutDim x InDim) of fn at x with explicit steps:
/// plus(x, d) with d an InDim vector, minus(y, y0) returning an OutDim vector.
template <int OutDim, int InDim, typename Scalar, typename In, typename Fn, typename Plus,
          typename Minus>
Eigen::Matrix<Scalar, OutDim, InDim> numericJacobianWith(
    const Fn& fn, const In& x, const Plus& plus, const Minus& minus,
    Scalar h = centralDifferenceStep<Scalar>()) {
  const auto y0 = fn(x);
  return centralDifferences<Scalar, OutDim, InDim>(
      [&](const Eigen::Matrix<Scalar, InDim, 1>& d) -> Eigen::Matrix<Scalar, OutDim, 1> {
        return minus(fn(plus(x, d)), y0);
      },
      InDim, h);
}

/// Central-difference Jacobian of fn: In -> Out through Manifold<In> and Manifold<Out>.
template <typename In, typename Fn>
auto numericJacobian(
    const Fn& fn, const In& x,
    typename Manifold<In>::Scalar h = centralDifferenceStep<typename Manifold<In>::Scalar>()) {
  using Out = std::decay_t<decltype(fn(x))>;
  using MIn = Manifold<In>;
  using MOut = Manifold<Out>;
  using Scalar = typename MIn::Scalar;
  return numericJacobianWith<MOut::kDim, MIn::kDim, Scalar>(
      fn, x, [](const In& a, const typename MIn::Tangent& d) { return MIn::plus(a, d); },
      [](const Out& y, const Out& y0) { return MOut::minus(y, y0); }, h);
}

/// Max absolute and relative entry error of an analytic Jacobian against a numeric one.
struct JacobianError {
  double max_abs = 0;  ///< max_ij |A - N|
  double scale = 0;    ///< max_ij |N|
  double max_rel = 0;  ///< max_abs / max(scale, 1)
};

template <typename DA, typename DN>
JacobianError jacobianError(const Eigen::MatrixBase<DA>& analytic,
                            const Eigen::MatrixBase<DN>& numeric) {
  JacobianError e;
  const auto a = analytic.template cast<double>().eval();
  const auto n = numeric.template cast<double>().eval();
  e.max_abs = (a - n).cwiseAbs().maxCoeff();
  e.scale = n.cwiseAbs().maxCoeff();
  e.max_rel = e.max_abs / std::max(e.scale, 1.0);
  if (!(a.allFinite() && n.allFinite())) {
    e.max_abs = e.max_rel = std::numeric_limits<double>::infinity();
  }
  return e;
}

/// Relative Frobenius error |A - N|_F / |N|_F of an analytic Jacobian A against a reference
/// N (|A - N|_F itself when N = 0); +inf when either is not finite.
template <typename DA, typename DN>
double relativeFrobeniusError(const Eigen::MatrixBase<DA>& analytic,
                              const Eigen::MatrixBase<DN>& numeric) {
  const auto a = analytic.template cast<double>().eval();
  const auto n = numeric.template cast<double>().eval();
  if (!(a.allFinite() && n.allFinite())) return std::numeric_limits<double>::infinity();
  const double scale = n.norm();
  return (a - n).norm() / (scale > 0 ? scale : 1.0);
}

}  // namespace quatfeat::numeric
