#include "estimator/estimator_config.h"

namespace craft {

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

EstimatorModelConfig estimator_model_config_from_json(JsonFields fields) {
  return parse_fields<EstimatorModelConfig>(std::move(fields));
}

Json to_json(const EstimatorModelConfig& c) {
  return write_fields(c);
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
}

EstimatorDataConfig estimator_data_config_from_json(JsonFields fields) {
  return parse_fields<EstimatorDataConfig>(std::move(fields));
}

Json to_json(const EstimatorDataConfig& c) {
  return write_fields(c);
}

std::string config_kind(const Json& config, const std::string& source) {
  if (!config.is_object() || !config.contains("kind") || !config.at("kind").is_string()) {
    throw Error((source.empty() ? std::string("config") : source) +
                ": kind: expected \"estimator\" or \"policy\", found " +
                (config.is_object() && config.contains("kind") ? config.at("kind").dump()
                                                               : std::string("nothing")));
  }
  return config.at("kind").get<std::string>();
}

EstimatorConfig estimator_config_from_json(const Json& config, const std::string& source) {
  const std::string kind = config_kind(config, source);
  if (kind != "estimator") {
    config_value_error(source, "kind", "\"estimator\"", "\"" + kind + "\"");
  }
  JsonFields f(config, "", source);
  std::string kind_read;
  f.get("kind", kind_read);
  EstimatorConfig c;
  f.get("description", c.description);
  c.model = estimator_model_config_from_json(f.object("model"));
  c.signals = signals::tactile_transform_config_from_json(f.object("signals"));
  c.data = estimator_data_config_from_json(f.object("data"));
  c.train = trainer_config_from_json(f.raw("train"), source);
  c.compute = compute_config_from_json(f.object("compute"));
  c.online = online_filter_config_from_json(f.object("online"));
  f.finish();
  return c;
}

Json to_json(const EstimatorConfig& c) {
  Json j = {{"kind", "estimator"},           {"model", to_json(c.model)},
            {"signals", to_json(c.signals)}, {"data", to_json(c.data)},
            {"train", to_json(c.train)},     {"compute", to_json(c.compute)},
            {"online", to_json(c.online)}};
  if (!c.description.empty()) j["description"] = c.description;
  return j;
}

}  // namespace craft
