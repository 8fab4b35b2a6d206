#include "arrays.hpp"

#include <string>

namespace quatfeat::python::detail {

using namespace nb::literals;

std::string shapeText(Shape shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.ndim; ++i) {
    if (i > 0) s += ", ";
    s += shape.dims[i] < 0 ? std::string("N") : std::to_string(shape.dims[i]);
  }
  if (shape.ndim == 1) s += ",";
  return s + ")";
}

namespace {

using AnyArray = nb::ndarray<nb::ro, nb::device::cpu>;

std::string shapeOf(const AnyArray& a) {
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

}  // namespace

nb::object checkedArray(nb::handle obj, const char* name, Shape shape, bool convert_arrays) {
  AnyArray a;
  nb::object source = nb::borrow(obj);
  if (convert_arrays || !nb::try_cast(obj, a, /*convert=*/false)) {
    source = asFloat64(obj, name);
    if (!nb::try_cast(source, a, /*convert=*/false)) {
      throw nb::value_error((std::string(name) + ": expected a CPU array").c_str());
    }
  }
  const std::string want =
      std::string(name) + ": expected a float64 array of shape " + shapeText(shape);
  if (a.dtype() != nb::dtype<double>()) {
    throw nb::value_error((want + ", got dtype " + dtypeName(a.dtype()) +
                           " (convert with numpy.asarray(x, dtype=numpy.float64))")
                              .c_str());
  }
  bool ok = a.ndim() == shape.ndim;
  for (std::size_t i = 0; ok && i < shape.ndim; ++i) {
    if (shape.dims[i] >= 0 && a.shape(i) != static_cast<std::size_t>(shape.dims[i])) ok = false;
  }
  if (!ok) throw nb::value_error((want + ", got shape " + shapeOf(a)).c_str());
  return source;
}

}  // namespace quatfeat::python::detail
