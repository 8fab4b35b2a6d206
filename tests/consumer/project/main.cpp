// Uses only the public API (quatfeat/quatfeat.hpp) and checks a few facts independently.
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <quatfeat/quatfeat.hpp>

namespace {
int failures = 0;
void check(bool ok, const char* what) {
  if (!ok) {
    std::printf("FAILED: %s\n", what);
    ++failures;
  }
}
}  // namespace

int main() {
  using quatfeat::FeatureQuaterniond;
  using V3 = Eigen::Vector3d;
  const V3 p(0.3, -1.2, 42.0);
  const FeatureQuaterniond f = FeatureQuaterniond::FromPoint(p);
  check((f.point() - p).norm() < 1e-12, "FromPoint/point round trip");
  check(std::abs(f.coeffs().norm() - 1.0) < 1e-15, "unit norm");

  const FeatureQuaterniond y = f.boxplus(V3(0.01, -0.02, 0.03));
  check(f.boxplus(y.boxminus(f)).coeffs().isApprox(y.coeffs(), 1e-14), "boxplus(boxminus)");
  const Eigen::Matrix<double, 4, 3> F = f.plusJacobian();
  check((F.transpose() * F - Eigen::Matrix3d::Identity()).norm() < 1e-14, "F^T F = I");

  // g = T f: the same point in a camera at p_J_K rotated by R_KJ; J_g_f against differences.
  const Eigen::Matrix3d R = quatfeat::so3Exp(V3(0.1, 0.2, -0.3));
  const V3 t(1.0, 2.0, -0.5);
  Eigen::Matrix3d J_g_f;
  Eigen::Matrix<double, 3, 6> J_g_pose;
  const FeatureQuaterniond g = quatfeat::transform(f, R, t, &J_g_f, &J_g_pose);
  check((g.point() - R * (p - t)).norm() < 1e-10, "transform value");
  for (int i = 0; i < 3; ++i) {
    V3 d = V3::Zero();
    d(i) = 1e-6;
    const V3 col = (quatfeat::transform(f.boxplus(d), R, t).boxminus(g) -
                    quatfeat::transform(f.boxplus(-d), R, t).boxminus(g)) /
                   2e-6;
    check((col - J_g_f.col(i)).norm() < 1e-7, "J_g_f column");
  }

  const FeatureQuaterniond inf = FeatureQuaterniond::FromBearing(V3(0, 0, 2));
  check(inf.isAtInfinity() && std::abs(inf.coeffs()(2) - 1.0) < 1e-15, "FromBearing");
  bool threw = false;
  try {
    FeatureQuaterniond::FromCoeffs(Eigen::Vector4d::Zero());
  } catch (const std::invalid_argument&) {
    threw = true;
  }
  check(threw, "FromCoeffs(0) throws");

  std::printf("consumer: %s (quatfeat %d.%d.%d)\n", failures == 0 ? "all checks passed" : "FAILED",
              QUATFEAT_VERSION_MAJOR, QUATFEAT_VERSION_MINOR, QUATFEAT_VERSION_PATCH);
  return failures == 0 ? 0 : 1;
}
