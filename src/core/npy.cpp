// .npy reader/writer (owned by the signals work).
#include "core/npy.h"

#include <cstring>
#include <fstream>
#include <limits>

#include "core/config.h"
#include "core/error.h"
#include "core/fs.h"

namespace craft {

constexpr std::array<EnumName<NpyDtype>, 3> enum_names(NpyDtype) {
  return {{{NpyDtype::kFloat32, "float32"},
           {NpyDtype::kFloat64, "float64"},
           {NpyDtype::kUint8, "uint8"}}};
}

namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr size_t kMagicLength = 6;

[[noreturn]] void bad(const std::string& path, const std::string& field,
                      const std::string& expected, const std::string& found) {
  throw Error(path + ": " + field + ": expected " + expected + ", found " + found);
}

size_t item_size(NpyDtype dtype) {
  switch (dtype) {
    case NpyDtype::kFloat32:
      return 4;
    case NpyDtype::kFloat64:
      return 8;
    case NpyDtype::kUint8:
      return 1;
  }
  return 0;
}

const char* dtype_name(NpyDtype dtype) {
  return enum_name(dtype);
}

/// The value text of `key` in the header dict ("'<f4'", "False", "(3, 4)").
std::string dict_value(const std::string& path, const std::string& header, const std::string& key) {
  const std::string quoted = "'" + key + "'";
  const size_t at = header.find(quoted);
  if (at == std::string::npos) bad(path, "header", "a '" + key + "' key", "none in " + header);
  size_t pos = header.find(':', at + quoted.size());
  if (pos == std::string::npos) bad(path, "header." + key, "a value", "none");
  ++pos;
  while (pos < header.size() && header[pos] == ' ') ++pos;
  size_t end = pos;
  if (header[pos] == '(') {
    end = header.find(')', pos);
    if (end == std::string::npos) bad(path, "header." + key, "a closed tuple", header.substr(pos));
    ++end;
  } else if (header[pos] == '\'' || header[pos] == '"') {
    end = header.find(header[pos], pos + 1);
    if (end == std::string::npos) bad(path, "header." + key, "a closed string", header.substr(pos));
    ++end;
  } else {
    while (end < header.size() && header[end] != ',' && header[end] != '}') ++end;
  }
  std::string value = header.substr(pos, end - pos);
  while (!value.empty() && value.back() == ' ') value.pop_back();
  return value;
}

std::vector<int64_t> parse_shape(const std::string& path, const std::string& text) {
  if (text.size() < 2 || text.front() != '(' || text.back() != ')') {
    bad(path, "header.shape", "a tuple of integers", text);
  }
  std::vector<int64_t> shape;
  std::string inner = text.substr(1, text.size() - 2);
  size_t pos = 0;
  while (pos < inner.size()) {
    while (pos < inner.size() && (inner[pos] == ' ' || inner[pos] == ',')) ++pos;
    if (pos >= inner.size()) break;
    size_t end = pos;
    while (end < inner.size() && inner[end] >= '0' && inner[end] <= '9') ++end;
    // 18 digits fit int64; a longer dimension could never match the file's size anyway.
    if (end == pos || end - pos > 18) bad(path, "header.shape", "non-negative integers", text);
    shape.push_back(std::stoll(inner.substr(pos, end - pos)));
    pos = end;
    while (pos < inner.size() && inner[pos] == ' ') ++pos;
    if (pos < inner.size() && inner[pos] != ',')
      bad(path, "header.shape", "a tuple of integers", text);
  }
  return shape;
}

template <typename T>
void write_npy_impl(const std::string& path, const NdArray<T>& array, NpyDtype dtype) {
  if (NdArray<T>::count(array.shape) != array.size()) {
    throw Error(path + ": array: expected " + std::to_string(NdArray<T>::count(array.shape)) +
                " elements for shape " + shape_string(array.shape) + ", found " +
                std::to_string(array.size()));
  }
  std::string shape = "(";
  for (size_t i = 0; i < array.shape.size(); ++i) {
    shape += std::to_string(array.shape[i]) + (array.shape.size() == 1 ? "," : "");
    if (i + 1 < array.shape.size()) shape += ", ";
  }
  shape += ")";
  std::string header = std::string("{'descr': '") + npy_descr(dtype) +
                       "', 'fortran_order': False, 'shape': " + shape + ", }";
  const size_t unpadded = kMagicLength + 4 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header.push_back('\n');
  if (header.size() > std::numeric_limits<uint16_t>::max()) {
    throw Error(path + ": shape: expected a header under 64 KiB, found " + shape);
  }
  std::string bytes(kMagic, kMagicLength);
  bytes.push_back('\x01');
  bytes.push_back('\x00');
  const auto length = static_cast<uint16_t>(header.size());
  bytes.push_back(static_cast<char>(length & 0xff));
  bytes.push_back(static_cast<char>(length >> 8));
  bytes += header;
  bytes.append(reinterpret_cast<const char*>(array.data.data()), array.data.size() * sizeof(T));
  write_file_atomic(path, bytes);
}

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open .npy file");
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

NpyHeader parse_header(const std::string& path, const std::string& bytes) {
  if (bytes.size() < kMagicLength + 4 ||
      bytes.compare(0, kMagicLength, kMagic, kMagicLength) != 0) {
    bad(path, "magic", "a NumPy .npy file (\\x93NUMPY)",
        bytes.size() < kMagicLength ? std::to_string(bytes.size()) + " bytes" : "other bytes");
  }
  const auto major = static_cast<uint8_t>(bytes[6]);
  size_t header_length = 0, header_start = 0;
  if (major == 1) {
    header_length = static_cast<uint8_t>(bytes[8]) | (static_cast<uint8_t>(bytes[9]) << 8);
    header_start = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12)
      bad(path, "header", "a 12-byte preamble", std::to_string(bytes.size()) + " bytes");
    header_length = 0;
    for (int i = 0; i < 4; ++i) {
      header_length |= static_cast<size_t>(static_cast<uint8_t>(bytes[8 + static_cast<size_t>(i)]))
                       << (8 * i);
    }
    header_start = 12;
  } else {
    bad(path, "version", "1.x, 2.x or 3.x", std::to_string(major) + ".x");
  }
  if (header_start + header_length > bytes.size()) {
    bad(path, "header", std::to_string(header_length) + " bytes",
        std::to_string(bytes.size() - header_start) + " bytes");
  }
  const std::string header = bytes.substr(header_start, header_length);
  NpyHeader out;
  std::string descr = dict_value(path, header, "descr");
  if (descr.size() >= 2) descr = descr.substr(1, descr.size() - 2);
  if (descr == "<f4") {
    out.dtype = NpyDtype::kFloat32;
  } else if (descr == "<f8") {
    out.dtype = NpyDtype::kFloat64;
  } else if (descr == "|u1" || descr == "<u1" || descr == "u1") {
    out.dtype = NpyDtype::kUint8;
  } else {
    bad(path, "descr", "'<f4' (float32), '<f8' (float64) or '|u1' (uint8), little-endian",
        "'" + descr + "'");
  }
  const std::string fortran = dict_value(path, header, "fortran_order");
  if (fortran != "False") bad(path, "fortran_order", "False (C order)", fortran);
  out.shape = parse_shape(path, dict_value(path, header, "shape"));
  out.data_offset = static_cast<int64_t>(header_start + header_length);
  const size_t found = bytes.size() - static_cast<size_t>(out.data_offset);
  // Multiplied out with a bound, as the data must fit the file: the plain product of the
  // dimensions a header declares can overflow.
  int64_t count = 1;
  for (const int64_t dim : out.shape) {
    if (dim != 0 && count > static_cast<int64_t>(bytes.size()) / dim) {
      bad(path, "data", "the bytes of shape " + shape_string(out.shape),
          std::to_string(found) + " bytes");
    }
    count *= dim;
  }
  const auto expected = static_cast<size_t>(count) * item_size(out.dtype);
  if (found != expected) {
    bad(path, "data",
        std::to_string(expected) + " bytes for " + dtype_name(out.dtype) + " " +
            shape_string(out.shape),
        std::to_string(found) + " bytes");
  }
  return out;
}

template <typename Out>
NdArray<Out> read_float_as(const std::string& path) {
  const std::string bytes = read_all(path);
  const NpyHeader header = parse_header(path, bytes);
  NdArray<Out> out(header.shape);
  const char* data = bytes.data() + header.data_offset;
  if (header.dtype == NpyDtype::kFloat32) {
    for (int64_t i = 0; i < out.size(); ++i) {
      float v;
      std::memcpy(&v, data + 4 * i, 4);
      out.data[static_cast<size_t>(i)] = static_cast<Out>(v);
    }
  } else if (header.dtype == NpyDtype::kFloat64) {
    for (int64_t i = 0; i < out.size(); ++i) {
      double v;
      std::memcpy(&v, data + 8 * i, 8);
      out.data[static_cast<size_t>(i)] = static_cast<Out>(v);
    }
  } else {
    bad(path, "descr", "float32 or float64", dtype_name(header.dtype));
  }
  return out;
}

}  // namespace

const char* npy_descr(NpyDtype dtype) {
  switch (dtype) {
    case NpyDtype::kFloat32:
      return "<f4";
    case NpyDtype::kFloat64:
      return "<f8";
    case NpyDtype::kUint8:
      return "|u1";
  }
  return "?";
}

NpyHeader read_npy_header(const std::string& path) {
  return parse_header(path, read_all(path));
}

NdArray<float> read_npy_float(const std::string& path) {
  return read_float_as<float>(path);
}
NdArray<double> read_npy_double(const std::string& path) {
  return read_float_as<double>(path);
}

NdArray<uint8_t> read_npy_uint8(const std::string& path) {
  const std::string bytes = read_all(path);
  const NpyHeader header = parse_header(path, bytes);
  if (header.dtype != NpyDtype::kUint8)
    bad(path, "descr", "uint8 ('|u1')", dtype_name(header.dtype));
  NdArray<uint8_t> out(header.shape);
  // An empty array's data() may be null, which memcpy must not get even for 0 bytes.
  if (!out.data.empty()) {
    std::memcpy(out.data.data(), bytes.data() + header.data_offset, out.data.size());
  }
  return out;
}

void write_npy(const std::string& path, const NdArray<float>& array) {
  write_npy_impl(path, array, NpyDtype::kFloat32);
}
void write_npy(const std::string& path, const NdArray<double>& array) {
  write_npy_impl(path, array, NpyDtype::kFloat64);
}
void write_npy(const std::string& path, const NdArray<uint8_t>& array) {
  write_npy_impl(path, array, NpyDtype::kUint8);
}

}  // namespace craft
