// quatfeat.batch: the feature-quaternion operations over the rows of float64 arrays. Inputs
// are typed nb::ndarrays read in place whatever their strides (no copy), outputs are new
// C-contiguous arrays, and the loops run without the GIL.
#include <cstddef>
#include <string>
#include <tuple>

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/tuple.h>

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

using Rows4 = Float64Array<-1, 4>;
using Rows3 = Float64Array<-1, 3>;
template <int N>
using RowsOut = nb::ndarray<nb::numpy, double, nb::shape<-1, N>>;

template <typename A, typename B>
void requireSameRows(const A& a, const char* a_name, const B& b, const char* b_name) {
  if (a.shape(0) != b.shape(0)) {
    throw nb::value_error((std::string(a_name) + " has " + std::to_string(a.shape(0)) +
                           " rows but " + b_name + " has " + std::to_string(b.shape(0)))
                              .c_str());
  }
}

/// Raises ValueError naming the first row of Q (called `name`) that does not meet the C++
/// unit-norm policy (FeatureQuaternion::IsUnitCoeffs), as from_coeffs does for one feature.
/// The rows are read without the GIL.
void requireUnitRows(const Rows4& Q, const char* name) {
  const std::size_t n = Q.shape(0);
  const auto q = Q.view();
  std::size_t bad = n;
  {
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < n && bad == n; ++i) {
      if (!FQ::IsUnitCoeffs(rowOf<4>(q, i))) bad = i;
    }
  }
  if (bad == n) return;
  throw nb::value_error((std::string(name) + "[" + std::to_string(bad) +
                         "] is not a unit quaternion (|" + name + "[" + std::to_string(bad) +
                         "]| = " + std::to_string(rowOf<4>(q, bad).norm()) +
                         "; finite and within 1e-6 of 1 is required)")
                            .c_str());
}

/// The (n, N) array whose row i is fn(i), computed without the GIL.
template <int N, typename Fn>
RowsOut<N> mapRows(std::size_t n, Fn fn) {
  double* out = nullptr;
  auto result = newArray<double, -1, N>({n, static_cast<std::size_t>(N)}, &out);
  {
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < n; ++i)
      Eigen::Map<Eigen::Matrix<double, N, 1>>(out + N * i) = fn(i);
  }
  return result;
}

RowsOut<4> boxplus(const Rows4& F, const Rows3& D) {
  requireSameRows(F, "F", D, "D");
  requireUnitRows(F, "F");
  const auto f = F.view();
  const auto d = D.view();
  return mapRows<4>(F.shape(0), [&](std::size_t i) -> Eigen::Vector4d {
    return boxplusCoeffs(rowOf<4>(f, i), rowOf<3>(d, i));
  });
}

RowsOut<3> boxminus(const Rows4& Y, const Rows4& X) {
  requireSameRows(Y, "Y", X, "X");
  requireUnitRows(Y, "Y");
  requireUnitRows(X, "X");
  const auto y = Y.view();
  const auto x = X.view();
  return mapRows<3>(Y.shape(0), [&](std::size_t i) -> Eigen::Vector3d {
    return FQ::FromUnitCoeffsUnchecked(rowOf<4>(y, i))
        .boxminus(FQ::FromUnitCoeffsUnchecked(rowOf<4>(x, i)));
  });
}

std::tuple<RowsOut<4>, nb::ndarray<nb::numpy, double, nb::shape<-1, 3, 3>>,
           nb::ndarray<nb::numpy, double, nb::shape<-1, 3, 6>>>
transformBatch(const Rows4& F, const Float64Array<3, 3>& R_KJ, const Float64Array<3>& p_J_K) {
  const Eigen::Matrix3d R = matrix3Of(R_KJ);
  const Eigen::Vector3d p = vectorOf<3>(p_J_K);
  requireUnitRows(F, "F");
  const std::size_t n = F.shape(0);
  const auto f = F.view();
  double *g_out = nullptr, *jf_out = nullptr, *jp_out = nullptr;
  auto G = newArray<double, -1, 4>({n, 4}, &g_out);
  auto J_g_f = newArray<double, -1, 3, 3>({n, 3, 3}, &jf_out);
  auto J_g_pose = newArray<double, -1, 3, 6>({n, 3, 6}, &jp_out);
  {
    nb::gil_scoped_release release;
    Eigen::Matrix3d Jf;
    Eigen::Matrix<double, 3, 6> Jp;
    for (std::size_t i = 0; i < n; ++i) {
      const FQ g = transform(FQ::FromUnitCoeffsUnchecked(rowOf<4>(f, i)), R, p, &Jf, &Jp);
      Eigen::Map<Eigen::Vector4d>(g_out + 4 * i) = g.coeffs();
      storeRowMajor(Jf, jf_out + 9 * i);
      storeRowMajor(Jp, jp_out + 18 * i);
    }
  }
  return {G, J_g_f, J_g_pose};
}

std::tuple<RowsOut<2>, nb::ndarray<nb::numpy, double, nb::shape<-1, 2, 3>>,
           nb::ndarray<nb::numpy, bool, nb::shape<-1>>>
projectBatch(const Rows4& G) {
  requireUnitRows(G, "G");
  const std::size_t n = G.shape(0);
  const auto g = G.view();
  double *y_out = nullptr, *j_out = nullptr;
  bool* valid_out = nullptr;
  auto y = newArray<double, -1, 2>({n, 2}, &y_out);
  auto J = newArray<double, -1, 2, 3>({n, 2, 3}, &j_out);
  auto valid = newArray<bool, -1>({n}, &valid_out);
  {
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < n; ++i) {
      Eigen::Matrix<double, 2, 3> Jy = Eigen::Matrix<double, 2, 3>::Zero();
      const Projection<double> pr =
          projectNormalized(FQ::FromUnitCoeffsUnchecked(rowOf<4>(g, i)), &Jy);
      Eigen::Map<Eigen::Vector2d>(y_out + 2 * i) = pr.y;
      storeRowMajor(Jy, j_out + 6 * i);
      valid_out[i] = pr.valid();
    }
  }
  return {y, J, valid};
}

}  // namespace

void bindBatch(nb::module_& m) {
  defArrayFunction(m, "boxplus", &boxplus, {"F", "D"},
                   "Row-wise boxplus: (N,4) unit quaternions F and (N,3) errors D -> (N,4), "
                   "Exp(D[i]) (x)JPL F[i]. Raises ValueError on a row of F that is not unit (the "
                   "C++ unit-norm policy: finite and within 1e-6 of 1), as do boxminus, "
                   "transform and project.");
  defArrayFunction(m, "boxminus", &boxminus, {"Y", "X"},
                   "Row-wise boxminus: (N,4) Y and X -> (N,3), Log(Y[i] (x)JPL X[i]^-1), so "
                   "that boxplus(X, boxminus(Y, X)) == Y.");
  defArrayFunction(m, "transform", &transformBatch, {"F", "R_KJ", "p_J_K"},
                   "The (N,4) features F of frame J in frame K (R_KJ (3,3), p_J_K (3,)): "
                   "(G (N,4), J_g_f (N,3,3), J_g_pose (N,3,6)), the pose error [theta; p].");
  defArrayFunction(m, "project", &projectBatch, {"G"},
                   "Normalized pinhole projection of the (N,4) features G in the camera frame: "
                   "(y (N,2), J_y_g (N,2,3), valid (N,)). valid is False behind the camera (y "
                   "and J still computed) and on the principal plane (y and J are 0).");
}

}  // namespace quatfeat::python
