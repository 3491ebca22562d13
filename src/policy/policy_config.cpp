#include "policy/policy_config.h"

#include <cmath>

#include "estimator/online_filter.h"
#include "models/act.h"
#include "models/checkpoint.h"
#include "signals/tactile.h"

namespace craft::policy {

void PolicyConfig::validate(const models::ActOptions& model, const std::string& source) const {
  if (n_action_steps < 0 || n_action_steps > model.chunk_size) {
    config_value_error(
        source, "policy.n_action_steps",
        "in [0, model.chunk_size = " + std::to_string(model.chunk_size) + "] (0 = the whole chunk)",
        std::to_string(n_action_steps));
  }
  if (temporal_ensemble && n_action_steps > 1) {
    config_value_error(source, "policy.n_action_steps",
                       "0 or 1 with policy.temporal_ensemble (the model is queried every step)",
                       std::to_string(n_action_steps));
  }
  if (prefetch_steps != 0) {
    const int64_t steps = action_steps(model.chunk_size);
    if (temporal_ensemble) {
      config_value_error(source, "policy.prefetch_steps",
                         "0 with policy.temporal_ensemble (every step queries)",
                         std::to_string(prefetch_steps));
    }
    if (prefetch_steps < 0 || prefetch_steps >= steps ||
        prefetch_steps + steps > model.chunk_size) {
      config_value_error(source, "policy.prefetch_steps",
                         "in [0, n_action_steps = " + std::to_string(steps) +
                             ") with prefetch_steps + n_action_steps <= model.chunk_size = " +
                             std::to_string(model.chunk_size),
                         std::to_string(prefetch_steps));
    }
  }
  if (hold_first_query && prefetch_steps == 0) {
    config_value_error(source, "policy.hold_first_query",
                       "false without policy.prefetch_steps (the hold lasts prefetch_steps steps)",
                       "true");
  }
  if (hold_first_query && model.action_dim != model.qpos_dim) {
    config_value_error(source, "model.action_dim",
                       "model.qpos_dim = " + std::to_string(model.qpos_dim) +
                           " with policy.hold_first_query (the hold commands the qpos)",
                       std::to_string(model.action_dim));
  }
  // LeRobot's ensembler takes any finite m: m > 0 weighs the older predictions more (ACT's
  // 0.01), m < 0 the newer ones.
  if (!std::isfinite(temporal_ensemble_coeff)) {
    config_value_error(source, "policy.temporal_ensemble_coeff", "a finite number",
                       std::to_string(temporal_ensemble_coeff));
  }
  if (relative_actions() && model.action_dim != model.qpos_dim) {
    config_value_error(source, "model.action_dim",
                       "model.qpos_dim = " + std::to_string(model.qpos_dim) +
                           " with policy.action_frame \"relative\"",
                       std::to_string(model.action_dim));
  }
}

void PolicyDataConfig::validate(const std::string& source) const {
  if (!(val_fraction >= 0.0 && val_fraction < 1.0)) {
    config_value_error(source, "data.val_fraction", "in [0, 1)", std::to_string(val_fraction));
  }
  if (cache_mb < 0) config_value_error(source, "data.cache_mb", ">= 0", std::to_string(cache_mb));
  if (max_val_samples <= 0) {
    config_value_error(source, "data.max_val_samples", "> 0", std::to_string(max_val_samples));
  }
  parse_fields<signals::TactileTransformConfig>(JsonFields(tactile, "data.tactile", source))
      .validate(source);
  if (affordance_from_estimator() && estimator.empty()) {
    config_value_error(source, "data.estimator",
                       "an estimator run folder (data.affordance_from \"estimator\")", "\"\"");
  }
  if (!estimator_online.is_object()) {
    config_value_error(source, "data.estimator_online", "an object", estimator_online.dump());
  }
  estimator::online_filter_config_from_json(
      JsonFields(estimator_online, "data.estimator_online", source));
}

void PolicyInitConfig::validate(const std::string& source) const {
  if (partial && from.empty()) {
    config_value_error(source, "init.partial", "init.from naming a run folder or checkpoint",
                       "true with no init.from");
  }
}

void PolicyRunConfig::validate(const std::string& source) const {
  model.validate(source);
  policy.validate(model, source);
  data.validate(source);
  if (data.affordance_from_estimator() && !model.affordance_token) {
    config_value_error(source, "data.affordance_from",
                       "\"labels\" for a model without the affordance token (model."
                       "affordance_token false)",
                       "\"estimator\"");
  }
  init.validate(source);
  compute.validate(source);
}

PolicyRunConfig policy_run_config_from_json(const Json& config, const std::string& source) {
  JsonFields f(config, "", source);
  std::string kind;
  f.get("kind", kind);
  if (kind != "policy") config_value_error(source, "kind", "\"policy\"", "\"" + kind + "\"");
  f.has("train");  // the trainer's
  return parse_fields<PolicyRunConfig>(std::move(f));
}

Json to_json(const PolicyRunConfig& c) {
  Json j = write_fields(c);
  j["kind"] = "policy";
  // Only when set: the configs of runs trained from scratch read as before.
  if (c.init.from.empty()) j.erase("init");
  return j;
}

models::ParameterReport policy_parameter_report(const Json& config) {
  PolicyRunConfig run = policy_run_config_from_json(config, "config");
  run.model.backbone_weights.clear();  // the counts do not depend on the values
  const models::Act net(run.model);
  return models::parameter_report(*net);
}

}  // namespace craft::policy
