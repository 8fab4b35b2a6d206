// Central-difference Jacobians of maps between manifolds, and an honest comparison with an
// analytic Jacobian. Shared by every test of quatfeat: include "support/numeric_jacobian.hpp".
//
// The differences themselves (centralDifferences, centralDifferenceStep, Manifold,
// numericJacobian[With], jacobianError) live in src/common/numeric_jacobian.hpp, free of gtest, so
// that the apps that measure Jacobians use the same code; this header brings them into
// quatfeat::test and adds the gtest predicate jacobianNear() and its default tolerance.
#pragma once

#include <sstream>
#include <type_traits>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "common/numeric_jacobian.hpp"

namespace quatfeat {
namespace test {

using numeric::centralDifferences;
using numeric::centralDifferenceStep;
using numeric::JacobianError;
using numeric::jacobianError;
using numeric::Manifold;
using numeric::numericJacobian;
using numeric::numericJacobianWith;

/// gtest predicate: passes when max|A - N| <= tol * max(1, max|N|). Prints both matrices
/// and the errors otherwise. Use as EXPECT_TRUE(jacobianNear(A, N, tol)).
template <typename DA, typename DN>
::testing::AssertionResult jacobianNear(const Eigen::MatrixBase<DA>& analytic,
                                        const Eigen::MatrixBase<DN>& numeric, double tol) {
  const JacobianError e = jacobianError(analytic, numeric);
  if (e.max_rel <= tol) return ::testing::AssertionSuccess();
  std::ostringstream os;
  os << "Jacobian mismatch: max abs error " << e.max_abs << ", relative " << e.max_rel << " > tol "
     << tol << "\nanalytic:\n"
     << analytic << "\nnumeric:\n"
     << numeric;
  return ::testing::AssertionFailure() << os.str();
}

/// Default tolerance of jacobianNear for a central difference with centralDifferenceStep:
/// a few hundred times the expected error eps^(2/3) (about 4e-11 for double, 2.4e-5 for
/// float), far below the O(1) relative error of a wrong sign or factor.
template <typename Scalar>
double jacobianTolerance() {
  return std::is_same<Scalar, float>::value ? 2e-3 : 1e-7;
}

}  // namespace test
}  // namespace quatfeat
