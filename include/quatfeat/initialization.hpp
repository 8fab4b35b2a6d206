// quatfeat: undelayed initialization of a feature quaternion from one bearing
// (paper eq. 29-36, docs/math.md section 5).
#pragma once

#include <Eigen/Core>

#include "quatfeat/feature_quaternion.hpp"

namespace quatfeat {

/// f0 = [u0; 0] (eq. 29): the first measured bearing u0, expressed in the frame the
/// feature lives in, as a point at infinity. Throws std::invalid_argument on a zero or
/// non-finite u0.
template <typename Scalar>
FeatureQuaternion<Scalar> initializeFromBearing(const Eigen::Matrix<Scalar, 3, 1>& u0) {
  return FeatureQuaternion<Scalar>::FromBearing(u0);
}

/// E[v~0 v~0^T] = 5/18 I for the vector part v~0 of the initial error quaternion
/// f (x)JPL f0^-1 (eq. 30-31), the paper's "0.277 I" (Test 2) in closed form:
/// E[cos^2 phi] E[u0 u0^T] + E[sin^2 phi] E[(u x u0)(u x u0)^T] = (1/2)(1/3) + (1/2)(2/9).
/// Assumes: no prior on the feature, i.e. the true direction u is isotropic and
/// independent of u0, and the angle phi of f = [u sin phi; cos phi] is uniform.
/// This is the covariance of the paper's linearized error (eq. 13), and of quatfeat's
/// chart only to first order: an estimator updating with boxplus() should use
/// kInitialLogChartVariance instead.
inline constexpr double kInitialVectorPartVariance = 5.0 / 18.0;

/// E[d0 d0^T] = 0.53168525188796... I for d0 = shortestBoxminus(f, f0), the error in
/// quatfeat's own chart (docs/math.md sections 2 and 5), under the same assumptions as
/// kInitialVectorPartVariance. With x = |sin phi cos theta| (theta the angle between u and
/// u0), |d0| = arccos(x), so the variance is E[arccos^2(|sin phi| c)] / 3 with
/// c ~ U[0, 1]; the constant is that double integral evaluated to 1e-14 and is checked by
/// Monte Carlo in the tests.
inline constexpr double kInitialLogChartVariance = 0.5316852518879648;

/// Which error the initial covariance is for.
enum class InitialErrorChart {
  kVectorPart,  ///< the paper's v~ (eq. 13): 5/18 I
  kLogChart,    ///< quatfeat's boxplus chart, shortest sign: 0.5317 I
};

/// The 3x3 initial covariance of the feature error after initializeFromBearing().
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 3> initialCovariance(
    InitialErrorChart chart = InitialErrorChart::kLogChart) {
  const double var = chart == InitialErrorChart::kVectorPart ? kInitialVectorPartVariance
                                                             : kInitialLogChartVariance;
  return Scalar(var) * Eigen::Matrix<Scalar, 3, 3>::Identity();
}

}  // namespace quatfeat
