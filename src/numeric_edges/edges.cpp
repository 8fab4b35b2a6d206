#include "numeric_edges/edges.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/names.hpp"
#include "common/numeric_jacobian.hpp"
#include "common/progress.hpp"
#include "quatfeat/quatfeat.hpp"
#include "common/output.hpp"
#include "common/rng.hpp"
#if QUATFEAT_NUMERIC_EDGES_HAVE_CERES
#include "quatfeat/ceres.hpp"
#endif

namespace quatfeat::numeric_edges {

namespace {

using output::format;
using random::RandomStream;
using LongDouble = long double;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// One row per operation, in table order: the one place that names them.
struct OperationInfo {
  Operation op;
  const char* key;         ///< JSON key
  const char* short_name;  ///< table row
  const char* measure;     ///< what the number is
  bool double_only;        ///< the Ceres manifold has no float version
};

const OperationInfo kOperations[] = {
    {Operation::kRoundTrip, "round_trip", "round trip",
     "boxplus/boxminus round trip |boxminus(boxplus(x, d), x) - d| / |d|", false},
    {Operation::kUnitNorm, "unit_norm", "unit norm",
     "unit norm after boxplus, | |boxplus(x, d)| - 1 |", false},
    {Operation::kPoint, "point", "point()",
     "point() of FromPoint(p) (depth 1e39: FromInverseDepth), |point() - p| / |p| (at infinity: "
     "the point(&p) flag)",
     false},
    {Operation::kBearing, "bearing", "bearing/inverseDepth",
     "bearing() and inverseDepth() of FromPoint(p), max(|bearing - p/|p||, |inverseDepth |p| - "
     "1|) (at infinity: max(|bearing - u|, inverseDepth))",
     false},
    {Operation::kTransformJgf, "transform_J_g_f", "transform J_g_f",
     "transform() J_g_f vs central differences, |A - N|_F / |N|_F", false},
    {Operation::kTransformJgPose, "transform_J_g_pose", "transform J_g_pose",
     "transform() J_g_pose vs central differences, |A - N|_F / |N|_F", false},
    {Operation::kProjection, "projection", "projection",
     "projectNormalized(transform(f)) vs long double, |y - y_true| / |y_true|", false},
    {Operation::kManifoldPlusZero, "manifold_plus_zero", "Plus(x,0)=x",
     "FeatureQuaternionManifold, max |Plus(x, 0) - x|", true},
    {Operation::kManifoldMinusPlus, "manifold_minus_plus", "Minus(Plus(x,d),x)=d",
     "FeatureQuaternionManifold, |Minus(Plus(x, d), x) - d| / |d|", true},
    {Operation::kManifoldMinusSelf, "manifold_minus_self", "Minus(x,x)=0",
     "FeatureQuaternionManifold, |Minus(x, x)|", true},
    {Operation::kManifoldPlusJacobian, "manifold_plus_jacobian", "PlusJacobian",
     "FeatureQuaternionManifold, PlusJacobian vs central differences, |A - N|_F / |N|_F", true},
    {Operation::kManifoldMinusPlusJacobian, "manifold_minus_jacobian_times_plus_jacobian",
     "MinusJ*PlusJ=I", "FeatureQuaternionManifold, |MinusJacobian PlusJacobian - I|_F", true},
    {Operation::kCheiralPlusSide, "cheiral_plus_side", "cheiral b>=0",
     "CheiralFeatureQuaternionManifold, max(0, -b) of Plus(x, d) from x with b >= 0 (how far "
     "the step went through infinity; by construction 0)",
     true},
};

const OperationInfo& info(Operation op) {
  for (const OperationInfo& i : kOperations) {
    if (i.op == op) return i;
  }
  throw std::logic_error("quatfeat::numeric_edges: unknown operation");
}

// ---- One random draw, shared by the float and the double evaluation of a sample ----

/// Everything a sample needs, drawn in double so that float and double see one geometry.
struct Draw {
  Eigen::Vector3d point;      ///< the feature's Cartesian point (depth cells), or its bearing
  Eigen::Vector3d direction;  ///< the unit direction of `point`
  Eigen::Vector4d coeffs;     ///< a random unit quaternion (step cells)
  Eigen::Vector3d step;       ///< d
  Eigen::Matrix3d R_KJ;       ///< a random rotation
  Eigen::Vector3d p_J_K;      ///< a unit translation
  Eigen::Vector3d x_plane = Eigen::Vector3d::Zero();  ///< principal plane: the point of J
};

Eigen::Vector4d unitQuaternion(RandomStream& rng) {
  for (;;) {
    const Eigen::Vector4d g(rng.normal(), rng.normal(), rng.normal(), rng.normal());
    if (g.norm() > 1e-6) return g.normalized();
  }
}

Draw draw(const Edge& edge, RandomStream& rng) {
  Draw s;
  const Eigen::Vector3d u = rng.unitVector();
  s.coeffs = unitQuaternion(rng);
  s.R_KJ = Eigen::Quaterniond(unitQuaternion(rng)).toRotationMatrix();
  s.p_J_K = rng.unitVector();
  const Eigen::Vector3d e = rng.unitVector();
  // Steps of a typical estimator: |d| log-uniform in [1e-3, 1].
  double length = std::exp(rng.uniform(std::log(1e-3), 0.0));
  s.point = u;
  s.direction = u;
  switch (edge.family) {
    case EdgeFamily::kDepth:
      s.point = edge.value * u;
      break;
    case EdgeFamily::kInfinity:
      break;
    case EdgeFamily::kPrincipalPlane: {
      // The camera-frame point at depth 1, edge.value rad from K's image plane (z = 0),
      // in front (z > 0), and the point of J that K sees there: R^T P_K + p_J_K.
      const double beta = rng.uniform(0.0, 2.0 * quatfeat::kPi<double>);
      const double a = edge.value;
      const Eigen::Vector3d P_K(std::cos(a) * std::cos(beta), std::cos(a) * std::sin(beta),
                                std::sin(a));
      s.x_plane = s.R_KJ.transpose() * P_K + s.p_J_K;
      break;
    }
    case EdgeFamily::kNearPi:
      length = quatfeat::kPi<double> - edge.value;
      break;
    case EdgeFamily::kSmallStep:
      length = edge.value;
      break;
  }
  s.step = length * e;
  return s;
}

/// One sample's outcome: an error, or the library's flag instead of an answer.
struct Outcome {
  double error = kNaN;
  bool flagged = false;
};

template <typename Scalar>
using Vec3 = Eigen::Matrix<Scalar, 3, 1>;

/// Depths beyond float's range (1e39) are built from the inverse depth: FromPoint() would
/// need a point that float cannot hold.
bool viaInverseDepth(const Edge& edge) {
  return edge.family == EdgeFamily::kDepth && edge.value > 1e30;
}

/// The feature of the sample in Scalar, built the way a user builds one.
template <typename Scalar>
FeatureQuaternion<Scalar> featureOf(const Edge& edge, const Draw& s) {
  using FQ = FeatureQuaternion<Scalar>;
  switch (edge.family) {
    case EdgeFamily::kDepth:
      if (viaInverseDepth(edge)) {
        return FQ::FromInverseDepth(s.direction.cast<Scalar>(), Scalar(1.0 / edge.value));
      }
      return FQ::FromPoint(s.point.cast<Scalar>());
    case EdgeFamily::kInfinity:
      return FQ::FromBearing(s.point.cast<Scalar>());
    case EdgeFamily::kPrincipalPlane:
      return FQ::FromPoint(s.x_plane.cast<Scalar>());
    case EdgeFamily::kNearPi:
    case EdgeFamily::kSmallStep:
      break;
  }
  return FQ::FromCoeffs(s.coeffs.cast<Scalar>());
}

template <typename Derived>
double norm(const Eigen::MatrixBase<Derived>& x) {
  return static_cast<double>(x.template cast<LongDouble>().norm());
}

/// The Cartesian point that the Scalar inputs of a depth cell describe, in long double.
template <typename Scalar>
Eigen::Matrix<LongDouble, 3, 1> truthPoint(const Edge& edge, const Draw& s) {
  if (!viaInverseDepth(edge)) return s.point.cast<Scalar>().template cast<LongDouble>();
  const Eigen::Matrix<LongDouble, 3, 1> u = s.direction.cast<Scalar>().template cast<LongDouble>();
  return u / (u.norm() * static_cast<LongDouble>(Scalar(1.0 / edge.value)));
}

template <typename Scalar>
Outcome measureScalar(Operation op, const Edge& edge, const Draw& s) {
  using FQ = FeatureQuaternion<Scalar>;
  using V3 = Vec3<Scalar>;
  using V6 = Eigen::Matrix<Scalar, 6, 1>;
  using M3 = Eigen::Matrix<Scalar, 3, 3>;
  const FQ x = featureOf<Scalar>(edge, s);
  const V3 d = s.step.cast<Scalar>();
  const M3 R = s.R_KJ.cast<Scalar>();
  const V3 t = s.p_J_K.cast<Scalar>();
  Outcome o;
  switch (op) {
    case Operation::kRoundTrip: {
      const V3 back = x.boxplus(d).boxminus(x);
      o.error = norm(back.template cast<LongDouble>() - d.template cast<LongDouble>()) / norm(d);
      break;
    }
    case Operation::kUnitNorm:
      o.error = std::abs(norm(x.boxplus(d).coeffs()) - 1.0);
      break;
    case Operation::kPoint: {
      V3 p;
      if (!x.point(&p)) {
        o.flagged = true;
        break;
      }
      if (edge.family == EdgeFamily::kInfinity) {
        o.error = kInf;  // a point at infinity must never be given a Cartesian point
        break;
      }
      const auto truth = truthPoint<Scalar>(edge, s);
      o.error = norm(p.template cast<LongDouble>() - truth) / norm(truth);
      if (std::isnan(o.error)) o.error = kInf;
      break;
    }
    case Operation::kBearing: {
      // The truth in long double from the Scalar input: its direction and inverse distance.
      const bool inf = edge.family == EdgeFamily::kInfinity;
      const auto input = inf ? s.point.cast<Scalar>().template cast<LongDouble>().eval()
                             : truthPoint<Scalar>(edge, s);
      const LongDouble n = input.norm();
      const double bearing_error = norm(x.bearing().template cast<LongDouble>() - input / n);
      const double inverse_depth_error =
          inf ? std::abs(static_cast<double>(x.inverseDepth()))
              : static_cast<double>(std::abs(static_cast<LongDouble>(x.inverseDepth()) * n - 1));
      o.error = std::max(bearing_error, inverse_depth_error);
      if (std::isnan(bearing_error) || std::isnan(inverse_depth_error)) o.error = kInf;
      break;
    }
    case Operation::kTransformJgf: {
      M3 J;
      transform(x, R, t, &J);
      const auto by_f = [&](const FQ& f) { return transform(f, R, t); };
      o.error = numeric::relativeFrobeniusError(J, numeric::numericJacobian(by_f, x));
      break;
    }
    case Operation::kTransformJgPose: {
      Eigen::Matrix<Scalar, 3, 6> J;
      transform(x, R, t, nullptr, &J);
      // The pose error of transform(): R = so3Exp(-theta~) R^, p = p^ + p~.
      const auto by_pose = [&](const V6& e) {
        const M3 Re = so3Exp(V3(-e.template head<3>())) * R;
        return transform(x, Re, V3(t + e.template tail<3>()));
      };
      const auto num = numeric::numericJacobianWith<3, 6, Scalar>(
          by_pose, V6(V6::Zero()), [](const V6& a, const V6& e) { return V6(a + e); },
          [](const FQ& y, const FQ& y0) { return y.boxminus(y0); });
      o.error = numeric::relativeFrobeniusError(J, num);
      break;
    }
    case Operation::kProjection: {
      const Projection<Scalar> proj = projectNormalized(transform(x, R, t));
      o.flagged = !proj.valid();
      if (proj.status == ProjectionStatus::kOnPrincipalPlane) break;
      // The truth: the same Scalar inputs, P = R (x - p) in long double.
      using V3L = Eigen::Matrix<LongDouble, 3, 1>;
      const V3L P =
          R.template cast<LongDouble>() *
          (s.x_plane.cast<Scalar>().template cast<LongDouble>() - t.template cast<LongDouble>());
      const Eigen::Matrix<LongDouble, 2, 1> y_true(P(0) / P(2), P(1) / P(2));
      o.error =
          static_cast<double>((proj.y.template cast<LongDouble>() - y_true).norm() / y_true.norm());
      break;
    }
    default:
      break;  // the manifold: measureManifold()
  }
  return o;
}

#if QUATFEAT_NUMERIC_EDGES_HAVE_CERES
Outcome measureManifold(Operation op, const Edge& edge, const Draw& s) {
  const FeatureQuaternionManifold m;
  const Eigen::Vector4d x = featureOf<double>(edge, s).coeffs();
  const Eigen::Vector3d d = s.step;
  Outcome o;
  switch (op) {
    case Operation::kManifoldPlusZero: {
      const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
      Eigen::Vector4d y;
      m.Plus(x.data(), zero.data(), y.data());
      o.error = (y - x).cwiseAbs().maxCoeff();
      break;
    }
    case Operation::kManifoldMinusPlus: {
      Eigen::Vector4d y;
      Eigen::Vector3d back;
      m.Plus(x.data(), d.data(), y.data());
      m.Minus(y.data(), x.data(), back.data());
      o.error = (back - d).norm() / d.norm();
      break;
    }
    case Operation::kManifoldMinusSelf: {
      Eigen::Vector3d r;
      m.Minus(x.data(), x.data(), r.data());
      o.error = r.norm();
      break;
    }
    case Operation::kManifoldPlusJacobian: {
      Eigen::Matrix<double, 4, 3, Eigen::RowMajor> J;
      m.PlusJacobian(x.data(), J.data());
      const auto plus = [&](const Eigen::Vector3d& e) {
        Eigen::Vector4d y;
        m.Plus(x.data(), e.data(), y.data());
        return y;
      };
      const auto num = numeric::numericJacobianWith<4, 3, double>(
          plus, Eigen::Vector3d(Eigen::Vector3d::Zero()),
          [](const Eigen::Vector3d& a, const Eigen::Vector3d& e) { return Eigen::Vector3d(a + e); },
          [](const Eigen::Vector4d& y, const Eigen::Vector4d& y0) {
            return Eigen::Vector4d(y - y0);
          });
      o.error = numeric::relativeFrobeniusError(J, num);
      break;
    }
    case Operation::kCheiralPlusSide: {
      // x on the cheiral hemisphere (b >= 0), as the bundle adjuster stores its points.
      const CheiralFeatureQuaternionManifold cheiral;
      const Eigen::Vector4d xc = x(3) < 0.0 ? Eigen::Vector4d(-x) : x;
      Eigen::Vector4d y;
      cheiral.Plus(xc.data(), d.data(), y.data());
      o.error = std::max(0.0, -y(3));
      break;
    }
    case Operation::kManifoldMinusPlusJacobian: {
      Eigen::Matrix<double, 4, 3, Eigen::RowMajor> P;
      Eigen::Matrix<double, 3, 4, Eigen::RowMajor> M;
      m.PlusJacobian(x.data(), P.data());
      m.MinusJacobian(x.data(), M.data());
      o.error = (M * P - Eigen::Matrix3d::Identity()).norm();
      break;
    }
    default:
      break;
  }
  return o;
}
#endif

void accumulate(ScalarResult* r, const Outcome& o) {
  r->measured = true;
  ++r->samples;
  if (o.flagged) ++r->flagged;
  if (std::isnan(o.error)) return;  // flagged: no answer to compare
  if (!(o.error <= r->worst)) r->worst = o.error;
}

}  // namespace

std::vector<Operation> allOperations() {
  std::vector<Operation> ops;
  for (const OperationInfo& i : kOperations) ops.push_back(i.op);
  return ops;
}

const char* operationKey(Operation op) { return info(op).key; }
const char* operationShortName(Operation op) { return info(op).short_name; }
const char* operationName(Operation op) { return info(op).measure; }
bool isDoubleOnly(Operation op) { return info(op).double_only; }

std::vector<Edge> defaultEdges() {
  std::vector<Edge> edges;
  for (double depth : {1e-30, 1e-6, 1e-3, 1.0, 1e3, 1e6, 1e9, 1e12, 1e39}) {
    edges.push_back({EdgeFamily::kDepth, depth, format("depth %.0e", depth)});
  }
  edges.push_back({EdgeFamily::kInfinity, kInf, "infinity (b = 0)"});
  for (double a : {1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8}) {
    edges.push_back({EdgeFamily::kPrincipalPlane, a, format("principal plane %.0e rad", a)});
  }
  for (double e : {1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6}) {
    edges.push_back({EdgeFamily::kNearPi, e, format("|d| = pi - %.0e", e)});
  }
  for (double s : {1e-2, 1e-4, 1e-6, 1e-8}) {
    edges.push_back({EdgeFamily::kSmallStep, s, format("|d| = %.0e", s)});
  }
  return edges;
}

bool appliesTo(Operation op, EdgeFamily family) {
  const bool depth = family == EdgeFamily::kDepth || family == EdgeFamily::kInfinity;
  const bool step = family == EdgeFamily::kNearPi || family == EdgeFamily::kSmallStep;
  switch (op) {
    case Operation::kPoint:
    case Operation::kBearing:
    case Operation::kTransformJgf:
    case Operation::kTransformJgPose:
      return depth;
    case Operation::kProjection:
      return family == EdgeFamily::kPrincipalPlane;
    default:
      return depth || step;  // boxplus, boxminus and the manifold
  }
}

namespace {

constexpr std::array<EnumName<Verdict>, 4> kVerdictNames{{{Verdict::kUsable, "usable"},
                                                          {Verdict::kNotUsable, "not usable"},
                                                          {Verdict::kFlagged, "flagged"},
                                                          {Verdict::kNotMeasured, "n/a"}}};

}  // namespace

const char* toString(Verdict v) { return nameOf(kVerdictNames, v); }

Verdict verdict(const ScalarResult& r, double threshold) {
  if (!r.measured || r.samples == 0) return Verdict::kNotMeasured;
  if (r.flagged == r.samples) return Verdict::kFlagged;
  if (r.flagged > 0 || !(r.worst < threshold)) return Verdict::kNotUsable;
  return Verdict::kUsable;
}

CellResult measureCell(Operation op, const Edge& edge, long samples, std::uint64_t seed,
                       std::uint64_t cell_index) {
  if (samples < 1) throw std::invalid_argument("quatfeat::numeric_edges: samples must be >= 1");
  CellResult c;
  c.op = op;
  c.edge = edge;
#if !QUATFEAT_NUMERIC_EDGES_HAVE_CERES
  if (isDoubleOnly(op)) return c;  // built without Ceres: not measured
#endif
  for (long i = 0; i < samples; ++i) {
    RandomStream rng(seed, cell_index, static_cast<std::uint64_t>(i));
    const Draw s = draw(edge, rng);
    if (isDoubleOnly(op)) {
#if QUATFEAT_NUMERIC_EDGES_HAVE_CERES
      accumulate(&c.double_result, measureManifold(op, edge, s));
#endif
      continue;
    }
    accumulate(&c.float_result, measureScalar<float>(op, edge, s));
    accumulate(&c.double_result, measureScalar<double>(op, edge, s));
  }
  return c;
}

EdgesReport runEdges(const EdgesConfig& config) {
  if (config.samples < 1) {
    throw std::invalid_argument("quatfeat::numeric_edges::runEdges: samples must be >= 1");
  }
  if (!(config.threshold > 0 && std::isfinite(config.threshold))) {
    throw std::invalid_argument("quatfeat::numeric_edges::runEdges: threshold must be > 0");
  }
  EdgesReport report;
  report.config = config;
  const std::vector<Edge> edges = defaultEdges();
  std::vector<std::pair<Operation, std::size_t>> todo;
  for (Operation op : allOperations()) {
    for (std::size_t e = 0; e < edges.size(); ++e) {
      if (appliesTo(op, edges[e].family)) todo.emplace_back(op, e);
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  apps::Progress progress("numeric edges", todo.size(), config.progress);
  for (const auto& [op, e] : todo) {
    // The stream of a cell depends on its edge only, so every operation sees the same draws.
    report.cells.push_back(measureCell(op, edges[e], config.samples, config.seed, e));
    progress.advance();
  }
  progress.finish();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

}  // namespace quatfeat::numeric_edges
