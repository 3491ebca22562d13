#include "arrays.h"

#include <cmath>
#include <cstdio>

namespace craft::python {

std::string shape_of(const py::array& array) {
  return shape_string(std::vector<int64_t>(array.shape(), array.shape() + array.ndim()));
}

namespace {

/// `value` if it is a numpy array, else np.asarray(value); ValueError when that fails (a ragged
/// list, an object).
py::array as_array(py::handle value, Name name) {
  if (py::isinstance<py::array>(value)) return py::reinterpret_borrow<py::array>(value);
  try {
    return py::module_::import("numpy").attr("asarray")(value);
  } catch (const py::error_already_set& e) {
    throw py::value_error(name + ": expected a numpy array, found " +
                          std::string(py::str(py::type::of(value).attr("__name__"))) + " (" +
                          e.what() + ")");
  }
}

std::string dtype_name(const py::array& array) {
  return py::str(array.dtype());
}

}  // namespace

py::array_t<uint8_t, py::array::c_style> uint8_array(py::handle value, Name name) {
  using Contiguous = py::array_t<uint8_t, py::array::c_style>;
  if (Contiguous::check_(value)) return py::reinterpret_borrow<Contiguous>(value);  // no copy
  const py::array array = as_array(value, name);
  if (array.dtype().kind() != 'u' || array.itemsize() != 1) {
    throw py::value_error(name + ": expected a uint8 array, found " + dtype_name(array));
  }
  return py::array_t<uint8_t, py::array::c_style | py::array::forcecast>::ensure(array);
}

namespace {

template <class Dims>
bool shape_matches(const py::array& array, const Dims& dims) {
  if (array.ndim() != static_cast<py::ssize_t>(dims.size())) return false;
  py::ssize_t axis = 0;
  for (const int64_t d : dims) {
    if (d >= 0 && array.shape(axis) != d) return false;
    ++axis;
  }
  return true;
}

}  // namespace

bool has_shape(const py::array& array, std::initializer_list<int64_t> dims) {
  return shape_matches(array, dims);
}

bool has_shape(const py::array& array, const std::vector<int64_t>& dims) {
  return shape_matches(array, dims);
}

void shape_error(const py::array& array, Name name, const std::string& expected) {
  throw py::value_error(name + ": expected " + expected + ", found " + shape_of(array));
}

void require_finite(const float* data, int64_t count, Name name) {
  const int64_t i = first_non_finite(data, count);
  if (i >= 0) {
    char value[32];
    std::snprintf(value, sizeof value, "%g", static_cast<double>(data[i]));
    throw py::value_error(name + ": expected finite values, found " + value + " at flat index " +
                          std::to_string(i));
  }
}

namespace {

/// float_array()'s dtype check without its conversion.
py::array checked_float(py::handle value, Name name) {
  const py::array array = as_array(value, name);
  const char kind = array.dtype().kind();
  const bool is_float = kind == 'f' && (array.itemsize() == 4 || array.itemsize() == 8);
  // A list of whole numbers is int64 to numpy; take it as the numbers it holds.
  const bool is_list_of_ints = !py::isinstance<py::array>(value) && (kind == 'i' || kind == 'u');
  if (!is_float && !is_list_of_ints) {
    throw py::value_error(name + ": expected a float32 or float64 array, found " +
                          dtype_name(array));
  }
  return array;
}

}  // namespace

py::array_t<float, py::array::c_style> float_array(py::handle value, Name name) {
  using Contiguous = py::array_t<float, py::array::c_style>;
  if (Contiguous::check_(value)) return py::reinterpret_borrow<Contiguous>(value);  // no copy
  return py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(
      checked_float(value, name));
}

NdArray<float> float_ndarray(py::handle value, Name name) {
  const py::array array = checked_float(value, name);
  NdArray<float> a(std::vector<int64_t>(array.shape(), array.shape() + array.ndim()));
  if (a.data.empty()) return a;
  // A view of a's buffer that numpy fills in one pass, converting float64 and any strides.
  py::array_t<float> view(a.shape, a.data.data(), py::capsule(a.data.data(), [](void*) {}));
  py::module_::import("numpy").attr("copyto")(view, array, py::arg("casting") = "unsafe");
  return a;
}

}  // namespace craft::python
