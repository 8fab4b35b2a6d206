// Array helpers of the Python module: float64 arrays of known shape read in place (typed
// nb::ndarray, whose type nanobind turns into the signatures), the conversion and the errors
// for everything else, and new numpy arrays handed back.
#pragma once

#include <array>
#include <cstddef>
#include <initializer_list>
#include <memory>
#include <string>
#include <tuple>
#include <utility>

#include <Eigen/Core>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

namespace quatfeat::python {

namespace nb = nanobind;

/// A read-only float64 CPU array of the given shape (-1: any length) and any strides.
template <long... Shape>
using Float64Array = nb::ndarray<const double, nb::shape<Shape...>, nb::device::cpu>;

namespace detail {
/// A shape as the arrays' type states it (-1: any length).
struct Shape {
  const long* dims;
  std::size_t ndim;
};

/// Describes a shape for error messages, "(N, 4)" for {-1, 4}.
std::string shapeText(Shape shape);

/// obj, or numpy.asarray(obj, dtype=float64) of it, once it is known to be a float64 CPU
/// array of the given shape; otherwise throws nb::value_error naming the argument. Arrays
/// (the buffer or DLPack protocol) are used as they are unless `convert_arrays`.
nb::object checkedArray(nb::handle obj, const char* name, Shape shape, bool convert_arrays);

template <typename Array>
struct ShapeOf;
template <long... Dims>
struct ShapeOf<Float64Array<Dims...>> {
  static constexpr long dims[] = {Dims...};
  static Shape get() { return {dims, sizeof...(Dims)}; }
};

template <std::size_t>
using Handle = nb::handle;
}  // namespace detail

/// obj as an Array (a Float64Array). Arrays are used in place, whatever their strides; they
/// must be float64. Other objects (lists, tuples) are converted by
/// numpy.asarray(obj, dtype=float64). Throws nb::value_error naming the argument on a
/// wrong shape or dtype.
template <typename Array>
Array asArray(nb::handle obj, const char* name) {
  return nb::cast<Array>(detail::checkedArray(obj, name, detail::ShapeOf<Array>::get(), false),
                         /*convert=*/false);
}

/// Like asArray, but any object numpy.asarray(obj, dtype=float64) accepts (an int array
/// too): for the one-feature API, where a copy of a few numbers costs nothing.
template <typename Array>
Array asSmallArray(nb::handle obj, const char* name) {
  return nb::cast<Array>(detail::checkedArray(obj, name, detail::ShapeOf<Array>::get(), true),
                         /*convert=*/false);
}

/// Row i of a 2-D array view as a fixed-size vector.
template <int N, typename View>
Eigen::Matrix<double, N, 1> rowOf(const View& v, std::size_t i) {
  Eigen::Matrix<double, N, 1> x;
  for (int j = 0; j < N; ++j) x(j) = v(i, static_cast<std::size_t>(j));
  return x;
}

/// A 1-D array of length N as a vector.
template <int N>
Eigen::Matrix<double, N, 1> vectorOf(const Float64Array<N>& a) {
  const auto v = a.view();
  Eigen::Matrix<double, N, 1> x;
  for (int j = 0; j < N; ++j) x(j) = v(static_cast<std::size_t>(j));
  return x;
}

/// A 3x3 array as a matrix.
inline Eigen::Matrix3d matrix3Of(const Float64Array<3, 3>& a) {
  const auto v = a.view();
  Eigen::Matrix3d m;
  for (std::size_t r = 0; r < 3; ++r)
    m.row(static_cast<Eigen::Index>(r)) = rowOf<3>(v, r).transpose();
  return m;
}

/// A new C-contiguous numpy array; *data receives its buffer. Needs the GIL.
template <typename T, long... Shape>
nb::ndarray<nb::numpy, T, nb::shape<Shape...>> newArray(std::initializer_list<std::size_t> shape,
                                                        T** data) {
  std::size_t total = 1;
  for (std::size_t s : shape) total *= s;
  std::unique_ptr<T[]> buffer(new T[total == 0 ? 1 : total]);
  nb::capsule owner(buffer.get(), [](void* p) noexcept { delete[] static_cast<T*>(p); });
  *data = buffer.release();
  return nb::ndarray<nb::numpy, T, nb::shape<Shape...>>(*data, shape, owner);
}

/// Binds `fn`, whose parameters are Float64Arrays, twice under `name`: once with the typed
/// arrays (a float64 array of the right shape is taken in place, no conversion), and once for
/// every other object, which asArray converts (lists, tuples) or refuses with a ValueError
/// naming the argument. nanobind derives both signatures from the types.
template <typename R, typename... Arrays, std::size_t... I>
void defArrayFunction(nb::module_& m, const char* name, R (*fn)(const Arrays&...),
                      const std::array<const char*, sizeof...(Arrays)>& names, const char* doc,
                      std::index_sequence<I...> /*indices*/) {
  m.def(name, fn, nb::arg(names[I]).noconvert()..., doc);
  m.def(
      name,
      [fn, names](detail::Handle<I>... args) {
        // A braced list converts left to right, so the first bad argument is the one named.
        const std::tuple<Arrays...> arrays{asArray<Arrays>(args, names[I])...};
        return fn(std::get<I>(arrays)...);
      },
      nb::arg(names[I])...,
      "Any other array-like: converted by numpy.asarray(x, dtype=numpy.float64); an array of "
      "another dtype or a wrong shape raises ValueError naming the argument.");
}

template <typename R, typename... Arrays>
void defArrayFunction(nb::module_& m, const char* name, R (*fn)(const Arrays&...),
                      const std::array<const char*, sizeof...(Arrays)>& names, const char* doc) {
  defArrayFunction(m, name, fn, names, doc, std::index_sequence_for<Arrays...>{});
}

}  // namespace quatfeat::python
