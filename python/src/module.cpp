// quatfeat._quatfeat: the Python bindings (nanobind) of the feature quaternion, its batch
// operations over numpy arrays and, with Ceres, the apps.
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <new>
#include <stdexcept>
#include <string>
#include <tuple>

#include <nanobind/nanobind.h>
#include <nanobind/eigen/dense.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include "quatfeat/quatfeat.hpp"

#include "arrays.hpp"
#include "module.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace quatfeat::python {
namespace {

using FQ = FeatureQuaterniond;

template <int N>
Eigen::Matrix<double, N, 1> smallVector(nb::handle obj, const char* name) {
  return vectorOf<N>(asSmallArray<Float64Array<N>>(obj, name));
}

Eigen::Matrix3d smallMatrix3(nb::handle obj, const char* name) {
  return matrix3Of(asSmallArray<Float64Array<3, 3>>(obj, name));
}

std::string repr(const FQ& f) {
  const Eigen::Vector4d& c = f.coeffs();
  char buf[160];
  std::snprintf(buf, sizeof(buf), "FeatureQuaternion([%.17g, %.17g, %.17g, %.17g])", c(0), c(1),
                c(2), c(3));
  return buf;
}

void bindFeatureQuaternion(nb::module_& m) {
  nb::class_<FQ>(m, "FeatureQuaternion",
                 "A 3D point feature stored as a unit quaternion f = [v; b], coefficients "
                 "[x y z w] (vector part first). The point is v / b; b = 0 is a point at "
                 "infinity; f and -f are the same point. boxplus(d) = Exp(d) (x)JPL f.")
      .def(nb::init<>(), "The point at the origin, [0 0 0 1].")
      .def_static(
          "from_point", [](nb::handle p) { return FQ::FromPoint(smallVector<3>(p, "p")); }, "p"_a,
          nb::sig("def from_point(p: numpy.typing.ArrayLike) -> FeatureQuaternion"),
          "f = [p; 1] / sqrt(1 + |p|^2). Raises ValueError if p is not finite.")
      .def_static(
          "from_bearing", [](nb::handle u) { return FQ::FromBearing(smallVector<3>(u, "u")); },
          "u"_a, nb::sig("def from_bearing(u: numpy.typing.ArrayLike) -> FeatureQuaternion"),
          "f = [u/|u|; 0], the point at infinity along u. Raises ValueError on a zero or "
          "non-finite u.")
      .def_static(
          "from_bearing_depth",
          [](nb::handle u, double depth) {
            return FQ::FromBearingDepth(smallVector<3>(u, "u"), depth);
          },
          "u"_a, "depth"_a,
          nb::sig("def from_bearing_depth(u: numpy.typing.ArrayLike, depth: float) -> "
                  "FeatureQuaternion"),
          "The point (u/|u|) depth; depth may be +-inf (at infinity) or negative (behind). "
          "Raises ValueError on a zero or non-finite u or a NaN depth.")
      .def_static(
          "from_inverse_depth",
          [](nb::handle u, double rho) {
            return FQ::FromInverseDepth(smallVector<3>(u, "u"), rho);
          },
          "u"_a, "rho"_a,
          nb::sig(
              "def from_inverse_depth(u: numpy.typing.ArrayLike, rho: float) -> FeatureQuaternion"),
          "The point (u/|u|) / rho; rho = 0 is the point at infinity. Raises ValueError on a "
          "zero or non-finite u or a non-finite rho.")
      .def_static(
          "from_coeffs",
          [](nb::handle c, bool normalize) {
            // The C++ unit-norm policy (FeatureQuaternion::IsUnitCoeffs), with a hint.
            const Eigen::Vector4d v = smallVector<4>(c, "c");
            if (!normalize && v.allFinite() && !FQ::IsUnitCoeffs(v)) {
              throw std::invalid_argument("FeatureQuaternion.from_coeffs: c must be unit (|c| = " +
                                          std::to_string(v.norm()) +
                                          "); pass normalize=True to normalize it");
            }
            return normalize ? FQ::FromCoeffs(v) : FQ::FromUnitCoeffs(v);
          },
          "c"_a, "normalize"_a = false,
          nb::sig("def from_coeffs(c: numpy.typing.ArrayLike, normalize: bool = False) -> "
                  "FeatureQuaternion"),
          "From unit coefficients [x y z w] = [v; b] (C++ FromUnitCoeffs). Raises ValueError "
          "on a non-finite input, and on one whose norm differs from 1 by more than 1e-6 (the "
          "C++ unit-norm policy) unless normalize=True (FromCoeffs: then only a zero norm is "
          "refused).")
      .def(
          "coeffs", [](const FQ& f) -> Eigen::Vector4d { return f.coeffs(); },
          "The unit coefficients [x y z w] = [v; b].")
      .def("vec", &FQ::vec, "The vector part v.")
      .def(
          "w", [](const FQ& f) { return f.w(); }, "The scalar part b.")
      .def(
          "point", [](const FQ& f) -> Eigen::Vector3d { return f.point(); },
          "The Cartesian point v / b (components +-inf or NaN at infinity: check "
          "is_at_infinity() first).")
      .def("bearing", &FQ::bearing,
           "The unit direction from the origin to the point ([0 0 0] at the origin).")
      .def("inverse_depth", &FQ::inverseDepth, "1/|p| (0 at infinity).")
      .def(
          "is_at_infinity", [](const FQ& f, double tol) { return f.isAtInfinity(tol); },
          "tolerance"_a = 0.0, "True when |b| <= tolerance.")
      .def(
          "boxplus", [](const FQ& f, nb::handle d) { return f.boxplus(smallVector<3>(d, "d")); },
          "d"_a, nb::sig("def boxplus(self, d: numpy.typing.ArrayLike) -> FeatureQuaternion"),
          "Exp(d) (x)JPL f, Exp(d) = [sin|d| d/|d|; cos|d|].")
      .def("boxminus", &FQ::boxminus, "x"_a,
           "Log(self (x)JPL x^-1): the d with x.boxplus(d) == self, |d| <= pi.")
      .def("shortest_boxminus", &FQ::shortestBoxminus, "x"_a,
           "Like boxminus, but identifying f with -f (|d| <= pi/2).")
      .def("plus_jacobian", &FQ::plusJacobian,
           "F = d boxplus(f, d)/d d at d = 0 = [b I + [v x]; -v^T] (4x3).")
      .def("minus_jacobian", &FQ::minusJacobian, "d boxminus(y, f)/d y at y = f = F^T (3x4).")
      .def(
          "is_approx",
          [](const FQ& f, const FQ& other, double prec) { return f.isApprox(other, prec); },
          "other"_a, "prec"_a = Eigen::NumTraits<double>::dummy_precision(),
          "True when both are the same point to relative precision prec (f and -f equal).")
      .def("__repr__", &repr)
      .def("__getstate__",
           [](const FQ& f) {
             const Eigen::Vector4d& c = f.coeffs();
             return std::make_tuple(c(0), c(1), c(2), c(3));
           })
      .def("__setstate__",
           [](FQ& f, const std::tuple<double, double, double, double>& c) {
             new (&f) FQ(FQ::FromUnitCoeffsUnchecked(
                 Eigen::Vector4d(std::get<0>(c), std::get<1>(c), std::get<2>(c), std::get<3>(c))));
           })
      .def("__copy__", [](const FQ& f) { return f; })
      .def(
          "__deepcopy__", [](const FQ& f, nb::handle) { return f; }, "memo"_a);
}

nb::tuple transformOne(const FQ& f, nb::handle R, nb::handle p) {
  Eigen::Matrix3d J_g_f;
  Eigen::Matrix<double, 3, 6> J_g_pose;
  const FQ g = transform(f, smallMatrix3(R, "R_KJ"), smallVector<3>(p, "p_J_K"), &J_g_f, &J_g_pose);
  return nb::make_tuple(g, J_g_f, J_g_pose);
}

nb::tuple projectOne(const FQ& g) {
  Eigen::Matrix<double, 2, 3> J = Eigen::Matrix<double, 2, 3>::Zero();
  const Projection<double> pr = projectNormalized(g, &J);
  return nb::make_tuple(Eigen::Vector2d(pr.y), J, pr.valid());
}

void bindFunctions(nb::module_& m) {
  m.def(
      "initial_covariance",
      [](const std::string& chart) {
        if (chart == "log") return initialCovariance<double>(InitialErrorChart::kLogChart);
        if (chart == "vector") return initialCovariance<double>(InitialErrorChart::kVectorPart);
        throw nb::value_error(
            ("initial_covariance: chart must be \"log\" or \"vector\", got \"" + chart + "\"")
                .c_str());
      },
      "chart"_a = "log",
      "The 3x3 covariance of the feature error after initialization from one bearing: "
      "chart=\"log\" for the boxplus chart (0.5317 I), \"vector\" for the paper's "
      "vector-part error (5/18 I).");
  m.def("transform", &transformOne, "f"_a, "R_KJ"_a, "p_J_K"_a,
        nb::sig("def transform(f: FeatureQuaternion, R_KJ: numpy.typing.ArrayLike, p_J_K: "
                "numpy.typing.ArrayLike) -> tuple[FeatureQuaternion, "
                "numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]"),
        "The feature f of frame J expressed in frame K, with its Jacobians: "
        "(g, J_g_f (3x3), J_g_pose (3x6)); the pose error is [theta; p].");
  m.def("project", &projectOne, "g"_a,
        nb::sig("def project(g: FeatureQuaternion) -> tuple[numpy.typing.NDArray[numpy.float64], "
                "numpy.typing.NDArray[numpy.float64], bool]"),
        "Pinhole projection in normalized coordinates of g in the camera frame: "
        "(y (2,), J_y_g (2x3), valid). valid is False behind the camera (y and J_y_g still "
        "computed) and on the principal plane |w_z| <= 1e-12 (y and J_y_g are 0).");
}

}  // namespace
}  // namespace quatfeat::python

NB_MODULE(_quatfeat, m) {
  m.doc() = "quatfeat: the unit-quaternion parameterization of point features.";
  m.attr("__version__") = std::to_string(QUATFEAT_VERSION_MAJOR) + "." +
                          std::to_string(QUATFEAT_VERSION_MINOR) + "." +
                          std::to_string(QUATFEAT_VERSION_PATCH);
  quatfeat::python::bindFeatureQuaternion(m);
  quatfeat::python::bindFunctions(m);
  nb::module_ batch = m.def_submodule("batch", "Vectorized operations over rows of arrays.");
  quatfeat::python::bindBatch(batch);
  quatfeat::python::bindApps(m);
}
