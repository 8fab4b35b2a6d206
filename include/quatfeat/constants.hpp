// quatfeat: mathematical constants, the one definition every header and app uses.
#pragma once

namespace quatfeat {

/// pi rounded to Scalar (a floating-point type): kPi<double> == M_PI == EIGEN_PI in
/// double, kPi<float> == float(M_PI). Where Scalar may be ceres::Jet (not a literal
/// type), write Scalar(kPi<double>).
template <typename Scalar>
inline constexpr Scalar kPi = static_cast<Scalar>(3.141592653589793238462643383279502884L);

}  // namespace quatfeat
