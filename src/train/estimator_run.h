#pragma once
// `craft train` / `craft eval` / `craft info --config` for estimator configs. Torch-free
// header: the CLI and the sweep call these without compiling torch.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "domain/episode.h"
#include "estimator/online_filter.h"
#include "models/parameter_report.h"
#include "train/classification.h"
#include "train/run_folder.h"

namespace craft::train {

using craft::to_json;  // the field-table to_json beside this namespace's own

/// An estimator training run: run.json.
struct EstimatorRunResult {
  RunRecord run;
  uint64_t data_seed = 0;  ///< data.seed: the split and the window draw
  std::array<int64_t, kNumAffordances> train_label_counts{};
  std::array<int64_t, kNumAffordances> val_label_counts{};
};
Json to_json(const EstimatorRunResult& result);

/// Trains an estimator from a loaded config (overrides already applied; `source` names it).
/// On --resume the run's config.json is the base and `config` may only change train.steps,
/// train.epochs, train.log_every or compute.* (Error listing other differences); pass null to
/// take config.json as is. Writes config.json, run.json, split.json, metrics.jsonl, last.pt and
/// best.pt into out_dir; returns what run.json records.
EstimatorRunResult train_estimator_run(const Json& config, const std::string& source,
                                       const TrainRunOptions& options);

struct EstimatorEvalOptions {
  std::string run_dir;
  std::string data_dir;  ///< "" = the data folder the run trained on (run.json)
  /// Score every episode of this folder (a test set of the same skin and robot) instead of the
  /// run's held-out episodes; "" = those.
  std::string test_dir;
  bool online = true;  ///< also run the EMA + duration filter over every held-out step
  bool progress = true;
};

/// An estimator's scores on its held-out episodes: eval.json.
struct EstimatorEvaluation {
  std::string model;
  int64_t num_params = 0;
  int64_t checkpoint_step = 0;  ///< of best.pt
  std::string data_dir;
  bool test_set = false;  ///< every episode of data_dir (EstimatorEvalOptions::test_dir)
  int64_t num_episodes = 0;
  double val_stride_s = 0.0;  ///< between the held-out windows
  ConfusionMatrix matrix;     ///< over every held-out window
  std::optional<estimator::OnlineMetrics>
      online;  ///< the filtered z over every step, when asked for
};
Json to_json(const EstimatorEvaluation& evaluation);
/// "cwt_cnn (41299 params), held-out episodes": the confusion matrix's title.
std::string evaluation_title(const EstimatorEvaluation& evaluation);

/// Evaluates best.pt on the run's held-out episodes (split.json), or on every episode of
/// options.test_dir: writes eval.json, online_steps.jsonl (with options.online) and
/// confusion.png into the run folder.
EstimatorEvaluation evaluate_estimator_run(const EstimatorEvalOptions& options);

/// What a trained estimator confirms at every control step of some episodes, the z a policy
/// sees in the closed loop: best.pt over each step's input, then a fresh EMA + duration filter
/// from the first complete step (no-contact before it), as the online evaluation and the
/// runtime do.
struct EstimatedAffordance {
  std::vector<std::vector<uint8_t>> states;  ///< per episode, [T] filtered state
  Json filter;                               ///< the filter settings used
  int64_t checkpoint_step = 0;
  double label_agreement = 0.0;  ///< fraction of all steps whose state equals the label
};

/// `filter_overrides` ({"ema_alpha", "duration_ms"}, {} = the run's own) replaces the run's
/// online settings, so that training can use the filter a bundle will be exported with. Error when
/// the run is not a trained estimator or an episode's tactile rate gives another input shape than
/// the run trained on.
EstimatedAffordance estimate_affordance_states(const std::string& run_dir,
                                               const std::vector<std::string>& episode_paths,
                                               const Json& filter_overrides, bool progress = true);

/// An estimator config's network: its parameter counts and the input they were counted for.
struct EstimatorParameterReport {
  models::ParameterReport parameters;
  std::string model;                 ///< "cwt_cnn" or "seq_mlp"
  std::vector<int64_t> input_shape;  ///< one window, [C, H, W] or [C, T]
  /// signals.tactile_rate_hz, else 1000 Hz: the rate that sizes the seq_mlp input.
  double assumed_tactile_rate_hz = 0.0;
};
/// {"num_params", "modules": {...}, "model", "input_shape", "assumed_tactile_rate_hz"}.
Json to_json(const EstimatorParameterReport& report);

/// The network an estimator config describes, counted.
EstimatorParameterReport estimator_parameter_report(const Json& config,
                                                    const std::string& source = "");

}  // namespace craft::train
