// quatfeat-fuzz-core-<scalar>: the core library on arbitrary bit patterns, for the scalar
// QUATFEAT_FUZZ_SCALAR (double or float). Properties, from the headers' documentation:
// - FromCoeffs throws std::invalid_argument exactly for zero or non-finite input, and
//   otherwise returns finite unit coefficients;
// - for finite d with a finite |d|, boxplus is finite and unit; boxminus(boxplus(x, d), x) == d for
//   |d| < pi/2; boxminus and shortestBoxminus stay within pi and pi/2 and boxplus
//   undoes them;
// - transform (with both Jacobians, in their documented range), projectNormalized,
//   PinholeCamera::project (where the pixel is representable) and unitVectorResidual give
//   finite values on finite input (a projection's y always; its Jacobian when the status
//   is not kOnPrincipalPlane);
// - FeatureQuaternionManifold: Plus == boxplus bit for bit, Plus(x, 0) == x, Minus
//   inverts Plus for |d| < pi/2.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>

#include "fuzz_check.hpp"
#include "quatfeat/ceres.hpp"
#include "quatfeat/quatfeat.hpp"

namespace {

using quatfeat::fuzz::ByteReader;
using quatfeat::fuzz::require;
using Scalar = QUATFEAT_FUZZ_SCALAR;
using FQ = quatfeat::FeatureQuaternion<Scalar>;
using Vector2 = Eigen::Matrix<Scalar, 2, 1>;
using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
using Vector4 = Eigen::Matrix<Scalar, 4, 1>;
using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;

constexpr Scalar kEps = std::numeric_limits<Scalar>::epsilon();
// Unit norm to ~1e-6 in float and ~1e-12 in double (a few ulps of the normalization).
constexpr double kUnitTol = sizeof(Scalar) == 4 ? 1e-6 : 1e-12;
// Round trips through sin/cos and atan2, relative to max(1, |d|).
constexpr double kRoundTripTol = 64.0 * static_cast<double>(kEps);
constexpr double kPi = quatfeat::kPi<double>;

template <typename Derived>
Eigen::Matrix<Scalar, Derived::RowsAtCompileTime, Derived::ColsAtCompileTime> read(ByteReader* in) {
  Eigen::Matrix<Scalar, Derived::RowsAtCompileTime, Derived::ColsAtCompileTime> m;
  for (Eigen::Index i = 0; i < m.size(); ++i) m(i) = in->next<Scalar>();
  return m;
}

// The norm in long double, so that the check is not limited by the scalar's own rounding.
template <typename Derived>
long double normOf(const Eigen::MatrixBase<Derived>& v) {
  return std::sqrt(v.template cast<long double>().squaredNorm());
}

// v / |v| computed in long double, so that subnormal input still gives a unit vector.
template <typename Derived>
Eigen::Matrix<Scalar, Derived::RowsAtCompileTime, 1> unitOf(const Eigen::MatrixBase<Derived>& v) {
  return (v.template cast<long double>() / normOf(v)).template cast<Scalar>();
}

template <typename Derived>
bool isUnit(const Eigen::MatrixBase<Derived>& q) {
  return q.allFinite() && std::fabs(normOf(q) - 1.0L) <= kUnitTol;
}

// |a - b| <= tol max(1, |b|), in long double.
template <typename A, typename B>
bool near(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b, double tol) {
  const long double diff = normOf(a.template cast<long double>() - b.template cast<long double>());
  return diff <= tol * std::max(1.0L, normOf(b));
}

// x.boxplus(d) equals y up to sign.
bool samePoint(const Vector4& a, const Vector4& b, double tol) {
  return near(a, b, tol) || near(a, (-b).eval(), tol);
}

FQ checkFromCoeffs(const Vector4& q) {
  const bool ok_input = q.allFinite() && !q.isZero(0);
  try {
    const FQ f = FQ::FromCoeffs(q);
    require(ok_input, "FromCoeffs accepted zero or non-finite coefficients");
    require(isUnit(f.coeffs()), "FromCoeffs returns unit coefficients");
    return f;
  } catch (const std::invalid_argument&) {
    require(!ok_input, "FromCoeffs threw on finite, non-zero coefficients");
    return FQ();
  }
}

void checkCharts(const FQ& x, const Vector3& d) {
  const FQ y = x.boxplus(d);
  require(isUnit(y.coeffs()), "boxplus of a finite d is finite and unit");
  const double nd = static_cast<double>(normOf(d));
  if (nd < kPi / 2) {
    require(near(y.boxminus(x), d, kRoundTripTol), "boxminus(boxplus(x, d), x) == d");
  }
  const Vector3 e = y.boxminus(x);
  require(e.allFinite() && normOf(e) <= kPi * (1 + kRoundTripTol), "|boxminus| <= pi");
  require(samePoint(x.boxplus(e).coeffs(), y.coeffs(), kRoundTripTol),
          "boxplus(x, boxminus(y, x)) == y");
  const Vector3 s = y.shortestBoxminus(x);
  require(s.allFinite() && normOf(s) <= kPi / 2 * (1 + kRoundTripTol),
          "|shortestBoxminus| <= pi/2");
  require(samePoint(x.boxplus(s).coeffs(), y.coeffs(), kRoundTripTol),
          "boxplus(x, shortestBoxminus(y, x)) == +-y");
}

// A rotation from four input values (identity where they do not normalize).
Matrix3 rotationFrom(const Vector4& r) {
  const long double n = normOf(r);
  if (!(r.allFinite() && n > 0 && std::isfinite(n))) return Matrix3::Identity();
  return Eigen::Quaternion<Scalar>(unitOf(r)).toRotationMatrix();
}

// transform's documented range: g finite for |p| <= max / 4; J_g_f finite while
// 2 (1 + |p|) / |T f| is representable (with room for the product's sums).
// Returns g, or nothing outside that range.
std::optional<FQ> checkTransform(const FQ& f, const Matrix3& R, const Vector3& p) {
  Matrix3 J_g_f;
  Eigen::Matrix<Scalar, 3, 6> J_g_pose;
  const FQ g = quatfeat::transform(f, R, p, &J_g_f, &J_g_pose);
  const long double big = std::numeric_limits<Scalar>::max();
  const long double np = normOf(p);
  if (np > big / 4) return std::nullopt;
  require(isUnit(g.coeffs()), "transform is finite and unit");
  require(J_g_pose.allFinite(), "transform's pose Jacobian is finite");
  // The bound uses s = |T f| as transform() computes it, in Scalar: v - b p can cancel to
  // far less in Scalar than in long double, and it is that s the Jacobian divides by.
  Eigen::Matrix<Scalar, 4, 1> tf_s;
  tf_s.template head<3>() = R * (f.vec() - f.w() * p);
  tf_s(3) = f.w();
  const Eigen::Matrix<long double, 4, 1> tf = tf_s.template cast<long double>();
  if (2 * (1 + np) / std::sqrt(tf.squaredNorm()) < big / 16) {
    require(J_g_f.allFinite(), "transform's feature Jacobian is finite");
  }
  return g;
}

void checkProjections(const FQ& g, const Vector4& intrinsics, const Vector3& u_in) {
  Eigen::Matrix<Scalar, 2, 3> J;
  const quatfeat::Projection<Scalar> pn = quatfeat::projectNormalized(g, &J);
  require(pn.y.allFinite(), "projectNormalized's y is finite");
  const bool on_plane = pn.status == quatfeat::ProjectionStatus::kOnPrincipalPlane;
  if (!on_plane) require(J.allFinite(), "projectNormalized's Jacobian is finite");

  const bool ok_camera = intrinsics.allFinite() && intrinsics(0) > 0 && intrinsics(1) > 0;
  try {
    const quatfeat::PinholeCamera<Scalar> camera(intrinsics(0), intrinsics(1), intrinsics(2),
                                                 intrinsics(3));
    require(ok_camera, "PinholeCamera accepted a bad focal length or principal point");
    const quatfeat::Projection<Scalar> pp = camera.project(g, &J);
    require(pp.status == pn.status, "project and projectNormalized agree on the status");
    // Finite where f |y_n| + |c| is representable (the pixel itself).
    const long double big = std::numeric_limits<Scalar>::max();
    const Vector2 f(intrinsics(0), intrinsics(1));
    bool representable = true;
    for (int i = 0; i < 2; ++i) {
      const long double px = static_cast<long double>(f(i)) * std::fabs(pn.y(i)) +
                             std::fabs(static_cast<long double>(intrinsics(2 + i)));
      representable = representable && px < big / 2;
    }
    if (representable) require(pp.y.allFinite(), "PinholeCamera::project's y is finite");
  } catch (const std::invalid_argument&) {
    require(!ok_camera, "PinholeCamera threw on a valid focal length and principal point");
  }

  const long double nu = normOf(u_in);
  if (u_in.allFinite() && nu > 0 && std::isfinite(nu)) {
    const Vector3 u = unitOf(u_in);
    Matrix3 J_y_g, J_y_alpha;
    const Vector3 y = quatfeat::unitVectorResidual(g, u, &J_y_g, &J_y_alpha);
    require(y.allFinite() && normOf(y) <= 1 + kUnitTol, "unitVectorResidual is finite, <= 1");
    require(J_y_g.allFinite() && J_y_alpha.allFinite(),
            "unitVectorResidual's Jacobians are finite");
  }
}

void checkManifold(const FQ& f, const Vector3& d_in) {
  const quatfeat::FeatureQuaternionManifold m;
  // Unit in double too (a float f is unit to float precision only): the manifold's domain.
  const Eigen::Vector4d x = f.coeffs().template cast<double>().normalized();
  const Eigen::Vector3d d = d_in.template cast<double>();
  Eigen::Vector4d y;
  m.Plus(x.data(), d.data(), y.data());
  require(y == quatfeat::boxplusCoeffs(x, d), "Plus == boxplus bit for bit");
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  Eigen::Vector4d x0;
  m.Plus(x.data(), zero.data(), x0.data());
  require(near(x0, x, 4 * std::numeric_limits<double>::epsilon()), "Plus(x, 0) == x");
  if (d.norm() < kPi / 2) {
    Eigen::Vector3d back;
    m.Minus(y.data(), x.data(), back.data());
    require(near(back, d, 64 * std::numeric_limits<double>::epsilon()),
            "Minus(Plus(x, d), x) == d");
  }
  double J[12];
  m.PlusJacobian(x.data(), J);
  require(Eigen::Map<Eigen::Matrix<double, 12, 1>>(J).allFinite(), "PlusJacobian is finite");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ByteReader in(data, size);
  const FQ f = checkFromCoeffs(read<Vector4>(&in));
  const Vector3 d = read<Vector3>(&in);
  // boxplus's domain: d and |d| finite (expMap).
  if (d.allFinite() && normOf(d) <= std::numeric_limits<Scalar>::max()) {
    checkCharts(f, d);
    checkManifold(f, d);
  }
  const Matrix3 R = rotationFrom(read<Vector4>(&in));
  const Vector3 p = read<Vector3>(&in);
  const Vector4 intrinsics = read<Vector4>(&in);
  const Vector3 u = read<Vector3>(&in);
  if (p.allFinite()) {
    if (const std::optional<FQ> g = checkTransform(f, R, p)) checkProjections(*g, intrinsics, u);
  }
  return 0;
}
