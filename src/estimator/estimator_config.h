#pragma once
// The estimator's run config: {"kind": "estimator", "model", "signals", "data", "train",
// "compute", "online"}. Every object refuses unknown keys; --set a.b=v overrides apply first.

#include <cstdint>
#include <string>
#include <vector>

#include "core/config.h"
#include "estimator/online_filter.h"
#include "signals/tactile.h"

namespace craft {

/// "cwt_cnn" (scalogram stacks) or "seq_mlp" (band-passed series).
struct EstimatorModelConfig {
  std::string type = "cwt_cnn";
  std::vector<int64_t> channels = {32, 64, 128, 128};  ///< cwt_cnn conv stages
  int64_t stem_stride = 2;  ///< cwt_cnn first-conv stride (1 = the pre-2026-12-13 network)
  std::vector<int64_t> hidden = {512, 128};  ///< seq_mlp hidden widths
  double dropout = 0.2;
  bool uses_scalograms() const { return type == "cwt_cnn"; }
  void validate(const std::string& source = "") const;
};
/// Each type accepts only its own keys (cwt_cnn: channels, stem_stride; seq_mlp: hidden).
EstimatorModelConfig estimator_model_config_from_json(JsonFields fields);
Json to_json(const EstimatorModelConfig& config);

struct EstimatorDataConfig {
  double val_fraction = 0.2;  ///< episodes held out, per torque condition
  /// Seeds the split and the choice of training windows (not the training itself), so runs
  /// with different train.seed share one split and one cached dataset.
  uint64_t seed = 0;
  int64_t windows_per_class = 1000;  ///< training windows drawn per label (all when fewer)
  /// Seconds between validation samples of a held-out episode; 0 = every control step.
  double val_stride_s = 0.1;
  /// Folder for cached transformed samples ("" = keep them in memory only). Entries are
  /// keyed by the episodes' names, sizes and times and by the transform and data settings.
  std::string cache_dir;
  int workers = 0;  ///< transform threads; 0 = the compute thread count
  void validate(const std::string& source = "") const;
};
EstimatorDataConfig estimator_data_config_from_json(JsonFields fields);
Json to_json(const EstimatorDataConfig& config);

struct EstimatorConfig {
  std::string description;  ///< free text, kept as read
  EstimatorModelConfig model;
  signals::TactileTransformConfig signals;
  EstimatorDataConfig data;
  TrainerConfig train;
  ComputeConfig compute;
  OnlineFilterConfig online;
};
/// Error when "kind" is not "estimator" or any object has a bad or unknown key.
EstimatorConfig estimator_config_from_json(const Json& config, const std::string& source = "");
Json to_json(const EstimatorConfig& config);

/// The "kind" of a run config ("estimator", "policy"); Error naming `source` when absent.
std::string config_kind(const Json& config, const std::string& source);

}  // namespace craft
