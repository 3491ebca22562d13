#pragma once
// Episode-wise train/validation split, seeded and stratified (by torque condition for the
// estimator), so that no episode contributes samples to both sides.

#include <cstdint>
#include <string>
#include <vector>

#include "core/config.h"

namespace craft::distributed {
class DistributedGroup;
}  // namespace craft::distributed

namespace craft::train {

struct EpisodeSplit {
  uint64_t seed = 0;
  double val_fraction = 0.2;
  std::vector<std::string> train;  ///< episode names (file names relative to the data folder)
  std::vector<std::string> val;
  /// What the split did beyond val_fraction (not saved): "" or the episode it held out because
  /// the fraction rounded to none.
  std::string note;
  template <class V>
  void fields(V& v) {
    v("seed", seed);
    v("val_fraction", val_fraction);
    v("train", train);
    v("val", val);
  }
  /// Error naming `source` when an episode is on both sides.
  void validate(const std::string& source = "split") const;
};

/// Splits `names` so that each stratum (same `strata[i]`) sends round(n * val_fraction) of
/// its episodes to validation, keeping at least one in training when the stratum has two or
/// more, and at least one of it in validation when val_fraction > 0 (so that validation has
/// every condition; `note` says where the fraction alone gave none). Episodes that are each
/// alone in their strata hold out the first. Deterministic for a seed: the result does not
/// depend on the order of `names`.
EpisodeSplit split_episodes(const std::vector<std::string>& names,
                            const std::vector<std::string>& strata, double val_fraction,
                            uint64_t seed);

void write_split(const std::string& path, const EpisodeSplit& split);
/// Parses and validates split.json; Error names the file and the field.
EpisodeSplit read_split(const std::string& path);

/// The run's episode split: split.json of a resumed run, else a new split_episodes(names,
/// strata, val_fraction, seed) written there. Error naming `data_dir` when either side is
/// empty. In a data-parallel world rank 0 makes it and sends it to the others (`writer`
/// false), so that it is computed once.
EpisodeSplit run_episode_split(const std::string& run_dir, bool resume,
                               const std::vector<std::string>& names,
                               const std::vector<std::string>& strata, double val_fraction,
                               uint64_t seed, const std::string& data_dir,
                               distributed::DistributedGroup* group = nullptr);

}  // namespace craft::train
