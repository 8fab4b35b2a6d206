// quatfeat internal: numeric helpers shared by the headers (not part of the API).
#pragma once

#include <cmath>

#include <Eigen/Core>

namespace quatfeat::internal {

/// Below this squared angle the Taylor series replace sin(x)/x and atan(x)/x: there the
/// truncated terms are far below one ulp. Eigen::NumTraits covers float, double and
/// ceres::Jet (which specializes it).
template <typename Scalar>
Scalar seriesThreshold() {
  return Eigen::NumTraits<Scalar>::epsilon() * Scalar(0.01);
}

/// T itself, in a context where template arguments are not deduced (std::type_identity
/// of C++20). Poses, optional Jacobian outputs and tolerances use it, so that Eigen
/// expressions, nullptr and double literals can be passed for any Scalar: transform-like
/// calls deduce Scalar from the feature only.
template <typename T>
struct NonDeduced {
  using type = T;
};
template <typename T>
using NonDeducedT = typename NonDeduced<T>::type;

/// max_i |x_i| (0 for an empty or zero x); with comparisons only, so Jets pass through.
template <typename Derived>
typename Derived::Scalar maxAbsCoeff(const Eigen::MatrixBase<Derived>& x) {
  using Scalar = typename Derived::Scalar;
  using std::abs;
  Scalar m(0);
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    if (abs(x(i)) > m) m = abs(x(i));
  }
  return m;
}

/// |x| computed as m |x / m| with m = max |x_i|, so that it neither overflows nor
/// underflows for finite x (Eigen's norm() squares first). Returns 0 for x = 0.
template <typename Derived>
typename Derived::Scalar scaledNorm(const Eigen::MatrixBase<Derived>& x) {
  using Scalar = typename Derived::Scalar;
  const Scalar m = maxAbsCoeff(x);
  if (!(m > Scalar(0))) return Scalar(0);
  return m * (x / m).norm();
}

/// x / |x| with the scaling of scaledNorm(). Domain: x finite and non-zero.
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, Derived::RowsAtCompileTime, 1> scaledNormalize(
    const Eigen::MatrixBase<Derived>& x) {
  const Eigen::Matrix<typename Derived::Scalar, Derived::RowsAtCompileTime, 1> y =
      x / maxAbsCoeff(x);
  return y / y.norm();
}

}  // namespace quatfeat::internal
