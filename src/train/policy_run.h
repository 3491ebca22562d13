#pragma once
// `craft train` for policy configs ({"kind": "policy"}): the run-folder conventions of the
// estimator (train/run_folder.h): config.json, run.json, split.json, stats.json,
// metrics.jsonl, atomic last.pt / best.pt with resume. Torch-free header for the CLI.

#include <cstdint>
#include <string>

#include "core/config.h"

namespace craft::policy {

struct PolicyTrainOptions {
  std::string data_dir;  ///< "" = data.dir of the config (or the run's, on resume)
  std::string out_dir;
  bool resume = false;
  bool progress = true;
  int cli_threads = 0;       ///< the CLI's --threads (0 = compute.threads applies when > 0)
  int64_t stop_at_step = 0;  ///< stop after this step (last.pt saved); 0 = to the end
};

/// Trains the policy a loaded config describes (overrides applied; `source` names it), from
/// the weights its "init" names (policy/policy_config.h PolicyInitConfig) or fresh ones. On
/// resume the run's config.json is the base; only train.steps, train.epochs,
/// train.log_every and compute.* may change. The normalisation statistics (over every
/// episode, as ACT) go into stats.json and into every checkpoint. Returns run.json's content.
Json train_policy_run(const Json& config, const std::string& source,
                      const PolicyTrainOptions& options);

}  // namespace craft::policy
