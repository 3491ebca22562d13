#pragma once
// numpy <-> CRAFT arrays for the bindings: one conversion on the way in (only when the dtype or
// layout differ), none on the way out (the result owns the moved buffer).

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "core/ndarray.h"

namespace craft::python {

namespace py = pybind11;

/// Where an array came from, for messages: "x", "tactile".
using Name = const std::string&;

/// "[2, 5, 3]".
std::string shape_of(const py::array& array);

/// `value` as a C-contiguous float32 array: float32 or float64 numpy arrays (any layout) and
/// sequences of numbers; ValueError "<name>: expected a float32 or float64 array, found <dtype>"
/// otherwise.
py::array_t<float, py::array::c_style> float_array(py::handle value, Name name);

/// `value` as a C-contiguous uint8 array; ValueError naming the dtype found otherwise.
py::array_t<uint8_t, py::array::c_style> uint8_array(py::handle value, Name name);

/// Whether `array` has dims.size() dimensions of the given sizes (-1: any).
bool has_shape(const py::array& array, std::initializer_list<int64_t> dims);
bool has_shape(const py::array& array, const std::vector<int64_t>& dims);

/// ValueError "<name>: expected <expected>, found <shape>".
[[noreturn]] void shape_error(const py::array& array, Name name, const std::string& expected);

/// has_shape() or shape_error(). Builds no message on the way (a step calls it per input).
inline void require_shape(const py::array& array, std::initializer_list<int64_t> dims, Name name,
                          const std::string& expected) {
  if (!has_shape(array, dims)) shape_error(array, name, expected);
}

/// ValueError "<name>: expected finite values, found <value> at flat index <i>".
void require_finite(const float* data, int64_t count, Name name);

/// float_array()'s checks, then one copy (and conversion) into an NdArray, the library's
/// input type.
NdArray<float> float_ndarray(py::handle value, Name name);

/// A numpy array that owns `a`'s buffer (moved, not copied).
template <class T>
py::array to_numpy(NdArray<T>&& a) {
  if (a.data.empty()) return py::array_t<T>(a.shape);  // no buffer to hand over
  auto* owned = new std::vector<T>(std::move(a.data));
  py::capsule owner(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(a.shape, owned->data(), owner);
}

/// A 1-D numpy array owning `values`.
template <class T>
py::array to_numpy(std::vector<T>&& values) {
  NdArray<T> a;
  a.shape = {static_cast<int64_t>(values.size())};
  a.data = std::move(values);
  return to_numpy(std::move(a));
}

/// A numpy array copied from contiguous `data` of `shape` (for small, reused buffers).
template <class T>
py::array copy_to_numpy(const T* data, const std::vector<int64_t>& shape) {
  py::array_t<T> out(shape);
  std::copy(data, data + out.size(), out.mutable_data());
  return out;
}

}  // namespace craft::python
