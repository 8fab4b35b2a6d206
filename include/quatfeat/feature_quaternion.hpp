// quatfeat: the feature quaternion, a 3D point stored as a unit quaternion (Maley and Huang).
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>

#include <Eigen/Core>

#include "quatfeat/internal/numeric.hpp"
#include "quatfeat/jpl.hpp"
#include "quatfeat/so3.hpp"

namespace quatfeat {

/// A point feature stored as a unit quaternion f = [v; b] (paper eq. 2, 6).
///
/// Conventions (stated once; README "Conventions" repeats them):
/// - Storage [x y z w] = [v; b], vector part first, as Eigen::Quaternion::coeffs().
///   Always unit norm. The Cartesian point is p = v / b (eq. 2); b = 0 is a point at
///   infinity in direction +-v. f and -f are the same point.
/// - Products are JPL (eq. 8-9, docs/math.md section 1): see jplProduct().
/// - Error state: a 3-vector d, with the error quaternion on the LEFT (eq. 8):
///   boxplus(f, d) = Exp(d) (x)JPL f, Exp(d) = [sin|d| d/|d|; cos|d|].
///   boxminus(y, x) = Log(y (x)JPL x^-1), so boxplus(x, boxminus(y, x)) == y exactly.
///   To first order d is the paper's vector error v~ (eq. 13), so covariances agree.
/// - boxminus is the chart's inverse and does not identify f with -f; estimators that
///   want the short way between two points use shortestBoxminus().
///
/// Every member is templated on Scalar, so ceres::Jet passes through.
template <typename ScalarT>
class FeatureQuaternion {
 public:
  using Scalar = ScalarT;
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
  using Vector4 = Eigen::Matrix<Scalar, 4, 1>;
  using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;
  using Matrix43 = Eigen::Matrix<Scalar, 4, 3>;
  using Matrix34 = Eigen::Matrix<Scalar, 3, 4>;
  static constexpr int kAmbientSize = 4;
  static constexpr int kTangentSize = 3;

  /// The point at the origin of the frame, [0 0 0 1].
  FeatureQuaternion() : coeffs_(Scalar(0), Scalar(0), Scalar(0), Scalar(1)) {}

  /// f = [p; 1] / sqrt(1 + |p|^2). Throws std::invalid_argument if p is not finite.
  /// Exact for every finite p (no overflow of |p|^2, e.g. |p| = 1e30 in float).
  static FeatureQuaternion FromPoint(const Vector3& p) {
    requireFinite(p, "FromPoint");
    return FeatureQuaternion(internal::scaledNormalize(homogeneousOf(p, Scalar(1))));
  }

  /// f = [u/|u|; 0]: the point at infinity in direction u (eq. 29).
  /// Throws std::invalid_argument if u is zero or not finite.
  static FeatureQuaternion FromBearing(const Vector3& u) {
    requireFinite(u, "FromBearing");
    const Scalar n = internal::scaledNorm(u);
    if (!(n > Scalar(0))) throw std::invalid_argument("quatfeat::FromBearing: zero bearing");
    return FeatureQuaternion(homogeneousOf(Vector3(u / n), Scalar(0)));
  }

  /// The point (u/|u|) * depth along a bearing u (|u| need not be 1). depth may be
  /// +-infinity (the point at infinity along +-u, one point) or 0 (the frame origin); a
  /// negative depth is the point behind, -u |depth|. Throws std::invalid_argument on zero
  /// or non-finite u or NaN depth.
  static FeatureQuaternion FromBearingDepth(const Vector3& u, const Scalar& depth) {
    requireFinite(u, "FromBearingDepth");
    using std::isinf;
    using std::isnan;
    if (isnan(depth)) throw std::invalid_argument("quatfeat::FromBearingDepth: NaN depth");
    const Scalar n = internal::scaledNorm(u);
    if (!(n > Scalar(0))) throw std::invalid_argument("quatfeat::FromBearingDepth: zero bearing");
    const Vector3 unit = u / n;
    if (isinf(depth)) return FeatureQuaternion(homogeneousOf(unit, Scalar(0)));
    // Through the point, not 1/depth: a subnormal depth would make 1/depth overflow.
    return FeatureQuaternion(
        internal::scaledNormalize(homogeneousOf(Vector3(unit * depth), Scalar(1))));
  }

  /// The point u / rho along a unit-normalized bearing u, rho = inverse depth (0: infinity,
  /// rho < 0: the point -u/|rho|). Throws std::invalid_argument on zero or non-finite u or
  /// non-finite rho.
  static FeatureQuaternion FromInverseDepth(const Vector3& u, const Scalar& rho) {
    requireFinite(u, "FromInverseDepth");
    using std::isfinite;
    if (!isfinite(rho)) throw std::invalid_argument("quatfeat::FromInverseDepth: non-finite rho");
    const Scalar n = internal::scaledNorm(u);
    if (!(n > Scalar(0))) throw std::invalid_argument("quatfeat::FromInverseDepth: zero bearing");
    return FeatureQuaternion(internal::scaledNormalize(homogeneousOf(Vector3(u / n), rho)));
  }

  /// Normalizes xyzw = [v; b]. Throws std::invalid_argument on zero norm or non-finite
  /// input.
  /// The norm is taken with scaling, so tiny (1e-30) and huge (1e30) finite inputs in
  /// float normalize correctly instead of under- or overflowing.
  static FeatureQuaternion FromCoeffs(const Vector4& xyzw) {
    requireFinite(xyzw, "FromCoeffs");
    if (!(internal::scaledNorm(xyzw) > Scalar(0))) {
      throw std::invalid_argument("quatfeat::FromCoeffs: zero norm");
    }
    return FeatureQuaternion(internal::scaledNormalize(xyzw));
  }

  /// The unit-norm policy, the one rule for coefficients given as a feature quaternion
  /// (FromUnitCoeffs here, and the Python package's from_coeffs and batch functions): they
  /// are finite and their norm is within UnitNormTolerance() of 1. The tolerance is 1e-6 in
  /// double and 1e-4 in float (about 840 ulps): far above the rounding that boxplus,
  /// transform and a text round trip leave, far below a vector that was never normalized.
  static Scalar UnitNormTolerance() {
    return std::is_same<Scalar, float>::value ? Scalar(1e-4) : Scalar(1e-6);
  }

  /// True when xyzw meets the unit-norm policy (finite, ||xyzw| - 1| <= UnitNormTolerance()).
  static bool IsUnitCoeffs(const Vector4& xyzw) {
    using std::abs;
    return xyzw.allFinite() && abs(xyzw.norm() - Scalar(1)) <= UnitNormTolerance();
  }

  /// Coefficients that meet the unit-norm policy (IsUnitCoeffs), normalized to remove the
  /// residue. Throws std::invalid_argument naming the norm otherwise: a vector that was never
  /// normalized is refused rather than silently scaled (FromCoeffs normalizes anything).
  static FeatureQuaternion FromUnitCoeffs(const Vector4& xyzw) {
    requireFinite(xyzw, "FromUnitCoeffs");
    if (!IsUnitCoeffs(xyzw)) {
      throw std::invalid_argument("quatfeat::FromUnitCoeffs: not unit (|c| = " +
                                  std::to_string(static_cast<double>(xyzw.norm())) + ")");
    }
    return FeatureQuaternion(xyzw / xyzw.norm());
  }

  /// Wraps coefficients the caller guarantees to be unit norm and finite (no check, no
  /// normalization). For hot paths that produce unit quaternions by construction.
  static FeatureQuaternion FromUnitCoeffsUnchecked(const Vector4& xyzw) {
    return FeatureQuaternion(xyzw);
  }

  /// [v; b], unit norm.
  const Vector4& coeffs() const { return coeffs_; }
  /// The vector part v.
  Vector3 vec() const { return coeffs_.template head<3>(); }
  /// The scalar part b (the homogeneous weight).
  const Scalar& w() const { return coeffs_(3); }

  /// The Cartesian point v / b (eq. 2). Domain: b != 0 and v / b representable; at b = 0
  /// the components are +-inf (or NaN where v is 0 too), and a subnormal b (a depth beyond
  /// the largest Scalar) overflows to +-inf: use point(Vector3*), which flags both.
  /// Accuracy: a few ulps at every representable depth (docs/numeric_edges.md).
  Vector3 point() const { return vec() / w(); }

  /// The Cartesian point, with a validity flag instead of infinities: returns false and
  /// leaves *p untouched when |b| <= tolerance, or when v / b is not representable in
  /// Scalar (a subnormal b, i.e. a depth beyond the largest Scalar, overflows).
  bool point(Vector3* p, const Scalar& tolerance = Scalar(0)) const {
    using std::abs;
    using std::isfinite;
    if (!(abs(w()) > tolerance)) return false;
    const Vector3 q = point();
    if (!(isfinite(q(0)) && isfinite(q(1)) && isfinite(q(2)))) return false;
    *p = q;
    return true;
  }

  /// The unit direction from the frame origin to the point, sign(b) v / |v|, so that for a
  /// finite point it is p/|p|. At infinity (b = 0) it is v/|v|. At the origin (v = 0)
  /// there is no direction: returns [0 0 0].
  /// |v| is taken with scaling (internal::scaledNorm), so the bearing is unit for every
  /// v != 0, however close to the origin (|v| down to the smallest subnormal).
  Vector3 bearing() const {
    if (!(internal::maxAbsCoeff(vec()) > Scalar(0))) return Vector3::Zero();
    return (w() < Scalar(0) ? Scalar(-1) : Scalar(1)) * internal::scaledNormalize(vec());
  }

  /// Inverse distance 1/|p| = |b| / |v| from the frame origin: 0 at infinity; +inf at
  /// the origin.
  Scalar inverseDepth() const {
    using std::abs;
    return abs(w()) / internal::scaledNorm(vec());
  }

  /// True when |b| <= tolerance (by default exactly 0): the point is at infinity.
  bool isAtInfinity(const Scalar& tolerance = Scalar(0)) const {
    using std::abs;
    return !(abs(w()) > tolerance);
  }

  /// The same point in another scalar type (e.g. float -> double, double -> Jet).
  template <typename NewScalar>
  FeatureQuaternion<NewScalar> cast() const {
    return FeatureQuaternion<NewScalar>::FromUnitCoeffsUnchecked(
        coeffs_.template cast<NewScalar>());
  }

  /// True when the two represent the same point to relative precision prec, treating f
  /// and -f as equal.
  bool isApprox(const FeatureQuaternion& other,
                const Scalar& prec = Eigen::NumTraits<Scalar>::dummy_precision()) const {
    return coeffs_.isApprox(other.coeffs_, prec) || coeffs_.isApprox(-other.coeffs_, prec);
  }

  /// f^-1 = [-v; b] as coefficients (a quaternion, not a point: the JPL inverse).
  Vector4 inverseCoeffs() const { return quaternionInverse(coeffs_); }

  /// boxplus(f, d) = Exp(d) (x)JPL f (eq. 8, docs/math.md section 2). Defined for every finite d
  /// with a finite |d| (see expMap; a non-finite d gives non-finite coefficients:
  /// estimators must not pass one). The result is unit to an ulp at every depth and at
  /// infinity; being stored to absolute precision eps, a step d is resolved to about
  /// eps / |d| relative: in float a step below about 1e-4 loses 1e-3 of itself
  /// (docs/numeric_edges.md).
  FeatureQuaternion boxplus(const Vector3& delta) const {
    return FeatureQuaternion(boxplusCoeffs(coeffs_, delta));
  }

  /// y.boxminus(x) = Log(y (x)JPL x^-1) (docs/math.md section 2): the d with
  /// x.boxplus(d) == y. |d| <= pi; it does not identify y with -y (see shortestBoxminus).
  /// Near |d| = pi the chart folds and the direction of d is recovered to about
  /// eps / (pi - |d|) only (float: 1e-3 at pi - 1e-4; docs/numeric_edges.md).
  Vector3 boxminus(const FeatureQuaternion& x) const {
    return logMap(jplProduct(coeffs_, x.inverseCoeffs()));
  }

  /// The shortest error from x to this point, identifying f with -f: y (x)JPL x^-1 is
  /// flipped to w >= 0 before Log, so |d| <= pi/2. x.boxplus(d) equals this point up
  /// to sign. Use it for estimator errors (NEES, residuals against the truth).
  Vector3 shortestBoxminus(const FeatureQuaternion& x) const {
    Vector4 q = jplProduct(coeffs_, x.inverseCoeffs());
    if (q(3) < Scalar(0)) q = -q;
    return logMap(q);
  }

  /// F = d boxplus(f, d) / d d at d = 0 = [b I + [v x]; -v^T] (4x3, eq. 13, 16).
  /// F^T F = I and F^T f = 0.
  Matrix43 plusJacobian() const { return plusJacobianOf(coeffs_); }

  /// d boxminus(y, f) / d y at y = f, = F^T (3x4, docs/math.md section 2).
  Matrix34 minusJacobian() const { return plusJacobian().transpose(); }

  /// F for any unit [v; b] (eq. 16); used for G of a transformed quaternion too.
  template <typename Derived>
  static Matrix43 plusJacobianOf(const Eigen::MatrixBase<Derived>& q) {
    Matrix43 F;
    F.template topRows<3>() = q(3) * Matrix3::Identity() + skew(q.template head<3>());
    F.template bottomRows<1>() = -q.template head<3>().transpose();
    return F;
  }

  // ---- The point-parameterization interface (see parameterizations.hpp) ----
  /// Name used by apps and output files.
  static const char* name() { return "quaternion"; }
  /// The homogeneous point: the coefficients themselves.
  const Vector4& homogeneous() const { return coeffs_; }
  /// d homogeneous() / d delta at delta = 0: F.
  Matrix43 homogeneousJacobian() const { return plusJacobian(); }
  /// d point() / d delta at delta = 0 = (1/b)(b I + [v x]) + (v / b^2) v^T. Domain: b != 0.
  Matrix3 pointJacobian() const {
    const Scalar b = w();
    return (b * Matrix3::Identity() + skew(vec())) / b + vec() * vec().transpose() / (b * b);
  }

  /// Normalizes in place (a no-op up to rounding: the invariant already holds).
  void normalize() { coeffs_ /= coeffs_.norm(); }
  /// The same, as a copy.
  FeatureQuaternion normalized() const { return FeatureQuaternion(coeffs_ / coeffs_.norm()); }

 private:
  explicit FeatureQuaternion(const Vector4& unit) : coeffs_(unit) {}

  // [x; w] without Eigen's comma initializer, whose 3-into-4 block copy trips g++ 12's
  // -Warray-bounds (a false positive that -Werror consumers would see).
  static Vector4 homogeneousOf(const Vector3& x, const Scalar& w) {
    Vector4 h;
    h.template head<3>() = x;
    h(3) = w;
    return h;
  }

  template <typename Derived>
  static void requireFinite(const Eigen::MatrixBase<Derived>& x, const char* where) {
    using std::isfinite;
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      if (!isfinite(x(i))) {
        throw std::invalid_argument(std::string("quatfeat::") + where + ": non-finite input");
      }
    }
  }

  Vector4 coeffs_;
};

using FeatureQuaterniond = FeatureQuaternion<double>;
using FeatureQuaternionf = FeatureQuaternion<float>;

}  // namespace quatfeat
