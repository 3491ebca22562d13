// The export's settings: the keys `craft export --set` may change, their split into the
// bundled configs and the manifest's sections, and the export config file.

#include <algorithm>
#include <array>
#include <set>

#include "core/fs.h"
#include "core/text.h"
#include "export/export.h"
#include "export/export_overrides.h"
#include "export/robot_limits.h"
#include "runtime/sensor_health.h"

namespace craft::exporting {

const std::vector<std::string> kExportOverridableKeys = [] {
  std::vector<std::string> keys = {"online.ema_alpha",
                                   "online.duration_ms",
                                   "policy.n_action_steps",
                                   "policy.temporal_ensemble",
                                   "policy.temporal_ensemble_coeff",
                                   "policy.prefetch_steps",
                                   "policy.hold_first_query"};
  // items() does not keep a temporary alive.
  for (const auto& [section, defaults] :
       {std::pair<const char*, Json>{"sensor_health", to_json(runtime::SensorHealthConfig{})},
        {"safety", to_json(SafetySettings{})}}) {
    for (const auto& item : defaults.items())
      keys.push_back(std::string(section) + "." + item.key());
  }
  return keys;
}();

ExportOverrides split_export_overrides(const std::vector<std::string>& overrides, bool learned) {
  ExportOverrides out;
  std::set<std::string> seen;
  for (const std::string& assignment : overrides) {
    const size_t eq = assignment.find('=');
    const std::string key = assignment.substr(0, eq);
    const auto& allowed = kExportOverridableKeys;
    if (eq == std::string::npos ||
        std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      throw OptionError("overrides",
                        "expected key=value with key one of " + join(allowed) +
                            " (inference settings; the rest is fixed by training), found " +
                            (eq == std::string::npos ? "no '='" : "'" + key + "'"),
                        assignment);
    }
    if (!seen.insert(key).second) {
      throw OptionError("overrides", "expected each key once, found '" + key + "' twice",
                        assignment);
    }
    const std::string section = key.substr(0, key.find('.'));
    if (section == "policy" && !learned) {
      throw OptionError("overrides",
                        "expected a learned policy for a policy setting, found policy "
                        "\"scripted\"",
                        assignment);
    }
    (section == "policy"          ? out.policy
     : section == "sensor_health" ? out.sensor_health
     : section == "safety"        ? out.safety
                                  : out.estimator)
        .push_back(assignment);
  }
  return out;
}

std::string config_source(const std::string& path, const std::vector<std::string>& overrides) {
  return overrides.empty() ? path : path + " with overrides " + join(overrides, ", ");
}

namespace {

/// The config's override sections, by name.
std::array<std::pair<const char*, const Json*>, 4> override_sections(const ExportConfig& c) {
  return {{{"online", &c.online},
           {"policy", &c.policy},
           {"sensor_health", &c.sensor_health},
           {"safety", &c.safety}}};
}

}  // namespace

void ExportConfig::validate(const std::string& source) const {
  if (kind != "export") config_value_error(source, "kind", "\"export\"", "\"" + kind + "\"");
  for (const auto& [section, values] : override_sections(*this)) {
    if (!values->is_object()) config_value_error(source, section, "an object", values->dump());
    for (const auto& item : values->items()) {
      const std::string name = std::string(section) + "." + item.key();
      const auto& allowed = kExportOverridableKeys;
      if (std::find(allowed.begin(), allowed.end(), name) == allowed.end()) {
        config_value_error(source, name, "one of " + join(allowed) + " (inference settings)",
                           "an unknown key" + did_you_mean(name, allowed));
      }
    }
  }
}

std::vector<std::string> ExportConfig::overrides() const {
  std::vector<std::string> out;
  for (const auto& [section, values] : override_sections(*this)) {
    for (const auto& item : values->items()) {
      out.push_back(std::string(section) + "." + item.key() + "=" + item.value().dump());
    }
  }
  return out;
}

ExportConfig load_export_config(const std::string& path) {
  return parse_fields<ExportConfig>(JsonFields(load_json_file(config_file_path(path)), "", path));
}

ExportOptions with_export_config(ExportOptions options, const ExportConfig& config) {
  const auto key_of = [](const std::string& a) { return a.substr(0, a.find('=')); };
  std::vector<std::string> merged;
  for (const std::string& assignment : config.overrides()) {
    const bool replaced =
        std::any_of(options.overrides.begin(), options.overrides.end(),
                    [&](const std::string& o) { return key_of(o) == key_of(assignment); });
    if (!replaced) merged.push_back(assignment);
  }
  merged.insert(merged.end(), options.overrides.begin(), options.overrides.end());
  options.overrides = std::move(merged);
  options.recovery_enabled = options.recovery_enabled && config.recovery_enabled;
  return options;
}

}  // namespace craft::exporting
