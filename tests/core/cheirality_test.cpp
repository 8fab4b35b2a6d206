// Cheirality in the core (docs/cheirality.md): sideOf, cheiralRepresentative and
// cheiralBoxplus, typed over float and double.
#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "support/test_utils.hpp"
#include "quatfeat/cheirality.hpp"

namespace quatfeat {
namespace {

using test::Random;

template <typename Scalar>
class CoreCheirality : public test::TypedFixture<Scalar> {};
TYPED_TEST_SUITE(CoreCheirality, test::ScalarTypes);

TYPED_TEST(CoreCheirality, SideOfIsScaleAndSignInvariant) {
  using V4 = typename TestFixture::V4;
  const V4 front(0.3f, -0.2f, 5.0f, 1.0f);
  const V4 behind(0.3f, -0.2f, -5.0f, 1.0f);
  for (const double s : {1.0, 1e-6, 1e6, -1.0, -1e-6}) {
    const V4 f = front * static_cast<TypeParam>(s);
    const V4 b = behind * static_cast<TypeParam>(s);
    EXPECT_EQ(sideOf(f), Side::kInFront) << s;
    EXPECT_EQ(sideOf(b), Side::kBehind) << s;
    // A camera looking down -z (BAL) sees the other half-space.
    EXPECT_EQ(sideOf(f, -1), Side::kBehind) << s;
    EXPECT_EQ(sideOf(b, -1), Side::kInFront) << s;
  }
  EXPECT_EQ(sideOf(V4(1, 2, 0, 1)), Side::kOnPrincipalPlane);
  EXPECT_EQ(sideOf(V4(1, 2, 0, 0)), Side::kOnPrincipalPlane);
}

TYPED_TEST(CoreCheirality, PointAtInfinityTakesTheSideOfItsDirection) {
  using V4 = typename TestFixture::V4;
  EXPECT_EQ(sideOf(V4(0.1f, 0.0f, 0.9f, 0.0f)), Side::kInFront);
  EXPECT_EQ(sideOf(V4(0.1f, 0.0f, -0.9f, 0.0f)), Side::kBehind);
  // The limit from b > 0: a far point in front has the side of [v; 0].
  const V4 far(0.1f, 0.0f, 0.9f, 1e-30f);
  EXPECT_EQ(sideOf(far), sideOf(V4(0.1f, 0.0f, 0.9f, 0.0f)));
}

TYPED_TEST(CoreCheirality, RepresentativeHasNonNegativeWeight) {
  using V4 = typename TestFixture::V4;
  const V4 x(0.1f, 0.2f, 0.3f, -0.9f);
  EXPECT_EQ(cheiralRepresentative(x), V4(-x));
  EXPECT_EQ(cheiralRepresentative(V4(-x)), V4(-x));
  const V4 at_infinity(0.6f, 0.0f, -0.8f, 0.0f);
  EXPECT_EQ(cheiralRepresentative(at_infinity), at_infinity);
  EXPECT_EQ(sideOf(cheiralRepresentative(x)), sideOf(x));
}

TYPED_TEST(CoreCheirality, StepThatStaysInTheHemisphereIsBoxplusBitForBit) {
  using Scalar = TypeParam;
  using V3 = typename TestFixture::V3;
  using V4 = typename TestFixture::V4;
  Random rng(7);
  int compared = 0;
  for (int i = 0; i < 2000; ++i) {
    const V4 x = cheiralRepresentative(rng.unitQuaternion().cast<Scalar>());
    const V3 d = (rng.gaussian3() * rng.uniform(0.0, 1.5)).cast<Scalar>();
    const V4 plain = boxplusCoeffs(x, d);
    // b(s) along the geodesic is A cos(s + phi): a step shorter than pi that ends at b >= 0
    // never crossed; longer ones may have crossed and come back.
    if (plain(3) < Scalar(0) || d.norm() >= Scalar(3.1)) continue;
    bool stopped = true;
    EXPECT_EQ(cheiralBoxplus(x, d, &stopped), plain);
    EXPECT_FALSE(stopped);
    ++compared;
  }
  EXPECT_GT(compared, 1000);
}

TYPED_TEST(CoreCheirality, CrossingStepStopsWhereItsGeodesicReachesInfinity) {
  using Scalar = TypeParam;
  using V3 = typename TestFixture::V3;
  using V4 = typename TestFixture::V4;
  Random rng(11);
  const double tol = std::is_same<Scalar, float>::value ? 1e-5 : 1e-12;
  int crossed = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector4d xd = cheiralRepresentative(rng.unitQuaternion());
    if (xd(3) < 1e-3) continue;
    const Eigen::Vector3d dd = rng.gaussian3() * rng.uniform(0.1, 3.0);
    const V4 x = xd.cast<Scalar>();
    const V3 d = dd.cast<Scalar>();
    // The first zero of b along the step, found in double by bisection on the geodesic.
    const double theta = dd.norm();
    const Eigen::Vector3d u = dd / theta;
    auto b_at = [&](double s) { return boxplusCoeffs(xd, Eigen::Vector3d(s * u))(3); };
    double lo = 0.0, hi = theta;
    if (b_at(hi) >= 0.0 && theta < M_PI) continue;  // no crossing
    // The geodesic's b(s) = A cos s - c sin s: sample for the first sign change.
    double first = -1.0;
    for (int k = 1; k <= 4000; ++k) {
      const double s = theta * k / 4000.0;
      if (b_at(s) < 0.0) {
        lo = theta * (k - 1) / 4000.0;
        hi = s;
        first = s;
        break;
      }
    }
    if (first < 0.0) continue;  // touched zero without going negative
    for (int k = 0; k < 80; ++k) {
      const double mid = 0.5 * (lo + hi);
      (b_at(mid) < 0.0 ? hi : lo) = mid;
    }
    Eigen::Vector4d expected = boxplusCoeffs(xd, Eigen::Vector3d(lo * u));
    expected(3) = 0.0;
    expected.head<3>().normalize();
    bool stopped = false;
    const V4 r = cheiralBoxplus(x, d, &stopped);
    EXPECT_TRUE(stopped);
    EXPECT_EQ(r(3), Scalar(0));
    EXPECT_NEAR(static_cast<double>(r.norm()), 1.0, tol);
    EXPECT_LE((r.template cast<double>() - expected).norm(), 100 * tol)
        << "x " << xd.transpose() << " d " << dd.transpose();
    ++crossed;
  }
  EXPECT_GT(crossed, 300);
}

TYPED_TEST(CoreCheirality, NoStepEverEndsBeyondInfinity) {
  using Scalar = TypeParam;
  using V3 = typename TestFixture::V3;
  using V4 = typename TestFixture::V4;
  Random rng(3);
  const double tol = std::is_same<Scalar, float>::value ? 1e-5 : 1e-13;
  for (int i = 0; i < 20000; ++i) {
    V4 x = cheiralRepresentative(rng.unitQuaternion().cast<Scalar>());
    if (i % 4 == 0) {  // points at infinity, exactly
      x(3) = Scalar(0);
      x.template head<3>().normalize();
    }
    const V3 d = (rng.gaussian3() * rng.uniform(0.0, 10.0)).cast<Scalar>();
    const V4 r = cheiralBoxplus(x, d);
    ASSERT_GE(r(3), Scalar(0)) << "x " << x.transpose() << " d " << d.transpose();
    ASSERT_NEAR(static_cast<double>(r.norm()), 1.0, tol);
  }
}

TYPED_TEST(CoreCheirality, PointAtInfinityMovesAlongThePlaneAtInfinityOrInwardUnlessHeld) {
  using Scalar = TypeParam;
  using V3 = typename TestFixture::V3;
  using V4 = typename TestFixture::V4;
  const V4 x(Scalar(0.6), Scalar(0), Scalar(0.8), Scalar(0));
  const V3 v = x.template head<3>();
  const V3 tangential(Scalar(0.8), Scalar(0.1), Scalar(-0.6));  // orthogonal to v
  // Outward (along +v, b would go negative): the v component is dropped.
  const V3 outward = Scalar(0.3) * v + Scalar(0.2) * tangential;
  bool stopped = false;
  const V4 r = cheiralBoxplus(x, outward, &stopped);
  EXPECT_TRUE(stopped);
  EXPECT_EQ(r(3), Scalar(0));
  V4 expected = boxplusCoeffs(x, V3(Scalar(0.2) * tangential));
  expected(3) = Scalar(0);
  expected.template head<3>().normalize();
  EXPECT_LE((r - expected).norm(), 10 * TestFixture::tol());
  // Inward (-v): an ordinary step to finite depth, b > 0.
  const V4 in = cheiralBoxplus(x, V3(Scalar(-0.3) * v), &stopped);
  EXPECT_FALSE(stopped);
  EXPECT_GT(in(3), Scalar(0.29));
  EXPECT_EQ(in, boxplusCoeffs(x, V3(Scalar(-0.3) * v)));
  // Held (AtInfinity::kHeld): inward, outward or along, only along the plane at infinity.
  for (const double along : {-0.3, 0.0, 0.3}) {
    stopped = false;
    const V4 held = cheiralBoxplus(x, V3(Scalar(along) * v + Scalar(0.2) * tangential),
                                   AtInfinity::kHeld, &stopped);
    EXPECT_TRUE(stopped);
    EXPECT_EQ(held(3), Scalar(0));
    EXPECT_LE((held - r).norm(), 10 * TestFixture::tol());  // r's v component was dropped alike
  }
  // Only a point at infinity is held: elsewhere kHeld is kFree.
  const V4 finite = V4(Scalar(0.6), Scalar(0), Scalar(0.8), Scalar(0.1)).normalized();
  const V3 d = Scalar(-0.3) * v + Scalar(0.2) * tangential;
  EXPECT_EQ(cheiralBoxplus(finite, d, AtInfinity::kHeld), cheiralBoxplus(finite, d));
  EXPECT_EQ(cheiralBoxplus(x, d, AtInfinity::kFree), cheiralBoxplus(x, d));
}

TYPED_TEST(CoreCheirality, StopIsContinuousInTheStep) {
  using Scalar = TypeParam;
  using V3 = typename TestFixture::V3;
  using V4 = typename TestFixture::V4;
  // Origin-side point at moderate depth, step straight outward: s* = atan2(b, u.v).
  const V4 x = V4(Scalar(0), Scalar(0), Scalar(0.6), Scalar(0.8));
  const V3 u(Scalar(0), Scalar(0), Scalar(1));
  const double s_star = std::atan2(0.8, 0.6);
  const double eps = std::is_same<Scalar, float>::value ? 1e-3 : 1e-7;
  const V4 before = cheiralBoxplus(x, V3(u * Scalar(s_star - eps)));
  const V4 after = cheiralBoxplus(x, V3(u * Scalar(s_star + eps)));
  const V4 far_after = cheiralBoxplus(x, V3(u * Scalar(s_star + 1.0)));
  EXPECT_GE(before(3), Scalar(0));
  EXPECT_LE((before - after).norm(), 3 * eps);
  EXPECT_EQ(after, far_after);  // every longer step stops at the same point
  EXPECT_EQ(after(3), Scalar(0));
}

// Front planes of a few cameras that have x in front: n . x > 0 (x on the hemisphere).
template <typename Scalar>
std::vector<Eigen::Matrix<Scalar, 4, 1>> frontPlanesOf(const Eigen::Vector4d& x, Random* rng,
                                                       int count) {
  std::vector<Eigen::Matrix<Scalar, 4, 1>> planes;
  while (static_cast<int>(planes.size()) < count) {
    Eigen::Vector4d n =
        Eigen::Vector4d(rng->normal(), rng->normal(), rng->normal(), rng->normal()).normalized();
    if (n.dot(x) < 0.0) n = -n;
    if (n.dot(x) > 0.05) planes.push_back(n.cast<Scalar>());
  }
  return planes;
}

TYPED_TEST(CoreCheirality, StepThatLeavesNoFrontPlaneIsTheHemisphereStepBitForBit) {
  using Scalar = TypeParam;
  using V3 = typename TestFixture::V3;
  using V4 = typename TestFixture::V4;
  Random rng(17);
  int compared = 0;
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector4d xd = cheiralRepresentative(rng.unitQuaternion());
    const auto planes = frontPlanesOf<Scalar>(xd, &rng, 1 + i % 4);
    const V4 x = xd.cast<Scalar>();
    const V3 d = (rng.gaussian3() * rng.uniform(0.0, 0.6)).cast<Scalar>();
    const AtInfinity at = i % 2 == 0 ? AtInfinity::kFree : AtInfinity::kHeld;
    bool hemisphere_stopped = false;
    const V4 plain = cheiralBoxplus(x, d, at, &hemisphere_stopped);
    if (hemisphere_stopped) continue;
    bool left = false;
    for (const V4& n : planes) left = left || !(n.dot(plain) > Scalar(0));
    if (left) continue;
    bool stopped = true;
    EXPECT_EQ(cheiralBoxplus(x, d, at, planes, Scalar(0.5), &stopped), plain);
    EXPECT_FALSE(stopped);
    ++compared;
  }
  EXPECT_GT(compared, 1000);
  // No planes: the hemisphere step itself.
  const V4 x = V4(Scalar(0.1), Scalar(0.2), Scalar(0.3), Scalar(0.9)).normalized();
  const V3 d(Scalar(0.3), Scalar(-0.2), Scalar(2.0));
  EXPECT_EQ(cheiralBoxplus(x, d, AtInfinity::kFree, std::vector<V4>(), Scalar(0.5)),
            cheiralBoxplus(x, d));
}

TYPED_TEST(CoreCheirality, StepStopsHalfwayToTheFirstFrontPlaneItWouldLeave) {
  using Scalar = TypeParam;
  using V3 = typename TestFixture::V3;
  using V4 = typename TestFixture::V4;
  Random rng(23);
  const bool is_float = std::is_same<Scalar, float>::value;
  const double tol = is_float ? 2e-5 : 1e-9;
  int checked = 0, at_infinity = 0;
  for (int i = 0; i < 1500; ++i) {
    Eigen::Vector4d xd = cheiralRepresentative(rng.unitQuaternion());
    const bool start_at_infinity = i % 3 == 0;
    if (start_at_infinity) {
      xd(3) = 0.0;
      xd.head<3>().normalize();
    }
    const auto planes = frontPlanesOf<Scalar>(xd, &rng, 1 + i % 5);
    const Eigen::Vector3d dd = rng.gaussian3().normalized() * rng.uniform(0.2, 5.0);
    const AtInfinity at = i % 2 == 0 ? AtInfinity::kFree : AtInfinity::kHeld;
    const V4 x = xd.cast<Scalar>();
    const V3 d = dd.cast<Scalar>();
    bool stopped = false;
    const V4 r = cheiralBoxplus(x, d, at, planes, Scalar(0.5), &stopped);
    // Always a unit point on the hemisphere, in front of every plane.
    ASSERT_GE(r(3), Scalar(0));
    ASSERT_NEAR(static_cast<double>(r.norm()), 1.0, tol);
    for (const V4& n : planes) ASSERT_GT(n.dot(r), Scalar(0)) << "x " << xd.transpose();
    // The reference, in double: the geodesic of the step the hemisphere takes (d, cut at
    // infinity, or along the plane at infinity), sampled for the first s where a plane is
    // reached.
    bool hemisphere_stopped = false;
    cheiralBoxplus(xd, dd, at, &hemisphere_stopped);
    bool along_infinity = false;
    const bool held = at == AtInfinity::kHeld && xd(3) == 0.0;
    const Eigen::Vector3d e =
        hemisphere_stopped
            ? internal::cheiralStepTaken(xd, dd, dd.squaredNorm(), held, &along_infinity)
            : dd;
    const double length = e.norm();
    if (length < 1e-6 || length >= M_PI) continue;
    const Eigen::Vector3d u = e / length;
    const auto on_geodesic = [&](double s) -> Eigen::Vector4d {
      return boxplusCoeffs(xd, Eigen::Vector3d(s * u));
    };
    double first = length + 1.0;
    for (const V4& nf : planes) {
      const Eigen::Vector4d n = nf.template cast<double>();
      for (int k = 1; k <= 2000; ++k) {
        const double s = length * k / 2000.0;
        if (!(n.dot(on_geodesic(s)) > 0.0)) {
          double lo = length * (k - 1) / 2000.0, hi = s;
          for (int b = 0; b < 60; ++b) {
            const double mid = 0.5 * (lo + hi);
            (n.dot(on_geodesic(mid)) > 0.0 ? lo : hi) = mid;
          }
          first = std::min(first, hi);
          break;
        }
      }
    }
    if (first > length) {
      EXPECT_EQ(r, cheiralBoxplus(x, d, at)) << "x " << xd.transpose() << " d " << dd.transpose();
      continue;
    }
    EXPECT_TRUE(stopped);
    Eigen::Vector4d expected = on_geodesic(0.5 * first);
    if (along_infinity) {
      expected(3) = 0.0;
      expected.head<3>().normalize();
      ++at_infinity;
    }
    EXPECT_LE((r.template cast<double>() - expected).norm(), 1e3 * tol)
        << "x " << xd.transpose() << " d " << dd.transpose();
    ++checked;
  }
  EXPECT_GT(checked, 300);
  EXPECT_GT(at_infinity, 50);  // held or outward points at infinity, moving along it
}

TYPED_TEST(CoreCheirality, LongStepStopsAtTheFirstOfInfinityAndTheFrontPlanes) {
  // Steps longer than pi (Ceres' projected gradient Plus(x, -g) is one) and steps that
  // cross infinity, from finite points: the one-pass stop of stopAtBoundaries equals the
  // hemisphere's stop followed by the front planes' cut of the step it took.
  using Scalar = TypeParam;
  using V3 = typename TestFixture::V3;
  using V4 = typename TestFixture::V4;
  Random rng(31);
  const double tol = std::is_same<Scalar, float>::value ? 1e-5 : 1e-13;
  int by_plane = 0, at_infinity = 0;
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector4d xd = cheiralRepresentative(rng.unitQuaternion());
    if (!(xd(3) > 0.02)) continue;
    const auto planes = frontPlanesOf<Scalar>(xd, &rng, 1 + i % 6);
    const double length = i % 2 == 0 ? rng.uniform(M_PI, 10.0) : std::exp(rng.uniform(0.0, 8.0));
    const V4 x = xd.cast<Scalar>();
    const V3 d = (rng.gaussian3().normalized() * length).cast<Scalar>();
    bool hemisphere_stopped = false;
    cheiralBoxplus(x, d, &hemisphere_stopped);
    if (!hemisphere_stopped) continue;  // shorter than its way to infinity: an ordinary step
    bool stopped = false;
    const V4 r = cheiralBoxplus(x, d, AtInfinity::kFree, planes, Scalar(0.5), &stopped);
    EXPECT_TRUE(stopped);
    ASSERT_GE(r(3), Scalar(0));
    for (const V4& n : planes) ASSERT_GT(n.dot(r), Scalar(0));
    bool along_infinity = false;
    const V3 e = internal::cheiralStepTaken(x, d, d.squaredNorm(), false, &along_infinity);
    ASSERT_FALSE(along_infinity);
    const V4 at_boundary = internal::ontoInfinity(boxplusCoeffs(x, e), x);
    bool cut = false;
    const V4 reference =
        internal::stopBeforePlanes(x, e, false, at_boundary, planes, Scalar(0.5), &cut);
    if (cut) {
      ++by_plane;
      EXPECT_LE((r - reference).norm(), Scalar(tol)) << "x " << xd.transpose();
    } else {
      ++at_infinity;
      EXPECT_EQ(r, reference);  // no plane left: the hemisphere's stop, bit for bit
      EXPECT_EQ(r(3), Scalar(0));
    }
  }
  EXPECT_GT(by_plane, 500);
  EXPECT_GT(at_infinity, 200);
}

}  // namespace
}  // namespace quatfeat
