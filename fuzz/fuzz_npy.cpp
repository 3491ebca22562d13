// The .npy reader (core/npy.h) on arbitrary bytes: every dtype's reader, so each path past the
// header parser is reached whatever descr the input declares.

#include "core/error.h"
#include "core/npy.h"
#include "fuzz_util.h"

namespace craft::fuzz {

int fuzz_npy(const uint8_t* data, size_t size) {
  const std::string path = write_scratch_file("input.npy", data, size);
  try {
    read_npy_header(path);
  } catch (const Error&) {
    return 0;  // the readers below would refuse it with the same message
  }
  try {
    read_npy_float(path);
  } catch (const Error&) {
  }
  try {
    read_npy_double(path);
  } catch (const Error&) {
  }
  try {
    read_npy_uint8(path);
  } catch (const Error&) {
  }
  return 0;
}

}  // namespace craft::fuzz

CRAFT_FUZZ_ENTRY(craft::fuzz::fuzz_npy)
