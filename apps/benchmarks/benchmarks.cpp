// quatfeat-benchmarks: Google Benchmark micro-benchmarks of
//  - the manifold operations (Plus, PlusJacobian, Minus, MinusJacobian) of
//    FeatureQuaternionManifold against ceres::SphereManifold<4> and
//    ceres::EigenQuaternionManifold, called through ceres::Manifold& as Ceres calls them;
//  - analytic against autodiff evaluation of the BAL reprojection cost (residual and
//    Jacobians), Cartesian and homogeneous points;
//  - the core's boxplus, transform and projection in float and double.
// Every benchmark walks a pool of random inputs so that nothing is constant-folded.
#include <memory>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include <ceres/ceres.h>

#include "quatfeat/ceres.hpp"
#include "quatfeat/ceres/cheiral_manifold.hpp"
#include "quatfeat/quatfeat.hpp"

namespace {

constexpr int kPool = 1024;  // power of two: index with & (kPool - 1)

template <typename Scalar>
std::vector<Eigen::Matrix<Scalar, 4, 1>> unitPool(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Eigen::Matrix<Scalar, 4, 1>> pool;
  for (int i = 0; i < kPool; ++i) {
    Eigen::Vector4d v(n(rng), n(rng), n(rng), n(rng));
    pool.push_back((v / v.norm()).cast<Scalar>());
  }
  return pool;
}

template <typename Scalar>
std::vector<Eigen::Matrix<Scalar, 3, 1>> tangentPool(std::uint32_t seed, double scale) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, scale);
  std::vector<Eigen::Matrix<Scalar, 3, 1>> pool;
  for (int i = 0; i < kPool; ++i)
    pool.emplace_back(Eigen::Vector3d(n(rng), n(rng), n(rng)).cast<Scalar>());
  return pool;
}

// ---------------------------------------------------------------- manifolds ---------

struct Quaternion {
  static std::unique_ptr<ceres::Manifold> make() {
    return std::make_unique<quatfeat::FeatureQuaternionManifold>();
  }
};
struct CheiralQuaternion {
  static std::unique_ptr<ceres::Manifold> make() {
    return std::make_unique<quatfeat::CheiralFeatureQuaternionManifold>();
  }
};
struct CheiralQuaternionHoldable {  // as CheiralityActiveSet makes it, nothing held
  static std::unique_ptr<ceres::Manifold> make() {
    static const bool held = false;
    return std::make_unique<quatfeat::CheiralFeatureQuaternionManifold>(&held);
  }
};
struct Sphere {
  static std::unique_ptr<ceres::Manifold> make() {
    return std::make_unique<ceres::SphereManifold<4>>();
  }
};
struct EigenQuaternion {
  static std::unique_ptr<ceres::Manifold> make() {
    return std::make_unique<ceres::EigenQuaternionManifold>();
  }
};

enum ManifoldOp { kPlus, kPlusJacobian, kMinus, kMinusJacobian };

// One manifold operation over the pool, through ceres::Manifold& (virtual, as Ceres calls
// it). Minus gets y = Plus(x, d) with |d| ~ 0.17, as in an optimizer.
template <typename M, ManifoldOp Op>
void BM_Manifold(benchmark::State& state) {
  const std::unique_ptr<ceres::Manifold> owned = M::make();
  const ceres::Manifold& m = *owned;
  // Points with b >= 0: the cheiral manifolds' domain (the others do not mind the sign).
  std::vector<Eigen::Vector4d> x = unitPool<double>(1);
  for (Eigen::Vector4d& p : x) p = quatfeat::cheiralRepresentative(p);
  const auto d = tangentPool<double>(2, 0.1);
  std::vector<Eigen::Vector4d> y(kPool);
  for (int k = 0; k < kPool; ++k) m.Plus(x[k].data(), d[k].data(), y[k].data());
  double out[12];
  int i = 0;
  for (auto _ : state) {
    if constexpr (Op == kPlus) m.Plus(x[i].data(), d[i].data(), out);
    if constexpr (Op == kPlusJacobian) m.PlusJacobian(x[i].data(), out);
    if constexpr (Op == kMinus) m.Minus(y[i].data(), x[i].data(), out);
    if constexpr (Op == kMinusJacobian) m.MinusJacobian(x[i].data(), out);
    benchmark::DoNotOptimize(out);
    benchmark::ClobberMemory();
    i = (i + 1) & (kPool - 1);
  }
}

// Each operation for the manifolds side by side.
#define QUATFEAT_BENCHMARK_MANIFOLDS(op)                          \
  BENCHMARK_TEMPLATE(BM_Manifold, Quaternion, op);                \
  BENCHMARK_TEMPLATE(BM_Manifold, CheiralQuaternion, op);         \
  BENCHMARK_TEMPLATE(BM_Manifold, CheiralQuaternionHoldable, op); \
  BENCHMARK_TEMPLATE(BM_Manifold, Sphere, op);                    \
  BENCHMARK_TEMPLATE(BM_Manifold, EigenQuaternion, op)
QUATFEAT_BENCHMARK_MANIFOLDS(kPlus);
QUATFEAT_BENCHMARK_MANIFOLDS(kPlusJacobian);
QUATFEAT_BENCHMARK_MANIFOLDS(kMinus);
QUATFEAT_BENCHMARK_MANIFOLDS(kMinusJacobian);

// ---------------------------------------------------------------- BAL costs ---------

// Random BAL cameras and points in front of them (looking down -z).
struct BalInputs {
  std::vector<std::array<double, quatfeat::kBalCameraSize>> cameras;
  std::vector<Eigen::Vector4d> homogeneous;
  std::vector<Eigen::Vector3d> cartesian;
  std::vector<Eigen::Vector2d> observed;

  BalInputs() {
    std::mt19937 rng(3);
    std::normal_distribution<double> n(0.0, 1.0);
    for (int i = 0; i < kPool; ++i) {
      std::array<double, quatfeat::kBalCameraSize> c{};
      for (int k = 0; k < 3; ++k) c[k] = 0.3 * n(rng);
      for (int k = 3; k < 6; ++k) c[k] = n(rng);
      c[6] = 500.0;
      c[7] = 0.01 * n(rng);
      c[8] = 0.001 * n(rng);
      const Eigen::Matrix3d R = quatfeat::so3Exp(Eigen::Vector3d(c[0], c[1], c[2]));
      const Eigen::Vector3d P(0.3 * n(rng), 0.3 * n(rng), -(5.0 + 5.0 * std::abs(n(rng))));
      const Eigen::Vector3d X = R.transpose() * (P - Eigen::Vector3d(c[3], c[4], c[5]));
      cameras.push_back(c);
      cartesian.push_back(X);
      Eigen::Vector4d h;
      h << X, 1.0;
      homogeneous.push_back(h / h.norm());
      observed.emplace_back(10.0 * n(rng), 10.0 * n(rng));
    }
  }
};

template <int PointSize>
void runCost(benchmark::State& state, bool analytic, bool with_jacobians) {
  static const BalInputs inputs;
  std::vector<std::unique_ptr<ceres::CostFunction>> costs;
  for (int i = 0; i < kPool; ++i) {
    const Eigen::Vector2d& o = inputs.observed[static_cast<std::size_t>(i)];
    costs.emplace_back(analytic ? static_cast<ceres::CostFunction*>(
                                      new quatfeat::BalAnalyticCost<PointSize>(o(0), o(1)))
                                : quatfeat::BalReprojection<PointSize>::Create(o(0), o(1)));
  }
  double residual[2];
  double J_camera[2 * quatfeat::kBalCameraSize];
  double J_point[2 * PointSize];
  double* jacobians[2] = {J_camera, J_point};
  int i = 0;
  for (auto _ : state) {
    const std::size_t k = static_cast<std::size_t>(i);
    const double* point =
        PointSize == 4 ? inputs.homogeneous[k].data() : inputs.cartesian[k].data();
    const double* blocks[2] = {inputs.cameras[k].data(), point};
    costs[k]->Evaluate(blocks, residual, with_jacobians ? jacobians : nullptr);
    benchmark::DoNotOptimize(residual);
    benchmark::DoNotOptimize(J_point);
    benchmark::ClobberMemory();
    i = (i + 1) & (kPool - 1);
  }
}

void BM_BalCostHomogeneousAnalytic(benchmark::State& s) { runCost<4>(s, true, true); }
void BM_BalCostHomogeneousAutodiff(benchmark::State& s) { runCost<4>(s, false, true); }
void BM_BalCostCartesianAnalytic(benchmark::State& s) { runCost<3>(s, true, true); }
void BM_BalCostCartesianAutodiff(benchmark::State& s) { runCost<3>(s, false, true); }
void BM_BalResidualHomogeneousAnalytic(benchmark::State& s) { runCost<4>(s, true, false); }
void BM_BalResidualHomogeneousAutodiff(benchmark::State& s) { runCost<4>(s, false, false); }
BENCHMARK(BM_BalCostHomogeneousAnalytic);
BENCHMARK(BM_BalCostHomogeneousAutodiff);
BENCHMARK(BM_BalCostCartesianAnalytic);
BENCHMARK(BM_BalCostCartesianAutodiff);
BENCHMARK(BM_BalResidualHomogeneousAnalytic);
BENCHMARK(BM_BalResidualHomogeneousAutodiff);

// The posed-camera cost (EigenQuaternion pose, feature-quaternion point).
void runFeatureCost(benchmark::State& state, bool analytic) {
  const auto q = unitPool<double>(4);
  const auto f = unitPool<double>(5);
  std::vector<Eigen::Vector3d> p(kPool, Eigen::Vector3d(0.1, -0.2, 0.3));
  std::unique_ptr<ceres::CostFunction> cost(
      analytic ? static_cast<ceres::CostFunction*>(
                     new quatfeat::FeatureReprojectionAnalyticCost(Eigen::Vector2d(0.1, 0.2), 1e-3))
               : quatfeat::FeatureReprojection::Create(Eigen::Vector2d(0.1, 0.2), 1e-3));
  double residual[2], Jq[8], Jp[6], Jf[8];
  double* jacobians[3] = {Jq, Jp, Jf};
  int i = 0;
  for (auto _ : state) {
    const double* blocks[3] = {q[i].data(), p[i].data(), f[i].data()};
    cost->Evaluate(blocks, residual, jacobians);
    benchmark::DoNotOptimize(residual);
    benchmark::DoNotOptimize(Jf);
    benchmark::ClobberMemory();
    i = (i + 1) & (kPool - 1);
  }
}
void BM_FeatureCostAnalytic(benchmark::State& s) { runFeatureCost(s, true); }
void BM_FeatureCostAutodiff(benchmark::State& s) { runFeatureCost(s, false); }
BENCHMARK(BM_FeatureCostAnalytic);
BENCHMARK(BM_FeatureCostAutodiff);

// ---------------------------------------------------------------- core, float/double -

template <typename Scalar>
void BM_Boxplus(benchmark::State& state) {
  const auto x = unitPool<Scalar>(6);
  const auto d = tangentPool<Scalar>(7, 0.1);
  int i = 0;
  for (auto _ : state) {
    const auto f = quatfeat::FeatureQuaternion<Scalar>::FromUnitCoeffsUnchecked(x[i]);
    auto g = f.boxplus(d[i]);
    benchmark::DoNotOptimize(g);
    i = (i + 1) & (kPool - 1);
  }
}

template <typename Scalar>
void BM_Transform(benchmark::State& state) {
  const auto x = unitPool<Scalar>(8);
  const auto t = tangentPool<Scalar>(9, 1.0);
  const Eigen::Matrix<Scalar, 3, 3> R =
      quatfeat::so3Exp(Eigen::Matrix<Scalar, 3, 1>(Scalar(0.1), Scalar(-0.2), Scalar(0.3)));
  const bool jacobians = state.range(0) != 0;
  Eigen::Matrix<Scalar, 3, 3> J_g_f;
  Eigen::Matrix<Scalar, 3, 6> J_g_pose;
  int i = 0;
  for (auto _ : state) {
    const auto f = quatfeat::FeatureQuaternion<Scalar>::FromUnitCoeffsUnchecked(x[i]);
    auto g = quatfeat::transform(f, R, t[i], jacobians ? &J_g_f : nullptr,
                                 jacobians ? &J_g_pose : nullptr);
    benchmark::DoNotOptimize(g);
    benchmark::DoNotOptimize(J_g_f);
    benchmark::DoNotOptimize(J_g_pose);
    i = (i + 1) & (kPool - 1);
  }
}

template <typename Scalar>
void BM_ProjectNormalized(benchmark::State& state) {
  auto x = unitPool<Scalar>(10);
  for (auto& v : x) v(2) = std::abs(v(2)) + Scalar(0.5);  // in front: w_z > 0
  const bool jacobians = state.range(0) != 0;
  Eigen::Matrix<Scalar, 2, 3> J;
  int i = 0;
  for (auto _ : state) {
    const auto g = quatfeat::FeatureQuaternion<Scalar>::FromCoeffs(x[i]);
    auto y = quatfeat::projectNormalized(g, jacobians ? &J : nullptr);
    benchmark::DoNotOptimize(y);
    benchmark::DoNotOptimize(J);
    i = (i + 1) & (kPool - 1);
  }
}

BENCHMARK_TEMPLATE(BM_Boxplus, float);
BENCHMARK_TEMPLATE(BM_Boxplus, double);
BENCHMARK_TEMPLATE(BM_Transform, float)->Arg(0)->Arg(1)->ArgName("jacobians");
BENCHMARK_TEMPLATE(BM_Transform, double)->Arg(0)->Arg(1)->ArgName("jacobians");
BENCHMARK_TEMPLATE(BM_ProjectNormalized, float)->Arg(0)->Arg(1)->ArgName("jacobians");
BENCHMARK_TEMPLATE(BM_ProjectNormalized, double)->Arg(0)->Arg(1)->ArgName("jacobians");

}  // namespace

BENCHMARK_MAIN();
