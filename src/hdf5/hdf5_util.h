#pragma once
// Thin RAII and checked helpers over the HDF5 C API, for the episode files that datasets/ reads
// and writes and recorder/ appends to while a robot runs. HDF5's own error printing is silenced
// once per process; every return code is checked and turned into a message that names the object.

#include <hdf5.h>

#include <string>
#include <vector>

namespace craft::hdf5 {

/// Owns an hid_t and closes it with the matching H5?close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  ~Handle() { reset(); }
  Handle(Handle&& other) noexcept : id_(other.id_), closer_(other.closer_) { other.id_ = -1; }
  Handle& operator=(Handle&& other) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset();

 private:
  hid_t id_ = -1;
  Closer closer_ = nullptr;
};

/// Turns off HDF5's automatic error-stack printing for the calling thread (idempotent).
void silence_errors();

/// The innermost messages of the current HDF5 error stack, joined; "" when empty.
std::string error_stack_message();

/// Whether `path` ("/observations/qpos") names an existing link, walking each component.
bool link_exists(hid_t file, const std::string& path);

/// What a dataset or attribute holds, in words: "float32", "uint8", "int64", "string",
/// "compound", ...
std::string describe_type(hid_t type);

struct DatasetInfo {
  bool exists = false;
  H5T_class_t type_class = H5T_NO_CLASS;
  size_t type_size = 0;
  bool is_signed = false;
  std::string type_name;
  std::vector<int64_t> shape;
};

DatasetInfo dataset_info(hid_t file, const std::string& path);

/// A scalar attribute of the root group, read as a number or string.
struct AttributeValue {
  bool exists = false;
  bool is_number = false;
  bool is_string = false;
  bool is_bool = false;  ///< h5py's numpy-bool enum, or an integer 0/1
  double number = 0.0;
  std::string text;
  std::string type_name;
  bool scalar = true;
  std::string error;  ///< set when the attribute exists but could not be read
};

AttributeValue read_attribute(hid_t object, const char* name);

/// Reads a whole dataset converted to `mem_type` into `out` (which must be sized already).
/// Returns "" on success, or the HDF5 error message.
std::string read_dataset(hid_t file, const std::string& path, hid_t mem_type, void* out);

/// Reads a rank-1 string dataset, variable-length (h5py's str) or fixed-length (numpy's "S"),
/// into `out`. Returns "" on success, or what is wrong.
std::string read_strings(hid_t file, const std::string& path, std::vector<std::string>& out);

/// Reads frames [first, first + count) of a rank-4 uint8 image dataset.
std::string read_frames(hid_t file, const std::string& path, int64_t first, int64_t count,
                        void* out);

// Writing. Each throws craft::Error naming `where` (the file) and the object on failure.
Handle create_group(hid_t parent, const std::string& name, const std::string& where);
void write_dataset(hid_t parent, const std::string& name, hid_t mem_type, hid_t file_type,
                   const std::vector<int64_t>& shape, const void* data, const std::string& where,
                   int gzip_level = 0, bool chunk_by_first_dim = false);
void write_attribute_double(hid_t object, const char* name, double value, const std::string& where);
void write_attribute_int(hid_t object, const char* name, int64_t value, const std::string& where);
/// As h5py writes a numpy bool: an int8 enum {FALSE, TRUE}.
void write_attribute_bool(hid_t object, const char* name, bool value, const std::string& where);
/// A rank-1 dataset of variable-length UTF-8 strings, as h5py writes a list of str.
void write_strings(hid_t parent, const std::string& name, const std::vector<std::string>& values,
                   const std::string& where);
/// Variable-length UTF-8, as h5py writes a Python str.
void write_attribute_string(hid_t object, const char* name, const std::string& value,
                            const std::string& where);

// Appending, for a file written while it is recorded: single-writer / multiple-reader (SWMR)
// mode keeps the file readable at every moment, so a killed writer leaves every row it flushed.

/// A new file in the latest format (SWMR needs it). Error naming `where` when it cannot be made.
Handle create_swmr_file(const std::string& path, const std::string& where);
/// A chunked dataset of shape [0, row_shape...] that grows along its first dimension, `chunk_rows`
/// rows per chunk, deflated at `gzip_level` (0: raw).
Handle create_appendable(hid_t parent, const std::string& name, hid_t file_type,
                         const std::vector<int64_t>& row_shape, int64_t chunk_rows, int gzip_level,
                         const std::string& where);
/// Writes `rows` rows of `data` (each of row_shape) at row `first`, growing the dataset to
/// first + rows.
void append_rows(hid_t dataset, hid_t mem_type, int64_t first, int64_t rows,
                 const std::vector<int64_t>& row_shape, const void* data, const std::string& where);

}  // namespace craft::hdf5
