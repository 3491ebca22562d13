#pragma once
// `craft train` for policy configs ({"kind": "policy"}): the run-folder conventions of the
// estimator (train/run_folder.h): config.json, run.json, split.json, stats.json,
// metrics.jsonl, atomic last.pt / best.pt with resume. Torch-free header for the CLI.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "train/run_folder.h"

namespace craft::train {

using craft::to_json;  // the field-table to_json beside this namespace's own

/// The weights a run started from (the config's init), as run.json records them.
struct PolicyInitRecord {
  std::string checkpoint;
  int64_t step = 0;  ///< the checkpoint's step
  bool partial = false;
  /// With partial: the tensor counts and names of models/checkpoint.h PartialLoadReport.
  int64_t loaded = 0;
  std::vector<std::string> grown, fresh, unused;
};
Json to_json(const PolicyInitRecord& init);
PolicyInitRecord policy_init_record_from_json(const Json& json, const std::string& source);

/// Where the run's affordance z came from when an estimator gave it.
struct PolicyAffordanceRecord {
  std::string estimator;  ///< the estimator run folder
  int64_t checkpoint_step = 0;
  Json filter;                         ///< the online filter settings used
  double label_agreement_train = 0.0;  ///< share of steps whose z equals the label
  double label_agreement_val = 0.0;
};

/// A policy training run: run.json.
struct PolicyRunResult {
  RunRecord run;
  double train_cache_mb = 0.0;                       ///< the training episodes' decoded-image cache
  std::optional<PolicyAffordanceRecord> affordance;  ///< none: z from the labels (or no z)
  std::optional<PolicyInitRecord> init;              ///< none: fresh weights
};
Json to_json(const PolicyRunResult& result);

/// Trains the policy a loaded config describes (overrides applied; `source` names it), from
/// the weights its "init" names (policy/policy_config.h PolicyInitConfig) or fresh ones. On
/// resume the run's config.json is the base; only train.steps, train.epochs,
/// train.log_every and compute.* may change. The normalisation statistics (over every
/// episode, as ACT) go into stats.json and into every checkpoint. Returns what run.json records.
PolicyRunResult train_policy_run(const Json& config, const std::string& source,
                                 const TrainRunOptions& options);

}  // namespace craft::train
