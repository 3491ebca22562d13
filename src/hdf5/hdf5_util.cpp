#include "hdf5/hdf5_util.h"

#include <algorithm>
#include <cstring>

#include "core/error.h"
#include "core/text.h"

namespace craft::hdf5 {

Handle& Handle::operator=(Handle&& other) noexcept {
  if (this != &other) {
    reset();
    id_ = other.id_;
    closer_ = other.closer_;
    other.id_ = -1;
  }
  return *this;
}

void Handle::reset() {
  if (id_ >= 0 && closer_) closer_(id_);
  id_ = -1;
}

void silence_errors() {
  // A thread-safe HDF5 keeps one error stack per thread, each printing until it is silenced.
  thread_local bool silenced = false;
  if (!silenced) H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  silenced = true;
}

namespace {

herr_t collect_message(unsigned, const H5E_error2_t* error, void* data) {
  auto* messages = static_cast<std::vector<std::string>*>(data);
  if (error->desc && error->desc[0]) messages->emplace_back(error->desc);
  return 0;
}

}  // namespace

std::string error_stack_message() {
  std::vector<std::string> messages;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, collect_message, &messages);
  H5Eclear2(H5E_DEFAULT);
  // The innermost frames say what went wrong ("truncated file: eof = ..."); the outer ones
  // only repeat "unable to open file".
  if (messages.size() > 2) messages.resize(2);
  return join(messages, "; ");
}

bool link_exists(hid_t file, const std::string& path) {
  std::string prefix;
  for (const auto& part : split(path, '/')) {
    if (part.empty()) continue;
    prefix += "/" + part;
    if (H5Lexists(file, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
  }
  return true;
}

std::string describe_type(hid_t type) {
  const H5T_class_t cls = H5Tget_class(type);
  const size_t size = H5Tget_size(type);
  switch (cls) {
    case H5T_FLOAT:
      return "float" + std::to_string(size * 8);
    case H5T_INTEGER:
      return (H5Tget_sign(type) == H5T_SGN_NONE ? "uint" : "int") + std::to_string(size * 8);
    case H5T_STRING:
      return "string";
    case H5T_ENUM:
      return "enum (bool)";
    case H5T_COMPOUND:
      return "compound";
    case H5T_ARRAY:
      return "array";
    case H5T_VLEN:
      return "variable-length";
    default:
      return "unsupported type";
  }
}

DatasetInfo dataset_info(hid_t file, const std::string& path) {
  DatasetInfo info;
  if (!link_exists(file, path)) return info;
  Handle obj(H5Oopen(file, path.c_str(), H5P_DEFAULT), H5Oclose);
  if (!obj.valid()) return info;
  if (H5Iget_type(obj.get()) != H5I_DATASET) {
    info.exists = true;
    info.type_name = "a group, not a dataset";
    return info;
  }
  Handle dset(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose);
  if (!dset.valid()) return info;
  info.exists = true;
  Handle type(H5Dget_type(dset.get()), H5Tclose);
  info.type_class = H5Tget_class(type.get());
  info.type_size = H5Tget_size(type.get());
  info.is_signed = info.type_class == H5T_INTEGER && H5Tget_sign(type.get()) != H5T_SGN_NONE;
  info.type_name = describe_type(type.get());
  Handle space(H5Dget_space(dset.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank > 0) {
    std::vector<hsize_t> dims(static_cast<size_t>(rank));
    H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
    for (hsize_t d : dims) info.shape.push_back(static_cast<int64_t>(d));
  }
  return info;
}

AttributeValue read_attribute(hid_t object, const char* name) {
  AttributeValue value;
  if (H5Aexists(object, name) <= 0) return value;
  value.exists = true;
  Handle attr(H5Aopen(object, name, H5P_DEFAULT), H5Aclose);
  if (!attr.valid()) {
    value.error = "unreadable attribute: " + error_stack_message();
    return value;
  }
  Handle type(H5Aget_type(attr.get()), H5Tclose);
  Handle space(H5Aget_space(attr.get()), H5Sclose);
  value.type_name = describe_type(type.get());
  const hssize_t count = H5Sget_simple_extent_npoints(space.get());
  value.scalar = count == 1;
  if (count != 1) return value;
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls == H5T_STRING) {
    value.is_string = true;
    if (H5Tis_variable_str(type.get()) > 0) {
      Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
      H5Tset_size(mem.get(), H5T_VARIABLE);
      H5Tset_cset(mem.get(), H5Tget_cset(type.get()));
      char* text = nullptr;
      if (H5Aread(attr.get(), mem.get(), &text) < 0) {
        value.error = "unreadable string: " + error_stack_message();
        return value;
      }
      value.text = text ? text : "";
      H5free_memory(text);
    } else {
      std::string buffer(H5Tget_size(type.get()), '\0');
      if (H5Aread(attr.get(), type.get(), buffer.data()) < 0) {
        value.error = "unreadable string: " + error_stack_message();
        return value;
      }
      value.text = buffer.c_str();
    }
    return value;
  }
  if (cls == H5T_ENUM) {
    // h5py stores numpy bools as an int8 enum. HDF5 converts enums only to enums, so read the
    // raw bytes in the file's own type and interpret them through the base integer type.
    Handle base(H5Tget_super(type.get()), H5Tclose);
    const size_t size = H5Tget_size(type.get());
    unsigned char raw[8] = {};
    if (size > sizeof raw || H5Aread(attr.get(), type.get(), raw) < 0) {
      value.error = "unreadable enum: " + error_stack_message();
      return value;
    }
    int64_t v = 0;
    std::memcpy(&v, raw, size);
    const bool is_signed = H5Tget_sign(base.get()) != H5T_SGN_NONE;
    if (is_signed && size < sizeof v && (raw[size - 1] & 0x80)) v -= int64_t{1} << (8 * size);
    value.is_number = true;
    value.is_bool = true;
    value.number = static_cast<double>(v);
    return value;
  }
  if (cls == H5T_INTEGER || cls == H5T_FLOAT) {
    if (H5Aread(attr.get(), H5T_NATIVE_DOUBLE, &value.number) < 0) {
      value.error = "unreadable number: " + error_stack_message();
      return value;
    }
    value.is_number = true;
    value.is_bool = cls == H5T_INTEGER && (value.number == 0.0 || value.number == 1.0);
  }
  return value;
}

std::string read_dataset(hid_t file, const std::string& path, hid_t mem_type, void* out) {
  Handle dset(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose);
  if (!dset.valid()) return "cannot open: " + error_stack_message();
  if (H5Dread(dset.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0) {
    return "cannot read data (file truncated or corrupt?): " + error_stack_message();
  }
  return "";
}

std::string read_strings(hid_t file, const std::string& path, std::vector<std::string>& out) {
  out.clear();
  Handle dset(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose);
  if (!dset.valid()) return "cannot open: " + error_stack_message();
  Handle type(H5Dget_type(dset.get()), H5Tclose);
  Handle space(H5Dget_space(dset.get()), H5Sclose);
  const hssize_t count = H5Sget_simple_extent_npoints(space.get());
  if (count < 0) return "cannot read its size: " + error_stack_message();
  const auto n = static_cast<size_t>(count);
  if (H5Tis_variable_str(type.get()) > 0) {
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    H5Tset_cset(mem.get(), H5Tget_cset(type.get()));
    std::vector<char*> texts(n, nullptr);
    if (n && H5Dread(dset.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, texts.data()) < 0) {
      return "cannot read strings: " + error_stack_message();
    }
    for (char* text : texts) {
      out.emplace_back(text ? text : "");
      H5free_memory(text);
    }
    return "";
  }
  const size_t width = H5Tget_size(type.get());
  std::string buffer(n * width, '\0');
  if (n && H5Dread(dset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()) < 0) {
    return "cannot read strings: " + error_stack_message();
  }
  for (size_t i = 0; i < n; ++i) {
    const char* text = buffer.data() + i * width;
    out.emplace_back(text, strnlen(text, width));  // numpy pads with NULs, or fills the width
  }
  return "";
}

std::string read_frames(hid_t file, const std::string& path, int64_t first, int64_t count,
                        void* out) {
  Handle dset(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose);
  if (!dset.valid()) return "cannot open: " + error_stack_message();
  Handle space(H5Dget_space(dset.get()), H5Sclose);
  hsize_t dims[4];
  if (H5Sget_simple_extent_ndims(space.get()) != 4) return "expected rank 4";
  H5Sget_simple_extent_dims(space.get(), dims, nullptr);
  const hsize_t start[4] = {static_cast<hsize_t>(first), 0, 0, 0};
  const hsize_t size[4] = {static_cast<hsize_t>(count), dims[1], dims[2], dims[3]};
  if (H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start, nullptr, size, nullptr) < 0) {
    return "bad frame range: " + error_stack_message();
  }
  Handle mem(H5Screate_simple(4, size, nullptr), H5Sclose);
  if (H5Dread(dset.get(), H5T_NATIVE_UINT8, mem.get(), space.get(), H5P_DEFAULT, out) < 0) {
    return "cannot read frames (file truncated or corrupt?): " + error_stack_message();
  }
  return "";
}

namespace {

[[noreturn]] void write_failed(const std::string& where, const std::string& object) {
  throw Error(where + ": cannot write " + object + ": " + error_stack_message());
}

void write_scalar_attribute(hid_t object, const char* name, hid_t file_type, hid_t mem_type,
                            const void* value, const std::string& where) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  if (H5Aexists(object, name) > 0) H5Adelete(object, name);
  Handle attr(H5Acreate2(object, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attr.valid() || H5Awrite(attr.get(), mem_type, value) < 0) {
    write_failed(where, std::string("attribute ") + name);
  }
}

}  // namespace

Handle create_group(hid_t parent, const std::string& name, const std::string& where) {
  Handle group(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (!group.valid()) write_failed(where, "group " + name);
  return group;
}

void write_dataset(hid_t parent, const std::string& name, hid_t mem_type, hid_t file_type,
                   const std::vector<int64_t>& shape, const void* data, const std::string& where,
                   int gzip_level, bool chunk_by_first_dim) {
  std::vector<hsize_t> dims(shape.begin(), shape.end());
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  Handle plist(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  bool any_zero = false;
  for (hsize_t d : dims) any_zero = any_zero || d == 0;
  if (chunk_by_first_dim && !dims.empty() && !any_zero) {
    std::vector<hsize_t> chunk = dims;
    chunk[0] = 1;
    H5Pset_chunk(plist.get(), static_cast<int>(chunk.size()), chunk.data());
    if (gzip_level > 0) H5Pset_deflate(plist.get(), static_cast<unsigned>(gzip_level));
  }
  Handle dset(H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT, plist.get(),
                         H5P_DEFAULT),
              H5Dclose);
  if (!dset.valid()) write_failed(where, "dataset " + name);
  if (!any_zero && H5Dwrite(dset.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
    write_failed(where, "dataset " + name);
  }
}

void write_attribute_double(hid_t object, const char* name, double value,
                            const std::string& where) {
  write_scalar_attribute(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value, where);
}

void write_attribute_int(hid_t object, const char* name, int64_t value, const std::string& where) {
  write_scalar_attribute(object, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &value, where);
}

void write_attribute_bool(hid_t object, const char* name, bool value, const std::string& where) {
  Handle type(H5Tenum_create(H5T_NATIVE_INT8), H5Tclose);
  const int8_t false_value = 0;
  const int8_t true_value = 1;
  H5Tenum_insert(type.get(), "FALSE", &false_value);
  H5Tenum_insert(type.get(), "TRUE", &true_value);
  const int8_t v = value ? 1 : 0;
  write_scalar_attribute(object, name, type.get(), type.get(), &v, where);
}

void write_strings(hid_t parent, const std::string& name, const std::vector<std::string>& values,
                   const std::string& where) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  std::vector<const char*> texts;
  for (const std::string& v : values) texts.push_back(v.c_str());
  write_dataset(parent, name, type.get(), type.get(), {static_cast<int64_t>(texts.size())},
                texts.data(), where);
}

void write_attribute_string(hid_t object, const char* name, const std::string& value,
                            const std::string& where) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  const char* text = value.c_str();
  write_scalar_attribute(object, name, type.get(), type.get(), &text, where);
}

Handle create_swmr_file(const std::string& path, const std::string& where) {
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V110, H5F_LIBVER_V110);  // any 1.10 reader
  Handle file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose);
  if (!file.valid()) throw Error(where + ": cannot create HDF5 file: " + error_stack_message());
  return file;
}

Handle create_appendable(hid_t parent, const std::string& name, hid_t file_type,
                         const std::vector<int64_t>& row_shape, int64_t chunk_rows, int gzip_level,
                         const std::string& where) {
  std::vector<hsize_t> dims{0};
  std::vector<hsize_t> max_dims{H5S_UNLIMITED};
  std::vector<hsize_t> chunk{static_cast<hsize_t>(std::max<int64_t>(chunk_rows, 1))};
  for (int64_t d : row_shape) {
    dims.push_back(static_cast<hsize_t>(d));
    max_dims.push_back(static_cast<hsize_t>(d));
    chunk.push_back(static_cast<hsize_t>(d));
  }
  const int rank = static_cast<int>(dims.size());
  Handle space(H5Screate_simple(rank, dims.data(), max_dims.data()), H5Sclose);
  Handle plist(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  H5Pset_chunk(plist.get(), rank, chunk.data());
  if (gzip_level > 0) H5Pset_deflate(plist.get(), static_cast<unsigned>(gzip_level));
  Handle dset(H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT, plist.get(),
                         H5P_DEFAULT),
              H5Dclose);
  if (!dset.valid()) write_failed(where, "dataset " + name);
  return dset;
}

void append_rows(hid_t dataset, hid_t mem_type, int64_t first, int64_t rows,
                 const std::vector<int64_t>& row_shape, const void* data,
                 const std::string& where) {
  if (rows <= 0) return;
  std::vector<hsize_t> end{static_cast<hsize_t>(first + rows)};
  std::vector<hsize_t> start{static_cast<hsize_t>(first)};
  std::vector<hsize_t> count{static_cast<hsize_t>(rows)};
  for (int64_t d : row_shape) {
    end.push_back(static_cast<hsize_t>(d));
    start.push_back(0);
    count.push_back(static_cast<hsize_t>(d));
  }
  if (H5Dset_extent(dataset, end.data()) < 0) write_failed(where, "rows (growing the dataset)");
  Handle space(H5Dget_space(dataset), H5Sclose);
  const int rank = static_cast<int>(count.size());
  Handle mem(H5Screate_simple(rank, count.data(), nullptr), H5Sclose);
  if (H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(),
                          nullptr) < 0 ||
      H5Dwrite(dataset, mem_type, mem.get(), space.get(), H5P_DEFAULT, data) < 0) {
    write_failed(where, "rows");
  }
}

}  // namespace craft::hdf5
