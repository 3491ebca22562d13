#pragma once
// `craft sweep`: estimator variants x seeds on one shared split (data.seed is fixed, only
// train.seed varies), each run trained and evaluated in <out>/runs/<variant>-seed<s>/, then
// summarised side by side (summary.json, summary.md). --shard i/n runs every n-th run so that
// a job array can split the work; --merge (or the end of any shard) joins the results.
//
// Sweep config: {"variants": [{"name", "config": path relative to the sweep file,
// "set": ["a.b=v", ...]}], "seeds": [0, 1, 2], "set": [applied to every variant]}.

#include <cstdint>
#include <string>
#include <vector>

#include "core/config.h"
#include "train/run_folder.h"

namespace craft::train {

using craft::to_json;  // the field-table to_json beside this namespace's own

struct SweepVariant {
  std::string name;
  std::string config;  ///< relative to the sweep file as read; load_sweep_config resolves it
  std::vector<std::string> set;
  template <class V>
  void fields(V& v) {
    v("name", name);
    v("config", config);
    v("set", set);
  }
};

struct SweepConfig {
  std::vector<SweepVariant> variants;
  std::vector<int64_t> seeds = {0, 1, 2};
  std::vector<std::string> set;
  template <class V>
  void fields(V& v) {
    v("variants", variants);
    v("seeds", seeds);
    v("set", set);
  }
  void validate(const std::string& source = "") const;
};
/// Parses and validates a sweep file; variant config paths become relative to the working
/// folder (or stay absolute).
SweepConfig load_sweep_config(const std::string& path);

struct SweepRun {
  std::string id;  ///< "<variant>-seed<s>"
  size_t variant = 0;
  int64_t seed = 0;
};
/// Every run in a fixed order; shard i of n takes runs whose index % n == i.
std::vector<SweepRun> sweep_runs(const SweepConfig& config);

struct SweepOptions {
  /// data_dir, out_dir (the sweep folder), progress and cli_threads; each run trains in its own
  /// folder below out_dir and resumes when that folder holds a last.pt.
  TrainRunOptions run;
  int shard_index = 0;
  int shard_count = 1;
  bool merge_only = false;
  std::vector<std::string> overrides;  ///< after the sweep's own
};

/// Parses "i/n" (0 <= i < n); UsageError otherwise.
std::pair<int, int> parse_shard(const std::string& text);

/// A score over the seeds that finished: mean, sample standard deviation, and each value.
struct SeedStats {
  double mean = 0.0;
  double std = 0.0;
  std::vector<double> values;
};

/// One variant's runs side by side.
struct SweepVariantSummary {
  std::string name;
  std::string config;
  std::vector<int64_t> seeds;  ///< those with a finished run
  int64_t num_params = 0;
  SeedStats accuracy, failure_recall, failure_precision;
  SeedStats train_time_s;  ///< dataset and training time
  SeedStats online_median_latency_ms, online_false_alarms_per_min, online_detection_rate;
  std::vector<std::vector<int64_t>> confusion_sum;  ///< [truth][prediction], over the seeds
};

/// summary.json (and summary.md).
struct SweepSummary {
  std::vector<SweepVariantSummary> variants;
  std::vector<std::string> missing;  ///< run ids without eval.json yet
  bool same_split = true;            ///< every finished run held out the same episodes
};
Json to_json(const SweepSummary& summary);

/// Runs this shard's runs that have no eval.json yet (resuming interrupted ones), then
/// writes summary.json and summary.md from every finished run.
SweepSummary run_sweep(const SweepConfig& config, const SweepOptions& options);

/// Reads every finished run of the sweep and writes summary.json / summary.md.
SweepSummary merge_sweep(const SweepConfig& config, const std::string& out_dir);

}  // namespace craft::train
