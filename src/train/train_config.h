#pragma once
// The trainer's settings, the "train" object of a run config, and a whole run config: the
// model's part, which the layer that runs the model reads, with the trainer's part beside it.

#include <array>
#include <cstdint>
#include <string>

#include "core/config.h"
#include "estimator/estimator_config.h"
#include "policy/policy_config.h"

namespace craft::train {

using craft::to_json;  // the field-table to_json beside this namespace's own

/// The optimisation loop settings shared by every trainer.
struct TrainConfig {
  int64_t steps = 1000;  ///< optimizer steps (used when epochs == 0)
  int64_t epochs = 0;    ///< passes over the training set; > 0 overrides steps
  int64_t batch_size = 32;
  int64_t log_every = 50;  ///< steps between metrics.jsonl lines
  int64_t eval_every = 0;  ///< steps between validations; 0 = once per epoch
  double lr = 1e-3;
  double weight_decay = 1e-4;
  double grad_clip_norm = 10.0;  ///< 0 disables clipping
  uint64_t seed = 0;
  template <class V>
  void fields(V& v) {
    v("steps", steps);
    v("epochs", epochs);
    v("batch_size", batch_size);
    v("log_every", log_every);
    v("eval_every", eval_every);
    v("lr", lr);
    v("weight_decay", weight_decay);
    v("grad_clip_norm", grad_clip_norm);
    v("seed", seed);
  }
  void validate(const std::string& source = "") const;
};

/// The learning rate over training: constant, or cosine to 0 at the end.
enum class LrSchedule { kConstant, kCosine };
constexpr std::array<EnumName<LrSchedule>, 2> enum_names(LrSchedule) {
  return {{{LrSchedule::kConstant, "constant"}, {LrSchedule::kCosine, "cosine"}}};
}

/// TrainConfig plus the loop settings only the trainer reads, in the same "train" object.
struct TrainerConfig {
  TrainConfig base;
  LrSchedule schedule = LrSchedule::kCosine;
  int64_t warmup_steps = 0;  ///< linear warm-up from 0 before the schedule
  int64_t save_every = 0;    ///< steps between last.pt saves; 0 = at each validation
  template <class V>
  void fields(V& v) {
    base.fields(v);
    v("schedule", schedule);
    v("warmup_steps", warmup_steps);
    v("save_every", save_every);
  }
  void validate(const std::string& source = "") const;
};
/// Parses the "train" object: TrainConfig's keys plus schedule, warmup_steps, save_every.
TrainerConfig trainer_config_from_json(const Json& train, const std::string& source = "");

/// A whole config file that `craft train` runs: the model's part (ModelConfig, which reads
/// every key but "train") and the trainer's "train" object.
template <class ModelConfig>
struct TrainingConfig : ModelConfig {
  TrainerConfig train;
};
using EstimatorTrainingConfig = TrainingConfig<estimator::EstimatorConfig>;
using PolicyTrainingConfig = TrainingConfig<policy::PolicyRunConfig>;

/// Both parts of an estimator config file (kind "estimator"), each parsed and validated.
EstimatorTrainingConfig estimator_training_config_from_json(const Json& config,
                                                            const std::string& source = "");
/// Both parts of a policy config file (kind "policy").
PolicyTrainingConfig policy_training_config_from_json(const Json& config,
                                                      const std::string& source = "");
/// The config file again: the model part's to_json with "train".
template <class ModelConfig>
Json to_json(const TrainingConfig<ModelConfig>& config) {
  Json j = to_json(static_cast<const ModelConfig&>(config));
  j["train"] = to_json(config.train);
  return j;
}

}  // namespace craft::train
