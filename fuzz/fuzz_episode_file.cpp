// The episode reader on arbitrary bytes as the HDF5 file itself. This reaches HDF5's own file
// parser, which is not hardened against malformed files: Debian's libhdf5 (1.10) crashes on
// some, inside the library (fuzz/known_hdf5_crashes/). So this harness is for sessions by hand;
// CI fuzzes the reader through fuzz_episode, which writes well-formed files of fuzzed content.

#include "fuzz_util.h"

namespace craft::fuzz {

int fuzz_episode_file(const uint8_t* data, size_t size) {
  read_episode_every_way(write_scratch_file("episode.hdf5", data, size));
  return 0;
}

}  // namespace craft::fuzz

CRAFT_FUZZ_ENTRY(craft::fuzz::fuzz_episode_file)
