#pragma once
// `craft export`: turns a trained estimator run (and a policy) into a runtime bundle
// (runtime/manifest.h): manifest.json, the estimator's resolved config and weights as a named-
// tensor file (Python's torch.load reads it as a dict), the policy's (for learned policies),
// and the recovery trajectory. The robot (joints, actions, cameras) comes from the runs' data,
// the recovery and the safety limits from the user's files or that data.

#include <string>
#include <vector>

#include "core/config.h"
#include "domain/robot.h"

namespace craft::exporting {

// The field-table to_json (core/config.h), found by argument-dependent lookup for this
// namespace's structs.
using craft::to_json;

/// What `craft export` writes of the networks: the libtorch weights (the C++ runtime runs
/// them), those and ONNX files (--onnx), or ONNX files alone (--onnx-only, for ONNX Runtime or
/// TensorRT; the C++ runtime refuses such a bundle). docs/export.md.
enum class OnnxMode { kNone, kAlso, kOnly };

/// One exported ONNX file, as the manifest lists it.
struct OnnxModelExport {
  std::string name;  ///< "estimator" or "policy"
  std::string file;  ///< relative to the bundle: <name>.onnx
  int opset = 0;
  Json inputs;   ///< [{"name", "shape"}], -1 for the dynamic batch
  Json outputs;  ///< the same
  /// The PyTorch mirror the graph was traced from, against the C++ forward on a probe.
  double mirror_max_abs_err = 0.0;
};
Json to_json(const OnnxModelExport& model);

struct ExportOptions {
  std::string estimator_run;  ///< a `craft train` estimator run folder
  std::string checkpoint;     ///< "" = best.pt of the run
  /// "scripted": the bundle's policy is external (a scripted expert, or any
  /// controller of the user's) and the runtime adds perception and recovery to it. Otherwise a
  /// `craft train` policy run folder (ACT / CACT), whose SA settings must match the estimator's.
  std::string policy = "scripted";
  std::string policy_checkpoint;  ///< "" = best.pt of the policy run
  /// A recovery trajectory file (runtime/recovery.h), or kExternalRecovery: the user's
  /// controller recovers. "" = the training data folder's recovery.json when it has one,
  /// else the external recovery (said on stderr).
  std::string recovery_file;
  /// A robot file with the safety limits (export/robot_limits.h); "" = from the training data.
  std::string robot_file;
  /// A bundle without joints: perception and the mode switch only, for an external policy and
  /// recovery (a step then takes no qpos and returns no command).
  bool perception_only = false;
  std::string out_dir;           ///< refused when it exists and is not empty
  double tactile_rate_hz = 0.0;  ///< 0 = the rate of the run's training data
  bool recovery_enabled = true;  ///< written as the bundle's mode_switch.recovery_enabled
  /// `key=value` changes to inference-only settings (kExportOverridableKeys), written into the
  /// bundled configs: the filter can be retuned, or a policy switched between chunk queue and
  /// temporal ensembling, without retraining. Training settings are refused (UsageError).
  std::vector<std::string> overrides;
  OnnxMode onnx = OnnxMode::kNone;
};

/// ExportOptions::recovery_file for the user's own recovery.
inline constexpr const char* kExternalRecovery = "external";

/// The settings `craft export --set` may change: online.* go to the estimator's config,
/// policy.* to the policy's, sensor_health.* to the manifest's sensor_health, safety.* to the
/// safety limits (export/robot_limits.h SafetySettings).
extern const std::vector<std::string> kExportOverridableKeys;

/// An export config file ({"kind": "export"}, configs/fig3/export_*.json): the recovery switch
/// and the inference settings `craft export` otherwise takes as options. The keys of "online",
/// "policy" and "sensor_health" are those of kExportOverridableKeys.
struct ExportConfig {
  std::string kind;
  std::string description;  ///< free text, kept as read
  bool recovery_enabled = true;
  Json online = Json::object();
  Json policy = Json::object();
  Json sensor_health = Json::object();  ///< the bundle's sensor_health (runtime/sensor_health.h)
  Json safety = Json::object();         ///< export/robot_limits.h SafetySettings
  template <class V>
  void fields(V& v) {
    v("kind", kind);
    v("description", description);
    v("recovery_enabled", recovery_enabled);
    v("online", online);
    v("policy", policy);
    v("sensor_health", sensor_health);
    v("safety", safety);
  }
  /// Error naming the key for a key outside kExportOverridableKeys.
  void validate(const std::string& source = "") const;
  /// Every section as overrides ("online.duration_ms=400"), in key order.
  std::vector<std::string> overrides() const;
};
ExportConfig load_export_config(const std::string& path);

/// `options` over `config`: the config's overrides, each replaced by an override of options
/// with the same key; the recovery switch on only when both leave it on.
ExportOptions with_export_config(ExportOptions options, const ExportConfig& config);

/// What an export wrote.
struct ExportResult {
  std::string bundle_dir;
  std::string estimator_type;  ///< "cwt_cnn" or "seq_mlp"
  int64_t estimator_params = 0;
  std::string policy_type;  ///< "external" (the caller's controller) or "act"
  double tactile_rate_hz = 0.0;
  RobotDescription robot;     ///< the bundle's joints, actions and cameras
  std::string recovery;       ///< "trajectory" or "external"
  std::string recovery_note;  ///< why the recovery is external when nobody asked ("" otherwise)
  std::string safety_source;  ///< "data", the robot file, or "" (no limits)
  std::vector<std::string> files;  ///< checksummed in manifest.json
  std::vector<OnnxModelExport> onnx;
};
Json to_json(const ExportResult& result);

/// Writes the bundle into a temporary sibling folder, renames it into place and verifies it.
ExportResult export_bundle(const ExportOptions& options);

}  // namespace craft::exporting
