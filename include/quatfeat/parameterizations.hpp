// quatfeat: the point parameterizations compared in the paper, behind one interface.
//
// Every parameterization P (FeatureQuaternion, CartesianPoint, InverseDepthPoint) offers:
//
//   using Scalar, Vector3, Vector4;           kAmbientSize (stored), kTangentSize == 3
//   static const char* name();               "quaternion", "cartesian", "inverse_depth"
//   P boxplus(const Vector3& delta) const;    the update with the native error state
//   Vector3 boxminus(const P& x) const;       y.boxminus(x): x.boxplus(d) == y
//   Vector4 homogeneous() const;              the point as a homogeneous 4-vector [h; w]
//   Matrix<4,3> homogeneousJacobian() const;  d homogeneous() / d delta at delta = 0
//   Vector3 point() const;                    the Cartesian point (domain: w != 0)
//   Matrix3 pointJacobian() const;            d point() / d delta (domain: w != 0)
//
// and the free function nativeError(truth, estimate), the error state an estimator's
// covariance describes. All coordinates are in the parameterization's own (anchor) frame;
// move the homogeneous point with transformHomogeneous() or transform().
// Generic code (triangulation, EKF, bundle adjustment) is written once against this, and
// checks it with static_assert(isPointParameterization<P>).
#pragma once

#include <cmath>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include <Eigen/Core>

#include "quatfeat/feature_quaternion.hpp"

namespace quatfeat {

/// A Cartesian point [x y z] with additive error: p = p^ + delta.
template <typename ScalarT>
class CartesianPoint {
 public:
  using Scalar = ScalarT;
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
  using Vector4 = Eigen::Matrix<Scalar, 4, 1>;
  using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;
  using Matrix43 = Eigen::Matrix<Scalar, 4, 3>;
  static constexpr int kAmbientSize = 3;
  static constexpr int kTangentSize = 3;

  CartesianPoint() : p_(Vector3::Zero()) {}
  /// Throws std::invalid_argument if p is not finite.
  static CartesianPoint FromPoint(const Vector3& p) {
    using std::isfinite;
    if (!(isfinite(p(0)) && isfinite(p(1)) && isfinite(p(2)))) {
      throw std::invalid_argument("quatfeat::CartesianPoint::FromPoint: non-finite point");
    }
    return CartesianPoint(p);
  }
  static const char* name() { return "cartesian"; }

  CartesianPoint boxplus(const Vector3& delta) const { return CartesianPoint(p_ + delta); }
  Vector3 boxminus(const CartesianPoint& x) const { return p_ - x.p_; }
  Vector4 homogeneous() const {
    Vector4 h;  // no comma initializer: g++ 12 -Warray-bounds false positive
    h.template head<3>() = p_;
    h(3) = Scalar(1);
    return h;
  }
  Matrix43 homogeneousJacobian() const {
    Matrix43 J = Matrix43::Zero();
    J.template topRows<3>().setIdentity();
    return J;
  }
  const Vector3& point() const { return p_; }
  Matrix3 pointJacobian() const { return Matrix3::Identity(); }
  /// The native coordinates [x y z].
  const Vector3& coeffs() const { return p_; }

 private:
  explicit CartesianPoint(const Vector3& p) : p_(p) {}
  Vector3 p_;
};

/// Inverse depth [alpha beta rho] in its anchor frame A (the MSCKF form of the paper's
/// section II): point = [alpha beta 1] / rho, homogeneous [alpha beta 1 rho]. Additive error.
/// rho = 0 is a point at infinity; rho < 0 lies behind the anchor's principal plane.
template <typename ScalarT>
class InverseDepthPoint {
 public:
  using Scalar = ScalarT;
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
  using Vector4 = Eigen::Matrix<Scalar, 4, 1>;
  using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;
  using Matrix43 = Eigen::Matrix<Scalar, 4, 3>;
  static constexpr int kAmbientSize = 3;
  static constexpr int kTangentSize = 3;

  InverseDepthPoint() : x_(Scalar(0), Scalar(0), Scalar(1)) {}
  /// From [alpha beta rho]. Throws std::invalid_argument if not finite.
  static InverseDepthPoint FromCoeffs(const Vector3& abr) {
    using std::isfinite;
    if (!(isfinite(abr(0)) && isfinite(abr(1)) && isfinite(abr(2)))) {
      throw std::invalid_argument("quatfeat::InverseDepthPoint::FromCoeffs: non-finite input");
    }
    return InverseDepthPoint(abr);
  }
  /// From a Cartesian point in the anchor frame. Throws std::invalid_argument unless p is
  /// finite with p_z != 0.
  static InverseDepthPoint FromPoint(const Vector3& p) {
    using std::isfinite;
    if (!(isfinite(p(0)) && isfinite(p(1)) && isfinite(p(2))) || p(2) == Scalar(0)) {
      throw std::invalid_argument(
          "quatfeat::InverseDepthPoint::FromPoint: need a finite point with z != 0");
    }
    return InverseDepthPoint(Vector3(p(0) / p(2), p(1) / p(2), Scalar(1) / p(2)));
  }
  /// From a homogeneous point [h; w] in the anchor frame. Returns false (and leaves *out
  /// untouched) when h_z is 0 or the input is not finite: inverse depth cannot represent a
  /// point on the anchor's principal plane.
  static bool FromHomogeneous(const Vector4& hw, InverseDepthPoint* out) {
    using std::isfinite;
    if (!(hw(2) != Scalar(0))) return false;
    const Vector3 abr(hw(0) / hw(2), hw(1) / hw(2), hw(3) / hw(2));
    if (!(isfinite(abr(0)) && isfinite(abr(1)) && isfinite(abr(2)))) return false;
    *out = InverseDepthPoint(abr);
    return true;
  }
  static const char* name() { return "inverse_depth"; }

  InverseDepthPoint boxplus(const Vector3& delta) const { return InverseDepthPoint(x_ + delta); }
  Vector3 boxminus(const InverseDepthPoint& x) const { return x_ - x.x_; }
  Vector4 homogeneous() const {
    Vector4 h;
    h << x_(0), x_(1), Scalar(1), x_(2);
    return h;
  }
  Matrix43 homogeneousJacobian() const {
    Matrix43 J = Matrix43::Zero();
    J(0, 0) = Scalar(1);
    J(1, 1) = Scalar(1);
    J(3, 2) = Scalar(1);
    return J;
  }
  /// [alpha beta 1] / rho. Domain: rho != 0.
  Vector3 point() const { return Vector3(x_(0), x_(1), Scalar(1)) / x_(2); }
  /// Domain: rho != 0.
  Matrix3 pointJacobian() const {
    const Scalar ir = Scalar(1) / x_(2);
    Matrix3 J = Matrix3::Zero();
    J(0, 0) = ir;
    J(1, 1) = ir;
    J.col(2) = -Vector3(x_(0), x_(1), Scalar(1)) * ir * ir;
    return J;
  }
  /// The native coordinates [alpha beta rho].
  const Vector3& coeffs() const { return x_; }

 private:
  explicit InverseDepthPoint(const Vector3& x) : x_(x) {}
  Vector3 x_;
};

namespace internal {
/// The contract of the file comment, member by member (detection idiom): false when a
/// member is missing, true only when every member exists with the stated type.
template <typename P, typename = void>
struct PointParameterizationCheck : std::false_type {};

template <typename P>
struct PointParameterizationCheck<
    P, std::void_t<typename P::Scalar, decltype(P::kAmbientSize), decltype(P::kTangentSize),
                   decltype(P::name()),
                   decltype(std::declval<const P&>().boxplus(
                       std::declval<const Eigen::Matrix<typename P::Scalar, 3, 1>&>())),
                   decltype(std::declval<const P&>().boxminus(std::declval<const P&>())),
                   decltype(std::declval<const P&>().homogeneous()),
                   decltype(std::declval<const P&>().homogeneousJacobian()),
                   decltype(std::declval<const P&>().point()),
                   decltype(std::declval<const P&>().pointJacobian())>> {
  using S = typename P::Scalar;
  using V3 = Eigen::Matrix<S, 3, 1>;
  static constexpr bool value =
      P::kTangentSize == 3 && (P::kAmbientSize == 3 || P::kAmbientSize == 4) &&
      std::is_convertible_v<decltype(P::name()), const char*> &&
      std::is_same_v<
          std::decay_t<decltype(std::declval<const P&>().boxplus(std::declval<const V3&>()))>, P> &&
      std::is_convertible_v<decltype(std::declval<const P&>().boxminus(std::declval<const P&>())),
                            V3> &&
      std::is_convertible_v<decltype(std::declval<const P&>().homogeneous()),
                            Eigen::Matrix<S, 4, 1>> &&
      std::is_convertible_v<decltype(std::declval<const P&>().homogeneousJacobian()),
                            Eigen::Matrix<S, 4, 3>> &&
      std::is_convertible_v<decltype(std::declval<const P&>().point()), V3> &&
      std::is_convertible_v<decltype(std::declval<const P&>().pointJacobian()),
                            Eigen::Matrix<S, 3, 3>>;
};
}  // namespace internal

/// True when P meets the point-parameterization contract of this file's comment. Generic
/// code states it with static_assert, so that a type that does not meet it is named in
/// one clear error instead of deep inside a template.
template <typename P>
inline constexpr bool isPointParameterization = internal::PointParameterizationCheck<P>::value;

static_assert(isPointParameterization<FeatureQuaternion<double>>);
static_assert(isPointParameterization<CartesianPoint<double>>);
static_assert(isPointParameterization<InverseDepthPoint<double>>);

/// The native error of an estimate against the truth, the quantity whose covariance an
/// estimator reports: truth.boxminus(estimate) for the additive parameterizations...
template <typename P>
Eigen::Matrix<typename P::Scalar, 3, 1> nativeError(const P& truth, const P& estimate) {
  static_assert(isPointParameterization<P>, "nativeError: P is not a point parameterization");
  return truth.boxminus(estimate);
}

/// ... and, for the feature quaternion, the shortest error (f and -f are one point).
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 1> nativeError(const FeatureQuaternion<Scalar>& truth,
                                        const FeatureQuaternion<Scalar>& estimate) {
  return truth.shortestBoxminus(estimate);
}

}  // namespace quatfeat
