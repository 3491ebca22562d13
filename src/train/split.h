#pragma once
// Episode-wise train/validation split, seeded and stratified (by torque condition for the
// estimator), so that no episode contributes samples to both sides.

#include <cstdint>
#include <string>
#include <vector>

#include "core/config.h"

namespace craft {

struct EpisodeSplit {
  uint64_t seed = 0;
  double val_fraction = 0.2;
  std::vector<std::string> train;  ///< episode names (file names relative to the data folder)
  std::vector<std::string> val;
};

/// Splits `names` so that each stratum (same `strata[i]`) sends round(n * val_fraction) of
/// its episodes to validation, keeping at least one in training when the stratum has two or
/// more. Deterministic for a seed: the result does not depend on the order of `names`.
EpisodeSplit split_episodes(const std::vector<std::string>& names,
                            const std::vector<std::string>& strata, double val_fraction,
                            uint64_t seed);

/// Throws Error when an episode is on both sides or listed twice.
void check_split_disjoint(const EpisodeSplit& split, const std::string& source = "split");

Json to_json(const EpisodeSplit& split);
/// Parses split.json content; Error names `source` and the field.
EpisodeSplit split_from_json(const Json& json, const std::string& source);

void write_split(const std::string& path, const EpisodeSplit& split);
EpisodeSplit read_split(const std::string& path);

/// The run's episode split: split.json of a resumed run, else a new split_episodes(names,
/// strata, val_fraction, seed) written there. Error naming `data_dir` when either side is
/// empty.
EpisodeSplit run_episode_split(const std::string& run_dir, bool resume,
                               const std::vector<std::string>& names,
                               const std::vector<std::string>& strata, double val_fraction,
                               uint64_t seed, const std::string& data_dir);

}  // namespace craft
