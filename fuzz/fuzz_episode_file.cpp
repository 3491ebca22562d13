// The episode reader and validator (datasets/episode.h, domain/episode.h) on arbitrary bytes as
// an HDF5 file: inspect (which lists problems instead of throwing), then read with and without
// images, then the in-memory checks again on what was read.

#include "core/error.h"
#include "datasets/episode.h"
#include "domain/episode.h"
#include "fuzz_util.h"

namespace craft::fuzz {

int fuzz_episode(const uint8_t* data, size_t size) {
  const std::string path = write_scratch_file("episode.hdf5", data, size);
  try {
    const EpisodeSummary summary = inspect_episode(path);
    to_json(summary);
  } catch (const Error&) {
  }
  for (const bool images : {false, true}) {
    try {
      EpisodeReadOptions options;
      options.images = images;
      const Episode episode = read_episode(path, options);
      validate_episode(episode);
      tactile_step_ends(episode);
    } catch (const Error&) {
    }
  }
  return 0;
}

}  // namespace craft::fuzz

CRAFT_FUZZ_ENTRY(craft::fuzz::fuzz_episode)
