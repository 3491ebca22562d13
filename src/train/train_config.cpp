#include "train/train_config.h"

#include <string>

namespace craft::train {

namespace {

/// The "train" object of `config` (defaults when it has none).
TrainerConfig trainer_part(const Json& config, const std::string& source) {
  return trainer_config_from_json(
      config.is_object() && config.contains("train") ? config.at("train") : Json::object(), source);
}

}  // namespace

void TrainConfig::validate(const std::string& source) const {
  if (steps <= 0 && epochs <= 0) {
    config_value_error(source, "train.steps", "> 0 (or train.epochs > 0)", std::to_string(steps));
  }
  if (epochs < 0) config_value_error(source, "train.epochs", ">= 0", std::to_string(epochs));
  if (batch_size <= 0)
    config_value_error(source, "train.batch_size", "> 0", std::to_string(batch_size));
  if (log_every <= 0)
    config_value_error(source, "train.log_every", "> 0", std::to_string(log_every));
  if (eval_every < 0)
    config_value_error(source, "train.eval_every", ">= 0", std::to_string(eval_every));
  if (!(lr > 0)) config_value_error(source, "train.lr", "> 0", std::to_string(lr));
  if (!(weight_decay >= 0)) {
    config_value_error(source, "train.weight_decay", ">= 0", std::to_string(weight_decay));
  }
  if (!(grad_clip_norm >= 0)) {
    config_value_error(source, "train.grad_clip_norm", ">= 0", std::to_string(grad_clip_norm));
  }
}

void TrainerConfig::validate(const std::string& source) const {
  base.validate(source);
  if (warmup_steps < 0) {
    config_value_error(source, "train.warmup_steps", ">= 0", std::to_string(warmup_steps));
  }
  if (save_every < 0)
    config_value_error(source, "train.save_every", ">= 0", std::to_string(save_every));
}

TrainerConfig trainer_config_from_json(const Json& train, const std::string& source) {
  return parse_fields<TrainerConfig>(JsonFields(train, "train", source));
}

EstimatorTrainingConfig estimator_training_config_from_json(const Json& config,
                                                            const std::string& source) {
  return {estimator::estimator_config_from_json(config, source), trainer_part(config, source)};
}

PolicyTrainingConfig policy_training_config_from_json(const Json& config,
                                                      const std::string& source) {
  return {policy::policy_run_config_from_json(config, source), trainer_part(config, source)};
}

}  // namespace craft::train
