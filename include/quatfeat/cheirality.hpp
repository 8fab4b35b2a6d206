// quatfeat: cheirality of homogeneous points (docs/cheirality.md): on which side of a camera a
// point lies, and the closed hemisphere b >= 0 on which a homogeneous point cannot pass
// through infinity to the far side of its cameras.
#pragma once

#include <cmath>
#include <cstddef>

#include <Eigen/Core>

#include "quatfeat/constants.hpp"
#include "quatfeat/jpl.hpp"

namespace quatfeat {

/// Where a point lies with respect to a camera.
enum class Side {
  kInFront,           ///< in the half-space the camera sees
  kBehind,            ///< in the other half-space
  kOnPrincipalPlane,  ///< on the camera's principal plane (w_z = 0): no projection
};

/// The side of a homogeneous point [w; b] in camera coordinates from its depth component
/// wz = w_z (times the viewing sign) and weight b: on the principal plane when |wz| <=
/// tolerance (or wz is NaN); otherwise in front when b wz > 0, and for b = 0 (infinity)
/// when wz > 0. The one cheirality test behind sideOf() and the projections' status.
template <typename Scalar>
Side sideOfDepth(const Scalar& wz, const Scalar& b, const Scalar& tolerance = Scalar(0)) {
  using std::abs;
  if (!(abs(wz) > tolerance)) return Side::kOnPrincipalPlane;
  const bool in_front = (b == Scalar(0)) ? (wz > Scalar(0)) : ((wz > Scalar(0)) == (b > Scalar(0)));
  return in_front ? Side::kInFront : Side::kBehind;
}

/// The side of a homogeneous point X_C = [w; b] expressed in camera coordinates (w the
/// vector part, b the weight; for a feature quaternion, transform(f, R, p).coeffs()). The
/// camera looks along +z when viewing_sign = +1 (pinhole, the core's camera) and along -z
/// when viewing_sign = -1 (BAL cameras). The point is in front when b w_z has the sign of
/// viewing_sign; the test is the same for X_C and -X_C, and for every positive scale.
///
/// A point at infinity (b = 0) takes the side of its direction, w_z viewing_sign > 0: this
/// is the limit from b > 0, i.e. the side it keeps on the hemisphere b >= 0 (see
/// cheiralRepresentative). Count points at infinity apart where "neither side" matters.
template <typename Derived>
Side sideOf(const Eigen::MatrixBase<Derived>& X_C, int viewing_sign = 1) {
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(Derived, 4);
  using Scalar = typename Derived::Scalar;
  return sideOfDepth(Scalar(X_C(2) * Scalar(viewing_sign)), Scalar(X_C(3)));
}

/// The representative of a homogeneous point [v; b] on the closed hemisphere b >= 0: X, or
/// -X when b < 0 (the same point). The cheiral manifold's domain.
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 4, 1> cheiralRepresentative(
    const Eigen::MatrixBase<Derived>& X) {
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(Derived, 4);
  using Scalar = typename Derived::Scalar;
  if (X(3) < Scalar(0)) return -X;
  return X;
}

namespace internal {

/// The step cheiralBoxplus takes along its geodesic once the ordinary step (|d|^2 = theta2)
/// has left the hemisphere or is longer than pi, or x is held at infinity: d itself (the
/// ordinary step ended at b < 0 only by rounding), s* u (stopped where it reaches infinity),
/// or d without its component along x_v (*along_infinity: the point moves along the plane at
/// infinity).
template <typename DerivedX, typename DerivedD>
Eigen::Matrix<typename DerivedX::Scalar, 3, 1> cheiralStepTaken(
    const Eigen::MatrixBase<DerivedX>& x, const Eigen::MatrixBase<DerivedD>& d,
    const typename DerivedX::Scalar& theta2, bool held, bool* along_infinity) {
  using Scalar = typename DerivedX::Scalar;
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
  using std::atan2;
  using std::sqrt;
  const auto v = x.template head<3>();
  *along_infinity = true;  // held at infinity: every step moves along the plane at infinity
  if (!held) {
    const Scalar theta = sqrt(theta2);
    const Vector3 u = d / theta;
    const Scalar c = u.dot(v);
    // At infinity a step with u . v >= 0 (+0 and -0 alike: exactly along the boundary)
    // leaves at once: s* = 0.
    const Scalar s_star = x(3) == Scalar(0) && !(c < Scalar(0)) ? Scalar(0) : atan2(x(3), c);
    if (s_star > Scalar(0)) {
      *along_infinity = false;
      return theta > s_star ? Vector3(s_star * u) : Vector3(d);
    }
  }
  // The step's component along v, the only one that changes b to first order, dropped.
  return d - d.dot(v) * v;
}

/// r with b set to 0 and the vector part normalized: a unit point at infinity (x itself in
/// the unreachable case of a zero vector part).
template <typename DerivedX>
Eigen::Matrix<typename DerivedX::Scalar, 4, 1> ontoInfinity(
    Eigen::Matrix<typename DerivedX::Scalar, 4, 1> r, const Eigen::MatrixBase<DerivedX>& x) {
  using Scalar = typename DerivedX::Scalar;
  using std::sqrt;
  r(3) = Scalar(0);
  const Scalar n2 = r.template head<3>().squaredNorm();
  if (n2 > Scalar(0)) {
    r.template head<3>() /= sqrt(n2);
  } else {
    r = x;
  }
  return r;
}

/// cheiralBoxplus once the ordinary step r = boxplusCoeffs(x, d) (|d|^2 = theta2) has left
/// the hemisphere or is longer than pi, or x is held at infinity: the stopped or projected
/// step. Kept out of line so that the common case inlines into its callers as boxplus plus
/// one comparison.
template <typename DerivedX, typename DerivedD>
EIGEN_DONT_INLINE Eigen::Matrix<typename DerivedX::Scalar, 4, 1> cheiralBoxplusStop(
    const Eigen::MatrixBase<DerivedX>& x, const Eigen::MatrixBase<DerivedD>& d,
    const typename DerivedX::Scalar& theta2, bool held) {
  bool along_infinity = false;
  return ontoInfinity(boxplusCoeffs(x, cheiralStepTaken(x, d, theta2, held, &along_infinity)), x);
}

/// y = [u; 0] (x)JPL x for a unit u: the geodesic of the step s u from x is
/// q(s) = cos(s) x + sin(s) y.
template <typename DerivedX>
Eigen::Matrix<typename DerivedX::Scalar, 4, 1> geodesicPartner(
    const Eigen::MatrixBase<DerivedX>& x, const Eigen::Matrix<typename DerivedX::Scalar, 3, 1>& u) {
  // Written out: u x v of a 3-vector and a block of x trips GCC 12's -Warray-bounds in float.
  Eigen::Matrix<typename DerivedX::Scalar, 4, 1> y;
  y << x(3) * u(0) - (u(1) * x(2) - u(2) * x(1)), x(3) * u(1) - (u(2) * x(0) - u(0) * x(2)),
      x(3) * u(2) - (u(0) * x(1) - u(1) * x(0)), -(u(0) * x(0) + u(1) * x(1) + u(2) * x(2));
  return y;
}

/// Of the planes n (n . x > 0) that the arc q(s) = cos(s) x + sin(s) y, s in [0, s_end],
/// leaves, the first: sets *a_first = n . x and *c_first = n . y of the plane with the
/// smallest zero s* = atan2(a, -c) in (0, pi) of n . q(s) = a cos s + c sin s, and returns
/// whether there is one. A plane is left when its value at s_end, a positive multiple of
/// a end_cos + c end_sin, is not positive (its zeros are pi apart and s_end <= pi), or
/// always when !check_end (an arc of pi or more). cot s* = -c / a falls on (0, pi), so the
/// first plane is the one with the largest -c / a, compared as products (a > 0): one atan2
/// per step, not one per plane.
template <typename DerivedX, typename Planes>
bool firstPlaneLeft(const Eigen::MatrixBase<DerivedX>& x,
                    const Eigen::Matrix<typename DerivedX::Scalar, 4, 1>& y, const Planes& planes,
                    bool check_end, const typename DerivedX::Scalar& end_cos,
                    const typename DerivedX::Scalar& end_sin, typename DerivedX::Scalar* a_first,
                    typename DerivedX::Scalar* c_first) {
  using Scalar = typename DerivedX::Scalar;
  bool crossed = false;
  for (std::size_t j = 0; j < planes.size(); ++j) {
    const auto& n = planes[j];
    const Scalar a = n.dot(x);
    if (!(a > Scalar(0))) continue;  // not in front at x: nothing to keep
    const Scalar c = n.dot(y);
    if (check_end && a * end_cos + c * end_sin > Scalar(0)) continue;  // ends in front
    if (!crossed || -c * *a_first > -*c_first * a) {
      *a_first = a;
      *c_first = c;
      crossed = true;
    }
  }
  return crossed;
}

/// Whether the step d (|d|^2 = theta2) from x is an ordinary one, setting *r to its end
/// boxplusCoeffs(x, d): x not held, and the step shorter than pi and ending at b >= 0 (two
/// zeros of b(s) are pi apart, so such a step never left the hemisphere). A longer step is
/// not taken (it always leaves).
template <typename DerivedX, typename DerivedD>
EIGEN_ALWAYS_INLINE bool ordinaryStep(const Eigen::MatrixBase<DerivedX>& x,
                                      const Eigen::MatrixBase<DerivedD>& d,
                                      const typename DerivedX::Scalar& theta2, bool held,
                                      Eigen::Matrix<typename DerivedX::Scalar, 4, 1>* r) {
  using Scalar = typename DerivedX::Scalar;
  const Scalar pi = Scalar(kPi<double>);
  if (held || !(theta2 < pi * pi)) return false;
  *r = boxplusCoeffs(x, d);
  return !((*r)(3) < Scalar(0));
}

/// The step cheiralBoxplus took, stopped short of the first front plane its geodesic leaves
/// (see cheiralBoxplus with planes). `e` is the step taken (cheiralStepTaken; d itself when
/// the hemisphere did not stop it), `r` its end point. Returns r unchanged when no plane is
/// left.
template <typename DerivedX, typename Planes>
EIGEN_DONT_INLINE Eigen::Matrix<typename DerivedX::Scalar, 4, 1> stopBeforePlanes(
    const Eigen::MatrixBase<DerivedX>& x, const Eigen::Matrix<typename DerivedX::Scalar, 3, 1>& e,
    bool along_infinity, const Eigen::Matrix<typename DerivedX::Scalar, 4, 1>& r,
    const Planes& planes, const typename DerivedX::Scalar& fraction, bool* stopped) {
  using Scalar = typename DerivedX::Scalar;
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
  using Vector4 = Eigen::Matrix<Scalar, 4, 1>;
  using std::atan2;
  using std::cos;
  using std::sin;
  using std::sqrt;
  const Scalar theta = sqrt(e.squaredNorm());
  if (!(theta > Scalar(0))) return r;
  const Vector3 u = e / theta;
  const Vector4 y = geodesicPartner(x, u);
  const Scalar pi = Scalar(kPi<double>);
  // The end of the step, once for every plane (the compiler does not hoist libm's calls).
  const bool shorter_than_pi = theta < pi;
  const Scalar cos_theta = shorter_than_pi ? Scalar(cos(theta)) : Scalar(0);
  const Scalar sin_theta = shorter_than_pi ? Scalar(sin(theta)) : Scalar(0);
  Scalar a_first(0);
  Scalar c_first(0);
  if (!firstPlaneLeft(x, y, planes, shorter_than_pi, cos_theta, sin_theta, &a_first, &c_first)) {
    return r;
  }
  const Scalar s_star = atan2(a_first, -c_first);  // the first zero
  if (!(s_star <= theta)) return r;                // ends in front but by rounding
  const Scalar s_stop = fraction * s_star;
  if (stopped != nullptr) *stopped = true;
  Vector4 q = boxplusCoeffs(x, Vector3(s_stop * u));
  // Along the plane at infinity b stays 0; inside it stays > 0 (s_stop is short of the
  // hemisphere's own stop), except by rounding.
  if (along_infinity || q(3) < Scalar(0)) q = ontoInfinity(q, x);
  return q;
}

/// cheiralBoxplus with planes once the ordinary step (|d|^2 = theta2) has left the hemisphere
/// or is longer than pi, or x is held at infinity. In the common case, a step along its own
/// geodesic that reaches infinity at s_h = atan2(x_b, u . v) < |d| (every step longer than
/// pi that is not at infinity; Ceres' projected gradient Plus(x, -g) is one), the hemisphere
/// is one more boundary on the same geodesic: a plane is left before infinity exactly when
/// its value at s_h, a cos s_h + c sin s_h, a positive multiple of a (u . v) + c x_b, is not
/// positive. So the decision needs no sine or cosine, and the end point is formed once (one
/// sine and cosine) instead of the step being taken to infinity first and then cut. The
/// result is the one of the two stops in
/// turn: bit for bit when no plane is left, to rounding in the stop's arc otherwise (the arc
/// is measured along d / |d| instead of along the shortened step's own direction). Every
/// other case (held, at infinity stepping outward, a step that ended at b < 0 by rounding)
/// takes the two stops in turn.
template <typename DerivedX, typename DerivedD, typename Planes>
EIGEN_DONT_INLINE Eigen::Matrix<typename DerivedX::Scalar, 4, 1> stopAtBoundaries(
    const Eigen::MatrixBase<DerivedX>& x, const Eigen::MatrixBase<DerivedD>& d,
    const typename DerivedX::Scalar& theta2, bool held, const Planes& planes,
    const typename DerivedX::Scalar& fraction) {
  using Scalar = typename DerivedX::Scalar;
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
  using Vector4 = Eigen::Matrix<Scalar, 4, 1>;
  using std::atan2;
  using std::sqrt;
  if (!held) {
    const Scalar theta = sqrt(theta2);
    const Vector3 u = d / theta;
    const Scalar c_h = u.dot(x.template head<3>());
    const bool leaves_at_once = x(3) == Scalar(0) && !(c_h < Scalar(0));
    const Scalar s_h = leaves_at_once ? Scalar(0) : atan2(x(3), c_h);
    if (s_h > Scalar(0) && theta > s_h) {
      const Vector4 y = geodesicPartner(x, u);
      // A plane is left before infinity when its value at s_h is not positive.
      Scalar a_first(0);
      Scalar c_first(0);
      const bool crossed = firstPlaneLeft(x, y, planes, true, c_h, x(3), &a_first, &c_first);
      if (crossed) {
        const Scalar s_star = atan2(a_first, -c_first);
        if (s_star <= s_h) {
          Vector4 q = boxplusCoeffs(x, Vector3(fraction * s_star * u));
          if (q(3) < Scalar(0)) q = ontoInfinity(q, x);
          return q;
        }
      }
      // cheiralBoxplusStop's step, s_h u, written the same way.
      return ontoInfinity(boxplusCoeffs(x, Vector3(s_h * u)), x);
    }
  }
  bool along_infinity = false;
  const Vector3 e = cheiralStepTaken(x, d, theta2, held, &along_infinity);
  const Vector4 r = ontoInfinity(boxplusCoeffs(x, e), x);
  return stopBeforePlanes(x, e, along_infinity, r, planes, fraction, nullptr);
}

}  // namespace internal

/// How cheiralBoxplus treats a point at infinity (b = 0): kFree, a step may take it back to
/// finite depth; kHeld, it is held at infinity (CheiralityActiveSet decides when): every step
/// moves it along the plane at infinity.
enum class AtInfinity { kFree, kHeld };

/// boxplus restricted to the closed hemisphere b >= 0: Exp(d) (x)JPL x, except that a step
/// that would carry b through zero stops where it reaches infinity.
///
/// The step is the geodesic q(s) = cos(s) x + sin(s) (u (x)JPL x), s in [0, |d|],
/// u = [d/|d|; 0], along which b(s) = x_b cos(s) - (u_v . x_v) sin(s). With x_b >= 0 its
/// first zero is s* = atan2(x_b, u_v . x_v) in [0, pi]:
/// - |d| <= s*: the ordinary boxplus (b stays >= 0 all the way);
/// - |d| > s* > 0: the point stops at q(s*) = [w; 0], the point at infinity the step
///   reached, on the side it came from (b set to exactly 0, w normalized);
/// - s* = 0 (x at infinity and the step points outward, or along the boundary), or x at
///   infinity and held (at_infinity = kHeld): the step's component along x_v, the only one
///   that changes b to first order, is dropped and the point moves along the plane at
///   infinity, b staying exactly 0. Held, this is the derivative-exact Plus of the model
///   whose PlusJacobian has no b row (docs/cheirality.md, section 5).
/// x must be unit with x_b >= 0 (see cheiralRepresentative). Sets *stopped (when given) to
/// whether the step was shortened or projected (always, for a held point at infinity).
/// Costs one comparison more than boxplus unless the step ends at b < 0 or is longer than
/// pi, or the point is held.
template <typename DerivedX, typename DerivedD>
EIGEN_ALWAYS_INLINE Eigen::Matrix<typename DerivedX::Scalar, 4, 1> cheiralBoxplus(
    const Eigen::MatrixBase<DerivedX>& x, const Eigen::MatrixBase<DerivedD>& d,
    AtInfinity at_infinity, bool* stopped = nullptr) {
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(DerivedX, 4);
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(DerivedD, 3);
  using Scalar = typename DerivedX::Scalar;
  const bool held = at_infinity == AtInfinity::kHeld && x(3) == Scalar(0);
  const Scalar theta2 = d.squaredNorm();
  Eigen::Matrix<Scalar, 4, 1> r;
  const bool ordinary = internal::ordinaryStep(x, d, theta2, held, &r);
  if (stopped != nullptr) *stopped = !ordinary;
  if (ordinary) return r;
  return internal::cheiralBoxplusStop(x, d, theta2, held);
}

/// cheiralBoxplus for a point that is not held: a point at infinity may step back to finite
/// depth.
template <typename DerivedX, typename DerivedD>
EIGEN_ALWAYS_INLINE Eigen::Matrix<typename DerivedX::Scalar, 4, 1> cheiralBoxplus(
    const Eigen::MatrixBase<DerivedX>& x, const Eigen::MatrixBase<DerivedD>& d,
    bool* stopped = nullptr) {
  return cheiralBoxplus(x, d, AtInfinity::kFree, stopped);
}

/// The front half-space of a camera on the hemisphere b >= 0. For the camera point
/// X_C = [R v + b t; b] of X = [v; b], n = viewing_sign [R^T e_z; t_z] has n . X =
/// viewing_sign (X_C)_z, so for b >= 0 n . X > 0 exactly when X is in front
/// (sideOf(X_C, viewing_sign) == Side::kInFront, a point at infinity by its direction). The
/// planes cheiralBoxplus stops a step short of.
template <typename Scalar>
Eigen::Matrix<Scalar, 4, 1> frontPlane(const Eigen::Matrix<Scalar, 3, 3>& R,
                                       const Eigen::Matrix<Scalar, 3, 1>& t, int viewing_sign) {
  Eigen::Matrix<Scalar, 4, 1> n;
  n << R.row(2).transpose(), t(2);
  return Scalar(viewing_sign) * n;
}

/// cheiralBoxplus that also keeps x in front of cameras. Each entry n of `planes` (a range
/// with size() and operator[] giving 4-vectors; see frontPlane) is a camera's
/// front half-space on the hemisphere: x is in front of the camera exactly when n . x > 0.
/// Along the step's geodesic q(s) (cheiralBoxplus's, after its own stop at infinity) n . q(s)
/// = a cos s + c sin s is a sinusoid, so the first s at which it would reach 0 is known in
/// closed form, s* = atan2(a, -c) (a = n . x > 0). A step that would leave any half-space
/// (s* within the step) stops at `fraction` (in (0, 1)) of the arc to the first such s*,
/// short of the principal plane where the camera has no projection; a step that leaves
/// none is cheiralBoxplus's, bit for bit, at the cost of one dot product per plane. A plane
/// with n . x <= 0 (x not in front of it) is ignored. docs/cheirality.md section 7.
template <typename DerivedX, typename DerivedD, typename Planes>
Eigen::Matrix<typename DerivedX::Scalar, 4, 1> cheiralBoxplus(
    const Eigen::MatrixBase<DerivedX>& x, const Eigen::MatrixBase<DerivedD>& d,
    AtInfinity at_infinity, const Planes& planes, const typename DerivedX::Scalar& fraction,
    bool* stopped = nullptr) {
  using Scalar = typename DerivedX::Scalar;
  if (planes.size() == 0) return cheiralBoxplus(x, d, at_infinity, stopped);
  const bool held = at_infinity == AtInfinity::kHeld && x(3) == Scalar(0);
  const Scalar theta2 = d.squaredNorm();
  Eigen::Matrix<Scalar, 4, 1> r;
  if (!internal::ordinaryStep(x, d, theta2, held, &r)) {
    if (stopped != nullptr) *stopped = true;
    return internal::stopAtBoundaries(x, d, theta2, held, planes, fraction);
  }
  // The ordinary step, shorter than pi: it left a half-space only if it ends outside it.
  if (stopped != nullptr) *stopped = false;
  bool left = false;
  for (std::size_t j = 0; j < planes.size() && !left; ++j) {
    left = !(planes[j].dot(r) > Scalar(0)) && planes[j].dot(x) > Scalar(0);
  }
  if (!left) return r;
  return internal::stopBeforePlanes(x, Eigen::Matrix<Scalar, 3, 1>(d), false, r, planes, fraction,
                                    stopped);
}

}  // namespace quatfeat
