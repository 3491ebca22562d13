#include "estimator/estimator_config.h"

#include <algorithm>

#include "core/text.h"

namespace craft::estimator {

void EstimatorModelConfig::validate(const std::string& source) const {
  const auto& widths = uses_scalograms() ? channels : hidden;
  const char* key = uses_scalograms() ? "model.channels" : "model.hidden";
  if (uses_scalograms() && widths.empty())
    config_value_error(source, key, "a non-empty list", "[]");
  for (const int64_t w : widths) {
    if (w <= 0) config_value_error(source, key, "positive widths", std::to_string(w));
  }
  if (uses_scalograms() && stem_stride < 1) {
    config_value_error(source, "model.stem_stride", ">= 1", std::to_string(stem_stride));
  }
  if (!(dropout >= 0.0 && dropout < 1.0)) {
    config_value_error(source, "model.dropout", "a value in [0, 1)", std::to_string(dropout));
  }
}

void EstimatorDataConfig::validate(const std::string& source) const {
  if (!(val_fraction > 0.0 && val_fraction < 1.0)) {
    config_value_error(source, "data.val_fraction", "a value in (0, 1)",
                       std::to_string(val_fraction));
  }
  if (windows_per_class <= 0) {
    config_value_error(source, "data.windows_per_class", "> 0", std::to_string(windows_per_class));
  }
  if (!(val_stride_s >= 0.0)) {
    config_value_error(source, "data.val_stride_s", ">= 0", std::to_string(val_stride_s));
  }
  if (workers < 0) config_value_error(source, "data.workers", ">= 0", std::to_string(workers));
  if (classes.empty()) {
    config_value_error(source, "data.classes", "one class or more of " + join(affordance_names()),
                       "[]");
  }
  for (size_t i = 0; i < classes.size(); ++i) {
    const auto& names = affordance_names();
    if (std::find(names.begin(), names.end(), classes[i]) == names.end() ||
        std::find(classes.begin(), classes.begin() + static_cast<std::ptrdiff_t>(i), classes[i]) !=
            classes.begin() + static_cast<std::ptrdiff_t>(i)) {
      config_value_error(source, "data.classes", "distinct names of " + join(names),
                         "\"" + classes[i] + "\"" + did_you_mean(classes[i], names));
    }
  }
}

namespace {

/// " (an export config: craft export --config)": which command a config that is no model's is
/// for, "" when it does not look like any of the toolkit's.
std::string command_for(const Json& config) {
  if (!config.is_object()) return "";
  const std::string kind =
      config.value("kind", Json("")).is_string() ? config.value("kind", "") : "";
  if (kind == "export") return " (an export config: craft export --config)";
  if (config.contains("variants") && config.contains("seeds")) {
    return " (a sweep config: craft sweep --config)";
  }
  if (config.contains("episode_s") || config.contains("physics_timestep_s")) {
    return " (a simulator config: craft generate --config, craft rollout --config)";
  }
  return "";
}

}  // namespace

std::string config_kind(const Json& config, const std::string& source) {
  const bool model = config.is_object() && config.contains("kind") && config.at("kind").is_string();
  const std::string kind = model ? config.at("kind").get<std::string>() : "";
  if (kind != "estimator" && kind != "policy") {
    const std::string found =
        config.is_object() && config.contains("kind") ? config.at("kind").dump() : "no kind";
    throw Error((source.empty() ? std::string("config") : source) +
                ": kind: expected \"estimator\" or \"policy\" (a model config), found " + found +
                command_for(config));
  }
  return kind;
}

void EstimatorConfig::validate(const std::string& source) const {
  model.validate(source);
  signals.validate(source);
  data.validate(source);
  compute.validate(source);
  online.validate(source);
}

EstimatorConfig estimator_config_from_json(const Json& config, const std::string& source) {
  const std::string kind = config_kind(config, source);
  if (kind != "estimator") {
    config_value_error(source, "kind", "\"estimator\"", "\"" + kind + "\"");
  }
  JsonFields f(config, "", source);
  f.has("kind");   // checked above; marks it as known
  f.has("train");  // the trainer's
  return parse_fields<EstimatorConfig>(std::move(f));
}

Json to_json(const EstimatorConfig& c) {
  Json j = write_fields(c);
  j["kind"] = "estimator";
  // Only when set, as run folders' config.json have always been written.
  if (c.description.empty()) j.erase("description");
  return j;
}

}  // namespace craft::estimator
