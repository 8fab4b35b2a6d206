#include "arrays.hpp"

#include <string>

namespace quatfeat::python {

using namespace nb::literals;

std::string shapeText(std::initializer_list<long> shape) {
  std::string s = "(";
  bool first = true;
  for (long d : shape) {
    if (!first) s += ", ";
    first = false;
    s += d < 0 ? std::string("N") : std::to_string(d);
  }
  if (shape.size() == 1) s += ",";
  return s + ")";
}

namespace {

std::string shapeOf(const nb::ndarray<nb::ro, nb::device::cpu>& a) {
  std::string s = "(";
  for (std::size_t i = 0; i < a.ndim(); ++i) {
    if (i > 0) s += ", ";
    s += std::to_string(a.shape(i));
  }
  if (a.ndim() == 1) s += ",";
  return s + ")";
}

std::string dtypeName(const nb::dlpack::dtype& t) {
  std::string kind;
  switch (static_cast<nb::dlpack::dtype_code>(t.code)) {
    case nb::dlpack::dtype_code::Int:
      kind = "int";
      break;
    case nb::dlpack::dtype_code::UInt:
      kind = "uint";
      break;
    case nb::dlpack::dtype_code::Float:
      kind = "float";
      break;
    case nb::dlpack::dtype_code::Bool:
      return "bool";
    case nb::dlpack::dtype_code::Complex:
      kind = "complex";
      break;
    default:
      kind = "other";
  }
  return kind + std::to_string(t.bits);
}

nb::object asFloat64(nb::handle obj, const char* name) {
  try {
    nb::module_ np = nb::module_::import_("numpy");
    return np.attr("asarray")(obj, "dtype"_a = np.attr("float64"));
  } catch (nb::python_error& e) {
    throw nb::value_error(
        (std::string(name) + ": cannot be converted to a float64 array (" + e.what() + ")")
            .c_str());
  }
}

View check(nb::handle obj, const char* name, std::initializer_list<long> shape) {
  using Array = nb::ndarray<nb::ro, nb::device::cpu>;
  Array a;
  if (!nb::try_cast(obj, a, /*convert=*/false)) {
    throw nb::value_error((std::string(name) + ": expected a CPU array").c_str());
  }
  const std::string want =
      std::string(name) + ": expected a float64 array of shape " + shapeText(shape);
  if (a.dtype() != nb::dtype<double>()) {
    throw nb::value_error((want + ", got dtype " + dtypeName(a.dtype()) +
                           " (convert with numpy.asarray(x, dtype=numpy.float64))")
                              .c_str());
  }
  bool ok = a.ndim() == shape.size();
  if (ok) {
    std::size_t i = 0;
    for (long d : shape) {
      if (d >= 0 && a.shape(i) != static_cast<std::size_t>(d)) ok = false;
      ++i;
    }
  }
  if (!ok) throw nb::value_error((want + ", got shape " + shapeOf(a)).c_str());
  View v;
  v.data = static_cast<const double*>(a.data());
  v.ndim = a.ndim();
  for (std::size_t i = 0; i < a.ndim(); ++i) {
    v.shape[i] = a.shape(i);
    v.stride[i] = a.stride(i);
  }
  v.array = std::move(a);
  return v;
}

}  // namespace

View viewArray(nb::handle obj, const char* name, std::initializer_list<long> shape) {
  nb::ndarray<nb::ro, nb::device::cpu> probe;
  if (nb::try_cast(obj, probe, /*convert=*/false)) return check(obj, name, shape);
  nb::object converted = asFloat64(obj, name);
  return check(converted, name, shape);
}

View viewSmall(nb::handle obj, const char* name, std::initializer_list<long> shape) {
  nb::object converted = asFloat64(obj, name);
  return check(converted, name, shape);
}

}  // namespace quatfeat::python
