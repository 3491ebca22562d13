#pragma once
// NumPy .npy files (format versions 1.0-3.0 read, 1.0 written): float32, float64 and uint8,
// little-endian, C order. Every refusal names the file, the field, what was expected and what
// was found. Writes are atomic.

#include <cstdint>
#include <string>
#include <vector>

#include "core/ndarray.h"

namespace craft {

enum class NpyDtype { kFloat32, kFloat64, kUint8 };

/// "<f4", "<f8", "|u1".
const char* npy_descr(NpyDtype dtype);

struct NpyHeader {
  NpyDtype dtype = NpyDtype::kFloat32;
  std::vector<int64_t> shape;
  int64_t data_offset = 0;  ///< bytes from the start of the file to the data
};

/// Parses and validates the header (magic, version, descr, fortran_order, shape, file size).
NpyHeader read_npy_header(const std::string& path);

/// Reads float32 or float64 data as float (float64 is rounded). Error for other dtypes.
NdArray<float> read_npy_float(const std::string& path);
/// Reads float32 or float64 data as double.
NdArray<double> read_npy_double(const std::string& path);
/// Reads uint8 data.
NdArray<uint8_t> read_npy_uint8(const std::string& path);

void write_npy(const std::string& path, const NdArray<float>& array);
void write_npy(const std::string& path, const NdArray<double>& array);
void write_npy(const std::string& path, const NdArray<uint8_t>& array);

}  // namespace craft
