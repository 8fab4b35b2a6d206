// quatfeat.batch: the feature-quaternion operations over the rows of float64 arrays. Inputs
// are read in place whatever their strides (no copy), outputs are new C-contiguous arrays,
// and the loops run without the GIL.
#include <cstddef>

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include "quatfeat/quatfeat.hpp"

#include "arrays.hpp"
#include "module.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace quatfeat::python {
namespace {

using FQ = FeatureQuaterniond;

/// Writes the R x C matrix m row-major at out.
template <typename Derived>
void storeRowMajor(const Eigen::MatrixBase<Derived>& m, double* out) {
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) out[r * m.cols() + c] = m(r, c);
  }
}

void requireSameRows(const View& a, const char* a_name, const View& b, const char* b_name) {
  if (a.shape[0] != b.shape[0]) {
    throw nb::value_error((std::string(a_name) + " has " + std::to_string(a.shape[0]) +
                           " rows but " + b_name + " has " + std::to_string(b.shape[0]))
                              .c_str());
  }
}

/// Raises ValueError naming the first row of Q (an (n, 4) array called `name`) that does
/// not meet the C++ unit-norm policy (FeatureQuaternion::IsUnitCoeffs), as from_coeffs does
/// for one feature. The rows are read without the GIL.
void requireUnitRows(const View& Q, const char* name) {
  const std::size_t n = Q.shape[0];
  std::size_t bad = n;
  {
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < n && bad == n; ++i) {
      if (!FQ::IsUnitCoeffs(rowOf<4>(Q, i))) bad = i;
    }
  }
  if (bad == n) return;
  throw nb::value_error((std::string(name) + "[" + std::to_string(bad) +
                         "] is not a unit quaternion (|" + name + "[" + std::to_string(bad) +
                         "]| = " + std::to_string(rowOf<4>(Q, bad).norm()) +
                         "; finite and within 1e-6 of 1 is required)")
                            .c_str());
}

/// The (n, N) array whose row i is fn(i), computed without the GIL.
template <int N, typename Fn>
nb::ndarray<nb::numpy, double> mapRows(std::size_t n, Fn fn) {
  double* out = nullptr;
  auto result = newArray<double>({n, static_cast<std::size_t>(N)}, &out);
  {
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < n; ++i)
      Eigen::Map<Eigen::Matrix<double, N, 1>>(out + N * i) = fn(i);
  }
  return result;
}

nb::ndarray<nb::numpy, double> boxplus(nb::handle F_obj, nb::handle D_obj) {
  const View F = viewArray(F_obj, "F", {-1, 4});
  const View D = viewArray(D_obj, "D", {-1, 3});
  requireSameRows(F, "F", D, "D");
  requireUnitRows(F, "F");
  return mapRows<4>(F.shape[0], [&](std::size_t i) -> Eigen::Vector4d {
    return boxplusCoeffs(rowOf<4>(F, i), rowOf<3>(D, i));
  });
}

nb::ndarray<nb::numpy, double> boxminus(nb::handle Y_obj, nb::handle X_obj) {
  const View Y = viewArray(Y_obj, "Y", {-1, 4});
  const View X = viewArray(X_obj, "X", {-1, 4});
  requireSameRows(Y, "Y", X, "X");
  requireUnitRows(Y, "Y");
  requireUnitRows(X, "X");
  return mapRows<3>(Y.shape[0], [&](std::size_t i) -> Eigen::Vector3d {
    return FQ::FromUnitCoeffsUnchecked(rowOf<4>(Y, i))
        .boxminus(FQ::FromUnitCoeffsUnchecked(rowOf<4>(X, i)));
  });
}

nb::tuple transformBatch(nb::handle F_obj, nb::handle R_obj, nb::handle p_obj) {
  const View F = viewArray(F_obj, "F", {-1, 4});
  const View Rv = viewArray(R_obj, "R_KJ", {3, 3});
  const View pv = viewArray(p_obj, "p_J_K", {3});
  const Eigen::Matrix3d R = matrix3Of(Rv);
  const Eigen::Vector3d p = vectorOf<3>(pv);
  requireUnitRows(F, "F");
  const std::size_t n = F.shape[0];
  double *g_out = nullptr, *jf_out = nullptr, *jp_out = nullptr;
  auto G = newArray<double>({n, 4}, &g_out);
  auto J_g_f = newArray<double>({n, 3, 3}, &jf_out);
  auto J_g_pose = newArray<double>({n, 3, 6}, &jp_out);
  {
    nb::gil_scoped_release release;
    Eigen::Matrix3d Jf;
    Eigen::Matrix<double, 3, 6> Jp;
    for (std::size_t i = 0; i < n; ++i) {
      const FQ g = transform(FQ::FromUnitCoeffsUnchecked(rowOf<4>(F, i)), R, p, &Jf, &Jp);
      Eigen::Map<Eigen::Vector4d>(g_out + 4 * i) = g.coeffs();
      storeRowMajor(Jf, jf_out + 9 * i);
      storeRowMajor(Jp, jp_out + 18 * i);
    }
  }
  return nb::make_tuple(G, J_g_f, J_g_pose);
}

nb::tuple projectBatch(nb::handle G_obj) {
  const View Gv = viewArray(G_obj, "G", {-1, 4});
  requireUnitRows(Gv, "G");
  const std::size_t n = Gv.shape[0];
  double *y_out = nullptr, *j_out = nullptr;
  bool* valid_out = nullptr;
  auto y = newArray<double>({n, 2}, &y_out);
  auto J = newArray<double>({n, 2, 3}, &j_out);
  auto valid = newArray<bool>({n}, &valid_out);
  {
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < n; ++i) {
      Eigen::Matrix<double, 2, 3> Jy = Eigen::Matrix<double, 2, 3>::Zero();
      const Projection<double> pr =
          projectNormalized(FQ::FromUnitCoeffsUnchecked(rowOf<4>(Gv, i)), &Jy);
      Eigen::Map<Eigen::Vector2d>(y_out + 2 * i) = pr.y;
      storeRowMajor(Jy, j_out + 6 * i);
      valid_out[i] = pr.valid();
    }
  }
  return nb::make_tuple(y, J, valid);
}

}  // namespace

void bindBatch(nb::module_& m) {
  m.def("boxplus", &boxplus, "F"_a, "D"_a,
        nb::sig("def boxplus(F: numpy.typing.ArrayLike, D: numpy.typing.ArrayLike) -> "
                "numpy.typing.NDArray[numpy.float64]"),
        "Row-wise boxplus: (N,4) unit quaternions F and (N,3) errors D -> (N,4), "
        "Exp(D[i]) (x)JPL F[i]. Raises ValueError on a row of F that is not unit (the C++ "
        "unit-norm policy: finite and within 1e-6 of 1), as do boxminus, transform and project.");
  m.def("boxminus", &boxminus, "Y"_a, "X"_a,
        nb::sig("def boxminus(Y: numpy.typing.ArrayLike, X: numpy.typing.ArrayLike) -> "
                "numpy.typing.NDArray[numpy.float64]"),
        "Row-wise boxminus: (N,4) Y and X -> (N,3), Log(Y[i] (x)JPL X[i]^-1), so that "
        "boxplus(X, boxminus(Y, X)) == Y.");
  m.def("transform", &transformBatch, "F"_a, "R_KJ"_a, "p_J_K"_a,
        nb::sig("def transform(F: numpy.typing.ArrayLike, R_KJ: numpy.typing.ArrayLike, "
                "p_J_K: numpy.typing.ArrayLike) -> tuple[numpy.typing.NDArray[numpy.float64], "
                "numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]"),
        "The (N,4) features F of frame J in frame K (R_KJ (3,3), p_J_K (3,)): "
        "(G (N,4), J_g_f (N,3,3), J_g_pose (N,3,6)), the pose error [theta; p].");
  m.def("project", &projectBatch, "G"_a,
        nb::sig("def project(G: numpy.typing.ArrayLike) -> "
                "tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64], "
                "numpy.typing.NDArray[numpy.bool_]]"),
        "Normalized pinhole projection of the (N,4) features G in the camera frame: "
        "(y (N,2), J_y_g (N,2,3), valid (N,)). valid is False behind the camera (y and J "
        "still computed) and on the principal plane (y and J are 0).");
}

}  // namespace quatfeat::python
