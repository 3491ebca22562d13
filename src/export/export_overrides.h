#pragma once
// Inside the export: `craft export --set` overrides split by where they go.

#include <string>
#include <vector>

namespace craft::exporting {

struct ExportOverrides {
  std::vector<std::string> estimator;  ///< online.*: the estimator's config
  std::vector<std::string> policy;     ///< policy.*: the policy's config
  std::vector<std::string> sensor_health;
  std::vector<std::string> safety;
};

/// Error (OptionError on "overrides") for a key outside kExportOverridableKeys, a key given
/// twice, or a policy setting without a learned policy.
ExportOverrides split_export_overrides(const std::vector<std::string>& overrides, bool learned);

/// Where a config's values came from, for validation errors: the file alone, or the file
/// changed by the overrides (so a bad override is not blamed on a file that does not hold it).
std::string config_source(const std::string& path, const std::vector<std::string>& overrides);

}  // namespace craft::exporting
