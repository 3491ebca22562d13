#include "runtime/manifest.h"

#include <algorithm>

#include "core/fs.h"

namespace craft::runtime {

namespace {

/// A version-1 manifest as version 2 says it: the joints of io.joint_names drive every action
/// entry (there were no others), the cameras' sizes were not recorded, the recovery was always
/// a trajectory, and there were no safety limits.
Json upgraded_from_version_1(Json manifest, const std::string& path) {
  const auto refuse = [&](const char* field, const char* expected, const Json& found) {
    throw Error(path + ": " + field + " (a version-1 manifest): expected " + expected + ", found " +
                (found.is_null() ? std::string("nothing") : found.dump().substr(0, 80)));
  };
  if (!manifest["io"].is_object()) refuse("io", "an object", manifest["io"]);
  if (!manifest["recovery"].is_object()) refuse("recovery", "an object", manifest["recovery"]);
  Json& io = manifest["io"];
  const Json names = io.value("joint_names", Json());
  if (!names.is_array() ||
      !std::all_of(names.begin(), names.end(), [](const Json& n) { return n.is_string(); })) {
    refuse("io.joint_names", "the joints' names", names);
  }
  io["robot"] = {{"joint_names", names}, {"action_names", names}, {"cameras", Json::array()}};
  for (const char* gone : {"joint_names", "action_dim", "joint_order"}) io.erase(gone);
  manifest["recovery"]["type"] = "trajectory";
  manifest["safety"] = {{"enabled", false}};
  manifest["format_version"] = kBundleFormatVersion;
  return manifest;
}

}  // namespace

void BundleManifest::validate(const std::string& source) const {
  io.robot.validate(source);
  io.tactile.geometry.validate(source);
  if (!(io.control_rate_hz > 0.0) || !(io.tactile_rate_hz > 0.0)) {
    config_value_error(
        source, "io.control_rate_hz/tactile_rate_hz", "positive rates",
        std::to_string(io.control_rate_hz) + "/" + std::to_string(io.tactile_rate_hz));
  }
  filter.validate(source, "filter");
  mode_switch.validate(source);
  sensor_health.validate(source);
  safety.validate(source);
  if (recovery.type == RecoveryKind::kTrajectory && recovery.file.empty()) {
    config_value_error(source, "recovery.file", "the trajectory's file (recovery.type trajectory)",
                       "\"\"");
  }
}

bool BundleManifest::has_backend(const std::string& name) const {
  return std::find(backends.begin(), backends.end(), name) != backends.end();
}

BundleManifest read_manifest(const std::string& dir) {
  Json json = verify_bundle(dir);
  const std::string path = dir + "/" + kManifestName;
  if (json.value("format_version", 0) == 1) json = upgraded_from_version_1(std::move(json), path);
  return parse_fields<BundleManifest>(JsonFields(json, "", path));
}

void write_manifest(const std::string& dir, BundleManifest manifest,
                    const std::vector<std::string>& files) {
  manifest.format = kBundleFormat;
  manifest.format_version = kBundleFormatVersion;
  manifest.library_version = CRAFT_VERSION;
  if (manifest.created_utc.empty()) manifest.created_utc = utc_now();
  manifest.files.clear();
  for (const auto& file : files) manifest.files[file] = sha256_file(dir + "/" + file);
  write_json_atomic(dir + "/" + kManifestName, to_json(manifest));
}

}  // namespace craft::runtime
