// Array helpers of the Python module: reading float64 arrays of known shape without a copy
// and handing new numpy arrays back.
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <string>

#include <Eigen/Core>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

namespace quatfeat::python {

namespace nb = nanobind;

/// A read-only view of a float64 array of any strides (in elements).
struct View {
  const double* data = nullptr;
  std::size_t ndim = 0;
  std::size_t shape[3] = {0, 0, 0};
  std::int64_t stride[3] = {0, 0, 0};
  nb::ndarray<nb::ro, nb::device::cpu> array;  ///< holds the data for the view's lifetime

  double at(std::size_t i, std::size_t j) const {
    return data[static_cast<std::int64_t>(i) * stride[0] +
                static_cast<std::int64_t>(j) * stride[1]];
  }
  double at(std::size_t i) const { return data[static_cast<std::int64_t>(i) * stride[0]]; }
};

/// Describes a shape for error messages, "(N, 4)" for {-1, 4}.
std::string shapeText(std::initializer_list<long> shape);

/// Views obj as a float64 array with the given shape (-1: any length). Arrays (anything
/// with the buffer or DLPack protocol on the CPU) are used in place, whatever their strides;
/// they must be float64. Other objects (lists, tuples) are converted by
/// numpy.asarray(obj, dtype=float64). Throws nb::value_error naming the argument on a
/// wrong shape or dtype.
View viewArray(nb::handle obj, const char* name, std::initializer_list<long> shape);

/// Like viewArray, but any object numpy.asarray(obj, dtype=float64) accepts (an int array
/// too): for the one-feature API, where a copy of a few numbers costs nothing.
View viewSmall(nb::handle obj, const char* name, std::initializer_list<long> shape);

/// Row i of a 2-D view as a fixed-size vector.
template <int N>
Eigen::Matrix<double, N, 1> rowOf(const View& v, std::size_t i) {
  Eigen::Matrix<double, N, 1> x;
  for (int j = 0; j < N; ++j) x(j) = v.at(i, static_cast<std::size_t>(j));
  return x;
}

/// A 1-D view of length N as a vector.
template <int N>
Eigen::Matrix<double, N, 1> vectorOf(const View& v) {
  Eigen::Matrix<double, N, 1> x;
  for (int j = 0; j < N; ++j) x(j) = v.at(static_cast<std::size_t>(j));
  return x;
}

/// A 3x3 view as a matrix.
inline Eigen::Matrix3d matrix3Of(const View& v) {
  Eigen::Matrix3d m;
  for (std::size_t r = 0; r < 3; ++r)
    m.row(static_cast<Eigen::Index>(r)) = rowOf<3>(v, r).transpose();
  return m;
}

/// A new C-contiguous numpy array; *data receives its buffer. Needs the GIL.
template <typename T>
nb::ndarray<nb::numpy, T> newArray(std::initializer_list<std::size_t> shape, T** data) {
  std::size_t total = 1;
  for (std::size_t s : shape) total *= s;
  std::unique_ptr<T[]> buffer(new T[total == 0 ? 1 : total]);
  nb::capsule owner(buffer.get(), [](void* p) noexcept { delete[] static_cast<T*>(p); });
  *data = buffer.release();
  return nb::ndarray<nb::numpy, T>(*data, shape, owner);
}

}  // namespace quatfeat::python
