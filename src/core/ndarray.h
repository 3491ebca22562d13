#pragma once
// A minimal owning n-d array (row-major) for file I/O, kept free of torch so that readers,
// writers and signal code compile fast and run without it.

#include <cmath>
#include <cstdint>
#include <numeric>
#include <string>
#include <vector>

namespace craft {

template <typename T>
struct NdArray {
  std::vector<int64_t> shape;
  std::vector<T> data;

  NdArray() = default;
  explicit NdArray(std::vector<int64_t> dims, T fill = T{})
      : shape(std::move(dims)), data(static_cast<size_t>(count(shape)), fill) {}

  static int64_t count(const std::vector<int64_t>& dims) {
    return std::accumulate(dims.begin(), dims.end(), int64_t{1}, std::multiplies<int64_t>());
  }
  bool empty() const { return shape.empty(); }
  int64_t rank() const { return static_cast<int64_t>(shape.size()); }
  int64_t size() const { return static_cast<int64_t>(data.size()); }
  int64_t dim(int i) const { return shape.at(static_cast<size_t>(i)); }
  /// Elements per index of the first dimension.
  int64_t row_size() const { return shape.empty() ? 0 : count({shape.begin() + 1, shape.end()}); }
  T* row(int64_t i) { return data.data() + i * row_size(); }
  const T* row(int64_t i) const { return data.data() + i * row_size(); }
};

/// The flat index of the first NaN or infinity in `values`, or -1 when every value is finite.
template <typename T>
int64_t first_non_finite(const T* values, int64_t count) {
  for (int64_t i = 0; i < count; ++i) {
    if (!std::isfinite(values[i])) return i;
  }
  return -1;
}

/// "[500, 14]".
inline std::string shape_string(const std::vector<int64_t>& shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

}  // namespace craft
