#include "train/split.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <set>

#include "core/fs.h"
#include "core/text.h"
#include "distributed/group.h"
#include "train/run_folder.h"

namespace craft::train {

namespace {

// std::shuffle's result depends on the standard library; this Fisher-Yates does not.
void seeded_shuffle(std::vector<std::string>& items, std::mt19937_64& rng) {
  for (size_t i = items.size(); i > 1; --i) {
    const size_t j = static_cast<size_t>(rng() % i);
    std::swap(items[i - 1], items[j]);
  }
}

/// Episodes that are all alone in their strata, none held out: the first goes to validation, so
/// that training can validate.
void hold_out_one_when_none(EpisodeSplit& split) {
  if (!split.val.empty() || split.train.size() < 2 || !(split.val_fraction > 0.0)) return;
  split.val.push_back(split.train.front());
  split.train.erase(split.train.begin());
  split.note =
      "split: every episode is alone in its torque condition; holding out " + split.val.front();
}

}  // namespace

EpisodeSplit split_episodes(const std::vector<std::string>& names,
                            const std::vector<std::string>& strata, double val_fraction,
                            uint64_t seed) {
  CRAFT_DEMAND(names.size() == strata.size(), "one stratum per episode");
  if (!(val_fraction >= 0.0 && val_fraction < 1.0)) {
    throw Error("data.val_fraction: expected a value in [0, 1), found " +
                std::to_string(val_fraction));
  }
  std::map<std::string, std::vector<std::string>> groups;
  for (size_t i = 0; i < names.size(); ++i) groups[strata[i]].push_back(names[i]);
  EpisodeSplit split;
  split.seed = seed;
  split.val_fraction = val_fraction;
  std::mt19937_64 rng(seed);
  std::vector<std::string> raised;  // strata whose share rounded to no validation episode
  for (auto& [stratum, members] : groups) {
    std::sort(members.begin(), members.end());
    seeded_shuffle(members, rng);
    const int64_t n = static_cast<int64_t>(members.size());
    int64_t n_val = static_cast<int64_t>(std::llround(static_cast<double>(n) * val_fraction));
    if (n_val == 0 && n >= 2 && val_fraction > 0.0) {  // validate on every condition there is
      n_val = 1;
      raised.push_back(stratum.empty() ? "the one condition" : stratum);
    }
    if (n >= 2) n_val = std::min(n_val, n - 1);
    if (n == 1) n_val = 0;
    for (int64_t i = 0; i < n; ++i) {
      (i < n_val ? split.val : split.train).push_back(members[static_cast<size_t>(i)]);
    }
  }
  if (!raised.empty()) {
    split.note = "split: data.val_fraction " + number_text(val_fraction) +
                 " rounds to no validation episode of " + join(raised) +
                 "; holding out one episode of each";
  }
  hold_out_one_when_none(split);
  std::sort(split.train.begin(), split.train.end());
  std::sort(split.val.begin(), split.val.end());
  split.validate();
  return split;
}

void EpisodeSplit::validate(const std::string& source) const {
  std::set<std::string> seen;
  for (const auto* side : {&train, &val}) {
    for (const auto& name : *side) {
      if (!seen.insert(name).second) {
        throw Error(source + ": episode '" + name +
                    "' appears twice (expected each episode on one side of the split only)");
      }
    }
  }
}

void write_split(const std::string& path, const EpisodeSplit& split) {
  write_json_atomic(path, to_json(split));
}

EpisodeSplit read_split(const std::string& path) {
  return parse_fields<EpisodeSplit>(JsonFields(load_json_file(path), "", path));
}

EpisodeSplit run_episode_split(const std::string& run_dir, bool resume,
                               const std::vector<std::string>& names,
                               const std::vector<std::string>& strata, double val_fraction,
                               uint64_t seed, const std::string& data_dir,
                               distributed::DistributedGroup* group) {
  const std::string path = run_file(run_dir, kRunSplitFile);
  EpisodeSplit split;
  const bool first = group == nullptr || group->rank() == 0;
  if (first && resume && path_exists(path)) {
    split = read_split(path);
  } else if (first) {
    split = split_episodes(names, strata, val_fraction, seed);
    write_split(path, split);
  }
  if (group != nullptr) {
    const std::string sent = group->broadcast_bytes(to_json(split).dump(), "split");
    if (!first)
      split = parse_fields<EpisodeSplit>(JsonFields(Json::parse(sent), "", "rank 0's split"));
  }
  if (split.train.empty() || split.val.empty()) {
    throw Error(data_dir + ": expected episodes on both sides of the split (" +
                std::to_string(names.size()) + " episodes, data.val_fraction " +
                number_text(val_fraction) + "), found " + std::to_string(split.train.size()) +
                " train and " + std::to_string(split.val.size()) + " validation: " +
                (names.size() < 2 ? "training needs 2 episodes or more (one to validate on)"
                                  : "set data.val_fraction above 0"));
  }
  if (!split.note.empty() && first) std::fprintf(stderr, "craft: %s\n", split.note.c_str());
  return split;
}

}  // namespace craft::train
