// The episode reader and validator (datasets/episode.h, domain/episode.h) on well-formed HDF5
// files of fuzzed content. Each input is a list of edits to a valid episode (a small one with
// tactile data, timestamps, a layout, labels and a camera): delete an object or attribute,
// replace a dataset by one of any type, rank, shape and values, replace the sensor names by
// 0-3 strings of 0-7 bytes, or set an attribute of any type. The edits go through the HDF5 library,
// so its own file parser (which crashes on some malformed files, see fuzz_episode_file.cpp) sees
// only files it wrote; what is fuzzed is what CRAFT makes of their content.

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <string>
#include <vector>

#include "datasets/episode.h"
#include "domain/episode.h"
#include "fuzz_util.h"

namespace craft::fuzz {
namespace {

using namespace episode_paths;

const char* const kObjects[] = {kQpos,
                                kQvel,
                                "/observations/images/global",
                                kTactile,
                                kLayout,
                                kTactileNames,
                                kTimes,
                                kTactileTimes,
                                kAction,
                                kLabels,
                                "/observations/images/other",
                                "/observations/images",
                                "/labels"};
const char* const kAttributes[] = {"craft_format",     "sim",  "control_rate_hz", "tactile_rate_hz",
                                   "torque_condition", "task", "compress"};

/// The valid episode every input edits, written once per process.
const std::string& base_file() {
  static const std::string path = [] {
    Episode ep;
    ep.sim = true;
    ep.tactile_rate_hz = 200.0;
    ep.torque_condition = "insufficient";
    ep.task = "unscrew";
    const int64_t steps = 6, dim = 4, samples = 24;
    ep.qpos = NdArray<float>({steps, dim});
    ep.qvel = NdArray<float>({steps, dim});
    ep.action = NdArray<float>({steps, dim});
    ep.images["global"] = NdArray<uint8_t>({steps, 2, 3, 3});
    ep.tactile = NdArray<float>({samples, kTactileSensors, kMagnetometersPerSensor});
    for (size_t i = 0; i < ep.tactile.data.size(); ++i) {
      ep.tactile.data[i] = 50.0f + std::sin(0.3f * static_cast<float>(i));
    }
    ep.tactile_layout_mm = NdArray<float>({kMagnetometersPerSensor, 2});
    for (int64_t t = 0; t < steps; ++t) ep.t.push_back(0.02 * static_cast<double>(t));
    for (int64_t n = 0; n < samples; ++n) ep.tactile_t.push_back(0.005 * static_cast<double>(n));
    ep.labels = {0, 0, 1, 1, 2, 2};
    const std::string file = scratch_dir() + "/base.hdf5";
    datasets::write_episode(file, ep);
    return file;
  }();
  return path;
}

/// A file type by number: the numeric types a writer might use, and a fixed-length string.
hid_t file_type(uint8_t code) {
  const hid_t types[] = {H5T_IEEE_F32LE, H5T_IEEE_F64LE, H5T_STD_U8LE,  H5T_STD_I8LE,
                         H5T_STD_I32LE,  H5T_STD_I64LE,  H5T_STD_U64BE, H5T_IEEE_F32BE};
  return types[code % 8];
}

void make_parents(hid_t file, const std::string& path) {
  for (size_t slash = path.find('/', 1); slash != std::string::npos;
       slash = path.find('/', slash + 1)) {
    const std::string group = path.substr(0, slash);
    if (H5Lexists(file, group.c_str(), H5P_DEFAULT) <= 0) {
      const hid_t g = H5Gcreate2(file, group.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      if (g >= 0) H5Gclose(g);
    }
  }
}

/// Replaces (or adds) a dataset: type, rank 0..4, dims 0..31 each, then values as doubles
/// (raw bits, so NaN and Inf come up), repeated to fill.
void replace_dataset(hid_t file, ByteReader& in) {
  const std::string path = kObjects[in.u8() % std::size(kObjects)];
  const hid_t type = file_type(in.u8());
  const int rank = in.u8() % 5;
  hsize_t dims[4] = {1, 1, 1, 1};
  hsize_t count = 1;
  // A dimension is any size below 32, or (high bit set) one of the base episode's own sizes,
  // so that shapes such as a per-sensor layout [2, 5, 2] or field vectors [24, 2, 5, 3] come up.
  const hsize_t own[] = {1, 2, 3, 5, 24};
  for (int d = 0; d < rank; ++d) {
    const uint8_t code = in.u8();
    count *= (dims[d] = code & 0x80 ? own[code % std::size(own)] : code % 32);
  }
  if (count > 65536) return;  // large enough for every check; larger only slows the fuzzer
  std::vector<double> values(count);
  const size_t given = std::min<size_t>(in.u8() % 8, count);
  for (size_t i = 0; i < given; ++i) values[i] = in.raw<double>();
  for (size_t i = given; i < count; ++i) values[i] = given ? values[i % given] : 0.5 * (i % 3);
  if (H5Lexists(file, path.c_str(), H5P_DEFAULT) > 0) H5Ldelete(file, path.c_str(), H5P_DEFAULT);
  make_parents(file, path);
  const hid_t space = rank == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(rank, dims, nullptr);
  const hid_t set =
      H5Dcreate2(file, path.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  // HDF5 converts the doubles to the file type (clipping what does not fit).
  if (set >= 0 && count > 0) {
    H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
  }
  if (set >= 0) H5Dclose(set);
  H5Sclose(space);
}

/// Sets a root attribute to a double, an int64, an h5py-style bool enum, a variable- or
/// fixed-length string, or an array of two doubles.
void set_attribute(hid_t file, ByteReader& in) {
  const char* name = kAttributes[in.u8() % std::size(kAttributes)];
  const uint8_t kind = in.u8() % 6;
  if (H5Aexists(file, name) > 0) H5Adelete(file, name);
  const std::string text = in.bytes(in.u8() % 16);
  const double number = in.raw<double>();
  const auto small = static_cast<int64_t>(static_cast<int8_t>(in.u8()));
  const hsize_t two = 2;
  const hid_t space = kind == 5 ? H5Screate_simple(1, &two, nullptr) : H5Screate(H5S_SCALAR);
  hid_t type = -1;
  if (kind == 0 || kind == 5) type = H5Tcopy(H5T_IEEE_F64LE);
  if (kind == 1) type = H5Tcopy(H5T_STD_I64LE);
  if (kind == 2) {
    type = H5Tenum_create(H5T_STD_I8LE);
    const int8_t no = 0, yes = 1;
    H5Tenum_insert(type, "FALSE", &no);
    H5Tenum_insert(type, "TRUE", &yes);
  }
  if (kind == 3 || kind == 4) {
    type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, kind == 3 ? H5T_VARIABLE : std::max<size_t>(text.size(), 1));
  }
  const hid_t attr = H5Acreate2(file, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  if (attr >= 0) {
    const double pair[2] = {number, -number};
    const int8_t flag = static_cast<int8_t>(text.empty() ? 0 : text[0]);
    const char* c_text = text.c_str();
    std::string fixed = text.empty() ? std::string(1, '\0') : text;
    if (kind == 0 || kind == 5) H5Awrite(attr, H5T_NATIVE_DOUBLE, pair);
    if (kind == 1) H5Awrite(attr, H5T_NATIVE_INT64, &small);
    if (kind == 2) H5Awrite(attr, type, &flag);
    if (kind == 3) H5Awrite(attr, type, &c_text);
    if (kind == 4) H5Awrite(attr, type, fixed.data());
    H5Aclose(attr);
  }
  H5Tclose(type);
  H5Sclose(space);
}

/// Replaces /observations/tactile_names by 0..3 names of 0..7 bytes each (empty, repeated or
/// not UTF-8 as the bytes give), as variable- or fixed-length strings.
void replace_names(hid_t file, ByteReader& in) {
  const bool variable = in.u8() % 2 == 0;
  std::vector<std::string> names(in.u8() % 4);
  size_t longest = 1;
  for (auto& name : names) {
    name = in.bytes(in.u8() % 8);
    longest = std::max(longest, name.size());
  }
  if (H5Lexists(file, kTactileNames, H5P_DEFAULT) > 0) H5Ldelete(file, kTactileNames, H5P_DEFAULT);
  const hsize_t count = names.size();
  const hid_t space = H5Screate_simple(1, &count, nullptr);
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, variable ? H5T_VARIABLE : longest);
  const hid_t set =
      H5Dcreate2(file, kTactileNames, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (set >= 0 && count > 0) {
    if (variable) {
      std::vector<const char*> pointers;
      for (const auto& name : names) pointers.push_back(name.c_str());
      H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, pointers.data());
    } else {
      std::string packed;
      for (const auto& name : names) packed += name + std::string(longest - name.size(), '\0');
      H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, packed.data());
    }
  }
  if (set >= 0) H5Dclose(set);
  H5Tclose(type);
  H5Sclose(space);
}

void edit(const std::string& path, ByteReader& in) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // an edit HDF5 refuses is just not made
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  if (file < 0) return;
  for (int op = 0; op < 16 && in.left() > 0; ++op) {
    switch (in.u8() % 5) {
      case 0: {
        const char* object = kObjects[in.u8() % std::size(kObjects)];
        if (H5Lexists(file, object, H5P_DEFAULT) > 0) H5Ldelete(file, object, H5P_DEFAULT);
        break;
      }
      case 1:
        replace_dataset(file, in);
        break;
      case 2:
        set_attribute(file, in);
        break;
      case 3:
        replace_names(file, in);
        break;
      default: {
        const char* name = kAttributes[in.u8() % std::size(kAttributes)];
        if (H5Aexists(file, name) > 0) H5Adelete(file, name);
      }
    }
  }
  H5Fclose(file);
}

}  // namespace

int fuzz_episode(const uint8_t* data, size_t size) {
  const std::string path = scratch_dir() + "/episode.hdf5";
  std::filesystem::copy_file(base_file(), path, std::filesystem::copy_options::overwrite_existing);
  ByteReader in(data, size);
  edit(path, in);
  read_episode_every_way(path);
  return 0;
}

}  // namespace craft::fuzz

CRAFT_FUZZ_ENTRY(craft::fuzz::fuzz_episode)
