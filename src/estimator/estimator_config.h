#pragma once
// The estimator's run config: {"kind": "estimator", "model", "signals", "data", "train" (the
// trainer's, train/train_config.h), "compute", "online"}. Every object refuses unknown keys;
// --set a.b=v overrides apply first.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/config.h"
#include "domain/episode.h"
#include "estimator/online_filter.h"
#include "signals/tactile.h"

namespace craft::estimator {

using craft::to_json;  // the config structs' generic mapping beside this module's own

/// "cwt_cnn" (scalogram stacks) or "seq_mlp" (band-passed series).
enum class EstimatorModelType { kCwtCnn, kSeqMlp };
constexpr std::array<EnumName<EstimatorModelType>, 2> enum_names(EstimatorModelType) {
  return {{{EstimatorModelType::kCwtCnn, "cwt_cnn"}, {EstimatorModelType::kSeqMlp, "seq_mlp"}}};
}

struct EstimatorModelConfig {
  EstimatorModelType type = EstimatorModelType::kCwtCnn;
  std::vector<int64_t> channels = {32, 64, 128, 128};  ///< cwt_cnn conv stages
  int64_t stem_stride = 2;  ///< cwt_cnn first-conv stride (1 = the pre-2026-12-13 network)
  std::vector<int64_t> hidden = {512, 128};  ///< seq_mlp hidden widths
  double dropout = 0.2;
  bool uses_scalograms() const { return type == EstimatorModelType::kCwtCnn; }
  /// Each type has only its own keys (cwt_cnn: channels, stem_stride; seq_mlp: hidden):
  /// `type` is read first, so the reader then asks for that type's keys alone.
  template <class V>
  void fields(V& v) {
    v("type", type);
    if (uses_scalograms()) {
      v("channels", channels);
      v("stem_stride", stem_stride);
    } else {
      v("hidden", hidden);
    }
    v("dropout", dropout);
  }
  void validate(const std::string& source = "") const;
};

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
  /// The classes (affordance names) that training and validation must both have windows of:
  /// a run stops before its first step when one has none. Leave out a class the data lacks by
  /// design (records that start at contact have no no-contact windows).
  std::vector<std::string> classes = affordance_names();
  template <class V>
  void fields(V& v) {
    v("val_fraction", val_fraction);
    v("seed", seed);
    v("windows_per_class", windows_per_class);
    v("val_stride_s", val_stride_s);
    v("cache_dir", cache_dir);
    v("workers", workers);
    v("classes", classes);
  }
  void validate(const std::string& source = "") const;
};

struct EstimatorConfig {
  std::string description;  ///< free text, kept as read
  EstimatorModelConfig model;
  signals::TactileTransformConfig signals;
  EstimatorDataConfig data;
  ComputeConfig compute;
  OnlineFilterConfig online;
  /// "kind" is not a field: estimator_config_from_json checks it and to_json writes it.
  template <class V>
  void fields(V& v) {
    v("description", description);
    v("model", model);
    v("signals", signals);
    v("data", data);
    v("compute", compute);
    v("online", online);
  }
  void validate(const std::string& source = "") const;
};
/// Error when "kind" is not "estimator" or any object has a bad or unknown key. A run config's
/// "train" object is the trainer's (train/train_config.h), and is not read here.
EstimatorConfig estimator_config_from_json(const Json& config, const std::string& source = "");
/// The fields with "kind"; "description" only when set.
Json to_json(const EstimatorConfig& config);

/// The "kind" of a run config ("estimator", "policy"); Error naming `source` when absent.
std::string config_kind(const Json& config, const std::string& source);

}  // namespace craft::estimator
